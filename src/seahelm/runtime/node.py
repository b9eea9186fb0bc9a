"""The node contract: named, typed ports and a step function whose state lives outside.

A node is a *description*: it declares the topics it reads and writes with their message types,
a rate, and two functions. The runtime (the in-process :class:`~seahelm.runtime.executor.Executor`
here, ROS 1/2 adapters later) owns the state, feeds the inputs and publishes the outputs::

    state = node.initial_state(rng)
    step = node.step(t_s, state, inputs)   # -> Step(state, outputs)

so reset, replay and Monte Carlo only need a new ``initial_state``. The algorithms that nodes
call know nothing of topics.
"""

from __future__ import annotations

import abc
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

import numpy as np

__all__ = ["Inputs", "Node", "Step"]

S = TypeVar("S")


@dataclass(slots=True)
class Inputs:
    """What a node sees when it steps.

    ``new[topic]``: the messages that arrived since the node last stepped, oldest first.
    ``latest[topic]``: the last message ever received on the topic, or ``None``.
    """

    new: Mapping[str, tuple[Any, ...]]
    latest: Mapping[str, Any]

    def last(self, topic: str) -> Any:
        """The latest message on ``topic`` (``None`` before the first)."""
        return self.latest.get(topic)


@dataclass(frozen=True, slots=True)
class Step(Generic[S]):
    """The result of one step: the node's next state and what it publishes (topic -> message)."""

    state: S
    outputs: Mapping[str, Any] = field(default_factory=dict)


class Node(abc.ABC, Generic[S]):
    """Base class of every seahelm node.

    Subclasses set ``name``, ``rate_hz``, ``inputs`` and ``outputs`` (topic -> message type) in
    ``__init__`` and implement :meth:`initial_state` and :meth:`step`. Inputs listed in
    ``optional_inputs`` may have no publisher in a graph.
    """

    name: str
    rate_hz: float
    inputs: Mapping[str, type]
    outputs: Mapping[str, type]
    optional_inputs: frozenset[str] = frozenset()

    @abc.abstractmethod
    def initial_state(self, rng: np.random.Generator) -> S:
        """A fresh state; every random draw of the node comes from ``rng``."""

    @abc.abstractmethod
    def step(self, t_s: float, state: S, inputs: Inputs) -> Step[S]:
        """Advance the node at time ``t_s``."""
