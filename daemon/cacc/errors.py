"""Every error this project raises on purpose.

A user sees ``str(err)``: one line saying what went wrong, where, and what to do.
"""

from __future__ import annotations


class CaccError(Exception):
    """Base of every error raised by this project."""


class ConfigError(CaccError, ValueError):
    """A configuration or scenario file is missing, unreadable or invalid.

    ``problems`` holds one line per problem (file, key, value, rule).
    """

    def __init__(self, problems: list[str] | str) -> None:
        self.problems = [problems] if isinstance(problems, str) else list(problems)
        super().__init__("\n".join(self.problems))


class ContractError(CaccError):
    """The DBC file is missing or does not define what the code needs."""


class FrameError(CaccError, ValueError):
    """A received frame cannot be used: wrong length, bad CRC, out-of-range value."""

    def __init__(self, message: str, reason: str) -> None:
        self.reason = reason
        super().__init__(message)


class StabilityError(CaccError):
    """A configuration is not vehicle- or string-stable."""


class BusError(CaccError):
    """The CAN bus cannot be opened or used."""


class ScenarioError(CaccError):
    """A scenario cannot be run (for example a missing leader profile file)."""


class BenchError(CaccError):
    """The HIL bench could not run a scenario to its end."""


class RecordError(CaccError, ValueError):
    """A record another process wrote (a log line, hil.json, a report) is not the one this
    reader knows: another schema or version, a missing or an unknown field."""


class MissingExtra(CaccError):
    """An optional part needs a package that is not installed: names it and its extra."""
