"""``cacc``: check configs, analyse stability, simulate, replay logs, run the HIL bench."""

from __future__ import annotations

import argparse
import sys
import traceback
from collections.abc import Sequence

from cacc_hil import cli_bench, cli_hil

from .. import __version__
from ..errors import CaccError, ConfigError
from . import analyze, check_config, replay, simulate

SUBCOMMANDS = [check_config, analyze, simulate, replay, cli_hil, cli_bench]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="cacc", description=__doc__)
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in SUBCOMMANDS:
        module.add_subparser(sub)
    return parser


def report_error(prog: str, err: BaseException, debug: bool) -> int:
    if debug:
        traceback.print_exception(err)
    lines = err.problems if isinstance(err, ConfigError) else str(err).splitlines() or [repr(err)]
    for line in lines:
        print(f"{prog}: error: {line}", file=sys.stderr)
    return 2 if isinstance(err, ConfigError) else 1


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except CaccError as err:
        return report_error("cacc", err, args.debug)
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
