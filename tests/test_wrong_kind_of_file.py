"""A scenario given where a vehicle config is expected, or the other way round, is said in
one line naming the file and what to give instead, not as one line per unknown key."""

from __future__ import annotations

import pytest

from cacc.cli.main import main as cacc_main
from caccd.app import main as caccd_main

from .conftest import CONFIG

SCENARIO = CONFIG / "scenarios" / "paper-5.yaml"
VEHICLE = CONFIG / "vehicle1.yaml"


@pytest.mark.parametrize(("main", "argv", "said"), [
    (caccd_main, ["--config", str(SCENARIO), "--interface", "virtual"],
     f"caccd: error: {SCENARIO}: a scenario (it has followers, leader), not a vehicle config"),
    (cacc_main, ["analyze", str(SCENARIO)],
     f"cacc: error: {SCENARIO}: a scenario (it has followers, leader), not a vehicle config"),
    (cacc_main, ["simulate", "--scenario", str(VEHICLE), "--out", "unused"],
     f"cacc: error: {VEHICLE}: a vehicle config (it has controller, preceding, vehicle), "
     "not a scenario"),
])
def test_the_other_kind_of_file_is_one_line(main, argv, said, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(said), err


@pytest.mark.parametrize("path", [SCENARIO, VEHICLE])
def test_check_config_still_takes_either(path, capsys):
    assert cacc_main(["check-config", str(path)]) == 0
    assert capsys.readouterr().out.startswith(f"{path}: ok (")
