"""check_node: the node contract, on toy nodes that break it one way each and on every node that
the bundled scenarios' graphs hold."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

from seahelm.graph import build_graph
from seahelm.messages import PlannerStatus
from seahelm.runtime import Executor, Inputs, Node, NodeCheckError, Step, check_node
from seahelm.runtime.check import same_messages
from seahelm.scenario import bundled_scenarios, load_scenario


@dataclass(frozen=True)
class Ping:
    value: float


@dataclass
class Loose:  # not frozen: not a message type
    value: float


class Counter(Node[int]):
    """Publishes how many pings it has seen, plus a seeded draw: keeps the contract."""

    def __init__(self) -> None:
        self.name, self.rate_hz = "counter", 10.0
        self.inputs: Mapping[str, type] = {"/ping": Ping}
        self.outputs: Mapping[str, type] = {"/count": Ping}

    def initial_state(self, rng: np.random.Generator) -> int:
        return int(rng.integers(1000))

    def step(self, t_s: float, state: int, inputs: Inputs) -> Step[int]:
        state += len(inputs.new["/ping"])
        return Step(state, {"/count": Ping(float(state))})


def test_a_node_that_keeps_the_contract_passes() -> None:
    check_node(Counter())
    check_node(Counter(), seed=3, feed=[{"/ping": (Ping(1.0),)}, {}, {"/ping": (Ping(2.0),) * 2}])


class Memory(Counter):
    """Keeps state in itself: a second run from the same seed differs."""

    def __init__(self) -> None:
        super().__init__()
        self.calls = 0

    def step(self, t_s: float, state: int, inputs: Inputs) -> Step[int]:
        self.calls += 1
        return Step(state, {"/count": Ping(float(self.calls))})


class Undeclared(Counter):
    def step(self, t_s: float, state: int, inputs: Inputs) -> Step[int]:
        return Step(state, {"/other": Ping(0.0)})


class WrongType(Counter):
    def step(self, t_s: float, state: int, inputs: Inputs) -> Step[int]:
        return Step(state, {"/count": Loose(0.0)})


class Raises(Counter):
    def step(self, t_s: float, state: int, inputs: Inputs) -> Step[int]:
        raise ZeroDivisionError("no pings")


class NotAStep(Counter):
    def step(self, t_s: float, state: int, inputs: Inputs) -> Any:
        return state, {}


@pytest.mark.parametrize(
    ("node", "says"),
    [
        (Memory(), "counter: step 0: not deterministic: /count differs"),
        (Undeclared(), "counter: step 0: published undeclared /other"),
        (WrongType(), "counter: step 0: published Loose on /count, declared Ping"),
        (Raises(), "counter: step 0 at t=0 s raised ZeroDivisionError: no pings"),
        (NotAStep(), "counter: step 0: expected a Step, got tuple"),
    ],
)
def test_a_step_that_breaks_the_contract_is_named(node: Node[Any], says: str) -> None:
    with pytest.raises(NodeCheckError, match=says):
        check_node(node)


def _declared(**changes: Any) -> Counter:
    node = Counter()
    for key, value in changes.items():
        setattr(node, key, value)
    return node


@pytest.mark.parametrize(
    ("changes", "says"),
    [
        ({"name": ""}, "Counter: name: expected a non-empty str"),
        ({"rate_hz": 0.0}, "rate_hz: expected a finite positive number, got 0.0"),
        ({"rate_hz": float("inf")}, "rate_hz: expected a finite positive number"),
        ({"inputs": {"ping": Ping}}, "inputs: expected a topic name '/...', got 'ping'"),
        ({"outputs": {"/count": Loose}}, "outputs /count: expected a message type"),
        ({"outputs": {"/count": float}}, "outputs /count: expected a message type"),
        ({"optional_inputs": frozenset({"/pong"})}, r"optional_inputs not among the inputs"),
    ],
)
def test_a_declaration_that_breaks_the_contract_is_named(
    changes: dict[str, Any], says: str
) -> None:
    with pytest.raises(NodeCheckError, match=says):
        check_node(_declared(**changes))


def test_a_feed_must_name_inputs() -> None:
    with pytest.raises(NodeCheckError, match=r"feed\[1\]: not inputs: \['/pong'\]"):
        check_node(Counter(), feed=[{}, {"/pong": (Ping(0.0),)}])


def test_same_messages_compares_arrays_and_nan_and_leaves_out_wall_clock_fields() -> None:
    assert same_messages((np.array([1.0, np.nan]), float("nan")), (np.array([1.0, np.nan]), np.nan))
    assert not same_messages(np.array([1.0, 2.0]), np.array([1.0, 2.5]))
    assert not same_messages(Ping(1.0), Loose(1.0))
    assert not same_messages(Ping(1.0), Ping(2.0))
    assert same_messages(Ping(1.0), Ping(2.0), wall_clock={(Ping, "value")})


@pytest.mark.parametrize("perception", ["oracle", "camera"])
@pytest.mark.parametrize("scenario", sorted(bundled_scenarios()))
def test_every_node_of_every_bundled_graph_keeps_the_contract(
    scenario: str, perception: str
) -> None:
    for node in build_graph(load_scenario(scenario), perception).nodes:
        check_node(node)


def _recorded_feed(
    nodes: Sequence[Node[Any]], duration_s: float
) -> list[list[dict[str, list[Any]]]]:
    """What each node received at each of its steps in an executor run (its feed)."""
    executor = Executor(nodes, seed=0)
    arrived: list[tuple[int, str, Any]] = []
    for topic in {t for n in nodes for t in n.outputs}:
        executor.tap(
            topic, lambda t_s, msg, topic=topic: arrived.append((executor.tick, topic, msg))
        )
    executor.run(duration_s)
    feeds = []
    for node, period in zip(nodes, executor.periods, strict=True):
        steps: list[dict[str, list[Any]]] = [{} for _ in range(0, executor.tick, period)]
        for tick, topic, msg in arrived:
            k = tick // period + 1  # seen at the node's next step after it was published
            if topic in node.inputs and k < len(steps):
                steps[k].setdefault(topic, []).append(msg)
        feeds.append(steps)
    return feeds


def test_every_node_keeps_the_contract_on_the_messages_of_a_run() -> None:
    nodes = build_graph(load_scenario("paper-single-obstacle"), "oracle").nodes
    for node, feed in zip(nodes, _recorded_feed(nodes, 1.0), strict=True):
        assert any(feed) or not node.inputs, f"{node.name} received nothing"
        check_node(node, feed=feed, wall_clock={(PlannerStatus, "solve_ms")})
