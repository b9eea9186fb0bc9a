"""Messages a ROS process could not read: dropped, counted, logged, never fatal.

A message that :func:`seahelm.ros.convert.from_ros` refuses (malformed JSON, a field of the
wrong type or shape, a non-finite value where a node would consume it) is dropped by the
transport's subscription (:func:`receiver`), which hands the :class:`ConversionError` to the
subscriber's ``on_drop``. The :class:`~seahelm.ros.host.NodeHost` counts it per topic in
its :class:`DropCounter` and counts it as received, so that the lock step, which waits for a
number of messages, goes on. Each drop is one line on stderr (the process's log,
``OUT/logs/NODE.log``), at most one a second per topic; a line says how many went unlogged
before it. Each node publishes its totals, :class:`DroppedMessages` on :data:`DROPPED`, at its
first step after a count changed (as the fusion publishes ``/seahelm/fusion``).
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from seahelm.ros.convert import ConversionError, from_ros

__all__ = ["DROPPED", "DropCounter", "DroppedMessages", "TopicCount", "receiver"]

DROPPED = "/seahelm/dropped"
#: the shortest wall-clock time between two log lines of one topic
LOG_INTERVAL_S = 1.0


@dataclass(frozen=True, slots=True)
class TopicCount:
    """``count`` messages dropped on ``topic``."""

    topic: str
    count: int


@dataclass(frozen=True, slots=True)
class DroppedMessages:
    """The messages ``node`` dropped since its start, per topic (each topic with a drop)."""

    stamp_s: float
    node: str
    dropped: tuple[TopicCount, ...]


def _stderr(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


class DropCounter:
    """The drops of one node, per topic; thread-safe (subscriptions call it from theirs)."""

    def __init__(
        self,
        node: str,
        log: Callable[[str], None] = _stderr,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.node = node
        self._log, self._clock = log, clock
        self._lock = threading.Lock()
        self.counts: dict[str, int] = {}
        self._unlogged: dict[str, int] = {}
        self._next_log: dict[str, float] = {}
        self._published: dict[str, int] = {}

    def drop(self, topic: str, error: ConversionError) -> None:
        """Count one dropped message on ``topic`` and log it (rate-limited)."""
        with self._lock:
            count = self.counts[topic] = self.counts.get(topic, 0) + 1
            now = self._clock()
            if now < self._next_log.get(topic, -float("inf")):
                self._unlogged[topic] = self._unlogged.get(topic, 0) + 1
                return
            self._next_log[topic] = now + LOG_INTERVAL_S
            unlogged = self._unlogged.pop(topic, 0)
        since = f", {unlogged} more since the last line" if unlogged else ""
        self._log(
            f"seahelm: {self.node}: dropped a message on {topic} ({count} so far{since}): {error}"
        )

    def status(self, stamp_s: float) -> DroppedMessages | None:
        """The totals when they changed since the last call that returned them, else None."""
        with self._lock:
            if self.counts == self._published:
                return None
            self._published = dict(self.counts)
        counts = tuple(TopicCount(t, n) for t, n in sorted(self._published.items()))
        return DroppedMessages(stamp_s, self.node, counts)


def receiver(
    kind: type,
    callback: Callable[[Any], None],
    on_drop: Callable[[ConversionError], None] | None,
) -> Callable[[Any], None]:
    """A subscription's callback: the ROS message converted to ``kind`` for ``callback``, or,
    when the converter refuses it, the error to ``on_drop`` (None: one line on stderr)."""

    def receive(ros_msg: Any) -> None:
        try:
            msg: Any = from_ros(kind, ros_msg)
        except ConversionError as exc:
            if on_drop is not None:
                on_drop(exc)
            else:
                _stderr(f"seahelm: dropped a message: {exc}")
            return
        callback(msg)

    return receive
