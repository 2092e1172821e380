"""Ending a run cleanly on SIGTERM or SIGINT (imports nothing heavy: the CLI uses it).

For the run's duration :func:`interrupt_handlers` makes both signals raise
:class:`RunInterrupted`, so the runner's bookkeeping closes the files and writes a summary
with ``end_reason: interrupted``; a second signal while it does so is ignored. The CLI exits
with ``128 + signal number`` (130 for SIGINT, 143 for SIGTERM). Inside :func:`signals_held`
(a run's files being finished: moved into place, a summary written) the handlers only note
the signal; it is raised when the block ends, so that nothing is left half-way. (Blocking
the signals would not do: a process-directed signal goes to another thread, OpenBLAS's
for one, and Python runs its handler in the main thread all the same.)
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from collections.abc import Callable, Iterator
from types import FrameType

__all__ = ["INTERRUPT_SIGNALS", "RunInterrupted", "interrupt_handlers", "signals_held"]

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
        if _held is not None:  # files being finished: raised at the end of signals_held
            _held.append(signum)
            return
        raise RunInterrupted(signum)

    old = {s: signal.signal(s, handler) for s in INTERRUPT_SIGNALS}

    def restore() -> None:
        for s, h in old.items():
            signal.signal(s, h)

    return restore


#: the signals noted inside :func:`signals_held` (None: outside it)
_held: list[int] | None = None


@contextlib.contextmanager
def signals_held() -> Iterator[None]:
    """Inside the block the handlers of :func:`interrupt_handlers` only note SIGTERM and
    SIGINT; the first one noted is raised as :class:`RunInterrupted` when the block ends,
    unless an exception leaves the block (that one goes on: the command ends all the same).
    Main thread only (signals are handled there); elsewhere it holds nothing."""
    global _held
    if _held is not None or threading.current_thread() is not threading.main_thread():
        yield  # nested, or not the signals' thread
        return
    _held = []
    try:
        yield
    except BaseException:
        _held = None
        raise
    noted, _held = _held, None
    if noted:
        raise RunInterrupted(noted[0])


def _forget_held() -> None:
    """A forked child starts outside any held block, whatever its parent was in."""
    global _held
    _held = None


os.register_at_fork(after_in_child=_forget_held)
