"""Optional real-time settings, each logged as granted or refused."""

from __future__ import annotations

import ctypes
import gc
import logging
import os
import resource
import struct

from cacc.config import VehicleConfig

from .events import Realtime, emit

DMA_LATENCY = "/dev/cpu_dma_latency"
_held: list[int] = []  # the PM QoS request lasts as long as the file stays open


def _said(said: Realtime) -> None:
    """A setting's ``realtime`` line: warned when refused."""
    emit(logging.INFO if said.result == "granted" else logging.WARNING, said)


def _realtime(setting: str, result: str, **details: object) -> None:
    _said(Realtime.of(setting, result, **details))


def apply(cfg: VehicleConfig) -> None:
    if cfg.sched_fifo_priority is not None:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(cfg.sched_fifo_priority))
            _realtime("SCHED_FIFO", "granted", priority=cfg.sched_fifo_priority)
        except OSError as err:
            _realtime("SCHED_FIFO", "refused", priority=cfg.sched_fifo_priority,
                      reason=err.strerror or str(err), hint="needs CAP_SYS_NICE")
    if cfg.cpu_affinity is not None:
        try:
            os.sched_setaffinity(0, cfg.cpu_affinity)
            _realtime("cpu_affinity", "granted", cpus=",".join(map(str, cfg.cpu_affinity)))
        except OSError as err:
            _realtime("cpu_affinity", "refused", reason=err.strerror or str(err))


    if cfg.cpu_dma_latency is not None:
        try:
            _held.append(hold_dma_latency(cfg.cpu_dma_latency))
            _realtime("cpu_dma_latency", "granted", us=cfg.cpu_dma_latency)
        except OSError as err:
            _realtime("cpu_dma_latency", "refused", reason=err.strerror or str(err))


def hold_dma_latency(us: int) -> int:
    """Ask the kernel's PM QoS to wake every CPU from idle within ``us`` microseconds (0: no
    idle state deeper than polling) for as long as the returned descriptor stays open, as
    cyclictest does. Raises OSError where refused (it needs root or a udev rule)."""
    fd = os.open(DMA_LATENCY, os.O_WRONLY | os.O_CLOEXEC)
    try:
        os.write(fd, struct.pack("i", us))
    except OSError:
        os.close(fd)
        raise
    return fd


def try_hold_dma_latency(us: int | None) -> int | None:
    """``hold_dma_latency(us)``'s descriptor, or None where not asked for (``us`` None) or
    refused: for a measurement that then runs without the hold and says so."""
    if us is None:
        return None
    try:
        return hold_dma_latency(us)
    except OSError:
        return None


def freeze_gc(cfg: VehicleConfig) -> None:
    """Move everything allocated at start-up out of the collector's reach."""
    if cfg.gc_freeze:
        gc.collect()
        gc.freeze()
        _realtime("gc_freeze", "granted", frozen=gc.get_freeze_count())


# mlockall(2)'s flags as Linux defines them for x86, arm and riscv (asm-generic): what is
# mapped now, what is mapped later, and each page only once it is touched (Linux >= 4.4)
MCL_CURRENT, MCL_FUTURE, MCL_ONFAULT = 1, 2, 4


def lock_memory(cfg: VehicleConfig) -> None:
    """Keep every page the daemon has touched in RAM, as cyclictest's ``-m`` does: a page the
    kernel evicted (memory pressure, a reclaim daemon such as DAMON's pageout) is read back
    from disk on its next use, and a tick that touches it waits milliseconds for the disk.
    Called once start-up is done, so its pages are the ones locked now (``lock_touched``)."""
    if not cfg.lock_memory:
        return
    _said(lock_touched())


def lock_touched() -> Realtime:
    """mlockall(2) of this process's pages as they are touched, now and later; its
    ``realtime setting=lock_memory`` record: ``result`` granted (with the page faults
    that read from disk so far) or refused (why, and what would grant it). The daemon
    (``lock_memory``) and the bench's emulated hardware (the HIL, the relay) call it.
    MCL_ONFAULT locks the pages as they are touched instead of reading in every mapping whole
    (numpy's libraries alone map tens of MiB the process never uses): the locked memory is
    the resident set."""
    try:
        _mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT)
    except OSError as err:
        return Realtime.of("lock_memory", "refused", reason=err.strerror or str(err),
                           hint="needs CAP_IPC_LOCK, or LimitMEMLOCK above the process's "
                           "mapped size")
    return Realtime.of("lock_memory", "granted", major_faults=major_faults())


def _mlockall(flags: int) -> None:
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.mlockall(flags) != 0:
        err = ctypes.get_errno()
        raise OSError(err, os.strerror(err))


def major_faults() -> int:
    """Page faults of this process that had to read from disk, since it started."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_majflt


def leave_realtime() -> None:
    """Back to the default scheduler, for the way out. Tearing an interpreter down takes
    ~20 ms of CPU; under SCHED_FIFO, which does not time-slice between equal priorities,
    several processes exiting at once would keep every CPU from the others at their
    priority (on the bench: the relay carrying this daemon's last frames) for that long."""
    try:
        if os.sched_getscheduler(0) != os.SCHED_OTHER:
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    except OSError:
        pass  # never raised, or not permitted: nothing to give back
