"""An e2e fixture that made its bench run again because the machine froze says so where a
CI log shows it (pytest's warnings summary), and fails when every run froze."""

from __future__ import annotations

import warnings
from types import SimpleNamespace
from typing import Any

import pytest

from tests import benchruns


def _script(monkeypatch: pytest.MonkeyPatch, spoiled: list[bool]) -> list[str]:
    """Bench runs whose reports are spoiled as scripted; the dirs they were given."""
    dirs: list[str] = []
    reports = iter(SimpleNamespace(machine_spoiled=s, platform_stalls=[{}] * (2 if s else 0))
                   for s in spoiled)

    def fake_run(name: str, out: Any, **_kw: Any) -> str:
        dirs.append(str(out))
        return name

    monkeypatch.setattr(benchruns, "run_bench", fake_run)
    monkeypatch.setattr(benchruns, "build_report", lambda _run: next(reports))
    monkeypatch.setattr(benchruns, "before_repeat", lambda *_a, **_k: lambda: None)
    return dirs


@pytest.mark.parametrize(("spoiled", "runs", "warned"), [
    ([False], 1, None),
    ([True, False], 2, r"paper-5: discarded 1 run\(s\) with a platform stall \(the machine "
                       r"froze or the host took the CPUs; platform stalls per run: \[2\]\); "
                       r"run 2 was judged"),
    ([True, True, True, False], 4, r"discarded 3 run\(s\).*\[2, 2, 2\]\); run 4"),
])
def test_a_repeat_is_a_warning(monkeypatch, tmp_path, spoiled, runs, warned):
    dirs = _script(monkeypatch, spoiled)
    if warned is None:
        with warnings.catch_warnings():
            warnings.simplefilter("error", benchruns.FrozenRunsRepeated)
            benchruns.clean_run("paper-5", lambda a: tmp_path / a)
    else:
        with pytest.warns(benchruns.FrozenRunsRepeated, match=warned):
            benchruns.clean_run("paper-5", lambda a: tmp_path / a)
    assert len(dirs) == runs


def test_every_run_frozen_fails(monkeypatch, tmp_path):
    _script(monkeypatch, [True] * benchruns.ATTEMPTS)
    with pytest.raises(pytest.fail.Exception,
                       match=r"a platform stall in every one of 5 runs \(platform stalls per run: "
                             r"\[2, 2, 2, 2, 2\]\)"):
        benchruns.clean_run("paper-5", lambda a: tmp_path / a)
