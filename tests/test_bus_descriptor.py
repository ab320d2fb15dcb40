"""``cacc.busfd.descriptor``: a bus's file descriptor when it has a usable one, else None,
for the daemon's select."""

from __future__ import annotations

import uuid

import can
import pytest

from cacc.busfd import descriptor


class Answers:
    def __init__(self, fd: object) -> None:
        self.fd = fd

    def fileno(self) -> object:
        if isinstance(self.fd, BaseException):
            raise self.fd
        return self.fd


@pytest.mark.parametrize(("answer", "expected"), [
    (7, 7), (0, 0), (-1, None), (NotImplementedError(), None), (OSError("closed"), None),
    ("3", None),
], ids=["a descriptor", "descriptor 0", "-1", "not implemented", "closed", "not an int"])
def test_descriptor(answer: object, expected: int | None) -> None:
    assert descriptor(Answers(answer)) == expected  # type: ignore[arg-type]


def test_pythons_can_virtual_bus_has_none() -> None:
    bus = can.Bus(interface="virtual", channel=f"fd-{uuid.uuid4().hex}")
    try:
        assert descriptor(bus) is None
    finally:
        bus.shutdown()
