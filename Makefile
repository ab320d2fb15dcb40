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

# The real-SocketCAN VM stage (tests marked vcan: qemu under TCG, its bench in slow motion)
# runs in a lane of its own beside the other tests, told so (CACC_VM_BESIDE_LOAD: its time
# scales stretched for a shared host); the other lane holds its timing beside one busy
# process. After the host's tests that lane runs the deployment stage (marked systemd, a
# second VM); the tests marked alone bring their own busy neighbour and run last, by
# themselves. On two cores the suite then takes about the longer lane's time, not the sum.
VM_LOG := $(OUT)/test-vcan-stage.log

test: $(STAMP) lint
	@mkdir -p $(OUT)
	@echo "the VM stage runs beside the other tests; its log: $(VM_LOG)"
	@CACC_VM_BESIDE_LOAD=1 $(BIN)/python -m pytest -m vcan > $(VM_LOG) 2>&1 & vm=$$!; \
	$(BIN)/python -m pytest -m "not vcan and not systemd and not alone"; host=$$?; \
	$(BIN)/python -m pytest -m "systemd and not vcan"; deploy=$$?; \
	wait $$vm; vm_rc=$$?; \
	echo "== the VM stage (pytest -m vcan), exit $$vm_rc; $(VM_LOG) ends:"; \
	tail -n 30 $(VM_LOG); \
	$(BIN)/python -m pytest -m "alone and not vcan and not systemd"; alone=$$?; \
	[ $$host = 0 ] && [ $$deploy = 0 ] && [ $$vm_rc = 0 ] && [ $$alone = 0 ]

bench: $(STAMP)
	$(BIN)/python bench/run_all.py

dist: $(STAMP)  # the sdist and the wheel, which carries the DBCs, configs and units
	rm -rf dist
	$(BIN)/python -m build --outdir dist .

clean:
	rm -rf $(VENV) $(OUT) dist .pytest_cache .mypy_cache .ruff_cache
