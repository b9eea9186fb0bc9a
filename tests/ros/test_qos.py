"""ROS 2 QoS that a vessel's drivers can feed: the fusion node, running free as against Njord's
simulator or a vessel, receives /nav/pose from a publisher with rclpy's sensor-data profile
(best effort) and from one with the default profile (reliable, volatile), each in a process of
its own as a driver would be."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from seahelm.ros.launch import loopback_env

DRIVER = """
import sys, time
import rclpy
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from geometry_msgs.msg import PoseStamped

rclpy.init()
node = rclpy.create_node("gnss_driver")
profile = qos_profile_sensor_data if sys.argv[1] == "sensor_data" else QoSProfile(depth=10)
pub = node.create_publisher(PoseStamped, "/nav/pose", profile)
msg = PoseStamped()
msg.header.frame_id = "wgs84"
msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = 63.4389, 10.399, 45.0
deadline = time.monotonic() + 60.0
while time.monotonic() < deadline:  # until the test ends it
    msg.pose.position.z += 0.5  # a heading that changes: no repeats for the fusion to skip
    pub.publish(msg)
    time.sleep(0.1)
"""

FUSION = """
import sys, time
from seahelm.messages import PoseStamped
from seahelm.nodes import POSE
from seahelm.ros.ros2 import Ros2Transport

transport = Ros2Transport("sensor_fusion", free=True)  # as `seahelm-node sensor_fusion --free`
got = []
transport.subscribe(POSE, PoseStamped, got.append)
deadline = time.monotonic() + 45.0
while len(got) < 3 and time.monotonic() < deadline:
    time.sleep(0.05)
print(len(got), got[-1].position.z if got else "none")
transport.close()
"""


@pytest.mark.usefixtures("ros2")
@pytest.mark.parametrize("profile", ["sensor_data", "default"])
def test_the_fusion_running_free_hears_a_driver_of_any_qos(profile: str, tmp_path: Path) -> None:
    env = loopback_env("ros2", {**os.environ, "ROS_DOMAIN_ID": str(1 + os.getpid() % 90)})
    driver = subprocess.Popen([sys.executable, "-c", DRIVER, profile], env=env, cwd=tmp_path)
    try:
        heard = subprocess.run(
            [sys.executable, "-c", FUSION], env=env, cwd=tmp_path, capture_output=True,
            text=True, timeout=90,
        )  # fmt: skip
    finally:
        driver.kill()
        driver.wait(10)
    assert heard.returncode == 0, heard.stderr[-2000:]
    count, heading = heard.stdout.split()[-2:]
    assert int(count) >= 3 and float(heading) > 45.0, heard.stdout
