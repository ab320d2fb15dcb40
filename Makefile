# The two newcomer commands: `make demo` (main job) and `make test`. Both set up .venv first.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
OUT ?= out

.PHONY: demo test lint bench dist clean

PLUGINS := plugins/cacc-checksum-sedan  # the sedan profile's checksum, a cacc.checksums plug-in

$(STAMP): pyproject.toml $(addsuffix /pyproject.toml,$(PLUGINS))
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]' $(addprefix -e ./,$(PLUGINS))
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/cacc bench --scenario paper-5 --out $(OUT)/bench-paper-5 --attempts 3
	$(BIN)/cacc analyze --plots $(OUT)/figures

lint: $(STAMP)
	$(BIN)/ruff check daemon hil tests bench plugins
	$(BIN)/mypy

test: $(STAMP) lint
	$(BIN)/python -m pytest

bench: $(STAMP)
	$(BIN)/python bench/run_all.py

dist: $(STAMP)  # the sdist and the wheel, which carries the DBCs, configs and units
	rm -rf dist
	$(BIN)/python -m build --outdir dist .

clean:
	rm -rf $(VENV) $(OUT) dist .pytest_cache .mypy_cache .ruff_cache
