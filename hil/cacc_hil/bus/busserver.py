"""A cross-process CAN channel: one python-can-remote server holding a ``virtual`` bus.

    python -m cacc_hil.bus.busserver --channel vcan1

Binds 127.0.0.1 on a port the kernel picks, prints the client channel URL
(``ws://127.0.0.1:PORT/``) as its first stdout line, and serves until SIGTERM/SIGINT.
Clients connect with ``interface="remote"`` and that URL; the remote client ignores
``set_filters()``, so clients pass ``can_filters=`` when they create the bus.
"""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import threading
from types import FrameType

HOST = "127.0.0.1"  # loopback only


def serve(channel: str, port: int = 0) -> tuple[object, str]:
    from can_remote.server import RemoteServer

    server = RemoteServer(HOST, port, bustype="virtual", channel=channel)
    return server, f"ws://{HOST}:{server.server_port}/"


def _quiet_disconnects(server: object, channel: str) -> None:
    """A client that dies (a killed daemon, on purpose in the fault catalogue) is one line on
    stderr, not the library's tracebacks from two threads."""
    def line(what: object) -> None:
        print(f"busserver {channel}: a client went away ({what!r})", file=sys.stderr)

    def thread_hook(args: threading.ExceptHookArgs) -> None:
        if args.exc_type is not None and issubclass(args.exc_type, OSError):
            line(args.exc_value)
        else:
            threading.__excepthook__(args)

    threading.excepthook = thread_hook
    server.handle_error = lambda _request, _address: line(sys.exc_info()[1])  # type: ignore[attr-defined]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m cacc_hil.bus.busserver", description=__doc__)
    ap.add_argument("--channel", required=True, help="name of the virtual channel")
    ap.add_argument("--port", type=int, default=0, help="TCP port (0: the kernel picks)")
    args = ap.parse_args(argv)
    logging.getLogger("can_remote").setLevel(logging.WARNING)
    server, url = serve(args.channel, args.port)
    _quiet_disconnects(server, args.channel)
    print(url, flush=True)
    done = threading.Event()

    def stop(_sig: int, _frame: FrameType | None) -> None:
        done.set()

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    worker = threading.Thread(target=server.serve_forever, daemon=True)  # type: ignore[attr-defined]
    worker.start()
    done.wait()
    server.shutdown()  # type: ignore[attr-defined]
    server.server_close()  # type: ignore[attr-defined]
    return 0


if __name__ == "__main__":
    sys.exit(main())
