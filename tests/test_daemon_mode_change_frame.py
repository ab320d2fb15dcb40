"""The daemon puts each mode change and its reason code on the bus (CACC_MODE_CHANGE): at
once, before the status frame that shows the new mode, then again every 100 ms until the
next change, each change counted; the code's number is the DBC's value table's."""

from __future__ import annotations

from cacc.modes import Code, Mode

from .harness import Harness


def changes(h: Harness) -> list[tuple[Mode, Mode, Code | None, int]]:
    return [(Mode(r.value.mode), Mode(r.value.old_mode), h.codec.code_of(r.value.code),
             r.value.change_count) for r in h.sent("CACC_MODE_CHANGE")]


def test_each_change_at_once_then_repeated_until_the_next(h):
    h.step(1, sensors=False)
    assert changes(h) == []  # no change yet: nothing to say
    h.step()  # the inputs arrive: STANDBY
    standby = (Mode.STANDBY, Mode.OFF, h.outputs[-1].reason.code, 0)
    assert changes(h) == [standby]
    out = h.engage()
    assert out.mode is Mode.CACC
    sent = changes(h)
    engaged = (Mode.CACC, Mode.STANDBY, Code.DRIVER_ENGAGE, 1)
    assert sent[-1] == engaged and set(sent[:-1]) == {standby}
    h.step(35)
    repeats = changes(h)[len(sent):]
    assert repeats == [engaged] * len(repeats) and 3 <= len(repeats) <= 4  # every 10 ticks


def test_the_change_comes_before_the_status_showing_it(h):
    h.step(2)
    h.sent("CACC_STATUS")  # read what the bus holds, in order
    names = [h.codec.name_of(m.arbitration_id) for m in h._seen]
    first_standby = next(i for i, m in enumerate(h._seen)
                         if names[i] == "CACC_STATUS"
                         and h.codec.decode(m.arbitration_id, m.data).value.mode
                         == int(Mode.STANDBY))
    assert names[first_standby - 1] == "CACC_MODE_CHANGE"


def test_every_code_has_a_number_and_back():
    from cacc.contract import Codec

    codec = Codec()
    numbers = {codec.code_number(c) for c in Code}
    assert len(numbers) == len(Code)
    assert all(codec.code_of(codec.code_number(c)) is c for c in Code)
    assert codec.code_of(250) is None
