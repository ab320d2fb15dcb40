"""Typed encode/decode of the bus contract, ``dbc/cacc.dbc``.

The DBC is the single source of truth: frame IDs, lengths, scalings, ranges, cycle times and the
E2E data IDs are read from it. Python only names the signals it uses, as dataclass fields whose
names are the snake_case form of the DBC signal names.

Safety-relevant frames carry an AUTOSAR E2E profile 1 header (CRC8 in byte 0, alive counter in the
low nibble of byte 1), computed by ``autosar-e2e``.
"""

from __future__ import annotations

import dataclasses
import math
import operator
import re
from collections.abc import Callable
from dataclasses import dataclass
from enum import IntEnum
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any, ClassVar

import can
import cantools
from cantools.database.can import Database, Message
from e2e.p01 import e2e_p01_check, e2e_p01_protect

from . import compiled
from .bitpack import Layout
from .errors import ContractError, FrameError
from .modes import Code, Mode

E2E_ATTRIBUTE = "E2EDataID"
CRC_SIGNAL = "CRC"
COUNTER_SIGNAL = "Counter"


CHANNEL_PREFIX = "vcan"  # the shipped configs' and the bench's channels: vcan1 for vehicle 1


def channel_name(vehicle: int) -> str:
    """The CAN channel of follower ``vehicle`` (1 = the first behind the leader) on the bench
    and in the shipped configs."""
    return f"{CHANNEL_PREFIX}{vehicle}"


def default_dbc_path() -> Path:
    return Path(str(resources.files("cacc") / "data" / "cacc.dbc"))


@cache
def load_database(path: str | None = None) -> Database:
    where = Path(path) if path else default_dbc_path()
    try:
        db = cantools.database.load_file(str(where), strict=True)
    except (OSError, cantools.database.UnsupportedDatabaseFormatError) as err:
        raise ContractError(f"{where}: cannot load the bus contract: {err}") from err
    assert isinstance(db, Database)
    return db


def _snake(name: str) -> str:
    return re.sub(r"(?<=[a-z0-9])(?=[A-Z])", "_", name).lower()


# --- frame types ------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class RadarTarget:
    MESSAGES: ClassVar[tuple[str, ...]] = ("RADAR_TARGET",)
    target_valid: bool
    spacing: float  # m
    rel_speed: float  # m/s, v_{i-1} - v_i
    target_id: int = 0  # the radar's ID of the object: another ID is another vehicle


@dataclass(frozen=True, slots=True)
class WheelSpeed:
    MESSAGES: ClassVar[tuple[str, ...]] = ("WHEEL_SPEED",)
    rear_axle_speed: float  # rad/s


@dataclass(frozen=True, slots=True)
class ImuAccel:
    MESSAGES: ClassVar[tuple[str, ...]] = ("IMU_ACCEL",)
    long_accel: float  # m/s^2
    yaw_rate: float = 0.0  # rad/s, positive to the left


@dataclass(frozen=True, slots=True)
class V2vState:
    MESSAGES: ClassVar[tuple[str, ...]] = ("V2V_IN", "V2V_OUT")
    seq_nr: int  # sender's tick modulo 256
    speed: float  # m/s
    accel: float  # m/s^2
    input: float  # m/s^2, the sender's commanded u


@dataclass(frozen=True, slots=True)
class AccelSetpoint:
    MESSAGES: ClassVar[tuple[str, ...]] = ("ACC_SETPOINT",)
    mode: int
    engaged: bool
    takeover_request: bool
    accel_cmd: float  # m/s^2


@dataclass(frozen=True, slots=True)
class DriverHmi:
    MESSAGES: ClassVar[tuple[str, ...]] = ("DRIVER_HMI",)
    engage_request: bool
    disengage_request: bool
    brake_pedal: bool
    gas_pedal: float  # %


@dataclass(frozen=True, slots=True)
class CaccStatus:
    MESSAGES: ClassVar[tuple[str, ...]] = ("CACC_STATUS",)
    mode: int
    takeover_request: bool
    fault_radar: bool
    fault_wheel_speed: bool
    fault_imu: bool
    fault_v2v_stale: bool
    fault_v2v_implausible: bool
    fault_hmi: bool
    fault_deadline: bool
    fault_send: bool
    fault_internal: bool
    wake_lateness_p99: float  # ms
    compute_p99: float  # ms
    overrun_count: int
    rx_count: int  # frames read before the tick sampled, modulo 64


@dataclass(frozen=True, slots=True)
class TickStats:
    MESSAGES: ClassVar[tuple[str, ...]] = ("CACC_TICK_STATS",)
    wake_lateness_p50: float  # ms
    wake_lateness_p99: float  # ms
    wake_lateness_max: float  # ms
    compute_max: float  # ms


@dataclass(frozen=True, slots=True)
class ModeChangeFrame:
    """The daemon's last mode change: the modes, its reason code's number in the DBC's
    value table (``Codec.code_number``), and how many changes came before, modulo 256."""

    MESSAGES: ClassVar[tuple[str, ...]] = ("CACC_MODE_CHANGE",)
    mode: int
    old_mode: int
    code: int
    change_count: int


FRAME_TYPES: tuple[type, ...] = (
    RadarTarget, WheelSpeed, ImuAccel, V2vState, AccelSetpoint, DriverHmi, CaccStatus, TickStats,
    ModeChangeFrame,
)


@dataclass(frozen=True, slots=True)
class Received:
    """A decoded frame: its message name, typed value and alive counter (None without E2E)."""

    name: str
    value: Any
    counter: int | None


@dataclass(frozen=True, slots=True)
class CounterCheck:
    """An alive counter against the newest one accepted (see ``check_counter``)."""

    stale: str | None  # "repeated" or "reordered": no new data; None: new data
    lost: int  # frames skipped since the newest (0 in order, or when stale)


def check_counter(counter: int, newest: int, modulo: int, in_sequence: bool) -> CounterCheck:
    """AUTOSAR E2E profile 1's sequence check, as every receiver here applies it. The same
    counter is never new data, however long ago the newest came. While ``in_sequence`` (the
    newest is within the receiver's timeout), a step of more than half the cycle is not
    far ahead but behind the newest: an older frame delivered late. After a timeout any
    other counter is new."""
    step = (counter - newest) % modulo
    if step == 0:
        return CounterCheck("repeated", 0)
    if in_sequence and step > modulo // 2:
        return CounterCheck("reordered", 0)
    return CounterCheck(None, step - 1)


class _Spec:
    """What the codec needs of one message, read once from the DBC."""

    __slots__ = ("data_id", "decoding", "encoding", "fast_check", "fast_decode", "fast_pack",
                 "fields",
                 "frame_id", "kind", "last", "length", "message", "name", "packer", "ranges",
                 "signals", "unpacker", "values_of")

    def __init__(self, message: Message, kind: type) -> None:
        self.message = message
        self.name = message.name
        self.kind = kind
        self.frame_id = message.frame_id
        self.length = message.length
        attr = message.dbc.attributes.get(E2E_ATTRIBUTE) if message.dbc else None
        self.data_id: int | None = int(attr.value) if attr is not None else None
        by_snake = {_snake(s.name): s for s in message.signals}
        self.fields: list[tuple[str, str, bool, bool]] = []  # field, signal, is_bool, is_int
        for f in dataclasses.fields(kind):
            sig = by_snake.get(f.name)
            if sig is None:
                raise ContractError(f"{message.name}: the DBC has no signal for field {f.name!r}")
            is_bool = f.type in ("bool", bool)
            is_int = f.type in ("int", int)
            self.fields.append((f.name, sig.name, is_bool, is_int))
        self.signals = [s.name for s in message.signals]
        # the fields' values as one tuple, in one call
        getter = operator.attrgetter(*(f for f, _s, _b, _i in self.fields))
        self.values_of: Callable[[Any], tuple[Any, ...]] = (
            getter if len(self.fields) > 1 else lambda v: (getter(v),))
        self.ranges = {
            s.name: (float(s.minimum), float(s.maximum))
            for s in message.signals
            if s.minimum is not None and s.maximum is not None
        }
        inf = math.inf
        self.encoding = [(f, sig, *self.ranges.get(sig, (-inf, inf)))
                         for f, sig, _b, _i in self.fields]
        # a raw value is a whole number of steps: allow rounding at the range ends
        self.decoding = [(f, sig, b, i, lo - 1e-9 * max(1.0, abs(lo)),
                          hi + 1e-9 * max(1.0, abs(hi)))
                         for (f, sig, b, i), (_f, _s, lo, hi) in zip(self.fields, self.encoding,
                                                                     strict=True)]
        if self.data_id is not None:
            by_name = {s.name: s for s in message.signals}
            crc, ctr = by_name.get(CRC_SIGNAL), by_name.get(COUNTER_SIGNAL)
            # AUTOSAR E2E profile 1 fixes the header: CRC in byte 0, counter in byte 1 bits 0-3
            if crc is None or ctr is None or (crc.start, crc.length, ctr.start, ctr.length) \
                    != (0, 8, 8, 4):
                raise ContractError(f"{message.name}: E2E profile 1 needs CRC at 0|8 and "
                                    "Counter at 8|4")
        self.last: tuple[Any, bytes] | None = None  # (value, payload with counter 0)
        # compiled shift-and-mask layouts where the DBC allows (None: cantools does it);
        # encoding writes the E2E header's signals as 0, after the fields
        header = [CRC_SIGNAL, COUNTER_SIGNAL] if self.data_id is not None else []
        self.packer = Layout.of(message, [sig for _f, sig, _b, _i in self.fields] + header)
        self.unpacker = Layout.of(message, [sig for _f, sig, _b, _i in self.fields])
        self.fast_decode: Callable[[bytes | bytearray], Received | None] | None = None
        self.fast_check: Callable[[bytes | bytearray], int | None] | None = None
        self.fast_pack: Callable[[Any], bytearray | None] | None = None

    def compile(self, counter_modulo: int) -> None:
        """The straight-line fast paths (``cacc.compiled``) where the layouts allow."""
        if self.unpacker is not None:
            self.fast_decode = compiled.decoder(self.name, self.unpacker, self.decoding,
                                                self.data_id, counter_modulo, self.kind,
                                                Received)
            self.fast_check = compiled.checker(self.unpacker, self.decoding, self.data_id,
                                               counter_modulo)
        if self.packer is not None:
            self.fast_pack = compiled.packer(self.packer, self.encoding, self.values_of)


class Codec:
    """Encode typed frames to CAN payloads and decode payloads back, checking E2E and ranges."""

    def __init__(self, db: Database | None = None) -> None:
        self.db = db if db is not None else load_database()
        self._by_name: dict[str, _Spec] = {}
        for kind in FRAME_TYPES:
            for name in kind.MESSAGES:  # type: ignore[attr-defined]
                try:
                    message = self.db.get_message_by_name(name)
                except KeyError as err:
                    raise ContractError(f"the DBC defines no message {name}") from err
                self._by_name[name] = _Spec(message, kind)
        self._by_id = {s.frame_id: s for s in self._by_name.values()}
        self.counter_modulo = self._counter_modulo()
        for spec in self._by_name.values():
            spec.compile(self.counter_modulo)
        self._check_value_table(Mode, "Mode",
                                ("ACC_SETPOINT", "CACC_STATUS", "CACC_MODE_CHANGE"))
        self._check_value_table(Mode, "OldMode", ("CACC_MODE_CHANGE",))
        self._codes = self._code_table()

    def _counter_modulo(self) -> int:
        """The alive counter's cycle: E2E profile 1 reserves the top value of its 4 bits
        (15 is "invalid"), so the counter runs 0 .. 2^length - 2. Every protected message's
        Counter must say so in its DBC range."""
        moduli = set()
        for spec in self._by_name.values():
            if spec.data_id is None:
                continue
            sig = spec.message.get_signal_by_name(COUNTER_SIGNAL)
            modulo = (1 << sig.length) - 1
            if sig.maximum is not None and int(sig.maximum) != modulo - 1:
                raise ContractError(f"{spec.name}.{COUNTER_SIGNAL}: range [0|{sig.maximum}], "
                                    f"E2E profile 1 needs [0|{modulo - 1}]")
            moduli.add(modulo)
        if len(moduli) != 1:
            raise ContractError(f"the DBC's alive counters do not share one cycle: {moduli}")
        return moduli.pop()

    def _check_value_table(self, enum: type[IntEnum], signal: str, names: tuple[str, ...]
                           ) -> None:
        """The code's enum and the DBC's value table must be the same table."""
        want = {int(m): m.name for m in enum}
        for name in names:
            sig = self._by_name[name].message.get_signal_by_name(signal)
            have = {int(k): str(v) for k, v in (sig.choices or {}).items()}
            if have != want:
                raise ContractError(f"{name}.{signal}: the DBC's value table {have} differs "
                                    f"from {enum.__name__} {want}")

    def _code_table(self) -> dict[Code, int]:
        """Each reason code's number on the bus, from the DBC's value table, which must name
        every code and nothing else."""
        sig = self._by_name["CACC_MODE_CHANGE"].message.get_signal_by_name("Code")
        table = {str(v): int(k) for k, v in (sig.choices or {}).items()}
        if set(table) != {c.name for c in Code}:
            raise ContractError(f"CACC_MODE_CHANGE.Code: the DBC's value table names "
                                f"{sorted(table)}, the daemon's codes are "
                                f"{sorted(c.name for c in Code)}")
        return {Code(name): n for name, n in table.items()}

    def code_number(self, code: Code) -> int:
        """A reason code as CACC_MODE_CHANGE carries it."""
        return self._codes[code]

    def code_of(self, number: int) -> Code | None:
        """The reason code a CACC_MODE_CHANGE carries (None: a number the table lacks)."""
        return next((c for c, n in self._codes.items() if n == number), None)

    def modulo(self, name: str, signal: str) -> int:
        """How many values an unsigned signal holds (2^length): the wrap of a sequence
        number or a count that the frame carries modulo its width."""
        return 1 << self._by_name[name].message.get_signal_by_name(signal).length

    def sender(self, name: str) -> str:
        """The node the DBC names as the one sender of message ``name``."""
        senders = self._by_name[name].message.senders
        if len(senders) != 1:
            raise ContractError(f"{name}: the DBC names {len(senders)} senders, expected one")
        return senders[0]

    # -- facts from the DBC ---------------------------------------------------------------------

    def frame_id(self, name: str) -> int:
        return self._by_name[name].frame_id

    def message(self, name: str, data: bytes, timestamp: float = 0.0) -> can.Message:
        """Message ``name`` with payload ``data`` (``encode``'s) as a frame to send or log:
        the one place the contract's frames are built."""
        return can.Message(timestamp=timestamp, arbitration_id=self._by_name[name].frame_id,
                           is_extended_id=False, data=data)

    def name_of(self, frame_id: int) -> str | None:
        spec = self._by_id.get(frame_id)
        return spec.name if spec else None

    def cycle_time(self, name: str) -> float:
        """Nominal period of a message in seconds (GenMsgCycleTime)."""
        ms = self._by_name[name].message.cycle_time
        if not ms:
            raise ContractError(f"{name}: the DBC gives no GenMsgCycleTime")
        return ms / 1000.0

    def signal_range(self, name: str, signal: str) -> tuple[float, float]:
        return self._by_name[name].ranges[signal]

    def received_by(self, node: str) -> list[str]:
        """Names of the messages the DBC lists ``node`` as a receiver of."""
        return [m.name for m in self.db.messages
                if any(node in s.receivers for s in m.signals) and m.name in self._by_name]

    def is_protected(self, name: str) -> bool:
        return self._by_name[name].data_id is not None

    # -- encode -----------------------------------------------------------------------------------

    def encode(self, name: str, value: Any, counter: int = 0) -> bytes:
        """Payload of ``value`` as message ``name``; values are clamped to their DBC range.

        Clamping to the range is exactly what cantools' strict mode checks, so the encode
        itself runs non-strict (strict costs two thirds of an encode); a property test
        shows the payloads equal strict encoding. A value equal to the message's previous one
        reuses its payload: only the alive counter and the CRC are written again.
        """
        spec = self._by_name[name]
        if type(value) is not spec.kind:
            raise TypeError(f"{name} encodes {spec.kind.__name__}, not {type(value).__name__}")
        if spec.last is not None and spec.last[0] == value:
            data = bytearray(spec.last[1])  # same content: only counter and CRC change
        else:
            fast = spec.fast_pack(value) if spec.fast_pack is not None else None
            data = fast if fast is not None else self._pack(spec, name, value)
            spec.last = (value, bytes(data))
        if spec.data_id is not None:
            data[1] = (data[1] & 0xF0) | (counter % self.counter_modulo)
            e2e_p01_protect(data, spec.data_id, increment_counter=False)
        return bytes(data)

    @staticmethod
    def _pack(spec: _Spec, name: str, value: Any) -> bytearray:
        clamped: list[float] = []
        for (_f, sig, lo, hi), v in zip(spec.encoding, spec.values_of(value), strict=True):
            raw = float(v)
            if not math.isfinite(raw):
                raise FrameError(f"{name}.{sig}: value {raw} is not finite", "nonfinite")
            clamped.append(lo if raw < lo else hi if raw > hi else raw)
        if spec.packer is not None:
            return spec.packer.pack([*clamped, 0, 0] if spec.data_id is not None else clamped)
        signals = {sig: v for (_f, sig, _lo, _hi), v in zip(spec.encoding, clamped, strict=True)}
        if spec.data_id is not None:
            signals[CRC_SIGNAL] = 0
            signals[COUNTER_SIGNAL] = 0
        return bytearray(spec.message.encode(signals, strict=False, padding=False))

    def encode_strict(self, name: str, value: Any, counter: int = 0) -> bytes:
        """The same payload through cantools' strict encode (for tests and audits)."""
        spec = self._by_name[name]
        signals = spec.message.decode(self.encode(name, value, counter), decode_choices=False)
        data = bytearray(spec.message.encode(signals, strict=True, padding=False))
        if spec.data_id is not None:
            e2e_p01_protect(data, spec.data_id, increment_counter=False)
        return bytes(data)

    def with_raw_maximum(self, name: str, data: bytes, signal: str) -> bytes:
        """``data`` with ``signal`` at its largest raw value and a valid CRC: a well-formed
        frame carrying a value outside the DBC range (fault injection, tests)."""
        spec = self._by_name[name]
        sig = spec.message.get_signal_by_name(signal)
        decoded: Any = spec.message.decode(bytes(data), decode_choices=False, scaling=False)
        raw: dict[str, Any] = dict(decoded)
        raw[signal] = (1 << (sig.length - 1)) - 1 if sig.is_signed else (1 << sig.length) - 1
        out = bytearray(spec.message.encode(raw, scaling=False, strict=False, padding=False))
        return self.protect(name, bytes(out))

    def protect(self, name: str, data: bytes) -> bytes:
        """``data`` with the CRC recomputed as message ``name`` (counter kept): a frame whose
        payload passes E2E whatever else is wrong with it (fault injection, fuzzing)."""
        spec = self._by_name[name]
        out = bytearray(data)
        if spec.data_id is not None and len(out) >= 2:
            e2e_p01_protect(out, spec.data_id, increment_counter=False)
        return bytes(out)

    # -- decode -----------------------------------------------------------------------------------

    def decode(self, frame_id: int, data: bytes | bytearray) -> Received:
        """Typed value of a received payload.

        Raises FrameError (with ``reason`` one of unknown, length, crc, counter, range) for a
        frame that must not be used.
        """
        spec = self._spec_of(frame_id)
        if spec.fast_decode is not None:
            rec = spec.fast_decode(data)
            if rec is not None:
                return rec
        return self._decode_checked(spec, data)

    def check(self, frame_id: int, data: bytes | bytearray) -> int | None:
        """Every check of ``decode`` and no value built: the frame's alive counter (None
        without E2E). Raises FrameError as ``decode`` does. For a reader that counts every
        frame but decodes few (``cacc monitor``)."""
        spec = self._spec_of(frame_id)
        if spec.fast_check is not None:
            counter = spec.fast_check(data)
            if counter is not None:
                return None if counter == compiled.NO_COUNTER else counter
        return self._decode_checked(spec, data).counter

    def _spec_of(self, frame_id: int) -> _Spec:
        spec = self._by_id.get(frame_id)
        if spec is None:
            raise FrameError(f"frame 0x{frame_id:X} is not in the bus contract", "unknown")
        return spec

    def _decode_checked(self, spec: _Spec, data: bytes | bytearray) -> Received:
        """The general path: every check in turn, raising at the first that fails."""
        if len(data) != spec.length:
            raise FrameError(
                f"{spec.name}: {len(data)} bytes, the contract says {spec.length}", "length"
            )
        counter: int | None = None
        if spec.data_id is not None:
            counter = data[1] & 0x0F
            if counter >= self.counter_modulo:
                raise FrameError(f"{spec.name}: invalid alive counter {counter}", "counter")
            if not e2e_p01_check(bytearray(data), spec.data_id):
                raise FrameError(f"{spec.name}: CRC mismatch", "crc")
        if spec.unpacker is not None:
            values = spec.unpacker.unpack(data)
        else:
            decoded: Any = spec.message.decode(bytes(data), decode_choices=False, scaling=True)
            values = [decoded[sig] for _f, sig, *_rest in spec.decoding]
        args: list[Any] = []
        for (_f, sig, is_bool, is_int, lo, hi), raw in zip(spec.decoding, values, strict=True):
            if raw < lo or raw > hi:
                raise FrameError(f"{spec.name}.{sig}: {raw} outside the DBC range", "range")
            args.append(bool(raw) if is_bool else int(raw) if is_int else float(raw))
        return Received(spec.name, spec.kind(*args), counter)
