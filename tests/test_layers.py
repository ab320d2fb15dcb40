"""The layers run one way: contract and core (``cacc``) <- daemon (``caccd``) <- bench
(``cacc_hil``) <- tools (``bench/``). No module imports a layer above its own, not even
lazily inside a function, and no modules import each other in a cycle."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAYERS = {"cacc": 0, "caccd": 1, "cacc_hil": 2, "tools": 3}
SOURCES = {"cacc": ROOT / "daemon" / "cacc", "caccd": ROOT / "daemon" / "caccd",
           "cacc_hil": ROOT / "hil" / "cacc_hil", "tools": ROOT / "bench"}


def modules() -> dict[str, Path]:
    out = {}
    for pkg, where in SOURCES.items():
        for path in where.rglob("*.py"):
            rel = path.relative_to(where).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            out[".".join([pkg, *parts]) if pkg != "tools" else f"tools.{rel.stem}"] = path
    return out


def imports(name: str, path: Path, top_level_only: bool = False) -> set[str]:
    """The first-party modules ``name`` imports (relative imports resolved)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            # ``from pkg import sub`` imports the module pkg.sub (and runs pkg's __init__,
            # which a module inside pkg is already part of); ``from mod import name`` imports mod
            subs = {f"{base}.{a.name}" for a in node.names}
            found |= subs if subs <= set(ALL) else {base}
    return {m for m in found if m.split(".")[0] in LAYERS}


def layer(module: str) -> int:
    return LAYERS[module.split(".")[0]]


ALL = modules()


@pytest.mark.parametrize("name", sorted(ALL))
def test_no_module_imports_a_layer_above_its_own(name):
    above = sorted(m for m in imports(name, ALL[name]) if layer(m) > layer(name))
    assert above == []


# The bench's own groups run one way too: the records its processes exchange under
# everything; the world, the bus, the machine's conduct and the HIL's slot keeping know
# nothing of each other; the HIL's shell runs the world; a run brings up buses, HIL and
# daemons; the report judges a run; the monitor watches one; suites of runs and the
# command lines sit on top.
GROUPS = {"cacc_hil.hil_records": 0, "cacc_hil.world": 1, "cacc_hil.bus": 1,
          "cacc_hil.platform": 1, "cacc_hil.hil_timing": 1, "cacc_hil.notify": 1,
          "cacc_hil.hil": 2,
          "cacc_hil.run": 3, "cacc_hil.report": 4, "cacc_hil.bench_monitor": 4,
          "cacc_hil.suites": 5, "cacc_hil.cli_hil": 6, "cacc_hil.cli_bench": 6}


def group(module: str) -> str | None:
    return next((g for g in GROUPS if module == g or module.startswith(g + ".")), None)


@pytest.mark.parametrize("name", sorted(n for n in ALL if group(n)))
def test_the_bench_groups_import_only_groups_below_them(name):
    mine = group(name)
    assert mine is not None
    wrong = sorted(m for m in imports(name, ALL[name]) if (g := group(m)) is not None
                   and g != mine and GROUPS[g] >= GROUPS[mine])
    assert wrong == []


def test_every_bench_module_is_in_a_group():
    assert sorted(n for n in ALL if n.startswith("cacc_hil.") and not group(n)) == []


@pytest.mark.parametrize("top_level_only", [True, False], ids=["top-level", "lazy-too"])
def test_no_modules_import_each_other_in_a_cycle(top_level_only):
    """Not even through an import inside a function: a lazy import that closes a cycle
    hides a knot (two modules that are one), it does not untie it."""
    graph = {n: {m for m in imports(n, p, top_level_only) if m in ALL} for n, p in
             ALL.items()}
    done: set[str] = set()

    def visit(n: str, path: list[str]) -> None:
        if n in path:
            pytest.fail("import cycle: " + " -> ".join([*path[path.index(n):], n]))
        if n in done:
            return
        for m in sorted(graph[n]):
            visit(m, [*path, n])
        done.add(n)

    for n in sorted(graph):
        visit(n, [])


def test_the_scan_sees_the_imports_it_judges():
    """The checks above would pass on a scan that found nothing: it finds known edges."""
    assert "cacc.modes" in imports("caccd.step", ALL["caccd.step"])
    assert "caccd.rt" in imports("cacc_hil.hil", ALL["cacc_hil.hil"])
    assert "cacc_hil.world.dbw" in imports("cacc_hil.report.acceptance",
                                           ALL["cacc_hil.report.acceptance"])
    assert layer("tools.run_all") > layer("cacc_hil.report")


@pytest.mark.parametrize("entry", ["caccd.app", "cacc.cli.main", "cacc.cli.analyze"])
def test_the_daemon_and_the_core_load_without_the_bench_or_its_extras(entry):
    """A vehicle PC's install: no python-can-remote, no matplotlib; the bench's package is
    never imported by the daemon or the core."""
    code = ("import sys\n"
            "for m in ('can_remote', 'matplotlib'):\n    sys.modules[m] = None\n"
            f"import {entry}\n"
            "bench = sorted(m for m in sys.modules if m.split('.')[0] == 'cacc_hil')\n"
            "assert not bench, bench\n")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_no_module_name_is_used_twice():
    """One name for each thing: two modules of one name (two ``modes``, two ``step``) make
    every reader ask which one is meant."""
    stems = sorted(p.stem for p in ALL.values() if p.name != "__init__.py")
    assert sorted({s for s in stems if stems.count(s) > 1}) == []
