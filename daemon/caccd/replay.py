"""Replay a recorded channel through the daemon's tick, offline, with the recorded timing.

A candump (or bench) log of one vehicle's channel holds everything the daemon read and
everything it wrote. Per tick the daemon sends ACC_SETPOINT, then V2V_OUT (whose SeqNr is
the tick number modulo 256) and CACC_STATUS (whose RxCount is how many frames it had read
before sampling, modulo 64). Those two fix which input frames each tick saw and how many
deadlines it missed, so the replay feeds the same frames to the same code (the daemon's
``Service``: its listener, then ``advance``, the tick sequence the timer runs) in the same
order, and recomputes every setpoint:

* identical config and code: every recomputed setpoint equals the recorded one, bit for bit
  at the DBC's resolution;
* a changed controller or config: the first divergence and the largest difference.

Frame receipt times are the log's timestamps, tick times the setpoint's. The log must start
before the daemon's first tick (the bench's logs do), or the replayed state starts fresh.
"""

from __future__ import annotations

import contextlib
import itertools
import logging
import uuid
from bisect import bisect_left
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field

import can

from cacc.config import VehicleConfig
from cacc.contract import AccelSetpoint, Codec
from cacc.control import build_controller
from cacc.errors import FrameError
from cacc.modes import Reason

from . import logs
from .service import Service
from .step import TickOutput

FIRST_TICK_MAX = 16  # a first SeqNr below this: the log saw the daemon start


@dataclass(frozen=True)
class TickRecord:
    """One recorded tick: its setpoint and where its frames sit in the log."""

    index: int  # position of the setpoint in the log
    time: float  # s, the setpoint's timestamp
    seq: int | None  # V2V_OUT.SeqNr; None when the daemon sent none (no own speed)
    rx_count: int  # CACC_STATUS.RxCount
    setpoint: AccelSetpoint


@dataclass
class Divergence:
    tick: int
    time: float  # s since the first tick
    recorded: AccelSetpoint
    replayed: AccelSetpoint


@dataclass
class ReplayResult:
    ticks: int = 0
    differing: int = 0
    max_accel_error: float = 0.0  # m/s^2
    first: Divergence | None = None
    mode_changes: list[tuple[int, str, Reason]] = field(default_factory=list)  # tick, mode, why
    warnings: list[str] = field(default_factory=list)

    @property
    def identical(self) -> bool:
        return self.ticks > 0 and self.differing == 0


def _ticks(msgs: list[can.Message], codec: Codec) -> tuple[list[TickRecord], list[str]]:
    sp_id, v2v_id, st_id = (codec.frame_id(n) for n in ("ACC_SETPOINT", "V2V_OUT",
                                                        "CACC_STATUS"))
    out, warnings = [], []
    j, n = 0, len(msgs)
    while j < n:
        if msgs[j].arbitration_id != sp_id:
            j += 1
            continue
        seq = rx = None
        k = j + 1
        while k < n and msgs[k].arbitration_id != sp_id and (seq is None or rx is None):
            m = msgs[k]
            try:
                if m.arbitration_id == v2v_id and seq is None:
                    seq = codec.decode(m.arbitration_id, m.data).value.seq_nr
                elif m.arbitration_id == st_id and rx is None:
                    rx = codec.decode(m.arbitration_id, m.data).value.rx_count
            except FrameError:
                pass
            k += 1
        try:
            sp = codec.decode(sp_id, msgs[j].data).value
        except FrameError as err:
            warnings.append(f"log line {j + 1}: setpoint does not decode ({err}); skipped")
            j += 1
            continue
        if rx is None:  # a log cut off inside a tick
            j += 1
            continue
        out.append(TickRecord(j, float(msgs[j].timestamp), seq, rx, sp))
        j += 1
    # the daemon's last word on SIGTERM (disengaged, no V2V_OUT) is no tick
    if out and out[-1].seq is None and not out[-1].setpoint.engaged:
        out.pop()
    return out, warnings


def replay(messages: Iterable[can.Message], cfg: VehicleConfig,
           codec: Codec | None = None) -> ReplayResult:
    codec = codec or Codec()
    msgs = [m for m in messages if not (m.is_error_frame or m.is_remote_frame)]
    records, warnings = _ticks(msgs, codec)
    result = ReplayResult(warnings=warnings)
    if not records:
        result.warnings.append("no daemon ticks in the log (no ACC_SETPOINT with V2V_OUT "
                               "and CACC_STATUS after it)")
        return result
    ours = {codec.frame_id(n) for n in codec.received_by(codec.sender("ACC_SETPOINT"))}
    rx_positions = [i for i, m in enumerate(msgs) if m.arbitration_id in ours]
    seen, k_prev = ticks_read(records, rx_positions, result.warnings,
                              codec.modulo("CACC_STATUS", "RxCount"), "log starts")
    with _quiet(logs.LOGGER):
        _run(result, cfg, codec, msgs, records, seen, k_prev)
    return result


def ticks_read(records: list[TickRecord], rx_positions: list[int], warnings: list[str],
               rx_modulo: int, starts: str) -> tuple[list[list[int]], int]:
    """The input frames each tick had read (positions in the log, from ``_consumed``) and
    the tick before the first: -1 when the recording saw the daemon start (its first tick
    is 0, or a few more if its first wake-up was late), else a warning that early ticks
    may differ (``starts``: what started late, for its text)."""
    first = next((r.seq for r in records if r.seq is not None), 0)
    started_in_log = records[0].seq is None or first < FIRST_TICK_MAX
    if not started_in_log:
        warnings.append(f"the {starts} at tick {first} (mod 256): the daemon was already "
                        "running, so early ticks may differ")
    counts = _consumed(records, [bisect_left(rx_positions, r.index) for r in records],
                       warnings, rx_modulo)
    return [rx_positions[:n] for n in counts], -1 if started_in_log else first - 1


def replayed_ticks(result: ReplayResult, svc: Service, clock: list[float],
                   records: list[TickRecord], seen: list[list[int]],
                   feed: Callable[[int], None], ts: float
                   ) -> Iterator[tuple[TickRecord, int, TickOutput]]:
    """The service run through the recorded ticks: before each, the frames it had read by
    then (``feed(position)`` hands one over at its timestamp), then the tick the timer would
    have run, ``advance``, at the setpoint's time; yields (record, tick number, output) and
    keeps the mode changes in ``result``."""
    seq_modulo = svc.seq_modulo
    fed, t_prev = 0, records[0].time
    for rec, positions in zip(records, seen, strict=True):
        if rec.seq is not None:
            k = svc.k + 1 + (rec.seq - (svc.k + 1)) % seq_modulo
        else:  # no V2V_OUT this tick: its number from the recorded timing
            k = svc.k + max(1, round((rec.time - t_prev) / ts))
        for pos in positions[fed:]:
            feed(pos)
        fed = max(fed, len(positions))
        clock[0] = rec.time
        out = svc.advance(k - svc.k, rec.time)
        if out.reason:
            result.mode_changes.append((k, out.mode.name, out.reason))
        yield rec, k, out
        t_prev = rec.time


def _run(result: ReplayResult, cfg: VehicleConfig, codec: Codec, msgs: list[can.Message],
         records: list[TickRecord], seen: list[list[int]], k_prev: int) -> None:
    """The daemon's own service, fed the log (``replayed_ticks``; ``seen``: positions in
    ``msgs``), each recomputed setpoint compared with the recorded one."""
    clock = [records[0].time]
    bus = can.Bus(interface="virtual", channel=f"replay-{uuid.uuid4().hex}")  # its output
    try:
        svc = Service(cfg, build_controller(cfg), bus, codec, clock=lambda: clock[0])
        svc.k, svc.inputs.tick = k_prev, k_prev + 1
        t0 = records[0].time

        def feed(pos: int) -> None:
            clock[0] = float(msgs[pos].timestamp)
            svc.on_message(msgs[pos])

        for rec, k, out in replayed_ticks(result, svc, clock, records, seen, feed, cfg.ts):
            mine = AccelSetpoint(int(out.mode), out.engaged, out.takeover, out.command)
            _compare(result, codec, k, rec, mine, rec.time - t0)
    finally:
        bus.shutdown()


@contextlib.contextmanager
def _quiet(logger: logging.Logger) -> Iterator[None]:
    """The service logs its mode changes and overruns: in a replay those are results, not
    events of this process."""
    was, logger.disabled = logger.disabled, True
    try:
        yield
    finally:
        logger.disabled = was


def _consumed(records: list[TickRecord], available: list[int], warnings: list[str],
              rx_modulo: int) -> list[int]:
    """How many of the log's input frames each tick had read, as positions in the log.

    RxCount gives the increments exactly (fewer than rx_modulo frames between two ticks); what is
    unknown is where in the log the daemon's socket opened. Frames consumed by tick k were
    on the bus before its setpoint, so start + total_k <= available_k at every tick, with
    equality at any tick where no frame slipped in between sampling and sending: the
    smallest slack over the run is the start.
    """
    totals = [records[0].rx_count]
    for prev, rec in itertools.pairwise(records):
        totals.append(totals[-1] + (rec.rx_count - prev.rx_count) % rx_modulo)
    start = min(a - t for a, t in zip(available, totals, strict=True))
    if start < 0:
        warnings.append(f"the daemon read {-start} more frames than the log holds before "
                        "its setpoints: frames are missing from the capture")
        start = 0
    return [start + t for t in totals]


def _compare(result: ReplayResult, codec: Codec, k: int, rec: TickRecord,
             mine: AccelSetpoint, t: float) -> None:
    # compare what would be on the bus: both through the DBC's scaling and clamping
    replayed = codec.decode(codec.frame_id("ACC_SETPOINT"),
                            codec.encode("ACC_SETPOINT", mine, 0)).value
    _compare_setpoints(result, k, rec.setpoint, replayed, t)


def _compare_setpoints(result: ReplayResult, k: int, recorded: AccelSetpoint,
                       replayed: AccelSetpoint, t: float) -> None:
    """One tick's recorded setpoint against the replayed one, both as read off the bus."""
    result.ticks += 1
    err = abs(replayed.accel_cmd - recorded.accel_cmd)
    result.max_accel_error = max(result.max_accel_error, err)
    if replayed != recorded:
        result.differing += 1
        if result.first is None:
            result.first = Divergence(k, t, recorded, replayed)
