"""Malformed and non-finite goals sent on /seahelm/goal while a lock-step graph runs over ROS
(tests/ros/test_graph.py): a process that sends them and reports how many each node dropped."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Callable
from typing import TypeVar

from seahelm.ros.launch import loopback_env

__all__ = ["BAD_GOALS", "ROS1_SENDER", "ROS2_SENDER", "with_bad_goals"]

T = TypeVar("T")

BAD_GOALS = (
    "{not json",
    '{"type": "MissionGoal", "stamp_s": 0.0, "waypoints_world_m": [[NaN, 0.0]]}',
)

#: the senders' end: until the path planner has counted every bad goal (its status on
#: /seahelm/dropped), the counts per node, printed as the last line
COUNT_DROPS = """counts = {}
while time.monotonic() < deadline and counts.get("path_planner", 0) < len(sys.argv) - 1:
    for s in list(statuses):
        seen = [c.count for c in s.dropped if c.topic == "/seahelm/goal"]
        counts[s.node] = max([counts.get(s.node, 0), *seen])
    time.sleep(0.05)
print(json.dumps(counts), flush=True)
"""

ROS2_SENDER = (
    """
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
"""
    + COUNT_DROPS
    + """transport.close()
"""
)

ROS1_SENDER = (
    """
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
"""
    + COUNT_DROPS
    + """rospy.signal_shutdown("done")
"""
)


def with_bad_goals(runtime: str, sender: str, run: Callable[[], T]) -> tuple[T, dict[str, int]]:
    """``run()`` (a run of the graph on ``runtime``) while a process sends ``BAD_GOALS`` with
    ``sender``; what it returned, and per node the count of dropped goals it reported."""
    proc = subprocess.Popen(
        [sys.executable, "-c", sender, *BAD_GOALS],
        env=loopback_env(runtime), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    assert proc.stdout is not None
    try:
        assert proc.stdout.readline().strip() == "sent", proc.stderr and proc.stderr.read()[-2000:]
        result = run()
        printed, errors = proc.communicate(timeout=180)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, errors[-2000:]
    counts: dict[str, int] = json.loads(printed.strip().splitlines()[-1])
    return result, counts
