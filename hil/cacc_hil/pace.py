"""How slowly an emulated machine must run the bench: its time scale from its CPUs' speed.

In the VM (``cacc_hil.vm``) the bench's load is a fixed amount of CPU work per scenario
second: the daemons' ticks, the HIL's frames, the kernel's vcan deliveries. The share of
the guest's CPUs it takes is that work divided by the wall time it is spread over, so a
guest whose CPUs run slower now (a busy process beside qemu on the host, a slow hour of a
shared machine) needs a larger time scale for the same idle share, in proportion:

    time scale = base * max(1, reference / rate)

``rate`` is measured here the way the load runs: a fixed pure-Python loop on every CPU at
once (with one CPU of two taken by a process beside qemu, one busy vCPU still gets a whole
host core; two do not), over the same wall window. ``reference`` is the rate at which
``base`` was found to leave the guest's CPUs their margin.

    python -m cacc_hil.pace [--workers N] [--seconds S]   # prints the rate on this machine
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import time
from dataclasses import asdict, dataclass

SECONDS = 4.0  # s of wall time measured, every worker at once
WARMUP = 0.5  # s each worker spins first: the emulator translates the loop's code then
STEP = 0.5  # the time scales chosen: multiples of this

# one worker, in an interpreter without site packages (it starts in a fraction of a second
# even emulated): says it is up, waits for the shared start, spins for WARMUP, then counts
# rounds of a fixed loop for SECONDS and prints rounds per second
WORKER = """
import sys, time
def spin(until):
    n, x = 0, 0.0
    while True:
        for i in range(1000):
            x = x * 0.5 + i
        n += 1
        if time.monotonic() >= until:
            return n
print("up", flush=True)
start = float(sys.stdin.readline())
while time.monotonic() < start:
    pass
spin(start + {warmup})
t0 = time.monotonic()
n = spin(t0 + {seconds})
print(n / (time.monotonic() - t0), flush=True)
"""


@dataclass(frozen=True)
class Pace:
    """A measured rate and the time scale it gives."""

    rate: float  # loop rounds per second per CPU, every CPU busy at once
    reference: float  # the rate at which ``base`` is right
    base: float  # wall seconds per scenario second at ``reference`` or faster
    time_scale: float  # what was chosen
    capped: bool  # the rate asked for more than ``cap``

    def as_dict(self) -> dict[str, float | bool]:
        return asdict(self)


def cpu_rate(workers: int | None = None, seconds: float = SECONDS) -> float:
    """Mean loop rounds per second of ``workers`` processes (default: one per CPU) spinning
    over the same wall window."""
    n = workers or os.cpu_count() or 1
    code = WORKER.format(warmup=WARMUP, seconds=seconds)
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
            p.stdin.close()
        rates = [float(_last_line(p, 60 + 10 * seconds)) for p in procs]
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()
    return sum(rates) / len(rates)


def _last_line(proc: subprocess.Popen[str], timeout: float) -> str:
    assert proc.stdout is not None
    out = proc.stdout.read()
    proc.wait(timeout)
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


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m cacc_hil.pace", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workers", type=int, help="default: one per CPU")
    ap.add_argument("--seconds", type=float, default=SECONDS)
    args = ap.parse_args(argv)
    print(f"{cpu_rate(args.workers, args.seconds):.1f} loop rounds/s per CPU")
    return 0


if __name__ == "__main__":
    sys.exit(main())
