"""Vehicle configuration: the shipped files load; every kind of bad file gives clear lines."""

from __future__ import annotations

import copy
import dataclasses

import pytest
import yaml

from cacc import config
from cacc.cli.main import main
from cacc.config import load_config, parse_config
from cacc.errors import ConfigError

from .conftest import CONFIG

BASE = yaml.safe_load((CONFIG / "vehicle1.yaml").read_text())


def test_shipped_configs_match_table_2(vehicle_configs):
    table = {1: (0.067, 30, 0.067, 15, 2, 7.5, 12.5, 0.0, 1.0),
             2: (0.1, 60, 0.067, 30, 5, 7.5, 12.5, 0.0, 1.0),
             3: (0.2, 40, 0.1, 60, 4, 5.0, 10.0, 1.0, 0.8),
             4: (0.15, 30, 0.2, 40, 3, 5.0, 10.0, 1.0, 0.8)}
    for path in vehicle_configs:
        c = load_config(path)
        g = c.gains
        assert (c.ego.tau, c.ego.delay_ticks, c.preceding.tau, c.preceding.delay_ticks,
                c.comm_delay_ticks, g.alpha, g.b, g.c, g.headway) == table[c.vehicle_id]
        assert c.ts == 0.01 and g.standstill == 10.0


def with_change(path: str, value):
    doc = copy.deepcopy(BASE)
    section, key = path.split(".")
    if value is KeyError:
        del doc[section][key]
    else:
        doc[section][key] = value
    return doc


@pytest.mark.parametrize(
    "key,value,rule",
    [
        ("vehicle.tau", 0.0, "must be > 0"),
        ("vehicle.tau", -0.1, "must be > 0"),
        ("controller.headway", 0, "must be > 0"),
        ("controller.alpha", -1.0, "must be > 0"),
        ("controller.b", 0.0, "must be > 0"),
        ("controller.c", -0.5, "must be >= 0"),
        ("vehicle.delay", -0.01, "must be >= 0"),
        ("preceding.comm_delay", -0.02, "must be >= 0"),
        ("vehicle.delay", 0.305, "nearest valid: 0.3 or 0.31"),
        ("preceding.comm_delay", 0.025, "nearest valid: 0.02 or 0.03"),
        ("timeouts.radar", 0.055, "whole multiple of controller.ts"),
        ("vehicle.tau", "fast", "must be a number"),
        ("vehicle.tau", True, "must be a number"),
        ("vehicle.tau", float("inf"), "must be finite"),
        ("vehicle.tau", float("nan"), "must be finite"),
        ("vehicle.id", 1.5, "must be an integer"),
        ("timeouts.bad_frames", "3", "must be an integer"),
        ("realtime.gc_freeze", "yes please", "must be true or false"),
        ("realtime.lock_memory", "yes please", "must be true or false"),
        ("vehicle.tau", KeyError, "is required"),
        ("controller.ts", KeyError, "is required"),
        ("limits.accel_max", -1.0, "must be > 0"),
        ("limits.safe_stop_decel", -9.0, "must not be below limits.accel_min"),
        ("logging.level", "LOUD", "must be one of"),
        ("realtime.sched_fifo_priority", 100, "must be within [1, 99]"),
        ("realtime.cpu_affinity", ["a"], "list of CPU numbers"),
    ],
)
def test_bad_value_names_file_key_value_and_rule(key, value, rule):
    with pytest.raises(ConfigError) as info:
        parse_config(with_change(key, value), "v.yaml")
    lines = [p for p in info.value.problems if f": {key}: " in p]
    assert lines, info.value.problems
    assert lines[0].startswith("v.yaml: ") and rule in lines[0]


@pytest.mark.parametrize("where", ["vehicle", "controller", None])
def test_unknown_keys_are_rejected(where):
    doc = copy.deepcopy(BASE)
    (doc[where] if where else doc)["alhpa"] = 7.5
    with pytest.raises(ConfigError) as info:
        parse_config(doc, "v.yaml")
    assert any("alhpa" in p and "unknown key" in p for p in info.value.problems)


def test_all_problems_are_reported_at_once():
    doc = with_change("vehicle.tau", -1.0)
    doc["controller"]["b"] = 0
    doc["controller"]["typo"] = 1
    with pytest.raises(ConfigError) as info:
        parse_config(doc, "v.yaml")
    assert len(info.value.problems) == 3


@pytest.mark.parametrize("text,needle", [("vehicle: [1, 2\n", "not valid YAML"),
                                         ("42\n", "must be a mapping")])
def test_unparsable_files(tmp_path, text, needle):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_config(p)
    assert needle in str(info.value) and str(p) in str(info.value)


# each a file a newcomer might hand over: one line saying what is wrong, exit status 2
@pytest.mark.parametrize(("content", "line"), [
    (bytes(range(128, 256)), "{p}: not UTF-8 text (byte 0): a YAML file is expected"),
    (b"", "{p}: the file is empty (expected a mapping of vehicle, preceding, controller, "
          "fallback, limits, timeouts, bus, realtime, logging, profile, channels)"),
    (b"# only a comment\n", "{p}: the file is empty (expected a mapping of vehicle, "
                             "preceding, controller, fallback, limits, timeouts, bus, "
                             "realtime, logging, profile, channels)"),
    (b"[1, 2, 3]\n", "{p}: (top level): [1, 2, 3]: must be a mapping"),
    (b"vehicle:\n  id: 1\n  tau: 0.1\n  id: 2\n",
     "{p}: line 4: not valid YAML: key 'id' given twice (first at line 2)"),
])
def test_a_bad_file_is_one_line(tmp_path, capsys, content, line):
    p = tmp_path / "v.yaml"
    p.write_bytes(content)
    assert main(["check-config", str(p)]) == 2
    out = capsys.readouterr()
    assert "Traceback" not in out.err
    assert out.err.strip().splitlines() == [f"cacc: error: {line.format(p=p)}"]


def test_a_section_that_is_not_a_mapping_is_one_line_without_a_stray_dot(tmp_path, capsys):
    doc = copy.deepcopy(BASE)
    doc["controller"] = [1, 2, 3]
    p = tmp_path / "v.yaml"
    p.write_text(yaml.safe_dump(doc))
    assert main(["check-config", str(p)]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        f"cacc: error: {p}: controller: [1, 2, 3]: must be a mapping"]


def test_every_key_is_declared_once_on_its_section():
    """The schema is the sections' fields: a key added to a section is checked and built."""
    for name, cls in config.SECTIONS.items():
        assert set(config.SCHEMA[name]) == {f.name for f in dataclasses.fields(cls)}
    assert "timeouts.actuator" in config.DELAY_KEYS and "timeouts.bad_frames" not in \
        config.DELAY_KEYS
    cfg = parse_config(with_change("timeouts.imu", 0.07), "v.yaml")
    assert cfg.timeouts.imu == 7 and cfg.timeouts.radar == 5 and cfg.timeouts.bad_frames == 3


def test_check_config_cli_ok(capsys, vehicle_configs):
    assert main(["check-config", *map(str, vehicle_configs)]) == 0
    assert capsys.readouterr().out.count(": ok") == 4


def test_check_config_cli_bad_file_exits_nonzero_without_traceback(tmp_path, capsys):
    p = tmp_path / "v.yaml"
    p.write_text(yaml.safe_dump(with_change("vehicle.delay", 0.305)))
    assert main(["check-config", str(p)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert err.strip().splitlines() == [
        f"cacc: error: {p}: vehicle.delay: 0.305: must be a whole multiple of controller.ts "
        "= 0.01 s (nearest valid: 0.3 or 0.31)"]


def test_missing_file_is_one_line(tmp_path, capsys):
    assert main(["check-config", str(tmp_path / "nope.yaml")]) == 2
    err = capsys.readouterr().err
    assert "cannot read" in err and len(err.strip().splitlines()) == 1
