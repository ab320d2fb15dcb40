"""Before a run the machine spoiled is made again: wait until the machine is calm.

A host's bad spell can last minutes (every run of a fixture's repeats can freeze one after
the other), so a repeat started at once starts inside the same spell. The freeze probe
(``load.FreezeProbe``: a SCHED_FIFO thread per CPU that only sleeps) watches the machine
CALM seconds at a time; the first window in which it saw no stop, and the host stole less
than ``load.HOST_STEAL`` of the CPUs (it can take them in slices too short for the probe),
ends the wait, LIMIT ends it anyway. Without SCHED_FIFO the probe proves nothing, and
nothing is waited for.

Waiting changes only when the repeat starts: which runs are repeated, and how each is
judged, stay with ``retry`` and the report.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import IO, Protocol

from cacc_hil.platform.load import CPUS, HOST_STEAL, FreezeProbe, stolen_seconds

CALM = 5.0  # s the probe must watch without a stop
LIMIT = 90.0  # s waited at most before the repeat starts anyway


class Probe(Protocol):
    fifo: bool
    gaps: list[tuple[float, float]]

    def start(self) -> Probe: ...

    def stop(self) -> None: ...


@dataclass(frozen=True)
class Settled:
    waited: float  # s
    windows: int  # windows of CALM s watched
    stopped: int  # of them, those with a stop
    longest: float  # s, the longest stop seen
    calm: bool  # the wait ended on a calm window (else on LIMIT, or without SCHED_FIFO)
    fifo: bool = True
    stolen: int = 0  # windows in which the host stole HOST_STEAL of the CPUs or more
    most_stolen: float = 0.0  # the largest share of the CPUs stolen in one window

    def text(self) -> str:
        if not self.fifo:
            return "not waited for calm: the freeze probe could not run under SCHED_FIFO"
        how = (f"{self.stopped} of {self.windows} windows of the freeze probe saw a stop, "
               f"the longest {self.longest * 1000:.0f} ms")
        if self.stolen:
            how += (f"; in {self.stolen} the host stole {HOST_STEAL:.0%} of the CPUs or more, "
                    f"at most {self.most_stolen:.0%}")
        if self.calm:
            return f"waited {self.waited:.0f} s for the machine to be calm ({how})"
        return f"the machine was not calm after {self.waited:.0f} s ({how}); running anyway"


def wait_for_calm(calm: float = CALM, limit: float = LIMIT, time_scale: float = 1.0,
                  probe: Callable[[], Probe] | None = None,
                  sleep: Callable[[float], None] = time.sleep,
                  clock: Callable[[], float] = time.monotonic,
                  steal: Callable[[], float] = stolen_seconds) -> Settled:
    """Watch the machine ``calm`` s at a time until a window shows no stop and little
    steal, or ``limit`` s have gone by. ``time_scale``: the runs' (an emulated machine's
    probe is as slow); ``steal``: CPU s stolen so far (``load.stolen_seconds``)."""
    if probe is None:
        probe = lambda: FreezeProbe(time_scale)  # noqa: E731
    t0 = clock()
    windows = stopped = stolen = 0
    longest = most = 0.0
    while True:
        p = probe().start()
        w0, s0 = clock(), steal()
        sleep(calm)
        share = (steal() - s0) / max(clock() - w0, 1e-9) / CPUS
        p.stop()
        if not p.fifo:
            return Settled(clock() - t0, windows, stopped, longest, calm=False, fifo=False)
        windows += 1
        stopped += bool(p.gaps)
        stolen += share >= HOST_STEAL
        longest = max([longest] + [b - a for a, b in p.gaps])
        most = max(most, share) if share >= HOST_STEAL else most
        quiet = not p.gaps and share < HOST_STEAL
        if quiet or clock() - t0 >= limit:
            return Settled(clock() - t0, windows, stopped, longest, calm=quiet,
                           stolen=stolen, most_stolen=round(most, 2))


def before_repeat(say: IO[str] | None = None, time_scale: float = 1.0,
                  prefix: str = "") -> Callable[[], None]:
    """``retry.until_valid``'s ``settle``: wait for calm at the runs' ``time_scale``, then
    write how long it took to ``say`` (after ``prefix``), where given."""
    def settle() -> None:
        settled = wait_for_calm(time_scale=time_scale)
        if say is not None:
            say.write(f"{prefix}{settled.text()}\n")
            say.flush()

    return settle
