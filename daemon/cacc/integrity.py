"""How one message proves it is fresh and whole: its counter and checksum, by scheme.

Schemes, chosen per message in a vehicle profile:

* ``none``: neither (many wheel-speed and pedal frames);
* ``counter``: an alive counter only, cycling over its whole width;
* ``e2e-p1``, ``e2e-p2``, ``e2e-p5``: AUTOSAR E2E profiles 1, 2 and 5, computed by
  ``autosar-e2e``, with the header where each profile puts it;
* any other name: a car maker's checksum, registered by a package under the entry point
  group ``cacc.checksums``. The entry point names an object with ``width`` (the checksum's
  bits) and ``compute(frame_id, data) -> int``, where ``data`` is the payload with the
  checksum's own bits zero; its counter, if the message has one, is the message's own.

``resolve`` fits a scheme to a message's layout from the DBC and says, one line each, why it
does not fit. Pure: no I/O beyond the entry points' import at resolve time.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from importlib import metadata
from typing import Any, Protocol

from cantools.database.can import Message, Signal
from e2e.p01 import e2e_p01_check, e2e_p01_protect
from e2e.p02 import e2e_p02_check, e2e_p02_protect
from e2e.p05 import e2e_p05_check, e2e_p05_protect

from .bitfield import BitField, byte_wise

ENTRY_POINT_GROUP = "cacc.checksums"
BUILT_IN = ("none", "counter", "e2e-p1", "e2e-p2", "e2e-p5")
# the names car makers' DBCs give these signals (opendbc: COUNTER and CHECKSUM)
COUNTER_NAMES = ("COUNTER", "ALIVE_COUNTER", "ALIVECOUNTER", "ROLLING_COUNTER", "CNT", "CTR")
CHECKSUM_NAMES = ("CHECKSUM", "CRC", "CHKSUM", "CRC8", "CHECKSUM8")
E2E_ATTRIBUTE = "E2EDataID"  # the DBC attribute that may carry a message's data ID


class Checksum(Protocol):
    """What a ``cacc.checksums`` plug-in provides."""

    width: int

    def compute(self, frame_id: int, data: bytes) -> int: ...


@dataclass(frozen=True)
class IntegritySpec:
    """A profile's words about one message's integrity (signals by name, None: the usual)."""

    scheme: str = "none"
    counter: str | None = None
    checksum: str | None = None
    data_id: int | None = None
    data_id_list: tuple[int, ...] | None = None  # E2E profile 2: 16 data IDs


@dataclass(frozen=True)
class Integrity:
    scheme: str
    counter: BitField | None
    modulo: int  # the counter's cycle (1 without a counter)
    checksum: BitField | None
    signals: tuple[str, ...]  # the counter's and checksum's signal names
    fill: Callable[[bytearray, int], None] | None  # (payload, frame ID): writes the checksum
    verify: Callable[[bytes, int], bool] | None
    # a plug-in's fill over a payload whose checksum bits are still zero (fresh from a
    # packer that leaves every unmapped bit 0): no copy to clear them first
    fill_zeroed: Callable[[bytearray, int], None] | None = None

    def protect(self, data: bytearray, counter: int, frame_id: int,
                zeroed: bool = False) -> None:
        """Write the counter (modulo its cycle), then the checksum over the rest;
        ``zeroed``: the checksum's bits are 0 already."""
        if self.counter is not None:
            self.counter.put(data, counter % self.modulo)
        if zeroed and self.fill_zeroed is not None:
            self.fill_zeroed(data, frame_id)
        elif self.fill is not None:
            self.fill(data, frame_id)

    def check(self, data: bytes | bytearray, frame_id: int) -> tuple[str | None, int | None]:
        """(why the frame must not be used or None, its counter or None)."""
        counter = self.counter.get(data) if self.counter is not None else None
        if counter is not None and counter >= self.modulo:
            return "counter", counter
        if self.verify is not None and not self.verify(bytes(data), frame_id):
            return "crc", counter
        return None, counter


NONE = Integrity("none", None, 1, None, (), None, None)


class Misfit(Exception):
    """The scheme does not fit the message: ``str`` is the one line saying why."""


def _named(message: Message, given: str | None, usual: tuple[str, ...], what: str,
           required: bool) -> Signal | None:
    by_name = {s.name: s for s in message.signals}
    if given is not None:
        if given not in by_name:
            raise Misfit(f"has no {what} signal {given!r}")
        return by_name[given]
    for s in message.signals:
        if s.name.upper() in usual:
            return s
    if required:
        raise Misfit(f"has no {what} signal (name it with {what}: SIGNAL)")
    return None


def _at(sig: Signal, start: int, width: int, what: str, scheme: str) -> None:
    if (sig.byte_order, sig.start, sig.length) != ("little_endian", start, width):
        raise Misfit(f"{scheme} needs its {what} at {start}|{width} little-endian, the DBC has "
                     f"{sig.name} at {sig.start}|{sig.length}")


def _data_id(message: Message, spec: IntegritySpec) -> int:
    if spec.data_id is not None:
        return spec.data_id
    attr = message.dbc.attributes.get(E2E_ATTRIBUTE) if message.dbc else None
    if attr is None:
        raise Misfit(f"{spec.scheme} needs a data_id (in the profile or the DBC's "
                     f"{E2E_ATTRIBUTE})")
    return int(attr.value)


def _header(message: Message, spec: IntegritySpec) -> tuple[Signal, Signal]:
    """An E2E profile's CRC and counter signals, both required."""
    crc = _named(message, spec.checksum, CHECKSUM_NAMES, "checksum", True)
    ctr = _named(message, spec.counter, COUNTER_NAMES, "counter", True)
    assert crc is not None and ctr is not None
    return crc, ctr


def _e2e_p1(message: Message, spec: IntegritySpec) -> Integrity:
    crc, ctr = _header(message, spec)
    offset = crc.start // 8
    _at(crc, offset * 8, 8, "CRC", spec.scheme)
    _at(ctr, offset * 8 + 8, 4, "counter", spec.scheme)
    data_id = _data_id(message, spec)
    return Integrity(
        spec.scheme, BitField.of(ctr, message.length), 15, BitField.of(crc, message.length),
        (crc.name, ctr.name),  # profile 1's counter value 15 means "invalid": it cycles 0..14
        lambda d, _fid: e2e_p01_protect(d, data_id, offset=offset, increment_counter=False),
        lambda d, _fid: bool(e2e_p01_check(bytearray(d), data_id, offset=offset)))


def _e2e_p2(message: Message, spec: IntegritySpec) -> Integrity:
    crc, ctr = _header(message, spec)
    _at(crc, 0, 8, "CRC", spec.scheme)
    _at(ctr, 8, 4, "counter", spec.scheme)
    ids = spec.data_id_list
    if ids is None or len(ids) != 16 or not all(0 <= i <= 255 for i in ids):
        raise Misfit("e2e-p2 needs data_id_list: 16 byte values, one per counter value")
    id_list = bytes(ids)
    return Integrity(
        spec.scheme, BitField.of(ctr, message.length), 16, BitField.of(crc, message.length),
        (crc.name, ctr.name),
        lambda d, _fid: e2e_p02_protect(d, id_list, increment_counter=False),
        lambda d, _fid: bool(e2e_p02_check(d, id_list, length=0)))


def _e2e_p5(message: Message, spec: IntegritySpec) -> Integrity:
    crc, ctr = _header(message, spec)
    offset = crc.start // 8
    _at(crc, offset * 8, 16, "CRC", spec.scheme)
    _at(ctr, offset * 8 + 16, 8, "counter", spec.scheme)
    if message.length < 3:
        raise Misfit(f"e2e-p5 needs at least 3 bytes, the DBC gives {message.length}")
    data_id = _data_id(message, spec)
    return Integrity(
        spec.scheme, BitField.of(ctr, message.length), 256, BitField.of(crc, message.length),
        (crc.name, ctr.name),
        lambda d, _fid: e2e_p05_protect(d, data_id, offset=offset, increment_counter=False),
        lambda d, _fid: bool(e2e_p05_check(d, data_id, offset=offset)))


def _counter_only(message: Message, spec: IntegritySpec) -> Integrity:
    ctr = _named(message, spec.counter, COUNTER_NAMES, "counter", True)
    assert ctr is not None
    if ctr.is_signed or ctr.length < 2:
        raise Misfit(f"counter {ctr.name} must be unsigned and at least 2 bits wide")
    return Integrity(spec.scheme, BitField.of(ctr, message.length), 1 << ctr.length, None,
                     (ctr.name,), None, None)


def _plug_in(message: Message, spec: IntegritySpec) -> Integrity:
    algorithm = load_checksum(spec.scheme)
    crc = _named(message, spec.checksum, CHECKSUM_NAMES, "checksum", True)
    ctr = _named(message, spec.counter, COUNTER_NAMES, "counter", False)
    assert crc is not None
    if crc.length != algorithm.width or crc.is_signed:
        raise Misfit(f"checksum {spec.scheme} is {algorithm.width} bits unsigned, the DBC's "
                     f"{crc.name} is {crc.length} bits")
    field = BitField.of(crc, message.length)
    get, put, cleared = byte_wise(field)
    compute, mask = algorithm.compute, field.mask

    def fill(data: bytearray, frame_id: int) -> None:
        put(data, compute(frame_id, cleared(data)))

    def fill_zeroed(data: bytearray, frame_id: int) -> None:
        put(data, compute(frame_id, bytes(data)))

    def verify(data: bytes, frame_id: int) -> bool:
        return get(data) == compute(frame_id, cleared(data)) & mask

    counter = BitField.of(ctr, message.length) if ctr is not None else None
    return Integrity(spec.scheme, counter, 1 << ctr.length if ctr is not None else 1, field,
                     tuple(s.name for s in (crc, ctr) if s is not None), fill, verify,
                     fill_zeroed)


SCHEMES: dict[str, Callable[[Message, IntegritySpec], Integrity]] = {
    "counter": _counter_only, "e2e-p1": _e2e_p1, "e2e-p2": _e2e_p2, "e2e-p5": _e2e_p5}


def resolve(message: Message, spec: IntegritySpec) -> Integrity:
    """``spec`` fitted to ``message``; raises Misfit with the one line saying why not."""
    if spec.scheme == "none":
        return NONE
    return SCHEMES.get(spec.scheme, _plug_in)(message, spec)


@cache
def installed_checksums() -> dict[str, metadata.EntryPoint]:
    return {ep.name: ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)}


def load_checksum(name: str) -> Checksum:
    """The ``cacc.checksums`` plug-in ``name``, loaded; Misfit naming what is installed."""
    ep = installed_checksums().get(name)
    if ep is None:
        have = ", ".join(sorted(installed_checksums())) or "none installed"
        raise Misfit(f"unknown integrity scheme {name!r} (built in: {', '.join(BUILT_IN)}; "
                     f"{ENTRY_POINT_GROUP} plug-ins: {have})")
    try:
        algorithm: Any = ep.load()
    except Exception as err:  # a plug-in's import error is its own; say whose it is
        raise Misfit(f"checksum plug-in {name!r} ({ep.value}) does not load: {err}") from err
    width = getattr(algorithm, "width", None)
    if not isinstance(width, int) or not callable(getattr(algorithm, "compute", None)):
        raise Misfit(f"checksum plug-in {name!r} ({ep.value}) has no integer width and "
                     "compute(frame_id, data)")
    return algorithm
