"""``caccd --config FILE --check``: every start-up check that needs no bus (the config with
the command line's overrides, its profile and bindings, the gains, the stability gate), one
line, and no bus opened: what a vehicle PC runs before it starts the unit, and what the
wheel's install test runs with nothing but the package."""

from __future__ import annotations

import can
import pytest

from caccd.app import main

from .conftest import CONFIG


@pytest.fixture
def no_bus(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("--check opened a bus")

    monkeypatch.setattr(can, "Bus", refuse)


CASES = [
    # case, config, extra arguments, exit code, the line's text
    ("the default profile", "vehicle1.yaml", [], 0,
     "ok (profile default: vehicle on socketcan vcan1; stable, spectral radius 0.9928"),
    ("the sedan's three channels", "sedan/vehicle1.yaml", ["--bind", "radar=can7"], 0,
     "vehicle on socketcan can0, radar on socketcan can7, v2v on socketcan can2; stable"),
    ("a bad binding", "vehicle1.yaml", ["--bind", "radar"], 2,
     "caccd: error: --bind 'radar': give LOGICAL=CHANNEL"),
]


@pytest.mark.parametrize(("config", "extra", "code", "text"), [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_check_is_one_line(no_bus: None, capsys: pytest.CaptureFixture[str], config: str,
                           extra: list[str], code: int, text: str) -> None:
    assert main(["--config", str(CONFIG / config), "--check", *extra]) == code
    out = capsys.readouterr()
    said = [x for x in (out.out + out.err).splitlines() if x.startswith("caccd:")]
    assert len(said) == 1 and text in said[0], said


def test_an_unstable_config_fails_the_check(no_bus: None, tmp_path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    p = tmp_path / "v.yaml"
    p.write_text((CONFIG / "vehicle1.yaml").read_text().replace("b: 12.5", "b: 11.0"))
    assert main(["--config", str(p), "--check"]) == 1
    assert "not string-stable" in capsys.readouterr().err
    assert main(["--config", str(p), "--check", "--allow-unstable"]) == 0
    assert "NOT stable, allowed" in capsys.readouterr().out
