"""The daemon at 100 Hz as a real process: CPU share, resident memory, input age.

    python bench/footprint.py [--seconds 60] [--json FILE]

The bench's relay on its Unix socket (``--bus relay-tcp``: the relay on 127.0.0.1, as it
was before; ``--bus remote``: a python-can-remote server, the earlier bus), one ``caccd``
with vehicle 2's config (the longest delays), and this process sending its radar, wheel-
speed, IMU, V2V and HMI frames every 10 ms; the daemon engages after 1 s. CPU share and
VmRSS are read from /proc once a second; input age (radar frame arrival -> the tick that
uses it; each cycle is sent 2 ms before a tick, the HIL's lead) and setpoint latency
(wake-up -> setpoint handed to the bus) come from the daemon's own summary line.

Then two floors under that share on this machine. The wake-up floor: a process that is
woken as often as the daemon (an asyncio loop on a 100 Hz timerfd, and once a cycle by a
datagram, as the daemon is by its sensors' burst) and does nothing else. The shell floor
(``--shell-seconds``): the daemon's own asyncio shell (``caccd.loop.LoopShell``) on the same
bus, fed the same frames, with its ``can.Notifier`` and drain, sending the same three
frames a tick, but no decoding, no tick and no encoding: what python-can and the shell cost
before the daemon does any of its own work. What the daemon costs above the shell floor is
its work; the wake-up floor is what waking a process 200 times a second costs here.

With ``--cpu-dma-latency US`` this process holds /dev/cpu_dma_latency at US microseconds
through the daemon's run and both floors, as ``cacc bench`` holds it for its daemons by
default and as ``realtime.cpu_dma_latency`` in a vehicle's config does: an idle CPU then
polls instead of halting, and a process woken every few milliseconds may find its caches
warmer (how much depends on the host's hour: ``bench/control_step.py``'s paced rows, with and
without the hold). Without it the idle states are left alone.

    python bench/footprint.py --shell-child INTERFACE CHANNEL   # the shell floor's process
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import dataclasses
import multiprocessing as mp
import os
import platform
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import can
import numpy as np
from result_records import FootprintResult

from cacc import records
from cacc.config import load_config
from cacc.contract import Codec
from cacc_hil.bus.buses import bring_up
from cacc_hil.platform.load import process_cpu
from cacc_hil.world.parts import LEAD
from cacc_hil.world.script import SensorScript
from caccd import events
from caccd.loop import LoopShell, drain
from caccd.rt import try_hold_dma_latency
from caccd.ticker import TimerFd, next_boundary

ROOT = Path(__file__).resolve().parents[1]

CONFIG = ROOT / "config" / "vehicle2.yaml"


def proc_rss_kib(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return 0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--bus", choices=("relay", "relay-tcp", "remote"), default="relay",
                    help="the bench's relay, the relay over TCP, or python-can-remote (the "
                         "earlier bus)")
    ap.add_argument("--floor-seconds", type=float, default=15.0,
                    help="how long each floor process is measured")
    ap.add_argument("--shell-seconds", type=float, default=20.0,
                    help="how long the shell floor is measured (0: not at all)")
    ap.add_argument("--shell-child", nargs=2, metavar=("INTERFACE", "CHANNEL"),
                    help=argparse.SUPPRESS)
    ap.add_argument("--cpu-dma-latency", type=int, metavar="US",
                    help="hold /dev/cpu_dma_latency at US microseconds for the whole run, as "
                         "cacc bench does (default: leave the CPUs' idle states alone)")
    ap.add_argument("--json")
    args = ap.parse_args()
    if args.shell_child:
        shell_only(*args.shell_child)
        return
    # the descriptor stays open: the hold ends with this process
    held = (args.cpu_dma_latency if try_hold_dma_latency(args.cpu_dma_latency) is not None
            else None)
    cpu, rss, log = drive_daemon(args.seconds, args.bus)
    summaries = [ev for ln in log if isinstance(ev := events.read(ln), events.TickSummary)]
    floor_timer = idle_floor(args.floor_seconds, datagrams=False)
    floor = idle_floor(args.floor_seconds, datagrams=True)
    floor_shell = None
    if args.shell_seconds:
        shell, _, _ = drive_daemon(args.shell_seconds, args.bus, shell=True)
        (t_a, c_a), (t_b, c_b) = shell[0], shell[-1]
        floor_shell = 100.0 * (c_b - c_a) / (t_b - t_a)
    result = figures(cpu, rss, summaries[-1], bus=args.bus, mode_codes=mode_codes(log),
                     cpu_dma_latency=held, floor_timer_percent=floor_timer,
                     floor_percent=floor, floor_shell_percent=floor_shell)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores; caccd at 100 Hz, "
          f"{CONFIG.name}, {args.bus} bus, "
          + (f"cpu_dma_latency {held} us held" if held is not None else
             "no cpu_dma_latency hold" + (" (refused here)"
                                          if args.cpu_dma_latency is not None else "")))
    for k, v in dataclasses.asdict(result).items():
        print(f"{k:<32} {v:>12.3f}" if isinstance(v, float) else f"{k:<32} {v!s:>12}")
    if args.json:
        records.write(result, Path(args.json))

def drive_daemon(seconds: float, bus: str, shell: bool = False
                 ) -> tuple[list[tuple[float, float]], list[int], list[str]]:
    """One caccd (with ``shell``, the shell floor's process instead) fed 100 Hz sensor
    cycles for ``seconds`` (after 2 s of start-up): its CPU seconds and RSS once a second,
    and its log lines."""
    cfg = load_config(CONFIG)
    chans = bring_up(1, bus)
    url = chans.channels[0]
    logf = open(Path("/tmp") / f"footprint-{os.getpid()}.log", "w+")  # noqa: SIM115
    cmd = ([sys.executable, __file__, "--shell-child", chans.interface, url] if shell else
           [sys.executable, "-m", "caccd.app", "--config", str(CONFIG),
            "--interface", chans.interface, "--channel", url])
    daemon = subprocess.Popen(cmd, stdout=logf, stderr=subprocess.STDOUT, text=True)
    sender = can.Bus(interface=chans.interface, channel=url,
                     can_filters=[{"can_id": 0x7FF, "can_mask": 0x7FF}])
    script = SensorScript(cfg, Codec(), spacing=21.0)
    cpu: list[tuple[float, float]] = []
    rss: list[int] = []
    try:
        t0 = time.monotonic()
        next_s = t0 + 2.0  # measure from 2 s: start-up is not the footprint
        # each cycle LEAD before a tick of the daemon's grid, as the HIL sends them: at an
        # arbitrary phase the input age would be that phase (4 ms in one run, 9.6 in the next)
        next_t = next_boundary(cfg.ts, t0) + cfg.ts - LEAD
        while time.monotonic() - t0 < seconds + 2.0:
            script.engage = time.monotonic() - t0 > 1.0
            for m in script.cycle():
                sender.send(m)
            now = time.monotonic()
            if now >= next_s:
                c = process_cpu(daemon.pid)
                if c is None:
                    raise SystemExit(f"caccd exited early (see {logf.name})")
                cpu.append((now, c))
                rss.append(proc_rss_kib(daemon.pid))
                next_s += 1.0
            next_t += cfg.ts
            time.sleep(max(0.0, next_t - time.monotonic()))
        daemon.send_signal(signal.SIGTERM)
        daemon.wait(5)
    finally:
        if daemon.poll() is None:
            daemon.kill()
        sender.shutdown()
        chans.close()
    logf.seek(0)
    return cpu, rss, logf.read().splitlines()


def shell_only(interface: str, channel: str) -> None:
    """The daemon's shell with nothing inside: its bus, filters, Notifier and drain, a
    100 Hz timerfd on the tick grid, three frames sent a tick (payloads built once)."""
    codec = Codec()
    me = codec.sender("ACC_SETPOINT")
    ids = [codec.frame_id(n) for n in codec.received_by(me)]
    bus = can.Bus(interface=interface, channel=channel,
                  can_filters=[{"can_id": i, "can_mask": 0x7FF, "extended": False}
                               for i in ids])
    sent = [(codec.frame_id(n), bytes(8)) for n in ("ACC_SETPOINT", "V2V_OUT", "CACC_STATUS")]
    shell = LoopShell()
    ts = load_config(CONFIG).ts

    def on_message(_msg: can.Message) -> None:
        pass  # the frame was read and handed to a listener: the shell's part ends there

    def on_burst(msg: can.Message) -> None:
        on_message(msg)
        drain(bus, on_message)

    def on_timer() -> None:
        assert shell.timer is not None
        if shell.timer.read():
            drain(bus, on_message)
            for fid, data in sent:
                # as the daemon: a full queue loses the frame, not the loop
                with contextlib.suppress(can.CanError):
                    bus.send(can.Message(arbitration_id=fid, is_extended_id=False, data=data),
                             timeout=0)

    try:
        asyncio.run(shell.serve(on_timer, [(bus, [on_burst])],
                                lambda: shell.arm(next_boundary(ts, shell.clock()) + ts, ts)))
    finally:
        bus.shutdown()


def _woken_loop(sock: socket.socket, period: float, seconds: float) -> None:
    """An asyncio loop woken by a periodic timerfd and by ``sock``, doing nothing else."""
    async def serve() -> None:
        loop = asyncio.get_running_loop()
        timer = TimerFd()
        timer.arm(next_boundary(period), period)
        loop.add_reader(timer.fileno(), timer.read)
        loop.add_reader(sock.fileno(), sock.recv, 64)
        await asyncio.sleep(seconds)
        timer.close()

    asyncio.run(serve())


def idle_floor(seconds: float, datagrams: bool, period: float = 0.01) -> float:
    """Percent of a core that a process woken every ``period`` by its timer (and, with
    ``datagrams``, once more a cycle by a datagram sent half a period later) spends."""
    ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_DGRAM)
    child = mp.get_context("fork").Process(target=_woken_loop,
                                           args=(theirs, period, seconds + 3.0))
    child.start()
    try:
        time.sleep(1.0)  # started and armed
        assert child.pid is not None
        t_a, c_a = time.monotonic(), process_cpu(child.pid)
        next_t = next_boundary(period) + period / 2
        while time.monotonic() - t_a < seconds:
            if datagrams:
                ours.send(b"x")
            next_t += period
            time.sleep(max(0.0, next_t - time.monotonic()))
        t_b, c_b = time.monotonic(), process_cpu(child.pid)
    finally:
        child.join(5.0)
        if child.is_alive():
            child.kill()
        ours.close()
        theirs.close()
    if c_a is None or c_b is None:
        raise SystemExit("the floor process exited early")
    return 100.0 * (c_b - c_a) / (t_b - t_a)


def mode_codes(log: list[str]) -> list[str]:
    """The reason code of each mode change the daemon logged, in order: a run measured in
    CACC throughout reads INPUTS_VALID, DRIVER_ENGAGE (the SIGTERM at the end logs none);
    anything after them (an input timeout) changed what was measured."""
    return [ev.code.value for ln in log if isinstance(ev := events.read(ln), events.ModeChanged)]


def figures(cpu: list[tuple[float, float]], rss: list[int], last: events.TickSummary,
            **floors: Any) -> FootprintResult:
    """CPU share and RSS from the samples; latencies from the daemon's last summary line;
    the bus, mode codes and floors as given."""
    (t_a, c_a), (t_b, c_b) = cpu[0], cpu[-1]
    rss_arr = np.array(rss)
    half = len(rss_arr) // 2
    return FootprintResult(
        machine=platform.platform(), seconds=t_b - t_a,
        cpu_share_percent=100.0 * (c_b - c_a) / (t_b - t_a),
        rss_first_mib=float(rss_arr[0] / 1024), rss_last_mib=float(rss_arr[-1] / 1024),
        rss_growth_second_half_kib=float(rss_arr[-1] - rss_arr[half]),
        input_age_p50_ms=last.input_age_p50_ms, input_age_p99_ms=last.input_age_p99_ms,
        setpoint_latency_p50_ms=last.setpoint_latency_p50_ms,
        setpoint_latency_p99_ms=last.setpoint_latency_p99_ms,
        late_p99_ms=last.late_p99_ms, overruns=last.overruns, mode=last.mode, **floors)

if __name__ == "__main__":
    main()
