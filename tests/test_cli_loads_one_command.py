"""`cacc COMMAND` imports that command's module, not every command's: the HIL process that
the bench starts (`cacc hil`) must not pay for the identification's or the bench's imports,
and `cacc --help` still lists them all."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from cacc.cli.main import command_named, commands

ROOT = Path(__file__).resolve().parents[1]
MODULES = {ep.name: ep.value for ep in commands()}


def loaded_after(argv: list[str]) -> set[str]:
    """The command modules imported once ``cacc`` built its parser for ``argv`` (in a
    fresh interpreter)."""
    code = ("import sys\n"
            "from cacc.cli.main import build_parser, command_named\n"
            f"argv = {argv!r}\n"
            "build_parser(command_named(argv))\n"
            f"print(' '.join(m for m in {sorted(MODULES.values())!r} if m in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True, cwd=ROOT).stdout
    return set(out.split())


@pytest.mark.parametrize("argv, command", [
    (["hil", "--scenario", "paper-5"], "hil"),
    (["--debug", "check-config", "config/vehicle1.yaml"], "check-config"),
    (["identify", "run.log", "--config", "config/vehicle1.yaml"], "identify"),
])
def test_a_command_loads_its_own_module_only(argv, command):
    assert command_named(argv) == command
    assert loaded_after(argv) == {MODULES[command]}


@pytest.mark.parametrize("argv", [[], ["--help"], ["--debug"], ["no-such-command"]])
def test_without_a_known_command_every_command_is_loaded(argv):
    assert command_named(argv) is None
    assert loaded_after(argv) == set(MODULES.values())


def test_help_lists_every_command():
    done = subprocess.run([sys.executable, "-m", "cacc.cli.main", "--help"],
                          capture_output=True, text=True, cwd=ROOT, check=True)
    assert all(name in done.stdout for name in MODULES)
