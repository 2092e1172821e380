"""Ending a run cleanly on SIGTERM or SIGINT (imports nothing heavy: the CLI uses it).

For the run's duration :func:`interrupt_handlers` makes both signals raise
:class:`RunInterrupted`, so the runner's bookkeeping closes the files and writes a summary
with ``end_reason: interrupted``; a second signal while it does so is ignored. The CLI exits
with ``128 + signal number`` (130 for SIGINT, 143 for SIGTERM).
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable
from types import FrameType

__all__ = ["INTERRUPT_SIGNALS", "RunInterrupted", "interrupt_handlers"]

INTERRUPT_SIGNALS = (signal.SIGTERM, signal.SIGINT)


class RunInterrupted(BaseException):
    """A run got SIGTERM or SIGINT (a BaseException, like KeyboardInterrupt, so that an
    ``except Exception`` in a planner does not swallow it)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum

    def __str__(self) -> str:
        return signal.Signals(self.signum).name

    @property
    def exit_status(self) -> int:
        """The shell's status of a process ended by the signal: 128 + its number."""
        return 128 + self.signum


def interrupt_handlers() -> Callable[[], None]:
    """Install the handlers; returns what restores the previous ones. Outside the main
    thread (where Python cannot handle signals) it installs nothing."""
    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    fired = False

    def handler(signum: int, frame: FrameType | None) -> None:
        nonlocal fired
        if fired:  # the run is already finishing its files
            return
        fired = True
        raise RunInterrupted(signum)

    old = {s: signal.signal(s, handler) for s in INTERRUPT_SIGNALS}

    def restore() -> None:
        for s, h in old.items():
            signal.signal(s, h)

    return restore
