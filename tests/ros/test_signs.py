"""Njord's sign convention over ROS: a client that knows only Njord's interface commands a pure
positive n (20 N m for 3 s) on /force_control (ROS 1: a class genpy builds from Njord's six
float32 lines; ROS 2: geometry_msgs/Wrench, torque.z) and watches /nav/pose: the simulated
vessel's bow turns to starboard, its heading (degrees clockwise from north) increasing.
seahelm's hull and sensors run free on the wall clock in a process of their own, as
``seahelm-node`` hosts them."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from seahelm.ros.launch import loopback_env

from .conftest import free_port
from .test_convert import NJORD_FORCE_MSG

SIMULATOR = """
import sys, threading, time

runtime = sys.argv[1]
if runtime == "ros1":
    from seahelm.ros.ros1 import Ros1Transport, use_debian_messages

    use_debian_messages()
    import rospy

    rospy.init_node("seahelm_simulator")
    transport = Ros1Transport()
else:
    from seahelm.ros.ros2 import Ros2Transport

    transport = Ros2Transport("seahelm_simulator", free=True)
from seahelm.graph import build_graph
from seahelm.ros.host import NodeHost, node_rng
from seahelm.ros.lockstep import run_free
from seahelm.scenario import load_scenario

nodes = build_graph(load_scenario("open-water"), "oracle").nodes
for i, node in enumerate(nodes):
    if node.name in ("vessel_sim", "sensors"):
        host = NodeHost(node, node_rng(0, i, len(nodes)), transport)
        threading.Thread(target=run_free, args=(host, transport), daemon=True).start()
time.sleep(60.0)
"""

CLIENT = """
import os, sys, time

runtime, text = sys.argv[1], sys.argv[2]
headings = []
if runtime == "ros1":
    from seahelm.ros.ros1 import use_debian_messages

    use_debian_messages()
    from genpy.dynamic import generate_dynamic
    import rospy
    from geometry_msgs.msg import PoseStamped

    Force = generate_dynamic("ros_clients/GeneralizedForce", text)["ros_clients/GeneralizedForce"]
    rospy.init_node("njord_client")
    pub = rospy.Publisher("/force_control", Force, queue_size=10)
    rospy.Subscriber("/nav/pose", PoseStamped, lambda m: headings.append(m.pose.position.z))
    publish = lambda: pub.publish(Force(n=20.0))
else:
    import threading
    import rclpy
    from geometry_msgs.msg import PoseStamped, Wrench

    rclpy.init()
    node = rclpy.create_node("njord_client")
    pub = node.create_publisher(Wrench, "/force_control", 10)
    node.create_subscription(
        PoseStamped, "/nav/pose", lambda m: headings.append(m.pose.position.z), 10
    )
    threading.Thread(target=rclpy.spin, args=(node,), daemon=True).start()
    wrench = Wrench()
    wrench.torque.z = 20.0
    publish = lambda: pub.publish(wrench)
deadline = time.monotonic() + 60.0
while len(headings) < 5 and time.monotonic() < deadline:  # the simulator is up
    time.sleep(0.1)
first = len(headings)
end = time.monotonic() + 3.0
while time.monotonic() < end:
    publish()
    time.sleep(0.05)
print(len(headings), headings[first - 1] if first else "none", headings[-1] if headings else "none")
sys.stdout.flush()
os._exit(0)  # rclpy's spinning thread would abort the interpreter's exit
"""


@pytest.mark.parametrize("runtime", ["ros1", "ros2"])
def test_a_positive_n_turns_the_bow_to_starboard_over_ros(
    runtime: str, request: pytest.FixtureRequest, tmp_path: Path
) -> None:
    request.getfixturevalue(runtime)  # skip (or, in CI, fail) without that ROS
    base = {**os.environ, "ROS_DOMAIN_ID": str(1 + (os.getpid() + 45) % 90)}
    procs = []
    if runtime == "ros1":
        base["ROS_MASTER_URI"] = f"http://127.0.0.1:{free_port()}"
    env = loopback_env(runtime, base)
    try:
        if runtime == "ros1":
            port = base["ROS_MASTER_URI"].rsplit(":", 1)[1]
            master = ["rosmaster", "--core", "-p", port]
            procs.append(subprocess.Popen(master, env=env, stdout=subprocess.DEVNULL))
        procs.append(subprocess.Popen([sys.executable, "-c", SIMULATOR, runtime], env=env,
                                      cwd=tmp_path))  # fmt: skip
        client = subprocess.run(
            [sys.executable, "-c", CLIENT, runtime, NJORD_FORCE_MSG], env=env, cwd=tmp_path,
            capture_output=True, text=True, timeout=120,
        )  # fmt: skip
    finally:
        for p in procs:
            p.kill()
            p.wait(10)
    assert client.returncode == 0, client.stderr[-2000:]
    count, before, after = client.stdout.split()[-3:]
    turned_deg = (float(after) - float(before) + 180.0) % 360.0 - 180.0
    assert int(count) > 10 and turned_deg > 5.0, client.stdout
