"""``cacc``: check configs, analyse stability, simulate, replay logs, run the HIL bench."""

from __future__ import annotations

import argparse
import sys
import traceback
from collections.abc import Callable, Sequence
from importlib.metadata import EntryPoint, entry_points

from .. import __version__
from ..errors import CaccError, ConfigError
from ..extras import missing_extra

# Every subcommand is an entry point of this group (pyproject.toml), the core's own and
# those of the layers above it (the daemon's replay, the bench's hil and bench): the core
# names none of them, and one whose module cannot load leaves the others working.
COMMANDS = "cacc.commands"
ORDER = ("check-config", "units", "deploy", "analyze", "tune", "simulate", "identify",
         "replay", "monitor", "hil", "bench")


def commands() -> list[EntryPoint]:
    eps = list(entry_points(group=COMMANDS))
    return sorted(eps, key=lambda e: (ORDER.index(e.name) if e.name in ORDER else len(ORDER),
                                      e.name))


def _unavailable(err: CaccError) -> Callable[[argparse.Namespace], int]:
    def run(_args: argparse.Namespace) -> int:
        raise err

    return run


def _load_subparser(ep: EntryPoint, sub: argparse._SubParsersAction) -> None:
    try:
        module = ep.load()
    except ModuleNotFoundError as err:
        # listed still, so that using it says what to install instead of "invalid choice"
        missing = missing_extra(f"cacc {ep.name}", err)
        # no option prefix: whatever follows is taken as is, and the command says why not
        p = sub.add_parser(ep.name, help=f"(unavailable: {missing})", add_help=False,
                           prefix_chars="\0")
        p.add_argument("rest", nargs="*")
        p.set_defaults(func=_unavailable(missing))
        return
    module.add_subparser(sub)


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser with every command, or with command ``only`` alone (what a run needs)."""
    parser = argparse.ArgumentParser(prog="cacc", description=__doc__)
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for ep in commands():
        if only is None or ep.name == only:
            _load_subparser(ep, sub)
    return parser


def command_named(argv: Sequence[str]) -> str | None:
    """The command ``argv`` runs, if it names one: the first word that is not an option
    (the top-level options take no value)."""
    word = next((a for a in argv if not a.startswith("-")), None)
    return word if word in {ep.name for ep in commands()} else None


def report_error(prog: str, err: BaseException, debug: bool) -> int:
    if debug:
        traceback.print_exception(err)
    lines = err.problems if isinstance(err, ConfigError) else str(err).splitlines() or [repr(err)]
    for line in lines:
        print(f"{prog}: error: {line}", file=sys.stderr)
    return 2 if isinstance(err, ConfigError) else 1


def main(argv: Sequence[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    # only the command that runs is imported: `cacc hil` does not load the identification's
    # or the plots' dependencies (seconds of start-up on a slow or emulated machine); help
    # and a mistyped command get the parser with all of them
    parser = build_parser(command_named(argv))
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except CaccError as err:
        return report_error("cacc", err, args.debug)
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
