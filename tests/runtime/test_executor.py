from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from seahelm.runtime.executor import Executor, GraphError, common_tick
from seahelm.runtime.node import Inputs, Node, Step


@dataclass(frozen=True)
class Ping:
    value: float


@dataclass(frozen=True)
class Pong:
    value: float


class Source(Node[int]):
    def __init__(self, rate_hz: float = 10.0, kind: type = Ping) -> None:
        self.name, self.rate_hz = "source", rate_hz
        self.inputs, self.outputs = {}, {"/ping": kind}

    def initial_state(self, rng: np.random.Generator) -> int:
        return 0

    def step(self, t_s: float, state: int, inputs: Inputs) -> Step[int]:
        return Step(state + 1, {"/ping": Ping(float(state))})


class Sink(Node[list[float]]):
    def __init__(self, rate_hz: float = 5.0) -> None:
        self.name, self.rate_hz = "sink", rate_hz
        self.inputs, self.outputs = {"/ping": Ping}, {}

    def initial_state(self, rng: np.random.Generator) -> list[float]:
        return []

    def step(self, t_s: float, state: list[float], inputs: Inputs) -> Step[list[float]]:
        return Step([*state, *(m.value for m in inputs.new["/ping"])])


def test_rates_order_and_delivery() -> None:
    ex = Executor([Source(10.0), Sink(5.0)], seed=0)
    assert ex.tick_s == pytest.approx(0.1)
    ex.run(1.0)
    # the sink steps at 0, 0.2, ... and sees every message published since its last step,
    # including the one published earlier in the same tick
    assert ex.states[1] == [float(i) for i in range(9)]
    ex.reset(0)
    assert ex.states == [0, []]


def test_unconnected_input_is_a_build_error() -> None:
    with pytest.raises(GraphError, match=r"sink: input /ping .* has no publisher"):
        Executor([Sink()], seed=0)


def test_type_mismatch_names_both_ends() -> None:
    with pytest.raises(
        GraphError, match="source publishes /ping as Pong but sink reads it as Ping"
    ):
        Executor([Source(kind=Pong), Sink()], seed=0)


def test_rate_must_divide_tick() -> None:
    with pytest.raises(GraphError, match="not a whole number"):
        Executor([Source(10.0), Sink(3.0)], seed=0, tick_s=0.1)
    assert common_tick([20.0, 10.0, 3.0]) == pytest.approx(1.0 / 60.0)


def test_a_bridged_topic_reaches_subscribers_only_through_the_inbox() -> None:
    """The publisher's messages go to the taps only; the sink gets what the inbox delivers,
    at the start of the next tick, oldest first."""
    ex = Executor([Source(10.0), Sink(10.0)], seed=0)
    outside: list[Ping] = []
    tapped: list[float] = []
    ex.tap("/ping", lambda t, msg: tapped.append(msg.value))
    # the outside world echoes each message back, scaled, so it can be told apart
    ex.tap("/ping", lambda t, msg: outside.append(Ping(100.0 + msg.value)))

    def inbox() -> list[Ping]:
        out = list(outside)
        outside.clear()
        return out

    ex.bridge("/ping", inbox)
    ex.run(0.5)
    assert tapped == [0.0, 1.0, 2.0, 3.0, 4.0]
    # tick k's message arrives at tick k + 1: the last one is still outside
    assert ex.states[1] == [100.0, 101.0, 102.0, 103.0]


def test_a_bridge_checks_what_it_delivers() -> None:
    ex = Executor([Source(10.0), Sink(10.0)], seed=0)
    ex.bridge("/ping", lambda: [Pong(1.0)])
    with pytest.raises(GraphError, match="bridge /ping: delivered Pong but sink reads it as Ping"):
        ex.spin_once()
    with pytest.raises(GraphError, match="bridge /nowhere: no node reads it"):
        ex.bridge("/nowhere", list)
