"""Deterministic in-process executor: one simulated clock, per-node rates, no threads.

Time advances in ticks of ``tick_s``; a node with rate f steps every ``round(1 / (f tick_s))``
ticks, starting at tick 0. Within a tick, nodes step in the order they were given, and a message
published by one node is visible to the nodes after it in the same tick (so list the simulator
first, then the pipeline in data-flow order). Every check of the graph happens at construction:
each input needs exactly one publisher of the same type, each topic at most one publisher, and
every period must be a whole number of ticks.

A topic can be routed through the world outside the graph (:meth:`Executor.bridge`, e.g.
``/force_control`` through Gemini's gRPC force service): its publisher's messages then go to the
taps only, and its subscribers get what the outside delivered, at the start of the next tick.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from fractions import Fraction
from typing import Any

import numpy as np

from seahelm.errors import SeahelmError
from seahelm.runtime.node import Inputs, Node

__all__ = ["Executor", "GraphError", "common_tick"]


class GraphError(SeahelmError):
    """The node graph is not wired correctly."""


def common_tick(rates_hz: Sequence[float]) -> float:
    """The longest tick that every rate divides: 1 / lcm(rates) (rates as simple fractions)."""
    fractions = [Fraction(r).limit_denominator(1000) for r in rates_hz]
    numerator = math.lcm(*(f.numerator for f in fractions))
    denominator = math.gcd(*(f.denominator for f in fractions))
    return float(Fraction(denominator, numerator))


class Executor:
    """Hosts nodes on a simulated clock. ``taps`` see every published message."""

    def __init__(self, nodes: Sequence[Node[Any]], seed: int, tick_s: float | None = None) -> None:
        self.nodes = list(nodes)
        self.tick_s = tick_s if tick_s is not None else common_tick([n.rate_hz for n in nodes])
        publisher: dict[str, Node[Any]] = {}
        for node in self.nodes:
            for topic in node.outputs:
                if topic in publisher:
                    raise GraphError(
                        f"topic {topic}: published by both {publisher[topic].name} and {node.name}"
                    )
                publisher[topic] = node
        for node in self.nodes:
            for topic, kind in node.inputs.items():
                src = publisher.get(topic)
                if src is None:
                    if topic in node.optional_inputs:
                        continue
                    raise GraphError(
                        f"{node.name}: input {topic} ({kind.__name__}) has no publisher"
                    )
                if src.outputs[topic] is not kind:
                    raise GraphError(
                        f"{src.name} publishes {topic} as {src.outputs[topic].__name__} but "
                        f"{node.name} reads it as {kind.__name__}"
                    )
        self.periods: list[int] = []
        for node in self.nodes:
            ticks = 1.0 / (node.rate_hz * self.tick_s)
            if abs(ticks - round(ticks)) > 1e-9 or round(ticks) < 1:
                raise GraphError(
                    f"{node.name}: rate {node.rate_hz} Hz is not a whole number of "
                    f"{self.tick_s} s ticks"
                )
            self.periods.append(round(ticks))
        hyper = math.lcm(*self.periods)
        # the nodes due at each tick of the hyperperiod, in order: idle ticks cost nothing
        self._schedule = [
            tuple(i for i, period in enumerate(self.periods) if k % period == 0)
            for k in range(hyper)
        ]
        self.subscribers: dict[str, list[int]] = {}
        for i, node in enumerate(self.nodes):
            for topic in node.inputs:
                self.subscribers.setdefault(topic, []).append(i)
        self.taps: dict[str, list[Callable[[float, Any], None]]] = {}
        self._bridged: dict[str, Callable[[], Sequence[Any]]] = {}
        self.reset(seed)

    def reset(self, seed: int) -> None:
        """Fresh node states from one seed: each node draws from its own child generator."""
        children = np.random.SeedSequence(seed).spawn(len(self.nodes))
        self.states = [
            node.initial_state(np.random.default_rng(child))
            for node, child in zip(self.nodes, children, strict=True)
        ]
        self.tick = 0
        self._pending: list[dict[str, list[Any]]] = [
            {topic: [] for topic in node.inputs} for node in self.nodes
        ]
        self._latest: list[dict[str, Any]] = [
            {topic: None for topic in node.inputs} for node in self.nodes
        ]

    @property
    def time_s(self) -> float:
        return self.tick * self.tick_s

    def tap(self, topic: str, callback: Callable[[float, Any], None]) -> None:
        """Call ``callback(t_s, message)`` for every message published on ``topic``."""
        self.taps.setdefault(topic, []).append(callback)

    def bridge(self, topic: str, inbox: Callable[[], Sequence[Any]]) -> None:
        """Route ``topic`` outside the graph: what a node publishes on it reaches only the taps
        (one of which sends it out), and what ``inbox()`` returns at the start of each tick is
        delivered to the topic's subscribers instead, oldest first, unseen by the taps.

        ``inbox`` is called on the executor's thread; whatever fills it from another thread
        must hand its messages over safely (seahelm.gemini.loop does).
        """
        if topic not in self.subscribers:
            raise GraphError(f"bridge {topic}: no node reads it")
        self._bridged[topic] = inbox

    def _deliver(self, topic: str, msg: Any) -> None:
        for j in self.subscribers.get(topic, ()):
            self._pending[j][topic].append(msg)
            self._latest[j][topic] = msg

    def spin_once(self) -> None:
        """Run one tick: step every node that is due, deliver what it publishes."""
        t = self.tick * self.tick_s
        for topic, inbox in self._bridged.items():
            for msg in inbox():
                for j in self.subscribers[topic]:
                    kind = self.nodes[j].inputs[topic]
                    if not isinstance(msg, kind):
                        raise GraphError(
                            f"bridge {topic}: delivered {type(msg).__name__} but "
                            f"{self.nodes[j].name} reads it as {kind.__name__}"
                        )
                self._deliver(topic, msg)
        for i in self._schedule[self.tick % len(self._schedule)]:
            node = self.nodes[i]
            pending = self._pending[i]
            new = {topic: tuple(msgs) for topic, msgs in pending.items()}
            for msgs in pending.values():
                msgs.clear()
            result = node.step(t, self.states[i], Inputs(new, self._latest[i]))
            self.states[i] = result.state
            for topic, msg in result.outputs.items():
                if topic not in self._bridged:
                    self._deliver(topic, msg)
                for callback in self.taps.get(topic, ()):
                    callback(t, msg)
        self.tick += 1

    def run(self, duration_s: float, stop: Callable[[], bool] | None = None) -> None:
        """Spin until ``duration_s`` of simulated time has passed or ``stop()`` is true."""
        end = round(duration_s / self.tick_s)
        while self.tick < end:
            self.spin_once()
            if stop is not None and stop():
                break
