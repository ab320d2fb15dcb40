"""Replay a vehicle profile's recording, one log per channel, through the daemon's tick.

``caccd.replay`` replays our contract's one channel. On a profile the daemon reads and
writes several channels (the sedan: its powertrain, its radar's CAN, the V2V gateway), so
its run is recorded as one log per channel. Merged by their timestamps (one clock: the
kernel's or the bench relay's), they hold what the single log holds: per tick the setpoint
(ours, or the car's own request frame with its checksum), V2V_OUT with the tick number and
CACC_STATUS with how many frames the daemon had read. The n-th setpoint belongs to the n-th
status (the daemon sends one of each a tick, its last word too). From there the replay is
the one-channel replay's: the same ``Service``, now with the profile's channels, fed the
frames each tick had read, and every setpoint recomputed and compared as the car's
drive-by-wire reads it.
"""

from __future__ import annotations

import can

from cacc.config import VehicleConfig
from cacc.contract import AccelSetpoint, Codec
from cacc.control import build_controller
from cacc.errors import FrameError
from cacc.profile import Contract, Profile
from cacc.vehicle_codec import VehicleCodec

from . import logs
from .replay import (
    ReplayResult,
    TickRecord,
    _compare_setpoints,
    _quiet,
    replayed_ticks,
    ticks_read,
)
from .service import Service

Tagged = tuple[str, can.Message]  # (logical channel, frame)


def merged(channels: dict[str, list[can.Message]]) -> list[Tagged]:
    """Every channel's frames in one list by timestamp (a channel's own order kept)."""
    rows = [(float(m.timestamp), k, i, ch, m) for k, (ch, msgs) in enumerate(channels.items())
            for i, m in enumerate(msgs) if not (m.is_error_frame or m.is_remote_frame)]
    rows.sort(key=lambda r: (r[0], r[1], r[2]))
    return [(ch, m) for _t, _k, _i, ch, m in rows]


class _Setpoints:
    """Where the profile puts the setpoint, and how the drive-by-wire reads one."""

    def __init__(self, profile: Profile, codec: Codec, vehicle: VehicleCodec | None) -> None:
        self.codec, self.vehicle = codec, vehicle
        sp = profile.setpoint
        if isinstance(sp, Contract):
            self.at = (sp.channel, codec.frame_id(sp.message))
        else:
            self.at = (sp.accel.channel, sp.accel.message.frame_id)

    def read(self, data: bytes | bytearray, mode: int) -> AccelSetpoint:
        if self.vehicle is None or self.vehicle.setpoint is None:
            value: AccelSetpoint = self.codec.decode(self.at[1], data).value
            return value
        command, bits, _counter = self.vehicle.decode_setpoint(data)
        return AccelSetpoint(mode, bits.get("engaged", 1.0) >= 0.5,
                             bits.get("takeover", 0.0) >= 0.5, command)

    def wire(self, sp: AccelSetpoint) -> AccelSetpoint:
        """``sp`` as it reaches the bus and is read back: the DBC's scaling and clamping."""
        if self.vehicle is None or self.vehicle.setpoint is None:
            value: AccelSetpoint = self.codec.decode(
                self.at[1], self.codec.encode("ACC_SETPOINT", sp, 0)).value
            return value
        from cacc.modes import Mode

        _ch, _fid, data = self.vehicle.encode_setpoint(Mode(sp.mode), sp.engaged,
                                                       sp.takeover_request, sp.accel_cmd, 0)
        return self.read(data, sp.mode)


def _ticks(msgs: list[Tagged], profile: Profile, codec: Codec, setpoints: _Setpoints
           ) -> tuple[list[TickRecord], list[str]]:
    st_at = (profile.status_channel, codec.frame_id("CACC_STATUS"))
    v2v_at = (profile.v2v_out.channel, codec.frame_id("V2V_OUT"))
    sp_pos = [i for i, (ch, m) in enumerate(msgs) if (ch, m.arbitration_id) == setpoints.at]
    out: list[TickRecord] = []
    warnings: list[str] = []
    seq: int | None = None
    n = 0
    for i, (ch, m) in enumerate(msgs):
        where = (ch, m.arbitration_id)
        try:
            if where == v2v_at:
                seq = codec.decode(m.arbitration_id, m.data).value.seq_nr
            elif where == st_at:
                status = codec.decode(m.arbitration_id, m.data).value
                if n < len(sp_pos):
                    j = sp_pos[n]
                    sp = setpoints.read(msgs[j][1].data, status.mode)
                    out.append(TickRecord(j, float(msgs[j][1].timestamp), seq,
                                          status.rx_count, sp))
                n += 1
                seq = None
        except FrameError as err:
            warnings.append(f"frame {i + 1} ({ch} 0x{m.arbitration_id:X}) does not decode "
                            f"({err}); skipped")
    if n != len(sp_pos):
        warnings.append(f"{len(sp_pos)} setpoints against {n} status frames: the recording "
                        "is cut; the ticks paired in order")
    if out and out[-1].seq is None and not out[-1].setpoint.engaged:
        out.pop()  # the daemon's last word on SIGTERM is no tick
    return out, warnings


def replay_channels(channels: dict[str, list[can.Message]], cfg: VehicleConfig,
                    profile: Profile) -> ReplayResult:
    """Replay ``channels`` (logical channel -> its recording) of a vehicle on ``profile``."""
    codec = Codec()
    vehicle = VehicleCodec(profile, cfg.wheel_radius) if profile.used else None
    setpoints = _Setpoints(profile, codec, vehicle)
    msgs = merged(channels)
    records, warnings = _ticks(msgs, profile, codec, setpoints)
    result = ReplayResult(warnings=warnings)
    if not records:
        result.warnings.append("no daemon ticks in the recordings (no setpoint with "
                               "CACC_STATUS)")
        return result
    ours = {(m.channel, codec.frame_id(m.message)) for m in profile.inputs.values()
            if isinstance(m, Contract)}
    if vehicle is not None:
        ours |= {(ch, fid) for ch in profile.channels for fid, _x in vehicle.received_ids(ch)}
    rx_positions = [i for i, (ch, m) in enumerate(msgs) if (ch, m.arbitration_id) in ours]
    seen, k_prev = ticks_read(records, rx_positions, result.warnings,
                              codec.modulo("CACC_STATUS", "RxCount"), "recordings start")
    with _quiet(logs.LOGGER):
        _run(result, cfg, profile, codec, setpoints, msgs, records, seen, k_prev)
    return result


def _run(result: ReplayResult, cfg: VehicleConfig, profile: Profile, codec: Codec,
         setpoints: _Setpoints, msgs: list[Tagged], records: list[TickRecord],
         seen: list[list[int]], k_prev: int) -> None:
    import uuid

    clock = [records[0].time]
    buses = {ch: can.Bus(interface="virtual", channel=f"replay-{ch}-{uuid.uuid4().hex}")
             for ch in profile.channels}
    try:
        main = buses[setpoints.at[0]]
        svc = Service(cfg, build_controller(cfg), main, codec, clock=lambda: clock[0],
                      profile=profile, buses=buses)
        svc.k, svc.inputs.tick = k_prev, k_prev + 1
        t0 = records[0].time

        def feed(pos: int) -> None:
            ch, m = msgs[pos]
            clock[0] = float(m.timestamp)
            svc.on_message(m, ch)

        for rec, k, out in replayed_ticks(result, svc, clock, records, seen, feed, cfg.ts):
            mine = setpoints.wire(AccelSetpoint(int(out.mode), out.engaged, out.takeover,
                                                out.command))
            _compare_setpoints(result, k, rec.setpoint, mine, rec.time - t0)
    finally:
        for b in buses.values():
            b.shutdown()
