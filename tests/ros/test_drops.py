"""A message that cannot be read is dropped, counted, logged and counted as received: never
fatal to a node, never a stall of the lock step. On a fake transport here; on ROS 2 and ROS 1,
malformed and non-finite goals on /seahelm/goal during a lock-step run of the graph, in
tests/ros/test_graph.py."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from seahelm.messages import MissionGoal
from seahelm.nodes import GOAL
from seahelm.ros.convert import ConversionError, from_json
from seahelm.ros.drops import DROPPED, DropCounter, DroppedMessages, TopicCount
from seahelm.ros.host import NodeHost
from seahelm.runtime.node import Inputs, Node, Step

from .bad_goals import BAD_GOALS


def _error(text: str) -> ConversionError:
    try:
        from_json(MissionGoal, text)
    except ConversionError as exc:
        return exc
    raise AssertionError(f"{text!r} was read")


class FakeTransport:
    def __init__(self) -> None:
        self.drop_hooks: dict[str, Callable[[ConversionError], None]] = {}
        self.sent: list[tuple[str, Any]] = []

    def publisher(self, topic: str, kind: type) -> Callable[[Any], None]:
        return lambda msg: self.sent.append((topic, msg))

    def subscribe(
        self,
        topic: str,
        kind: type,
        callback: Callable[[Any], None],
        on_drop: Callable[[ConversionError], None] | None = None,
    ) -> None:
        assert on_drop is not None
        self.drop_hooks[topic] = on_drop


class Listener(Node[int]):
    def __init__(self) -> None:
        self.name, self.rate_hz = "listener", 10.0
        self.inputs, self.outputs = {GOAL: MissionGoal}, {}

    def initial_state(self, rng: np.random.Generator) -> int:
        return 0

    def step(self, t_s: float, state: int, inputs: Inputs) -> Step[int]:
        return Step(state + len(inputs.new[GOAL]), {})


def test_a_dropped_message_counts_as_received_and_its_count_goes_out_once() -> None:
    transport = FakeTransport()
    lines: list[str] = []
    host = NodeHost(Listener(), np.random.default_rng(), transport)  # type: ignore[arg-type]
    host.drops = DropCounter("listener", lines.append)
    for text in BAD_GOALS:
        transport.drop_hooks[GOAL](_error(text))
    host.step(0.1, {GOAL: len(BAD_GOALS)}, timeout_s=0.0)  # no wait: both count as received
    assert host.state == 0  # the node saw none of them
    host.step(0.2)  # no new drop: no new status
    statuses = [msg for topic, msg in transport.sent if topic == DROPPED]
    assert statuses == [DroppedMessages(0.1, "listener", (TopicCount(GOAL, len(BAD_GOALS)),))]
    assert len(lines) == 1 and GOAL in lines[0] and "not JSON" in lines[0]  # rate-limited


def test_each_topic_logs_a_drop_at_most_once_a_second_and_says_how_many_it_did_not() -> None:
    now = [0.0]
    lines: list[str] = []
    drops = DropCounter("path_planner", lines.append, lambda: now[0])
    error = _error(BAD_GOALS[0])
    for _ in range(5):
        drops.drop(GOAL, error)
    drops.drop("/seahelm/obstacles", error)
    now[0] = 1.5
    drops.drop(GOAL, error)
    assert [line.split(" (")[0] for line in lines] == [
        f"seahelm: path_planner: dropped a message on {topic}"
        for topic in (GOAL, "/seahelm/obstacles", GOAL)
    ]
    assert "(6 so far, 4 more since the last line)" in lines[-1]
    status = drops.status(2.0)
    assert status is not None and {c.topic: c.count for c in status.dropped} == {
        GOAL: 6,
        "/seahelm/obstacles": 1,
    }
    assert drops.status(2.1) is None
