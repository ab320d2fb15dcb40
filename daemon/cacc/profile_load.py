"""Reading a vehicle profile: every reference checked against its DBCs, one line per problem.

The checks, each a line naming the profile key: an unknown message or signal; a unit that
cannot be converted; an integrity scheme that does not fit its message; a signal claimed
twice; a received message with neither a cycle time nor a timeout; two messages with one
frame ID on a channel; used signals that overlap in a DBC loaded non-strictly.
"""

from __future__ import annotations

import dataclasses
import fnmatch
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import cantools
from cantools.database.can import Database, Message

from . import physical
from .bitfield import BitField
from .config import ChannelBinding, VehicleConfig
from .contract import load_database
from .errors import ConfigError
from .integrity import NONE, IntegritySpec, Misfit, resolve
from .objects import Motion
from .profile import (
    CONTRACT_DBC,
    CONTRACT_INPUTS,
    CONTRACT_OUTPUTS,
    DEFAULT_PROFILE,
    DEFAULT_TIMEOUT_CYCLES,
    SETPOINT_WORDS,
    STATUS_MESSAGES,
    TOP_KEYS,
    AccelMap,
    ChannelSpec,
    Contract,
    DriverMap,
    InputMap,
    ObjectsMap,
    Problems,
    Profile,
    RadarMap,
    SetpointMap,
    SignalRef,
    SlotRefs,
    SlotsMap,
    SpeedMap,
    Used,
    shipped_dir,
)
from .schema import read_yaml
from .target_select import InPath


def find_profile(name: str, relative_to: Path | None = None) -> Path:
    """A profile by path (relative to the vehicle config) or by a shipped profile's name."""
    given = Path(name)
    if given.suffix in (".yaml", ".yml"):
        return given if given.is_absolute() or relative_to is None else relative_to / given
    return shipped_dir("profiles") / f"{name}.yaml"


def load_profile(name: str = DEFAULT_PROFILE, relative_to: Path | None = None) -> Profile:
    path = find_profile(name, relative_to)
    if not path.is_file():
        have = ", ".join(sorted(p.stem for p in shipped_dir("profiles").glob("*.yaml")))
        raise ConfigError(f"{path}: no such vehicle profile (shipped: {have})")
    return parse_profile(read_yaml(path), str(path), path.parent)


def parse_profile(doc: Any, source: str, base: Path) -> Profile:
    p = Problems(source)
    if not isinstance(doc, Mapping):
        raise ConfigError(f"{source}: a vehicle profile must be a mapping of "
                          f"{', '.join(TOP_KEYS)}")
    for key in doc:
        if key not in TOP_KEYS:
            p.add(str(key), doc[key], f"unknown key (known here: {', '.join(TOP_KEYS)})")
    reader = _Reader(p, base, doc)
    profile = reader.read()
    if p.lines or profile is None:
        raise ConfigError(p.lines or [f"{source}: not a usable vehicle profile"])
    return profile


def _db_path(file: str, base: Path) -> Path:
    here = base / file
    return here if here.is_file() else shipped_dir("dbc") / file


class _Reader:
    """One pass over a profile document, collecting problems as it resolves references."""

    def __init__(self, p: Problems, base: Path, doc: Mapping[str, Any]) -> None:
        self.p, self.base, self.doc = p, base, doc
        self.channels: dict[str, ChannelSpec] = {}
        self.claimed: dict[tuple[str, str], list[SignalRef]] = {}
        self.used_in: dict[tuple[str, str], Message] = {}  # received vehicle messages
        self.used_out: dict[tuple[str, str], Message] = {}
        self.contracts: list[Contract] = []
        self.broken = False  # a DBC did not load: references it would hold are not news
        cycles = doc.get("timeout_cycles", DEFAULT_TIMEOUT_CYCLES)
        if not isinstance(cycles, int) or isinstance(cycles, bool) or cycles < 1:
            p.add("timeout_cycles", cycles, "must be a whole number of cycles >= 1")
            cycles = DEFAULT_TIMEOUT_CYCLES
        self.cycles = cycles

    def read(self) -> Profile | None:
        self._channels(self.doc.get("channels"))
        inputs = self._inputs(self.doc.get("inputs"))
        outputs = self.doc.get("outputs")
        if not isinstance(outputs, Mapping):
            self.p.add("outputs", outputs, "must map setpoint, status and v2v")
            outputs = {}
        setpoint = self._setpoint(outputs.get("setpoint"))
        status = self._channel_of("outputs.status", outputs.get("status"))
        v2v_out = self._contract("outputs.v2v", outputs.get("v2v"), CONTRACT_OUTPUTS["v2v"])
        for key in outputs:
            if key not in ("setpoint", "status", "v2v"):
                self.p.add(f"outputs.{key}", outputs[key], "unknown output (known: setpoint, "
                                                           "status, v2v)")
        used = self._used()
        self._claimed_twice()
        self._ids_per_channel(status)
        if setpoint is None or status is None or v2v_out is None or None in inputs.values():
            return None
        return Profile(name=str(self.doc.get("name") or Path(self.p.source).stem),
                       source=self.p.source, channels=self.channels,
                       inputs={k: v for k, v in inputs.items() if v is not None},
                       setpoint=setpoint, status_channel=status, v2v_out=v2v_out, used=used)

    # -- channels and their DBCs --------------------------------------------------------------

    def _channels(self, doc: Any) -> None:
        if not isinstance(doc, Mapping) or not doc:
            self.p.add("channels", doc, "must map each logical channel to its DBC files")
            return
        for name, spec in doc.items():
            spec = spec or {}
            if not isinstance(spec, Mapping):
                self.p.add(f"channels.{name}", spec, "must be a mapping (dbc, strict)")
                continue
            files = spec.get("dbc", [])
            files = [files] if isinstance(files, str) else files
            strict = spec.get("strict", True)
            dbs, paths = [], []
            for i, file in enumerate(files):
                path = _db_path(str(file), self.base)
                db = self._load(f"channels.{name}.dbc[{i}]", path, bool(strict))
                if db is not None:
                    dbs.append(db)
                    paths.append(path)
            self.channels[str(name)] = ChannelSpec(str(name), tuple(paths), tuple(dbs),
                                                   bool(strict))

    def _load(self, key: str, path: Path, strict: bool) -> Database | None:
        if path.name == CONTRACT_DBC and not (self.base / path.name).is_file():
            return load_database()
        try:
            db = cantools.database.load_file(str(path), strict=strict)
        except OSError as err:
            self.p.add(key, str(path), f"cannot read: {err.strerror or err}")
            self.broken = True
            return None
        except Exception as err:  # cantools' parse and strict-check errors
            hint = ("; if the DBC's unused signals overlap, say strict: false on the channel"
                    if strict else "")
            self.p.add(key, str(path), f"does not load: {err}{hint}")
            self.broken = True
            return None
        assert isinstance(db, Database)
        return db

    def _channel_of(self, key: str, doc: Any) -> str | None:
        name = doc.get("channel") if isinstance(doc, Mapping) else None
        if name not in self.channels:
            self.p.add(f"{key}.channel", name, "must name a channel of channels: "
                                               f"({', '.join(self.channels)})")
            return None
        return str(name)

    # -- signal references --------------------------------------------------------------------

    def ref(self, key: str, doc: Any, quantity: str | None, direction: str = "in"
            ) -> SignalRef | None:
        """A signal reference: ``MESSAGE.SIGNAL`` or {signal, unit, equals, above}."""
        spec = {"signal": doc} if isinstance(doc, str) else doc
        if not isinstance(spec, Mapping) or not isinstance(spec.get("signal"), str) \
                or "." not in spec["signal"]:
            self.p.add(key, doc, "must be MESSAGE.SIGNAL or a mapping with signal: "
                                 "MESSAGE.SIGNAL")
            return None
        msg_name, sig_name = spec["signal"].split(".", 1)
        found = [(ch, db.get_message_by_name(msg_name)) for ch, c in self.channels.items()
                 for db in c.dbs if msg_name in {m.name for m in db.messages}]
        if not found and self.broken:
            return None
        if len(found) != 1:
            rule = (f"unknown message {msg_name} (on no channel's DBC)" if not found else
                    f"message {msg_name} is on {len(found)} channels' DBCs")
            self.p.add(key, spec["signal"], rule)
            return None
        channel, message = found[0]
        signal = next((s for s in message.signals if s.name == sig_name), None)
        if signal is None:
            self.p.add(key, spec["signal"], f"{msg_name} has no signal {sig_name}")
            return None
        above = spec.get("above")
        if above is not None and not _number(above):
            self.p.add(f"{key}.above", above, "must be a number (the flag's on level)")
            above = None
        unit = spec.get("unit", signal.unit)
        ref = SignalRef(key, channel, message, signal, str(unit) if unit else None,
                        _equals(self.p, key, spec.get("equals"), signal),
                        float(above) if above is not None else None)
        if signal.is_float:
            self.p.add(key, spec["signal"], "is a floating-point signal: not supported")
        if quantity is not None and not ref.flag:
            why = physical.unit_problem(quantity, ref.unit)
            if why:
                self.p.add(f"{key}.unit" if "unit" in spec else key, spec["signal"], why)
        table = self.used_in if direction == "in" else self.used_out
        table[(channel, msg_name)] = message
        self.claimed.setdefault((channel, ref.name), []).append(ref)
        return ref

    def _contract(self, key: str, doc: Any, want: str) -> Contract | None:
        if not isinstance(doc, Mapping) or doc.get("contract") != want:
            self.p.add(f"{key}.contract", doc.get("contract") if isinstance(doc, Mapping)
                       else doc, f"must be {want} (our contract's frame)")
            return None
        channel = self._channel_of(key, doc)
        if channel is None:
            return None
        c = Contract(channel, want)
        self.contracts.append(c)
        return c

    # -- inputs and outputs -------------------------------------------------------------------

    def _inputs(self, doc: Any) -> dict[str, InputMap | None]:
        if not isinstance(doc, Mapping):
            self.p.add("inputs", doc, f"must map {', '.join(CONTRACT_INPUTS)}")
            return dict.fromkeys(CONTRACT_INPUTS)
        for key in doc:
            if key not in CONTRACT_INPUTS:
                self.p.add(f"inputs.{key}", doc[key],
                           f"unknown input (known: {', '.join(CONTRACT_INPUTS)})")
        out: dict[str, InputMap | None] = {}
        for name, want in CONTRACT_INPUTS.items():
            spec, key = doc.get(name), f"inputs.{name}"
            if name == "v2v" or (isinstance(spec, Mapping) and "contract" in spec):
                out[name] = self._contract(key, spec, want)
            elif not isinstance(spec, Mapping | str):
                self.p.add(key, spec, "is required")
                out[name] = None
            else:
                out[name] = MAPPERS[name](self, key, spec)
        return out

    def _setpoint(self, doc: Any) -> Contract | SetpointMap | None:
        key = "outputs.setpoint"
        if isinstance(doc, Mapping) and "contract" in doc:
            return self._contract(key, doc, CONTRACT_OUTPUTS["setpoint"])
        if not isinstance(doc, Mapping):
            self.p.add(key, doc, "must be contract: ACC_SETPOINT or map accel and set")
            return None
        accel = self.ref(f"{key}.accel", doc.get("accel"), "accel", direction="out")
        if accel is None:
            return None
        by_name = {s.name: s for s in accel.message.signals}
        bits: list[tuple[Any, str | float]] = []
        for sig, what in (doc.get("set") or {}).items():
            where = f"{key}.set.{sig}"
            if sig not in by_name:
                self.p.add(where, what, f"{accel.message.name} has no signal {sig}")
            elif not (what in SETPOINT_WORDS or _number(what)):
                self.p.add(where, what, f"must be a number or one of {', '.join(SETPOINT_WORDS)}")
            else:
                bits.append((by_name[sig], what if isinstance(what, str) else float(what)))
                name = f"{accel.message.name}.{sig}"
                self.claimed.setdefault((accel.channel, name), []).append(
                    SignalRef(where, accel.channel, accel.message, by_name[sig], None))
        return SetpointMap(accel, tuple(bits))

    # -- per message: integrity and timeout ---------------------------------------------------

    def _used(self) -> dict[tuple[str, str], Used]:
        section = self.doc.get("messages") or {}
        if not isinstance(section, Mapping):
            self.p.add("messages", section, "must map message names to integrity and timeout")
            section = {}
        names = {name for _ch, name in (*self.used_in, *self.used_out)}
        for name in section if not self.p.lines else ():  # else: a bad reference's echo
            if not fnmatch.filter(names, str(name)):
                self.p.add(f"messages.{name}", section[name],
                           "is not a message any input or output maps")
        out: dict[tuple[str, str], Used] = {}
        for direction, table in (("in", self.used_in), ("out", self.used_out)):
            for (channel, name), message in table.items():
                spec: Mapping[str, Any] = section.get(name) or next(
                    (v for k, v in section.items() if fnmatch.fnmatchcase(name, str(k))), {}) \
                    or {}
                integrity = self._integrity(f"messages.{name}", message, spec)
                timeout = self._timeout(f"messages.{name}", message, spec) \
                    if direction == "in" else None
                out[(channel, name)] = Used(channel, message, integrity, timeout)
                self._overlaps(f"messages.{name}", message, integrity)
        return out

    def _integrity(self, key: str, message: Message, spec: Mapping[str, Any]) -> Any:
        ids = spec.get("data_id_list")
        try:
            integrity = resolve(message, IntegritySpec(
                scheme=str(spec.get("integrity", "none")), counter=spec.get("counter"),
                checksum=spec.get("checksum"), data_id=spec.get("data_id"),
                data_id_list=tuple(ids) if isinstance(ids, list) else None))
        except Misfit as err:
            self.p.add(f"{key}.integrity", spec.get("integrity", "none"),
                       f"{message.name} {err}")
            return NONE
        for sig in integrity.signals:  # the scheme's own signals are not the mapping's
            for ref in self.claimed.get((self._channel_for(message), f"{message.name}.{sig}"),
                                        []):
                self.p.add(ref.key, ref.name, f"is the {integrity.scheme} scheme's own signal")
        return integrity

    def _timeout(self, key: str, message: Message, spec: Mapping[str, Any]) -> float | None:
        given = spec.get("timeout")
        if given is not None:
            if not _number(given) or given <= 0:
                self.p.add(f"{key}.timeout", given, "must be a duration in s, > 0")
                return None
            return float(given)
        if message.cycle_time:
            return self.cycles * message.cycle_time / 1000.0
        self.p.add(f"{key}.timeout", None, f"{message.name} has no GenMsgCycleTime in its DBC: "
                                           "give its timeout in s")
        return None

    def _channel_for(self, message: Message) -> str:
        return next(ch for (ch, name) in (*self.used_in, *self.used_out)
                    if name == message.name)

    # -- the checks across references ---------------------------------------------------------

    def _claimed_twice(self) -> None:
        for refs in self.claimed.values():
            if len(refs) < 2:
                continue
            # one value-table signal may serve several flags on disjoint values (a button
            # signal: SET, RESUME, CANCEL); anything else is claimed twice
            sets = [r.equals for r in refs if r.equals is not None]
            if len(sets) == len(refs) and sum(map(len, sets)) == len(frozenset().union(*sets)):
                continue
            for r in refs[1:]:
                self.p.add(r.key, r.name, f"is claimed twice (also by {refs[0].key})")

    def _overlaps(self, key: str, message: Message, integrity: Any) -> None:
        names = {name.split(".", 1)[1] for (ch, name) in self.claimed
                 if name.split(".", 1)[0] == message.name} | set(integrity.signals)
        taken: dict[tuple[int, int], str] = {}
        for sig in message.signals:
            if sig.name not in names:
                continue
            for bit in _bits(sig, message.length):
                if bit in taken and taken[bit] != sig.name:
                    self.p.add(key, message.name, f"the signals {taken[bit]} and {sig.name} "
                                                  "overlap in the DBC")
                    return
                taken[bit] = sig.name

    def _ids_per_channel(self, status: str | None) -> None:
        contract = load_database()
        on: dict[str, dict[int, set[str]]] = {}
        for (channel, name), message in (*self.used_in.items(), *self.used_out.items()):
            on.setdefault(channel, {}).setdefault(message.frame_id, set()).add(name)
        ours = [(c.channel, c.message) for c in self.contracts]
        ours += [(status, m) for m in STATUS_MESSAGES] if status is not None else []
        for channel, name in ours:
            fid = contract.get_message_by_name(name).frame_id
            on.setdefault(channel, {}).setdefault(fid, set()).add(name)
        for channel, ids in on.items():
            for fid, names in ids.items():
                if len(names) > 1:
                    self.p.add(f"channels.{channel}", ", ".join(sorted(names)),
                               f"share frame ID 0x{fid:X} on one channel")


def _bits(sig: Any, length: int) -> set[tuple[int, int]]:
    """The (byte, bit) cells a signal occupies, in either byte order."""
    field = BitField.of(sig, length)
    if field.order == "little":
        return {((field.shift + i) // 8, (field.shift + i) % 8) for i in range(sig.length)}
    return {(length - 1 - (field.shift + i) // 8, (field.shift + i) % 8)
            for i in range(sig.length)}


def _number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _equals(p: Problems, key: str, doc: Any, signal: Any) -> frozenset[int] | None:
    """Raw values that turn a flag on, given as numbers or the DBC's value-table names."""
    if doc is None:
        return None
    table = {str(v): int(k) for k, v in (signal.choices or {}).items()}
    out: set[int] = set()
    for item in doc if isinstance(doc, list) else [doc]:
        if isinstance(item, int) and not isinstance(item, bool):
            out.add(item)
        elif str(item) in table:
            out.add(table[str(item)])
        else:
            p.add(f"{key}.equals", item, f"is neither a number nor a name of {signal.name}'s "
                                         f"value table ({', '.join(table) or 'none'})")
    return frozenset(out)


# -- the inputs a profile may map signal by signal -------------------------------------------------

def _radar(r: _Reader, key: str, doc: Any) -> RadarMap | ObjectsMap | SlotsMap | None:
    if isinstance(doc, Mapping) and "objects" in doc:
        return _objects(r, key, doc)
    if isinstance(doc, Mapping) and "slots" in doc:
        return _slots(r, key, doc)
    spacing = r.ref(f"{key}.spacing", doc.get("spacing"), "distance")
    if ("rel_speed" in doc) == ("target_speed" in doc):
        r.p.add(f"{key}.rel_speed", None, "give rel_speed (the target's speed less ours) or "
                                          "target_speed (its own), one of them")
        return None
    which = "rel_speed" if "rel_speed" in doc else "target_speed"
    speed = r.ref(f"{key}.{which}", doc[which], "speed")
    valid = r.ref(f"{key}.valid", doc["valid"], None) if "valid" in doc else None
    target_id = r.ref(f"{key}.target_id", doc["target_id"], None) if "target_id" in doc \
        else None
    if spacing is None or speed is None or ("target_id" in doc and target_id is None):
        return None
    return RadarMap(spacing, speed, valid, which == "target_speed", target_id)


OBJECT_KEYS = ("count", "cycle", "id", "long_dist", "lat_dist", "rel_speed", "lat_speed",
               "motion")
# what each object signal measures, either layout (its unit is checked against it)
OBJECT_QUANTITIES = {"long_dist": "distance", "lat_dist": "distance", "rel_speed": "speed",
                     "lat_speed": "speed"}


def _only_beside(r: _Reader, key: str, doc: Mapping[str, Any], layout: str) -> None:
    """A problem for each key beside a radar's layout key (objects: or slots:) and in_path:."""
    for extra in doc:
        if extra not in (layout, "in_path"):
            r.p.add(f"{key}.{extra}", doc[extra], f"unknown key beside {layout}: (known: "
                                                  f"{layout}, in_path)")


def _objects(r: _Reader, key: str, doc: Mapping[str, Any]) -> ObjectsMap | None:
    """An object radar's list layout: the header's and the object frame's signals, how the
    motion signal's values read, and the in-path window."""
    _only_beside(r, key, doc, "objects")
    spec = doc["objects"]
    if not isinstance(spec, Mapping):
        r.p.add(f"{key}.objects", spec, f"must map {', '.join(OBJECT_KEYS)}")
        return None
    refs: dict[str, SignalRef | None] = {}
    for name in OBJECT_KEYS:
        optional = name in ("lat_speed", "motion")
        if name not in spec and optional:
            refs[name] = None
            continue
        item = spec.get(name)
        sig = {k: v for k, v in item.items() if k not in MOTIONS} \
            if name == "motion" and isinstance(item, Mapping) else item
        refs[name] = r.ref(f"{key}.objects.{name}", sig, OBJECT_QUANTITIES.get(name))
        if refs[name] is None:
            return None
    for name in spec:
        if name not in OBJECT_KEYS:
            r.p.add(f"{key}.objects.{name}", spec[name], f"unknown key (known here: "
                                                         f"{', '.join(OBJECT_KEYS)})")
    frames = {(ref.channel, ref.message.name) for n, ref in refs.items()
              if ref is not None and n not in ("count", "cycle")}
    heads = {(ref.channel, ref.message.name) for n, ref in refs.items()
             if ref is not None and n in ("count", "cycle")}
    if len(frames) != 1 or len(heads) != 1 or frames == heads:
        r.p.add(f"{key}.objects", None, "count and cycle must be signals of one header "
                                        "message, the others of one object message")
        return None
    motion = refs["motion"]
    motions = _motions(r, f"{key}.objects.motion", spec.get("motion"), motion)
    in_path = _in_path(r, f"{key}.in_path", doc.get("in_path") or {})
    assert refs["count"] and refs["cycle"] and refs["id"] and refs["long_dist"] \
        and refs["lat_dist"] and refs["rel_speed"]
    return ObjectsMap(refs["count"], refs["cycle"], refs["id"], refs["long_dist"],
                      refs["lat_dist"], refs["rel_speed"], refs["lat_speed"], motion,
                      motions, in_path)


SLOT_KEYS = ("messages", "valid", "new_track", "long_dist", "lat_dist", "rel_speed",
             "lat_speed", "motion")


def _slots(r: _Reader, key: str, doc: Mapping[str, Any]) -> SlotsMap | None:
    """An object radar's slot layout: its slot messages, in slot order, and the signal each
    of them has for each quantity (the same names in every slot's message)."""
    _only_beside(r, key, doc, "slots")
    spec = doc["slots"]
    if not isinstance(spec, Mapping) or not isinstance(spec.get("messages"), list) \
            or not spec["messages"]:
        r.p.add(f"{key}.slots", spec, "must list messages: (one per slot, in slot order) and "
                                      f"map {', '.join(SLOT_KEYS[1:])} to their signals")
        return None
    for name in spec:
        if name not in SLOT_KEYS:
            r.p.add(f"{key}.slots.{name}", spec[name], f"unknown key (known here: "
                                                       f"{', '.join(SLOT_KEYS)})")
    motion_doc = spec.get("motion")
    motion_sig = motion_doc.get("signal") if isinstance(motion_doc, Mapping) else motion_doc
    slots: list[SlotRefs] = []
    for k, message in enumerate(spec["messages"]):
        refs: dict[str, SignalRef | None] = {}
        for name in SLOT_KEYS[1:]:
            sig = motion_sig if name == "motion" else spec.get(name)
            if sig is None and name in ("lat_speed", "motion"):
                refs[name] = None
                continue
            refs[name] = r.ref(f"{key}.slots.{name}", f"{message}.{sig}" if sig else None,
                               OBJECT_QUANTITIES.get(name))
            if refs[name] is None:
                return None
        assert refs["valid"] and refs["new_track"] and refs["long_dist"] and refs["lat_dist"] \
            and refs["rel_speed"]
        if k and refs["valid"].channel != slots[0].valid.channel:
            r.p.add(f"{key}.slots.messages[{k}]", message, "is on another channel than slot 0")
        slots.append(SlotRefs(refs["valid"], refs["new_track"], refs["long_dist"],
                              refs["lat_dist"], refs["rel_speed"], refs["lat_speed"],
                              refs["motion"]))
    motions = _motions(r, f"{key}.slots.motion", motion_doc, slots[0].motion)
    return SlotsMap(tuple(slots), motions, _in_path(r, f"{key}.in_path", doc.get("in_path") or {}))


MOTIONS = {m.value: m for m in Motion if m is not Motion.UNKNOWN}


def _motions(r: _Reader, key: str, doc: Any, ref: SignalRef | None
             ) -> tuple[tuple[int, Motion], ...]:
    """The motion signal's raw values of each Motion, by number or value-table name;
    values not listed read as unknown."""
    if ref is None or not isinstance(doc, Mapping):
        if ref is not None:
            r.p.add(key, doc, f"must map signal and the raw values of {', '.join(MOTIONS)}")
        return ()
    out: dict[int, Motion] = {}
    for name, motion in MOTIONS.items():
        for raw in sorted(_equals(r.p, f"{key}.{name}", doc.get(name), ref.signal) or ()):
            if raw in out:
                r.p.add(f"{key}.{name}", raw, f"is also {out[raw].value}")
            out[raw] = motion
    return tuple(sorted(out.items()))


def _in_path(r: _Reader, key: str, doc: Any) -> InPath:
    """The in-path window's settings, each a number, defaulting to InPath's."""
    if not isinstance(doc, Mapping):
        r.p.add(key, doc, "must map the in-path window's settings")
        return InPath()
    known = {f.name: f for f in dataclasses.fields(InPath)}
    values: dict[str, Any] = {}
    for name, v in doc.items():
        if name not in known:
            r.p.add(f"{key}.{name}", v, f"unknown key (known here: {', '.join(known)})")
        elif not _number(v) or (name == "confirm" and not isinstance(v, int)) or (
                name in ("half_width", "hysteresis", "confirm", "coast") and v < 0):
            r.p.add(f"{key}.{name}", v, "must be a number (confirm, coast: whole cycles), "
                                        "not negative for a width or a count")
        else:
            values[name] = v
    return InPath(**values)


def _speed(r: _Reader, key: str, doc: Any) -> SpeedMap | None:
    unit = doc.get("unit") if isinstance(doc, Mapping) else None
    quantity: str | None = "speed"
    if unit is not None:  # one unit for every wheel: checked once, here
        why = physical.unit_problem("speed", str(unit))
        if why:
            r.p.add(f"{key}.unit", unit, why)
            return None
        quantity = None
    items = doc.get("mean_of") if isinstance(doc, Mapping) and "mean_of" in doc else [doc]
    refs = []
    for i, item in enumerate(items if isinstance(items, list) else [items]):
        spec = {"signal": item} if isinstance(item, str) else dict(item or {})
        if isinstance(doc, Mapping) and "signal" in doc and "mean_of" not in doc:
            spec = dict(doc)
        if unit is not None:
            spec.setdefault("unit", unit)
        where = f"{key}.mean_of[{i}]" if isinstance(doc, Mapping) and "mean_of" in doc else key
        refs.append(r.ref(where, spec, quantity))
    good = tuple(x for x in refs if x is not None)
    return SpeedMap(good) if good and len(good) == len(refs) else None


def _accel(r: _Reader, key: str, doc: Any) -> AccelMap | None:
    positive = doc.get("positive", "forward") if isinstance(doc, Mapping) else "forward"
    if positive not in ("forward", "backward"):
        r.p.add(f"{key}.positive", positive, "must be forward or backward")
    spec = {k: v for k, v in doc.items() if k not in ("positive", "yaw_rate")} \
        if isinstance(doc, Mapping) else doc
    ref = r.ref(key, spec, "accel")
    yaw = doc.get("yaw_rate") if isinstance(doc, Mapping) else None
    yaw_rate = r.ref(f"{key}.yaw_rate", yaw, "yaw_rate") if yaw is not None else None
    if ref is None or (yaw is not None and yaw_rate is None):
        return None
    return AccelMap(ref, -1.0 if positive == "backward" else 1.0, yaw_rate)


def _driver(r: _Reader, key: str, doc: Any) -> DriverMap | None:
    if not isinstance(doc, Mapping):
        r.p.add(key, doc, "must map engage, cancel, brake and gas")
        return None
    engage = r.ref(f"{key}.engage", doc.get("engage"), None)
    cancel = r.ref(f"{key}.cancel", doc.get("cancel"), None)
    brake = r.ref(f"{key}.brake", doc.get("brake"), None)
    gas = r.ref(f"{key}.gas", doc["gas"], "percent") if doc.get("gas") else None
    return DriverMap(engage, cancel, brake, gas) if engage and cancel and brake else None


MAPPERS: dict[str, Any] = {"radar": _radar, "speed": _speed, "accel": _accel,
                           "driver": _driver}


def vehicle_profile(cfg: VehicleConfig) -> tuple[Profile, dict[str, ChannelBinding]]:
    """The vehicle config's profile and each of its logical channels' bus; one ConfigError
    with a line per unbound or unknown channel. Without channels: the default profile's one
    channel is the config's bus: section."""
    profile = load_profile(cfg.profile or DEFAULT_PROFILE, Path(cfg.source).parent)
    bound = dict(cfg.channels)
    if not bound and len(profile.channels) == 1:
        only = next(iter(profile.channels))
        bound[only] = ChannelBinding(cfg.interface, cfg.channel)
    problems = [f"{cfg.source}: channels.{name}: (missing): profile {profile.name}'s channel "
                f"{name} is not bound to an interface (channels: {{{name}: {{channel: ...}}}})"
                for name in profile.channels if name not in bound]
    problems += [f"{cfg.source}: channels.{name}: {bound[name].channel!r}: profile "
                 f"{profile.name} has no channel {name} (its channels: "
                 f"{', '.join(profile.channels)})" for name in bound
                 if name not in profile.channels]
    if problems:
        raise ConfigError(problems)
    return profile, {name: bound[name] for name in profile.channels}
