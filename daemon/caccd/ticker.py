"""The tick clock: a Linux timerfd on CLOCK_MONOTONIC with absolute deadlines.

asyncio's own timers wake about 1 ms late here (epoll rounds timeouts to whole
milliseconds). A timerfd read through ``loop.add_reader`` wakes on the kernel's hrtimer
instead, and its expiration count says how many deadlines passed, so a late wake-up never
shifts the grid: deadline k is always start + k Ts, with no drift over hours.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import math
import os
import time

CLOCK_MONOTONIC = 1  # linux/time.h; time.monotonic() reads the same clock
TFD_NONBLOCK = os.O_NONBLOCK
TFD_CLOEXEC = os.O_CLOEXEC
TFD_TIMER_ABSTIME = 1


class _Timespec(ctypes.Structure):
    _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]


class _Itimerspec(ctypes.Structure):
    _fields_ = [("it_interval", _Timespec), ("it_value", _Timespec)]


def _timespec(seconds: float) -> _Timespec:
    # whole nanoseconds first, then the split: rounding the fraction alone turns a time a
    # hair below a whole second (a grid deadline k * Ts often is) into tv_nsec = 10^9,
    # which timerfd_settime refuses with EINVAL (a daemon of the VM stage died at start so)
    whole, nsec = divmod(round(seconds * 1e9), 1_000_000_000)
    return _Timespec(whole, nsec)


_libc = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)


class TimerFd:
    """A periodic timerfd; ``read()`` returns how many deadlines passed since the last read."""

    def __init__(self) -> None:
        fd = _libc.timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC)
        if fd < 0:
            err = ctypes.get_errno()
            raise OSError(err, f"timerfd_create: {os.strerror(err)}")
        self.fd = fd
        self.start = 0.0
        self.period = 0.0

    def fileno(self) -> int:
        return self.fd

    def arm(self, start: float, period: float) -> None:
        """First expiry at monotonic time ``start``, then every ``period`` seconds."""
        self.start, self.period = start, period
        spec = _Itimerspec(_timespec(period), _timespec(start))
        if _libc.timerfd_settime(self.fd, TFD_TIMER_ABSTIME, ctypes.byref(spec), None) != 0:
            err = ctypes.get_errno()
            raise OSError(err, f"timerfd_settime: {os.strerror(err)}")

    def read(self) -> int:
        try:
            return int.from_bytes(os.read(self.fd, 8), "little")
        except BlockingIOError:
            return 0

    def close(self) -> None:
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1


def next_boundary(period: float, now: float | None = None) -> float:
    """The first whole multiple of ``period`` of the monotonic clock after now."""
    now = time.monotonic() if now is None else now
    return (math.floor(now / period) + 1) * period
