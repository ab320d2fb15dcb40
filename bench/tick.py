"""Tick wake-up: the daemon's timerfd against a plain asyncio.sleep loop, in the same run.

    python bench/tick.py [--seconds 20] [--json FILE]

For each mechanism, idle and with two CPU-bound processes, with and without SCHED_FIFO
(where permitted), a child process ticks at 100 Hz against absolute deadlines and records
wake lateness, missed ticks and, for the timerfd, the compute time of the daemon's real tick
(inputs decoded, mode logic, control, encode, send on a virtual bus).
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import multiprocessing as mp
import os
import platform
import time
import uuid
from pathlib import Path
from typing import Any

import numpy as np
from result_records import Spread, TickResult, WakeCase

from cacc import records

TS = 0.01  # s, 100 Hz
FIFO_PRIORITY = 50
CYCLES_AHEAD = 3000  # the counters wrap at 15 and 256, so the cycles repeat cleanly


def _burn(stop_at: float) -> None:
    x = 0
    while time.monotonic() < stop_at:
        x += 1


@contextlib.contextmanager
def _daemon_tick(bus_kind: str = "virtual"):
    """A Service on a bus, fed one cycle of inputs per tick, engaged in CACC.

    ``bus_kind`` "virtual": python-can's virtual bus, whose ``send`` deep-copies each
    message into every other bus's queue (a sink here, drained each cycle); "relay": a
    channel of the bench's relay, started for this, where a send is a record packed and
    written to a socket, as the daemon's sends are in ``cacc bench``.
    Yields ``step(k)`` (inputs of tick k, then the tick) and an object whose
    ``drain_inputs(k)`` and ``tick_only(k)`` split the two; the buses (and the relay) are
    shut down on leaving (python-can warns at exit about a bus left open).
    """
    import can

    from cacc.config import load_config
    from cacc.scenario import scenario_dir
    from cacc_hil.bus.buses import bring_up

    cfg = load_config(scenario_dir().parent / "vehicle2.yaml")  # the longest delays
    held = contextlib.ExitStack()  # whatever is up is shut down, even if set-up fails
    sink: can.BusABC | None = None
    with held:
        if bus_kind == "relay":
            relay = bring_up(1, prefer="relay")
            held.callback(relay.close)
            bus = can.Bus(interface=relay.interface, channel=relay.channels[0])
            # the relay reads and drops what nobody else on the channel takes: no sink
        else:
            ch = f"bench-{uuid.uuid4().hex}"
            bus = can.Bus(interface="virtual", channel=ch)
            sink = can.Bus(interface="virtual", channel=ch)  # keeps the frames; drained
            held.callback(sink.shutdown)
        held.callback(bus.shutdown)
        yield from _ticking(cfg, bus, sink)


def _ticking(cfg: Any, bus: Any, sink: Any) -> Any:
    """The Service on ``bus`` and its split tick, for ``_daemon_tick``."""
    from cacc.contract import Codec
    from cacc.control import build_controller
    from cacc_hil.world.script import SensorScript
    from caccd.service import Service

    codec = Codec()
    svc = Service(cfg, build_controller(cfg), bus, codec)
    script = SensorScript(cfg, codec, spacing=21.0)
    # the sensors' frames are built ahead: only the daemon's work is timed
    cycles = []
    for k in range(CYCLES_AHEAD):
        script.engage = k > 5
        cycles.append(script.cycle())

    class Split:
        service = svc

        @staticmethod
        def drain_inputs(k: int) -> None:
            for m in cycles[k % CYCLES_AHEAD]:
                svc.on_message(m)
            while sink is not None and sink.recv(0) is not None:
                pass

        @staticmethod
        def tick_only(k: int) -> None:
            svc.advance(k - svc.k, time.monotonic())

    def step(k: int) -> None:
        Split.drain_inputs(k)
        Split.tick_only(k)

    yield step, Split


class _Wakes:
    """Per wake-up: how late it was and how long the tick's work took; missed deadlines."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.late = np.empty(n)
        self.comp = np.zeros(n)
        self.missed = 0

    def case(self, mechanism: str, load: str, fifo: bool, seconds: float,
             compute: bool) -> WakeCase:
        p = np.percentile(self.late, [50, 99, 99.9]) * 1000
        c = np.percentile(self.comp, [50, 99]) * 1e6
        return WakeCase(mechanism, load, fifo, seconds, ticks=self.n, missed=self.missed,
                        late_ms=Spread(float(p[0]), float(p[1]), float(self.late.max() * 1000)),
                        late_p999_ms=float(p[2]),
                        compute_us=(Spread(float(c[0]), float(c[1]),
                                           float(self.comp.max() * 1e6)) if compute else None))


async def _run_timerfd(w: _Wakes, step: Any) -> None:
    """The daemon's way: a timerfd on the loop, the real tick run at each wake-up."""
    from caccd.ticker import TimerFd, next_boundary

    loop = asyncio.get_running_loop()
    t = TimerFd()
    t.arm(next_boundary(TS) + TS, TS)
    done = asyncio.Event()
    state = {"i": 0, "k": -1}

    def on_tick() -> None:
        passed = t.read()
        if not passed:
            return
        woke = time.monotonic()
        state["k"] += passed
        w.missed += passed - 1
        i = state["i"]
        w.late[i] = woke - (t.start + state["k"] * TS)
        step(state["k"])
        w.comp[i] = time.monotonic() - woke
        state["i"] = i + 1
        if state["i"] >= w.n:
            done.set()

    loop.add_reader(t.fileno(), on_tick)
    await done.wait()
    loop.remove_reader(t.fileno())
    t.close()


async def _run_sleep(w: _Wakes) -> None:
    """The plain way: asyncio.sleep to each absolute deadline, no work."""
    start = time.monotonic() + TS
    k = 0
    for i in range(w.n):
        deadline = start + k * TS
        await asyncio.sleep(max(0.0, deadline - time.monotonic()))
        woke = time.monotonic()
        w.late[i] = woke - deadline
        behind = int((woke - start) / TS) - k
        w.missed += max(0, behind)
        k += 1 + max(0, behind)


def _measure(mechanism: str, load: str, fifo: bool, seconds: float, q: Any) -> None:
    if fifo:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(FIFO_PRIORITY))
        except OSError:
            q.put(WakeCase(mechanism, load, fifo, seconds, refused=True))
            return
    w = _Wakes(int(seconds / TS))
    if mechanism == "timerfd":
        with _daemon_tick() as (step, _):
            asyncio.run(_run_timerfd(w, step))
    else:
        asyncio.run(_run_sleep(w))
    q.put(w.case(mechanism, load, fifo, seconds, compute=mechanism == "timerfd"))


def run_case(mechanism: str, load: bool, fifo: bool, seconds: float) -> WakeCase:
    ctx = mp.get_context("spawn")
    burners = []
    if load:
        stop_at = time.monotonic() + seconds + 5
        burners = [ctx.Process(target=_burn, args=(stop_at,)) for _ in range(2)]
        for b in burners:
            b.start()
    q = ctx.Queue()
    p = ctx.Process(target=_measure,
                    args=(mechanism, "2 busy" if load else "idle", fifo, seconds, q))
    p.start()
    case: WakeCase = q.get()
    p.join()
    for b in burners:
        b.terminate()
        b.join()
    return case


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=20.0, help="per case")
    ap.add_argument("--long-seconds", type=float, default=60.0,
                    help="for the target case, SCHED_FIFO with two busy processes")
    ap.add_argument("--json", help="also write the results here")
    ap.add_argument("--no-fifo", action="store_true")
    args = ap.parse_args()
    rows = run_cases(args.seconds, args.long_seconds, fifo=not args.no_fifo)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, "
          f"python {platform.python_version()}, {args.seconds:g} s per case at 100 Hz "
          f"({args.long_seconds:g} s for SCHED_FIFO + 2 busy)")
    print_table(rows)
    if args.json:
        records.write(TickResult(platform.platform(), rows), Path(args.json))


def run_cases(seconds: float, long_seconds: float, fifo: bool) -> list[WakeCase]:
    """Every mechanism, idle and loaded, without and (where asked) with SCHED_FIFO; the
    target case, SCHED_FIFO beside two busy processes, for ``long_seconds``."""
    rows = []
    for with_fifo in ([False, True] if fifo else [False]):
        for load in (False, True):
            for mech in ("timerfd", "asyncio.sleep"):
                secs = long_seconds if (with_fifo and load) else seconds
                rows.append(run_case(mech, load, with_fifo, secs))
    return rows


def print_table(rows: list[WakeCase]) -> None:
    print(f"{'mechanism':<14} {'load':<7} {'fifo':<8} {'p50 ms':>7} {'p99 ms':>7} "
          f"{'p99.9 ms':>8} {'max ms':>7} {'missed':>6} {'tick p50 us':>11} {'p99 us':>7}")
    for r in rows:
        if r.late_ms is None or r.late_p999_ms is None:
            print(f"{r.mechanism:<14} {r.load:<7} refused")
            continue
        tick = (f"{r.compute_us.p50:>11.0f} {r.compute_us.p99:>7.0f}"
                if r.compute_us is not None else f"{'':>11} {'':>7}")
        print(f"{r.mechanism:<14} {r.load:<7} {r.fifo!s:<8} "
              f"{r.late_ms.p50:>7.3f} {r.late_ms.p99:>7.3f} {r.late_p999_ms:>8.3f} "
              f"{r.late_ms.max:>7.3f} {r.missed:>6} {tick}")


if __name__ == "__main__":
    main()
