"""The VM guest reads the Python runtime and the project's sources through a cached mount
of the host's files (``cacc_hil.suites.vm.cached_dirs``), and never over the output folder."""

from __future__ import annotations

import sys
import sysconfig
from pathlib import Path

import pytest

import cacc
from cacc import records
from cacc_hil.platform import jitwatch
from cacc_hil.suites import vm
from cacc_hil.suites.stage_record import Stage

from .reporttools import stage

DAEMON = Path(cacc.__file__).resolve().parents[1]
HIL = Path(vm.__file__).resolve().parents[1]
LIBRARIES = ("stdlib", "platstdlib", "purelib", "platlib")
RUNTIME = [Path(sys.base_prefix).resolve(), Path(sys.prefix).resolve(),
           *(Path(sysconfig.get_paths()[k]).resolve() for k in LIBRARIES)]


@pytest.mark.parametrize(("out", "left_out"), [
    (Path("/tmp/stage-out"), None),  # outside all of them: every folder is bound
    (HIL / "out" / "vm", HIL),  # inside the bench's sources: a bind would hide its mount
    (DAEMON, DAEMON),  # the folder itself
])
def test_every_runtime_and_source_folder_is_cached_but_the_one_holding_the_output(
        out, left_out):
    dirs = vm.cached_dirs(out)
    expected = {*RUNTIME, DAEMON, HIL} - {left_out}
    # a folder inside another bound one is bound with it (a venv inside the interpreter's)
    assert set(dirs) == {d for d in expected if not any(o in d.parents for o in expected)}
    assert all(d != out.resolve() and d not in out.resolve().parents for d in dirs)


def test_a_system_prefix_is_bound_only_in_its_library_folders(monkeypatch, tmp_path):
    """The guest's init overlays /usr/lib (the kernel's modules among it): a bind over all
    of /usr would hide that, and modprobe vcan with it."""
    venv = tmp_path / "venv"
    libs = {"stdlib": "/usr/lib/python3.11", "platstdlib": f"{venv}/lib/python3.11",
            "purelib": f"{venv}/lib/python3.11/site-packages",
            "platlib": f"{venv}/lib/python3.11/site-packages"}
    monkeypatch.setattr(sys, "base_prefix", "/usr")
    monkeypatch.setattr(sys, "prefix", str(venv))
    monkeypatch.setattr(sysconfig, "get_paths", lambda: libs)
    dirs = vm.cached_dirs(tmp_path / "out")
    assert Path("/usr") not in dirs and Path("/") not in dirs
    assert Path("/usr/lib/python3.11") in dirs and venv.resolve() in dirs
    assert {DAEMON, HIL} <= set(dirs)


def test_the_guest_binds_each_cached_folder_and_says_what_it_did(tmp_path):
    script = vm.host_cache_script(tmp_path)
    assert "cache=loose" in script and f" {vm.HOST_CACHE_TAG} {vm.HOST_CACHE_MOUNT}" in script
    for d in vm.cached_dirs(tmp_path):
        assert f" {d}" in script
    assert str(tmp_path / vm.HOST_FILES) in script
    assert "not mounted" in script  # a guest without the export still runs the stage


def test_the_stage_record_keeps_what_the_guest_bound(tmp_path):
    path = tmp_path / "stage.json"
    records.write(stage({}), path)
    (tmp_path / vm.HOST_FILES).write_text(f"bound {DAEMON}\nnot bound {HIL}\n")
    jit = jitwatch.summary([])
    vm.record_emulator(path, jit)
    emulator = records.read(Stage, path).emulator
    assert emulator is not None
    assert emulator.host_files == [f"bound {DAEMON}", f"not bound {HIL}"]
    assert emulator.code_cache == jit

    (tmp_path / vm.HOST_FILES).unlink()
    vm.record_emulator(path, jit)
    emulator = records.read(Stage, path).emulator
    assert emulator is not None and emulator.host_files == ["no record"]


@pytest.mark.parametrize("top", [False, True], ids=["plain", "CACC_VM_TOP"])
def test_qemu_exports_the_hosts_root_read_only_under_the_tag_the_guest_mounts(
        tmp_path, monkeypatch, top):
    if vm.kernel()[0] is None or vm._bin("vng") is None:
        pytest.skip("no VM tooling here: " + (vm.unavailable() or ""))
    if top:  # the guest's top starts too, and after the mount like everything else
        monkeypatch.setenv("CACC_VM_TOP", "1")
    else:
        monkeypatch.delenv("CACC_VM_TOP", raising=False)
    args = vm.command(tmp_path)
    opts = next(a for a in args if a.startswith("--qemu-opts="))
    assert f"-virtfs local,path=/,mount_tag={vm.HOST_CACHE_TAG}," in opts
    assert "readonly=on" in opts
    assert args[-1].startswith(vm.host_cache_script(tmp_path.resolve()))
