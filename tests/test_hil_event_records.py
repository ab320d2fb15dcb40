"""The HIL's and the relay's lines that the bench reads are typed records
(``cacc_hil.hil_records``, ``cacc_hil.bus.relay.ChannelSummary``): what the producer prints
reads back as the record, and a renamed field fails the consumers (the clock map, the
report's forensics, the bench's channel summary) in one line instead of reading as absent."""

from __future__ import annotations

import pytest

from cacc.errors import RecordError
from cacc_hil.bus import relay
from cacc_hil.hil_records import Complete, Progress, Stall, Started, event_line, read_event
from cacc_hil.platform.clockmap import ClockMap, first_started_mono
from caccd.events import Realtime
from caccd.logs import line, read_record, record_fields

EXAMPLES = [Started(1766530000.125, 812.5), Progress(3, 40.0, 1766530003.25),
            Stall(4.125, 17.5, 1, 0.5), Complete(40.0),
            Realtime("lock_memory", "granted", {"major_faults": "0"})]


@pytest.mark.parametrize("ev", EXAMPLES, ids=lambda e: type(e).__name__)
def test_an_event_reads_back_as_the_record_it_was_printed_from(ev):
    assert read_event(event_line(ev)) == ev


def test_lines_for_people_are_not_events():
    assert read_event('event=waiting vehicles=4 slot=0.01') is None


def test_the_clock_map_reads_the_started_and_progress_records():
    lines = [event_line(e) for e in EXAMPLES]
    cm = ClockMap.of(lines, 1.0)
    assert cm is not None and cm.t0 == 1766530000.125 and cm.to_wall(3.0) == 1766530003.25
    assert first_started_mono(lines) == 812.5


@pytest.mark.parametrize(("consumer", "said"), [
    (lambda lines: ClockMap.of(lines, 1.0), "event=started: fields missing wall; unknown wal"),
    (first_started_mono, "event=started: fields missing wall; unknown wal"),
])
def test_a_renamed_field_fails_the_consumers_in_one_line(consumer, said):
    lines = [event_line(e).replace(" wall=", " wal=") for e in EXAMPLES]
    with pytest.raises(RecordError, match=said) as err:
        consumer(lines)
    assert "\n" not in str(err.value)


def test_the_relay_summary_is_a_record_too():
    row = relay.ChannelSummary("vcan1", 50, 2)
    text = line(event=row.EVENT, **record_fields(row))
    assert read_record(text, relay.LINES, "relay") == row
    with pytest.raises(RecordError, match="missing dropped; unknown lost"):
        read_record(text.replace("dropped=", "lost="), relay.LINES, "relay")
