"""Hosting one seahelm node on a middleware: its state, its ports on a transport, its steps.

A :class:`NodeHost` holds one unchanged :class:`~seahelm.runtime.node.Node`: it subscribes the
node's inputs and publishes its outputs through a :class:`Transport` (rospy, rclpy), and steps
it when told to, once the messages it is told to expect have arrived. Every node draws from the
same child generator as in the executor (:func:`node_rng`: one per node, spawned from the run's
seed in graph order).

A message that cannot be read (:mod:`seahelm.ros.drops`) is dropped, counted and logged, and
counts as received: the lock step goes on, and the node steps without it.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterable, Mapping
from typing import Any, Protocol

import numpy as np

from seahelm.errors import SeahelmError
from seahelm.ros.convert import ConversionError
from seahelm.ros.drops import DROPPED, DropCounter, DroppedMessages
from seahelm.runtime.node import Inputs, Node

__all__ = ["LockstepError", "NodeHost", "Transport", "node_rng"]


class LockstepError(SeahelmError):
    """A node of a ROS run did not answer, or failed."""


class Transport(Protocol):
    """What a runtime (rospy, rclpy) offers the hosts: seahelm messages in and out."""

    def publisher(self, topic: str, kind: type) -> Callable[[Any], None]: ...

    def subscribe(
        self,
        topic: str,
        kind: type,
        callback: Callable[[Any], None],
        on_drop: Callable[[ConversionError], None] | None = None,
    ) -> None:
        """``callback(message)`` for each message on ``topic``; ``on_drop(error)`` instead for
        one that cannot be converted to ``kind`` (:func:`seahelm.ros.drops.receiver`)."""
        ...

    def publishers(self, topic: str) -> int:
        """How many publishers this process's subscription of ``topic`` is connected to."""
        ...

    def publish_clock(self, t_s: float) -> None: ...

    def now_s(self) -> float:
        """The middleware's clock (ROS time)."""
        ...

    def ok(self) -> bool: ...


def node_rng(seed: int, index: int, count: int) -> np.random.Generator:
    """The generator the executor gives node ``index`` of ``count`` for ``seed``."""
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(count)[index])


class NodeHost:
    """One node, its state and its ports on a transport.

    Inputs in ``local`` are delivered by the caller (:meth:`deliver`) instead of subscribed.
    A message that cannot be read is counted in ``drops`` and as received; the totals go out
    on :data:`~seahelm.ros.drops.DROPPED` at the next step after they changed.
    """

    def __init__(
        self,
        node: Node[Any],
        rng: np.random.Generator,
        transport: Transport,
        local: Iterable[str] = (),
    ) -> None:
        self.node = node
        self.state = node.initial_state(rng)
        self._cond = threading.Condition()
        self.received = {topic: 0 for topic in node.inputs}
        self._pending: dict[str, list[Any]] = {topic: [] for topic in node.inputs}
        self._latest: dict[str, Any] = {topic: None for topic in node.inputs}
        self.drops = DropCounter(node.name)
        local = set(local)
        for topic, kind in node.inputs.items():
            if topic not in local:
                transport.subscribe(topic, kind, self._callback(topic), self._on_drop(topic))
        self._publish = {
            topic: transport.publisher(topic, kind) for topic, kind in node.outputs.items()
        }
        self._publish_drops = transport.publisher(DROPPED, DroppedMessages)

    def _callback(self, topic: str) -> Callable[[Any], None]:
        return lambda msg: self.deliver(topic, msg)

    def _on_drop(self, topic: str) -> Callable[[ConversionError], None]:
        return lambda error: self.dropped(topic, error)

    def dropped(self, topic: str, error: ConversionError) -> None:
        """A message on ``topic`` that could not be read: counted, logged, and received."""
        self.drops.drop(topic, error)
        with self._cond:
            self.received[topic] += 1
            self._cond.notify_all()

    def send(self, topic: str, send: Callable[[Any], None]) -> None:
        """Hand what the node publishes on ``topic`` to ``send`` instead of the transport."""
        self._publish[topic] = send

    def deliver(self, topic: str, msg: Any) -> None:
        with self._cond:
            self._pending[topic].append(msg)
            self._latest[topic] = msg
            self.received[topic] += 1
            self._cond.notify_all()

    def step(
        self, t_s: float, expect: Mapping[str, int] | None = None, timeout_s: float = 60.0
    ) -> dict[str, Any]:
        """Step once ``expect`` arrived; publish and return the outputs (topic -> message)."""
        with self._cond:
            if expect and not self._cond.wait_for(
                lambda: all(self.received[t] >= n for t, n in expect.items()), timeout_s
            ):
                missing = {t: (self.received[t], n) for t, n in expect.items()}
                raise LockstepError(
                    f"{self.node.name}: inputs did not arrive in {timeout_s:.0f} s "
                    f"(received, expected): {missing}"
                )
            new = {topic: tuple(msgs) for topic, msgs in self._pending.items()}
            for msgs in self._pending.values():
                msgs.clear()
            latest = dict(self._latest)
        if (status := self.drops.status(t_s)) is not None:
            self._publish_drops(status)
        result = self.node.step(t_s, self.state, Inputs(new, latest))
        self.state = result.state
        for topic, msg in result.outputs.items():
            self._publish[topic](msg)
        return dict(result.outputs)
