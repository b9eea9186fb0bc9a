"""The inner loop of a ROS graph drives a Gemini directly, without Njord's ROS bridge:
``seahelm-node inner_loop ... --free --gemini HOST:PORT`` sends each force by ApplyForce."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from seahelm.gemini.force_service import ForceServer
from seahelm.messages import GeneralizedForce
from seahelm.ros.launch import loopback_env


@pytest.mark.usefixtures("ros2")
def test_the_ros_inner_loop_sends_its_forces_by_apply_force(tmp_path: Path) -> None:
    got: list[GeneralizedForce] = []
    env = loopback_env("ros2", {**os.environ, "ROS_DOMAIN_ID": str(1 + (os.getpid() + 20) % 90)})
    with ForceServer(got.append) as server:
        node = subprocess.Popen(
            [sys.executable, "-m", "seahelm.ros.ros2", "inner_loop", "open-water", "--free",
             "--wall-time", "--gemini", f"127.0.0.1:{server.port}"],
            env=env, cwd=tmp_path, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        try:
            deadline = time.monotonic() + 60.0
            while len(got) < 10 and node.poll() is None and time.monotonic() < deadline:
                time.sleep(0.1)
        finally:
            node.kill()
            _, errors = node.communicate(timeout=10)
    # with no command yet the inner loop asks for no force, 20 times a second, through gRPC
    assert len(got) >= 10, errors[-2000:]
    assert all(f == GeneralizedForce() for f in got)


@pytest.mark.usefixtures("ros2")
def test_only_the_inner_loop_running_free_sends_to_gemini(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "seahelm.ros.ros2", "path_planner", "open-water", "--free",
         "--gemini", "127.0.0.1:1"],
        cwd=tmp_path, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 2 and "--gemini: expected the inner_loop node" in done.stderr
