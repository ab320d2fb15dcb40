"""Replaying a recording through the monitor's UI headless, to its end (textual's pilot)."""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from typing import Any


def replay_to_end(app: Any, clock: Any, check: Callable[[str], None],
                  size: tuple[int, int] = (180, 40)) -> None:
    """Run ``app`` until ``clock`` has replayed every frame and the screen has caught up,
    then ``check(pane)`` with the log pane's text, while the app still runs."""
    from textual.widgets import RichLog

    async def run() -> None:
        async with app.run_test(size=size) as pilot:
            while not clock.done:
                await pilot.pause(0.05)
            await pilot.pause(0.6)
            check("\n".join(str(ln.text) for ln in app.query_one("#changes", RichLog).lines))

    asyncio.run(run())
