"""The run loop that every closed-loop run shares: in process and in lock step over ROS.

A run advances its clock (the in-process :class:`~seahelm.runtime.executor.Executor`, or the
ROS lock-step :class:`~seahelm.ros.lockstep.Coordinator`) one tick at a time until the first of:

- ``duration_s`` of simulated time has passed;
- :data:`SETTLE_S` after the mission finished (``finished_at()`` is not None);
- a stop was requested (Ctrl-C, SIGTERM: :mod:`seahelm.interrupt`), at the end of that tick;
- a tick raised (a bug in a node, or a silent ROS node): the run ends with ``fault`` set.

``progress(sim_time_s, duration_s)`` is called every simulated second. With ``pace`` (a
real-time factor) the loop waits before each tick until the wall clock has caught up.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from seahelm import interrupt

__all__ = ["SETTLE_S", "LoopEnd", "Ticker", "run_loop"]

SETTLE_S = 10.0  # simulated time a run goes on after the last waypoint is reached


class Ticker(Protocol):
    """A clock that steps a graph: the executor, or the lock-step coordinator."""

    tick: int

    @property
    def tick_s(self) -> float: ...

    @property
    def time_s(self) -> float: ...

    def spin_once(self) -> None: ...


@dataclass(frozen=True, slots=True)
class LoopEnd:
    """How a run ended: its wall time, the fault that ended it (None: none), and the signal that
    stopped it before its end (None: it ran to its end or to a fault)."""

    wall_s: float
    fault: str | None
    interrupted_by: str | None


def run_loop(
    ticker: Ticker,
    duration_s: float,
    finished_at: Callable[[], float | None],
    progress: Callable[[float, float], None] | None = None,
    pace: float | None = None,
) -> LoopEnd:
    """Spin ``ticker`` until the run ends (see the module docstring)."""
    end = round(duration_s / ticker.tick_s)
    ticks_per_second = round(1.0 / ticker.tick_s)
    interrupted_by: str | None = None
    fault: str | None = None
    start = time.perf_counter()
    try:
        while ticker.tick < end:
            if pace is not None:
                time.sleep(max(0.0, start + ticker.time_s / pace - time.perf_counter()))
            ticker.spin_once()
            if progress is not None and ticker.tick % ticks_per_second == 0:
                progress(ticker.time_s, duration_s)
            if (interrupted_by := interrupt.requested()) is not None:
                break
            finished = finished_at()
            if finished is not None and ticker.time_s >= finished + SETTLE_S:
                break
    except Exception as exc:  # a bug in a node: keep everything recorded up to here
        fault = f"{type(exc).__name__} at t={ticker.time_s:.2f} s: {exc}"
    return LoopEnd(time.perf_counter() - start, fault, interrupted_by)
