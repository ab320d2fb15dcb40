"""Without an optional package, what needs it says in one line which package and which
extra bring it, and everything else keeps working (cantools' ``_load_subparser``)."""

from __future__ import annotations

import sys
from importlib.metadata import EntryPoint
from pathlib import Path

import pytest

import cacc
from cacc.cli import main as cli

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


def without(monkeypatch, *modules: str) -> None:
    """As if ``modules`` were not installed (and not imported yet by anything here)."""
    for name in list(sys.modules):
        if name.split(".")[0] in modules or name == "cacc.plots":
            monkeypatch.delitem(sys.modules, name)
    monkeypatch.delattr(cacc, "plots", raising=False)
    for m in modules:
        monkeypatch.setitem(sys.modules, m, None)


def test_simulate_without_matplotlib_finishes_and_names_the_extra(monkeypatch, tmp_path,
                                                                  capsys):
    without(monkeypatch, "matplotlib")
    assert cli.main(["simulate", "--scenario", "experiment-2", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr()
    assert (tmp_path / "trajectories.csv").exists() and (tmp_path / "metrics.json").exists()
    assert "no plot: the plot needs matplotlib, which is not installed: pip install " \
           "'predictor-cacc[plots]'" in out.out
    assert "Traceback" not in out.err


def test_analyze_plots_without_matplotlib_is_one_line(monkeypatch, tmp_path, capsys):
    without(monkeypatch, "matplotlib")
    assert cli.main(["analyze", "--plots", str(tmp_path)]) == 1
    assert capsys.readouterr().err.strip().splitlines() == [
        "cacc: error: cacc analyze --plots needs matplotlib, which is not installed: "
        "pip install 'predictor-cacc[plots]'"]


def test_bench_on_remote_servers_without_python_can_remote_is_one_line(monkeypatch, tmp_path,
                                                                       capsys):
    without(monkeypatch, "can_remote")
    code = cli.main(["bench", "--scenario", "experiment-2", "--bus", "remote", "--out",
                     str(tmp_path)])
    assert code == 1
    assert capsys.readouterr().err.strip().splitlines() == [
        "cacc: error: --bus remote needs python-can-remote, which is not installed: "
        "pip install 'predictor-cacc[bench]'"]


def test_a_subcommand_whose_module_cannot_load_says_what_to_install(monkeypatch, tmp_path,
                                                                    capsys):
    """A command module that imports a missing package: listed, and one line when used;
    the other commands still work."""
    (tmp_path / "needs_remote.py").write_text("import can_remote\n\n\ndef add_subparser(s):\n"
                                              "    raise AssertionError\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    without(monkeypatch, "can_remote")
    real = cli.commands()
    broken = EntryPoint("bench", "needs_remote", cli.COMMANDS)
    monkeypatch.setattr(cli, "commands",
                        lambda: [e for e in real if e.name != "bench"] + [broken])
    assert cli.main(["bench", "--scenario", "paper-5"]) == 1
    assert capsys.readouterr().err.strip().splitlines() == [
        "cacc: error: cacc bench needs python-can-remote, which is not installed: "
        "pip install 'predictor-cacc[bench]'"]
    assert cli.main(["analyze"]) == 0


def test_every_shipped_command_is_an_entry_point():
    assert [e.name for e in cli.commands()] == list(cli.ORDER)


def test_monitor_without_textual_is_one_line(monkeypatch, capsys):
    without(monkeypatch, "textual")
    monkeypatch.delitem(sys.modules, "cacc.monitor_app", raising=False)
    log = Path(__file__).parent / "data" / "experiment-2-vcan1.log.gz"
    assert cli.main(["monitor", "--log", str(log)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["cacc: error: cacc monitor needs textual, which is not installed: "
                   "pip install 'predictor-cacc[monitor]'"]
