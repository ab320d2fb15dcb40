"""``cacc deploy``: a vehicle PC's units, sysusers file and example configs, from the
installed package (``cacc.cli.deploy``): listed, shown as shipped, installed under a root,
a vehicle's own config kept; a name it does not ship is one line naming those it does."""

from __future__ import annotations

from pathlib import Path

import pytest

from cacc.cli.deploy import SHIPPED
from cacc.cli.main import main

from .conftest import ROOT


def test_every_shipped_file_is_listed_with_where_it_goes(capsys: pytest.CaptureFixture[str]):
    assert main(["deploy", "--list"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == len(SHIPPED)
    assert "caccd@.service             /etc/systemd/system/caccd@.service" in out
    assert any(x.startswith("80-can.network") and "not installed" in x for x in out)


@pytest.mark.parametrize("shipped", SHIPPED, ids=[s.name for s in SHIPPED])
def test_shown_as_in_the_checkout(shipped, capsys: pytest.CaptureFixture[str]):
    assert main(["deploy", "--show", shipped.name]) == 0
    assert capsys.readouterr().out == (ROOT / shipped.source).read_text()


def test_installed_under_a_root_keeping_the_vehicles_config(tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]):
    own = tmp_path / "etc/cacc/vehicle1.yaml"
    own.parent.mkdir(parents=True)
    own.write_text("# this car's own\n")
    assert main(["deploy", "--root", str(tmp_path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert own.read_text() == "# this car's own\n"
    assert f"kept      {own} (the vehicle's own)" in lines
    for s in SHIPPED:
        if s.target is None:
            assert not (tmp_path / "etc/systemd/network").exists()
        elif s.name != "vehicle1.yaml":
            target = tmp_path / s.target
            assert target.read_text() == (ROOT / s.source).read_text(), s.name
            assert target.stat().st_mode & 0o777 == 0o644
    assert (tmp_path / "usr/lib/sysusers.d/cacc.conf").exists()
    assert main(["deploy", "--root", str(tmp_path)]) == 0  # again: the same files


def test_a_name_it_does_not_ship_is_one_line(capsys: pytest.CaptureFixture[str]):
    assert main(["deploy", "--show", "caccd.service"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "caccd.service: not a shipped file" in err[0]
    assert "caccd@.service" in err[0]
