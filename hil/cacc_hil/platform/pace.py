"""How slowly an emulated machine must run the bench: its time scale from its CPUs' speed.

In the VM (``cacc_hil.suites.vm``) the bench's load is a fixed amount of CPU work per scenario
second: the daemons' ticks, the HIL's frames, the kernel's vcan deliveries. The share of
the guest's CPUs it takes is that work divided by the wall time it is spread over, so a
guest whose CPUs run slower now (a busy process beside qemu on the host, a slow hour of a
shared machine) needs a larger time scale for the same idle share, in proportion:

    time scale = base * max(1, reference / rate)

``rate`` is measured the way the load runs: on every CPU at once, a worker woken every
PERIOD does a fixed amount of pure-Python work (ROUNDS rounds of a loop), and the rate is
that work over the time from when it was due to when it was done, averaged. A loop that
only spins measured the same guest's throughput and missed most of what a busy host
costs it: a woken vCPU waits for a host core too. ``reference`` is the rate at which
``base`` was found to leave the guest's CPUs their margin.

The rate is measured before a scenario, and once more after a run that failed with an
overload (``run_paced``): a guest can slow down in the middle of a stage (in one CI run its
CPUs measured 711 rounds/s before paper-5 and 311 after it, and paper-5, at the scale the
first figure gave, overloaded). Only when the second figure is well below the first (SLOWED)
and asks for a larger scale is the scenario run again, at that scale, and the replaced run
is reported beside the result.

    python -m cacc_hil.platform.pace [--workers N] [--wakes N]   # prints the rate on this machine
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol, Self, TypeVar

PERIOD = 0.02  # s between a worker's wake-ups: a guest tick (10 ms) at a time scale of 2
ROUNDS = 5  # rounds of the loop per wake-up: 4 ms of the guest's CPU, 0.3 ms of the host's
WAKES = 250  # wake-ups per worker measured: 5 s
WARMUP = 10  # wake-ups first, not counted: the emulator translates the loop's code then
STEP = 0.5  # the time scales chosen: multiples of this

# one worker, in an interpreter without site packages (it starts in a fraction of a second
# even emulated): says it is up, waits for the shared start, then wakes every PERIOD, does
# ROUNDS rounds, and prints ROUNDS over the mean time from due to done
WORKER = """
import sys, time
def rounds(k):
    x = 0.0
    for _ in range(k):
        for i in range(1000):
            x = x * 0.5 + i
print("up", flush=True)
due = float(sys.stdin.readline())
while time.monotonic() < due:
    pass
took = []
for n in range({warmup} + {wakes}):
    due += {period}
    now = time.monotonic()
    if due > now:
        time.sleep(due - now)
    rounds({rounds})
    if n >= {warmup}:
        took.append(time.monotonic() - due)
print({rounds} / (sum(took) / len(took)), flush=True)
"""


@dataclass(frozen=True)
class Pace:
    """A measured rate and the time scale it gives."""

    rate: float  # loop rounds per second from due to done, woken on every CPU at once
    reference: float  # the rate at which ``base`` is right
    base: float  # wall seconds per scenario second at ``reference`` or faster
    time_scale: float  # what was chosen
    capped: bool  # the rate asked for more than ``cap``


def cpu_rate(workers: int | None = None, wakes: int = WAKES) -> float:
    """Mean rate of ``workers`` processes (default: one per CPU) woken together, ``wakes``
    times each: loop rounds per second from when each wake-up was due until its work was
    done."""
    n = workers or os.cpu_count() or 1
    code = WORKER.format(warmup=WARMUP, wakes=wakes, period=PERIOD, rounds=ROUNDS)
    procs = [subprocess.Popen([sys.executable, "-S", "-I", "-c", code], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True) for _ in range(n)]
    try:
        for p in procs:
            assert p.stdout is not None
            if p.stdout.readline().strip() != "up":
                raise RuntimeError("a CPU-rate worker did not start")
        start = time.monotonic() + 0.1
        for p in procs:
            assert p.stdin is not None
            p.stdin.write(f"{start!r}\n")
            p.stdin.flush()  # communicate() closes it
        rates = [float(_last_line(p, 60 + 10 * wakes * PERIOD)) for p in procs]
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()
    return sum(rates) / len(rates)


def _last_line(proc: subprocess.Popen[str], timeout: float) -> str:
    """The worker's last line, within ``timeout`` seconds: a worker that hangs is killed
    (by the caller) rather than waited for."""
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        raise RuntimeError(f"a CPU-rate worker gave no answer in {timeout:g} s") from None
    if proc.returncode != 0 or not out.strip():
        raise RuntimeError(f"a CPU-rate worker failed (exit code {proc.returncode})")
    return out.strip().splitlines()[-1]


def time_scale_for(rate: float, reference: float, base: float, cap: float) -> Pace:
    """``base`` stretched by how much slower than ``reference`` the CPUs run, rounded up to
    a multiple of STEP, at most ``cap``."""
    wanted = base * max(1.0, reference / rate) if rate > 0 else math.inf
    scale = cap if wanted > cap else min(cap, math.ceil(wanted / STEP - 1e-9) * STEP)
    return Pace(rate=round(rate, 1), reference=reference, base=base, time_scale=scale,
                capped=wanted > cap)


# the rate after an overloaded run must be below this share of the rate before it for the
# run to be made again: the idle guest's own measurements spread over 673-817 rounds/s, and a
# drop within that spread is the measurement, not a slower machine (ci13's was to 0.44)
SLOWED = 0.8
class PacedRun(Protocol):
    """What ``run_paced`` reads of a run's result, and how it adds the rates to it."""

    @property
    def attempt(self) -> int: ...

    @property
    def problems(self) -> Sequence[str]: ...

    @property
    def overloads(self) -> Sequence[object]: ...

    def paced(self, pace: Pace | None, pace_after: Pace | None = None,
              replaced: Self | None = None) -> Self: ...


R = TypeVar("R", bound=PacedRun)


def run_paced(measure: Callable[[], Pace | None], run: Callable[[float, int], R],
              base: float) -> R:
    """``run(scale, first_attempt)`` at the scale ``measure()`` gives (``base`` when it gives
    None), with that ``pace``. A run that failed (``problems``) with an overload
    (``overloads``) is measured again (``pace_after``); when the rate fell below SLOWED of
    the first and asks for a larger scale, the CPUs slowed down under the run and its scale
    was too small for them, so it is run once more, at the larger scale, and that result is
    returned with the one it replaced (``replaced``). Any other run, passed or failed, is
    returned as it is."""
    paced = measure()
    scale = paced.time_scale if paced else base
    result = run(scale, 0)
    if paced is None or not (result.problems and result.overloads):
        return result.paced(paced)
    after = measure()
    first = result.paced(paced, after)
    if after is None or after.rate >= SLOWED * paced.rate or after.time_scale <= scale:
        return first
    again = run(after.time_scale, result.attempt + 1)
    return again.paced(after, replaced=first)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m cacc_hil.platform.pace", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workers", type=int, help="default: one per CPU")
    ap.add_argument("--wakes", type=int, default=WAKES,
                    help=f"wake-ups per worker, one every {PERIOD:g} s")
    args = ap.parse_args(argv)
    print(f"{cpu_rate(args.workers, args.wakes):.1f} loop rounds/s per CPU, due to done")
    return 0


if __name__ == "__main__":
    sys.exit(main())
