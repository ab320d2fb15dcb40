"""A VM run whose guest wrote no verdict does not inherit the last run's."""

from __future__ import annotations

import json

from cacc_hil.suites import vm


def test_a_guest_that_writes_nothing_leaves_no_verdict(tmp_path, monkeypatch):
    stale = {"scenarios": {}, "raw_can_socket_without_capabilities": {"ok": True}}
    (tmp_path / "stage.json").write_text(json.dumps(stale))
    # the guest: boots, fails before the stage writes anything
    monkeypatch.setattr(vm, "command", lambda *args: ["false"])
    done = vm.run(tmp_path)
    assert done.returncode != 0
    assert not (tmp_path / "stage.json").exists()
