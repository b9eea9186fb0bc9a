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
