"""The real-SocketCAN stage: paper-5, experiment-2, and experiment-2 on the sedan profile
(three channels per vehicle, the car's own frames and checksums) on kernel vcan channels;
in the VM, paper-5 and experiment-2 on the sedan (``vm.VM_SCENARIOS``: both profiles, both
scenarios, at a few minutes of emulation each).

Where it runs, first that applies:

* natively, when this kernel speaks SocketCAN and vcan1..4 exist (or can be created: root);
* in a VM (``cacc_hil.suites.vm``: virtme-ng, qemu, Debian's kernel), when its tooling is installed,
  as ``.ci/run`` does; the bench then runs in slow motion (``vm.TIME_SCALES``), since TCG
  emulation runs Python about ten times slower than the host;
* nowhere: the test is skipped, and the skip line says what is missing.

The checks are ``cacc_hil.suites.vcan_stage``'s: the bench acceptance checks (same thresholds as
the native bench tests), the candump -L captures decoded by cantools, a cansend of a
corrupted setpoint rejected by the drive-by-wire, sd_notify and clean SIGTERM exits.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time

import pytest

from cacc import records
from cacc.contract import Codec, channel_name
from cacc.scenario import load_scenario, with_profile
from cacc_hil.bus.buses import native_vcan
from cacc_hil.platform.load import PROBE_FIFO
from cacc_hil.run import BENCH_FIFO
from cacc_hil.suites import vm
from cacc_hil.suites.captures import channel_dbcs, is_shutdown
from cacc_hil.suites.stage_record import Stage
from cacc_hil.suites.vcan_stage import SCENARIOS, SOFTIRQ_FIFO

pytestmark = [pytest.mark.processes, pytest.mark.slow, pytest.mark.vcan]

CHANNELS = [channel_name(i) for i in range(1, 5)]
NATIVE_TIMEOUT = 900.0  # s: both scenarios in real time, with retries


def where() -> tuple[str | None, str]:
    if native_vcan(CHANNELS):
        return "native", ""
    try:
        socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW).close()
        if os.geteuid() == 0:
            return "native", ""  # the stage creates the channels
        kernel_can = "SocketCAN but no vcan1..4 and not root to create them"
    except (OSError, AttributeError):
        kernel_can = "no SocketCAN in this kernel"
    why = vm.unavailable()
    if why is None:
        return "vm", ""
    return None, f"real-SocketCAN stage skipped: {kernel_can}, and no VM tooling ({why})"


@pytest.fixture(scope="module")
def stage(tmp_path_factory):  # type: ignore[no-untyped-def]
    mode, why = where()
    if mode is None:
        pytest.skip(why)
    out = tmp_path_factory.mktemp("vcan-stage")
    t0 = time.monotonic()
    if mode == "native":
        done = subprocess.run([sys.executable, "-m", "cacc_hil.suites.vcan_stage", "--out",
                               str(out)],
                              capture_output=True, text=True, timeout=NATIVE_TIMEOUT)
    else:
        done = vm.run(out)
    wall = time.monotonic() - t0
    path = out / "stage.json"
    assert path.exists(), f"{mode} stage wrote no result:\n{done.stdout[-3000:]}\n" \
                          f"{done.stderr[-3000:]}"
    doc = records.read(Stage, path)  # through the record's type, as the host reads it
    print(f"vcan stage ({mode}, kernel {doc.kernel}, time scales {doc.time_scales}): "
          f"{wall:.0f} s wall\n{done.stdout}")
    return mode, doc, done


def test_the_reference_scenarios_pass_on_kernel_socketcan(stage):
    mode, doc, done = stage
    assert set(SCENARIOS) == set(vm.TIME_SCALES) >= set(vm.VM_SCENARIOS)
    assert set(doc.scenarios) == set(SCENARIOS if mode == "native" else vm.VM_SCENARIOS)
    for name, r in doc.scenarios.items():
        assert r.problems == [], (name, r.problems)
    assert done.returncode == 0, done.stdout[-2000:]


def test_the_corrupted_setpoint_was_sent_and_rejected(stage):
    _mode, doc, _done = stage
    for r in doc.scenarios.values():
        assert r.dbw_setpoints_vehicle1["crc"] == 1
        assert r.dbw_setpoints_vehicle1["valid"] > 1000


def test_captures_decode_and_end_with_the_shutdown_setpoint(stage):
    _mode, doc, _done = stage
    for r in doc.scenarios.values():
        channels = channel_dbcs(with_profile(load_scenario(r.scenario), r.profile), Codec())
        assert set(r.captures) == set(channels), r.scenario
        for bus, c in r.captures.items():
            assert c.undecoded == 0 and c.lines > 1000, bus
            if channels[bus].setpoint_id is not None:  # the setpoint's channel
                assert c.last_setpoint is not None, bus
                assert is_shutdown(c.last_setpoint_line, channels[bus]), bus


def test_every_daemon_was_watched_and_stopped_cleanly(stage):
    _mode, doc, _done = stage
    for r in doc.scenarios.values():
        for n, w in r.sd_notify.items():
            assert w.ready and w.stopping, n
            assert w.max_ping_gap_s < w.watchdog_sec, n
        for p in r.processes:
            assert p.exit_code == 0 and not p.killed, p


def test_a_raw_can_socket_needs_no_capability(stage):
    _mode, doc, _done = stage
    raw = doc.raw_can_socket_without_capabilities
    if raw.ok is None:
        pytest.skip(raw.why)
    assert raw.ok, raw.output


def test_the_vm_runs_the_kernels_softirq_threads_above_the_bench(stage):
    """In the guest the kernel's frame delivery must not wait behind the bench's SCHED_FIFO
    processes (cacc_hil.suites.vcan_stage.SOFTIRQ_FIFO)."""
    mode, doc, _done = stage
    if mode != "vm":
        pytest.skip("natively the stage leaves the kernel's threads as the machine has them")
    threads = doc.softirq_fifo
    assert threads and set(threads.values()) == {SOFTIRQ_FIFO}, threads
    assert BENCH_FIFO < SOFTIRQ_FIFO < PROBE_FIFO


def test_the_vm_paces_each_scenario_to_its_cpus(stage):
    """Each scenario ran at the scale its CPUs' measured rate gave: the base or slower, and a
    run made again after an overload (``pace.run_paced``) slower than the one it replaced."""
    mode, doc, _done = stage
    if mode != "vm":
        pytest.skip("natively the stage runs in real time")
    for name, r in doc.scenarios.items():
        p = r.pace
        assert p.rate > 0 and p.reference == vm.PACE_REFERENCE, (name, p)
        assert r.time_scale == p.time_scale >= vm.TIME_SCALES[name], (name, p)
        old = r.replaced  # made again slower after the CPUs slowed under an overload
        assert old is None or old.time_scale < r.time_scale, (name, old)


def test_the_emulators_code_cache_never_filled(stage):
    """qemu never threw its translations away during the stage (cacc_hil.platform.jitwatch): a flush
    doubles every bench process's CPU time for a second and says nothing of the bench."""
    mode, doc, _done = stage
    if mode != "vm":
        pytest.skip("natively there is no emulator")
    cache = doc.emulator.code_cache
    assert cache.answers > 0, cache
    assert cache.flushes == 0, cache


def test_the_guest_read_its_runtime_through_the_cached_mount(stage):
    """Every folder of ``vm.cached_dirs`` was bound from the cached export: over the plain
    uncached root each process's imports took three times as long."""
    mode, doc, _done = stage
    if mode != "vm":
        pytest.skip("natively there is no guest")
    bound = doc.emulator.host_files
    assert bound and all(line.startswith("bound /") for line in bound), bound


def test_each_scenario_says_how_busy_it_kept_the_cpus(stage):
    """The load over each scenario is in the result (``load``), as the bench's report
    measured it: the share of the CPUs its time scale left busy."""
    _mode, doc, _done = stage
    for name, r in doc.scenarios.items():
        busy = r.load.machine_busy
        assert busy is not None and 0.0 < busy <= 1.0, (name, r.load)
        assert r.load.bench_cores > 0.0, (name, r.load)
