"""Structured log lines: what ``event`` writes, ``parse`` reads back."""

from __future__ import annotations

import io
import logging

from caccd import logs


def test_round_trip():
    stream = io.StringIO()
    logger = logs.setup("INFO")
    logger.handlers[0].stream = stream  # type: ignore[attr-defined]
    logs.event(logging.WARNING, "mode", tick=12, previous="CACC", mode="SAFE_STOP",
               reason="radar timeout (62 ms)", late_ms=0.123456)
    fields = logs.parse(stream.getvalue().strip())
    assert fields == {"level": "WARNING", "event": "mode", "tick": "12", "previous": "CACC",
                      "mode": "SAFE_STOP", "reason": "radar timeout (62 ms)",
                      "late_ms": "0.1235"}


def test_unbalanced_quote_still_parses():
    assert logs.parse('event=x reason="oops t=3')["t"] == "3"
