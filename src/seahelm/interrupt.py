"""Stopping a run on Ctrl-C (SIGINT) or SIGTERM with its record whole.

Inside :func:`signals_stop_runs` the first SIGINT or SIGTERM only records which signal came
(:func:`requested`): the run checks it after every tick and ends there, as at the end of its
duration, so the log, the summary and the plots hold everything up to that tick. A native
solve in progress stops at its next iteration (the spline planner's IPOPT callback asks
:func:`requested`), so a run ends within a fraction of a second whatever it is doing. A second
signal gets the handling from before (SIGINT: KeyboardInterrupt, SIGTERM: the process ends);
the log may then be cut, which `seahelm report` recovers.

The state is the process's, as signals are: one run at a time per process.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType
from typing import Any

__all__ = ["STOP_SIGNALS", "exit_code", "request", "requested", "reset", "signals_stop_runs"]

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)

_received: list[signal.Signals] = []  # the first stop signal of the run, if any


def requested() -> str | None:
    """The name of the signal that asked the run to stop (``"SIGINT"``), or None."""
    return _received[0].name if _received else None


def request(signum: int) -> None:
    """Ask the run to stop as signal ``signum`` does (the first request is kept)."""
    if not _received:
        _received.append(signal.Signals(signum))


def reset() -> None:
    """Forget a request (a new run starts)."""
    _received.clear()


def exit_code(name: str) -> int:
    """The shell's exit status of a process ended by signal ``name``: 128 + its number."""
    return 128 + int(signal.Signals[name])


@contextmanager
def signals_stop_runs() -> Iterator[None]:
    """SIGINT and SIGTERM ask the run to stop (once) instead of interrupting it; the handlers
    from before come back on exit. Off the main thread (no signal handlers there) it does
    nothing."""
    reset()
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    # None: a handler not set from Python; SIG_DFL is then the nearest
    before: dict[signal.Signals, Any] = {
        s: signal.getsignal(s) or signal.SIG_DFL for s in STOP_SIGNALS
    }

    def handler(signum: int, frame: FrameType | None) -> None:
        if _received:  # the second one: as before this run
            signal.signal(signum, before[signal.Signals(signum)])
            signal.raise_signal(signum)
            return
        request(signum)

    for s in STOP_SIGNALS:
        signal.signal(s, handler)
    try:
        yield
    finally:
        for s, previous in before.items():
            signal.signal(s, previous)
