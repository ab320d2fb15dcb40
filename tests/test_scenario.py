"""Scenario files are validated like the vehicle configs; the leader profile kinds work."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from cacc.cli.main import main
from cacc.errors import ConfigError
from cacc.scenario import load_scenario, scenario_dir
from cacc.sim import simulate

from .conftest import CONFIG


def write(tmp_path, doc, name="s.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(doc))
    return p


def base(tmp_path, **leader_profile):
    return {
        "name": "t", "duration": 5.0,
        "leader": {"tau": 0.067, "delay": 0.15, "speed": 5.0,
                   "profile": leader_profile or {"kind": "constant"}},
        "followers": [{"config": str(CONFIG / "vehicle1.yaml"), "speed": 5.0}],
    }


def test_shipped_scenarios_load():
    names = sorted(p.stem for p in scenario_dir().glob("*.yaml"))
    assert {"paper-5", "experiment-2"} <= set(names)
    sc = load_scenario("paper-5")
    assert len(sc.followers) == 4 and sc.steps_per_tick == 10
    assert sc.followers[0].spacing == 19.5 and sc.followers[1].spacing == 20.0
    assert sc.followers[2].spacing == pytest.approx(18.0)


@pytest.mark.parametrize(
    "change,needle",
    [
        (lambda d: d["leader"].update(tau=0.1), "preceding.tau"),
        (lambda d: d["leader"].update(delay=0.2), "preceding.delay"),
        (lambda d: d.update(plant_step=0.003), "plant_step"),
        (lambda d: d["leader"]["profile"].update(kind="ramp"), "must be one of"),
        (lambda d: d.update(followers=[]), "at least one follower"),
        (lambda d: d["followers"][0].update(config="nope.yaml"), "cannot read"),
        (lambda d: d["followers"][0].update(sped=3), "unknown key"),
        (lambda d: d.update(duration=-1.0), "duration"),
        (lambda d: d["leader"]["profile"].update(kind="csv"), "required for kind csv"),
        (lambda d: d["leader"]["profile"].update(kind="segments",
                                                 segments=[{"duration": 0, "accel": 1}]),
         "segments[0].duration"),
        (lambda d: d["followers"][0].update(plant={"delay": 0.355}),
         "followers[0].plant.delay"),
        (lambda d: d["followers"][0].update(plant={"tau": 0}), "plant.tau"),
        (lambda d: d["followers"][0].update(plant={"gian": 1.0}), "unknown key"),
    ],
)
def test_bad_scenarios(tmp_path, change, needle):
    doc = base(tmp_path)
    change(doc)
    with pytest.raises(ConfigError) as info:
        load_scenario(str(write(tmp_path, doc)))
    assert any(needle in p for p in info.value.problems), info.value.problems


def test_csv_leader_profile(tmp_path):
    (tmp_path / "lead.csv").write_text("t,accel\n0,0\n1,0\n1.0001,1\n3,1\n3.0001,0\n5,0\n")
    doc = base(tmp_path, kind="csv", file="lead.csv")
    sc = load_scenario(str(write(tmp_path, doc)))
    r = simulate(sc)
    assert r.v[-1, 0] == pytest.approx(7.0, abs=0.01)  # 5 m/s + 2 s at 1 m/s^2


def test_bad_csv_is_reported(tmp_path):
    (tmp_path / "lead.csv").write_text("time,a\n0,0\n")
    with pytest.raises(ConfigError) as info:
        load_scenario(str(write(tmp_path, base(tmp_path, kind="csv", file="lead.csv"))))
    assert "columns t, accel" in str(info.value)


def test_sine_leader_profile(tmp_path):
    sc = load_scenario(str(write(tmp_path, base(tmp_path, kind="sine", amplitude=0.5,
                                                frequency=2.0, start=1.0))))
    u = sc.leader.commands
    assert np.all(u[: int(1.0 / sc.ts)] == 0) and np.max(u) == pytest.approx(0.5, abs=1e-3)


def test_check_config_accepts_scenarios(capsys):
    assert main(["check-config", str(scenario_dir() / "paper-5.yaml")]) == 0
    assert "scenario paper-5, 4 followers" in capsys.readouterr().out


def test_a_follower_plant_defaults_to_its_config_and_overrides_what_it_names(tmp_path):
    sc = load_scenario(str(write(tmp_path, base(tmp_path))))
    f = sc.followers[0]
    assert (f.plant.tau, f.plant.delay_ticks, f.plant.gain) == (0.067, 30, 1.0)
    assert not f.mismatched
    doc = base(tmp_path)
    doc["followers"][0]["plant"] = {"delay": 0.35, "gain": 0.9}
    f = load_scenario(str(write(tmp_path, doc, "m.yaml"))).followers[0]
    assert (f.plant.tau, f.plant.delay_ticks, f.plant.gain) == (0.067, 35, 0.9) and f.mismatched
    assert f.config.ego.delay_ticks == 30  # the controller still believes its config


def test_the_simulator_drives_the_scenarios_plant(tmp_path):
    """A follower whose actuator is 50 ms slower answers the leader's step 5 ticks later
    than the same follower as configured; its controller is the same."""
    doc = base(tmp_path, kind="segments", segments=[{"duration": 1.0, "accel": 0.0},
                                                   {"duration": 4.0, "accel": 1.0}])
    doc["driver"] = {"engage": 0.0}
    plain = simulate(load_scenario(str(write(tmp_path, doc))))
    doc["followers"][0]["plant"] = {"delay": 0.35}
    late = simulate(load_scenario(str(write(tmp_path, doc, "late.yaml"))))

    def first_move(r):
        return int(np.argmax(np.abs(r.a[:, 1]) > 1e-6))

    assert first_move(late) == first_move(plain) + 5
