"""A message that cannot be read is dropped, counted, logged and counted as received: never
fatal to a node, never a stall of the lock step. On a fake transport, then on ROS 2 and ROS 1:
malformed and non-finite goals on /seahelm/goal during a lock-step run of the graph."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from seahelm.messages import MissionGoal
from seahelm.nodes import GOAL
from seahelm.ros.convert import ConversionError, from_json
from seahelm.ros.drops import DROPPED, DropCounter, DroppedMessages, TopicCount
from seahelm.ros.host import NodeHost
from seahelm.ros.launch import loopback_env, run_graph
from seahelm.runtime.node import Inputs, Node, Step

from .conftest import free_port
from .test_graph import RUN_S, SCENARIO, _assert_like_inprocess, _assert_no_children_left

BAD_GOALS = (
    "{not json",
    '{"type": "MissionGoal", "stamp_s": 0.0, "waypoints_world_m": [[NaN, 0.0]]}',
)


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


ROS2_SENDER = """
import json, sys, time
from std_msgs.msg import String
from seahelm.ros.drops import DROPPED, DroppedMessages
from seahelm.ros.ros2 import Ros2Transport

transport = Ros2Transport("bad_goals")
statuses = []
transport.subscribe(DROPPED, DroppedMessages, statuses.append)
# transient local: the outer loop gets them when its subscription matches, however late
goal = transport.node.create_publisher(String, "/seahelm/goal", transport.qos)
for text in sys.argv[1:]:
    goal.publish(String(data=text))
print("sent", flush=True)
deadline = time.monotonic() + 150.0
counts = {}
while time.monotonic() < deadline and counts.get("path_planner", 0) < len(sys.argv) - 1:
    for s in list(statuses):
        seen = [c.count for c in s.dropped if c.topic == "/seahelm/goal"]
        counts[s.node] = max([counts.get(s.node, 0), *seen])
    time.sleep(0.05)
print(json.dumps(counts), flush=True)
transport.close()
"""

ROS1_SENDER = """
import json, sys, time
from seahelm.ros.ros1 import Ros1Transport, use_debian_messages

print("sent", flush=True)  # sent once a subscriber connects: the master comes with the run
use_debian_messages()
import rospy
from std_msgs.msg import String
from seahelm.ros.drops import DROPPED, DroppedMessages

rospy.init_node("bad_goals")
transport = Ros1Transport()
statuses = []
transport.subscribe(DROPPED, DroppedMessages, statuses.append)
goal = rospy.Publisher("/seahelm/goal", String, queue_size=None)
deadline = time.monotonic() + 150.0
while goal.get_num_connections() == 0 and time.monotonic() < deadline:
    time.sleep(0.02)
time.sleep(0.2)
for text in sys.argv[1:]:
    goal.publish(String(data=text))
counts = {}
while time.monotonic() < deadline and counts.get("path_planner", 0) < len(sys.argv) - 1:
    for s in list(statuses):
        seen = [c.count for c in s.dropped if c.topic == "/seahelm/goal"]
        counts[s.node] = max([counts.get(s.node, 0), *seen])
    time.sleep(0.05)
print(json.dumps(counts), flush=True)
rospy.signal_shutdown("done")
"""


def _run_with_bad_goals(runtime: str, sender: str, tmp_path: Path) -> dict[str, int]:
    """A run of the graph while a process sends ``BAD_GOALS``; what it saw counted."""
    proc = subprocess.Popen(
        [sys.executable, "-c", sender, *BAD_GOALS],
        env=loopback_env(runtime), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    assert proc.stdout is not None
    try:
        assert proc.stdout.readline().strip() == "sent", proc.stderr.read()[-2000:]
        summary: dict[str, Any] = {}
        out = tmp_path / runtime
        run = threading.Thread(
            target=lambda: summary.update(
                run_graph(SCENARIO, runtime, out, duration_s=RUN_S, perception="oracle")
            )
        )
        run.start()
        run.join()
        printed, errors = proc.communicate(timeout=180)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, errors[-2000:]
    assert summary["fault"] is None and summary["sim_time_s"] == pytest.approx(RUN_S - 0.1)
    _assert_like_inprocess(out, RUN_S, tmp_path)  # the dropped goals changed nothing
    log = (out / "logs" / "path_planner.log").read_text()
    assert f"path_planner: dropped a message on {GOAL}" in log
    counts: dict[str, int] = json.loads(printed.strip().splitlines()[-1])
    return counts


@pytest.mark.usefixtures("ros2")
def test_ros2_malformed_goals_are_dropped_and_counted_and_the_run_goes_on(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    domain = f"ROS_DOMAIN_ID={100 + (os.getpid() + 50) % 100}"
    monkeypatch.setenv(*domain.split("="))
    counts = _run_with_bad_goals("ros2", ROS2_SENDER, tmp_path)
    assert counts == {"path_planner": len(BAD_GOALS)}
    _assert_no_children_left(domain)


@pytest.mark.usefixtures("ros1")
def test_ros1_malformed_goals_are_dropped_and_counted_and_the_run_goes_on(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    uri = f"http://127.0.0.1:{free_port()}"
    monkeypatch.setenv("ROS_MASTER_URI", uri)
    counts = _run_with_bad_goals("ros1", ROS1_SENDER, tmp_path)
    assert counts == {"path_planner": len(BAD_GOALS)}
    _assert_no_children_left(f"ROS_MASTER_URI={uri}")
