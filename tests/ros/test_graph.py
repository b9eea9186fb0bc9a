"""The graph on ROS 1 and ROS 2, one process per node on the loopback, against the in-process
run of the same seed; the Njord interface as rosgraph lists it; rosbag records it.

Tolerance: the lock step feeds every node exactly what the executor would, so the runs differ
only by header stamps rounded to nanoseconds and yaw through a quaternion: 1 cm on the track,
1e-4 on the commands (m/s, rad/s) and 1e-2 N on the forces, at timeseries.csv's 6 digits.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from seahelm.cli import app
from seahelm.logs.report import read_log, replay
from seahelm.nodes import GOAL
from seahelm.ros.convert import GENERALIZED_FORCE_TYPE
from seahelm.ros.launch import Processes, loopback_env, run_graph

from .bad_goals import BAD_GOALS, ROS1_SENDER, ROS2_SENDER, with_bad_goals
from .conftest import free_port
from .test_convert import NJORD_FORCE_MD5, NJORD_FORCE_MSG

SCENARIO = "paper-single-obstacle"
TRACK_M, COMMAND, FORCE_N = 0.01, 1e-4, 1e-2
RUN_S = 10.0  # simulated seconds of a lock-step run over ROS: about 10 s to start, 0.5 s each


def _table(out: Path) -> np.ndarray:
    return np.genfromtxt(out / "timeseries.csv", delimiter=",", names=True)


def _assert_like_inprocess(ros: Path, duration_s: float, tmp_path: Path) -> None:
    ref = tmp_path / "inprocess"
    expected = run_graph(SCENARIO, "inprocess", ref, duration_s=duration_s, perception="oracle")
    a, b = _table(ref), _table(ros)
    assert len(a) == len(b) == expected["control_steps"] > 0
    assert np.hypot(a["x_true_m"] - b["x_true_m"], a["y_true_m"] - b["y_true_m"]).max() < TRACK_M
    for column in (
        "surge_nominal_mps",
        "yaw_rate_nominal_rps",
        "surge_cmd_mps",
        "yaw_rate_cmd_rps",
    ):
        assert np.abs(a[column] - b[column]).max() < COMMAND, column
    for column in ("surge_force_n", "yaw_moment_nm"):
        assert np.abs(a[column] - b[column]).max() < FORCE_N, column
    # it got under way east, towards waypoint 1 (from rest, speeding up gently: not vacuous)
    assert a["x_true_m"][-1] > 1.0 and a["surge_true_mps"][-1] > 0.1


def _assert_goals_dropped(out: Path, counts: dict[str, int]) -> None:
    """The malformed goals sent during the run were dropped by the one node that reads them,
    counted on /seahelm/dropped and logged; the run itself went on as in-process."""
    assert counts == {"path_planner": len(BAD_GOALS)}
    log = (out / "logs" / "path_planner.log").read_text()
    assert f"path_planner: dropped a message on {GOAL}" in log


@pytest.mark.usefixtures("ros1")
def test_ros1_graph_is_the_inprocess_run_with_malformed_goals_dropped(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    uri = f"http://127.0.0.1:{free_port()}"
    monkeypatch.setenv("ROS_MASTER_URI", uri)
    out = tmp_path / "ros1"
    summary, counts = with_bad_goals(
        "ros1",
        ROS1_SENDER,
        lambda: run_graph(SCENARIO, "ros1", out, duration_s=RUN_S, perception="oracle"),
    )
    assert summary["fault"] is None and summary["sim_time_s"] == pytest.approx(RUN_S - 0.1)
    _assert_like_inprocess(out, RUN_S, tmp_path)  # the dropped goals changed nothing
    _assert_goals_dropped(out, counts)
    assert replay(read_log(out / "run.mcap", None, None)).summary == summary  # seahelm report
    assert {p.name for p in (out / "logs").iterdir()} >= {"rosmaster.log", "path_planner.log"}
    _assert_no_children_left(f"ROS_MASTER_URI={uri}")


@pytest.mark.realtime
@pytest.mark.usefixtures("ros1")
def test_ros1_nodes_run_free_on_ros_time(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """As against Njord's simulator: the nodes step at their rates on /clock, which ours only
    publishes, in real time. The loop closes; latency (and the planner's wall time) make it
    differ from the in-process run: by 3 cm after 12 s in real time and 2.4 m after 30 s at
    twice real time when measured."""
    monkeypatch.setenv("ROS_MASTER_URI", f"http://127.0.0.1:{free_port()}")
    out = tmp_path / "free"
    summary = run_graph(SCENARIO, "ros1", out, duration_s=12.0, free_pace=1.0, perception="oracle")
    assert summary["fault"] is None
    assert summary["wall_time_s"] > 11.5  # paced to real time, not as fast as it can go
    ref = tmp_path / "inprocess"
    run_graph(SCENARIO, "inprocess", ref, duration_s=12.0, perception="oracle")
    a, b = _table(ref), _table(out)
    assert len(b) > 0.8 * len(a)  # the control loop ran at about its 10 Hz
    x = np.interp(a["t_s"], b["t_s"], b["x_true_m"]) - a["x_true_m"]
    y = np.interp(a["t_s"], b["t_s"], b["y_true_m"]) - a["y_true_m"]
    deviation = np.hypot(x, y).max()
    assert deviation < 5.0, deviation
    # the loop closed through ROS: the filtered command and the thrust reached the simulator and
    # the vessel is under way (how far it got in 12 s depends on how long the node processes
    # took to start, which a loaded CI machine stretches: the simulator does not wait for them)
    assert b["surge_cmd_mps"].max() > 0.1 and b["surge_force_n"].max() > 1.0
    assert b["surge_true_mps"][-1] > 0.05


@pytest.mark.usefixtures("ros2")
def test_ros2_graph_is_the_inprocess_run_with_malformed_goals_dropped_and_its_bag_reports_it(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    write_ros2_bag: Callable[[Path, Any, str], Path],
) -> None:
    domain = f"ROS_DOMAIN_ID={100 + os.getpid() % 100}"
    monkeypatch.setenv(*domain.split("="))
    out = tmp_path / "ros2"
    summary: dict[str, Any] = {}

    def watched() -> set[str]:
        run = threading.Thread(
            target=lambda: summary.update(
                run_graph(SCENARIO, "ros2", out, duration_s=RUN_S, perception="oracle")
            )
        )
        run.start()
        bound: set[str] = set()
        while run.is_alive():  # every socket of every process, while they run: loopback only
            bound |= _bound_addresses(_pids_with(domain) - {os.getpid()})
            time.sleep(0.5)
        run.join()
        return bound

    bound, counts = with_bad_goals("ros2", ROS2_SENDER, watched)
    assert bound and bound <= LOOPBACK, bound
    assert summary["fault"] is None and summary["sim_time_s"] == pytest.approx(RUN_S - 0.1)
    _assert_like_inprocess(out, RUN_S, tmp_path)  # the dropped goals changed nothing
    _assert_goals_dropped(out, counts)
    _assert_no_children_left(domain)
    # seahelm report of a ROS 2 bag of the run: the topics as they crossed ROS 2 (the simulator
    # logged what it received), in the storage ros2 bag record writes by default
    bag = write_ros2_bag(tmp_path / "bag", read_log(out / "run.mcap").messages, "mcap")
    args = ["report", str(bag), "--scenario", SCENARIO, "--out", str(tmp_path / "report")]
    done = CliRunner().invoke(app, args)
    assert done.exit_code == 0, done.output
    again = json.loads((tmp_path / "report" / "summary.json").read_text())
    assert again["control_steps"] == summary["control_steps"] > 0
    # this bag holds seahelm's topics, not /nav/pose and /nav/twist: their silences are unknown
    assert again["pose_silence_max_s"] is None and again["twist_silence_max_s"] is None
    for key, value in summary.items():
        if key in ("wall_time_s", "real_time_factor", "pose_silence_max_s", "twist_silence_max_s"):
            continue  # the run's wall clock, and the sensor topics: not in this bag
        if isinstance(value, float):
            assert again[key] == pytest.approx(value, rel=1e-9, abs=1e-6), key
        else:
            assert again[key] == value, key


def _assert_no_children_left(variable: str) -> None:
    assert _pids_with(variable) - {os.getpid()} == set()  # rosmaster and every node stopped


NJORD = {
    "/nav/pose": "geometry_msgs/PoseStamped",
    "/nav/twist": "geometry_msgs/TwistStamped",
    "/optical/Front/image_raw": "sensor_msgs/Image",
    "/force_control": GENERALIZED_FORCE_TYPE,
    "/clock": "rosgraph_msgs/Clock",
    "/sim/ground_truth": "nav_msgs/Odometry",
    "/seahelm/state": "nav_msgs/Odometry",
    "/seahelm/cmd_vel": "geometry_msgs/TwistStamped",
    "/seahelm/obstacles": "std_msgs/String",
}


LOOPBACK = {"0100007F", "00000000000000000000000001000000"}  # 127.0.0.1, ::1 in /proc/net


def _bound_addresses(pids: set[int]) -> set[str]:
    """The local addresses of the TCP servers and bound UDP sockets of ``pids`` (as /proc has
    them: hex)."""
    inodes = set()
    for pid in pids:
        try:
            for fd in os.listdir(f"/proc/{pid}/fd"):
                target = os.readlink(f"/proc/{pid}/fd/{fd}")
                if target.startswith("socket:["):
                    inodes.add(target[8:-1])
        except OSError:
            continue
    addresses = set()
    for table in ("tcp", "tcp6", "udp", "udp6"):
        for line in Path(f"/proc/net/{table}").read_text().splitlines()[1:]:
            fields = line.split()
            address, port = fields[1].rsplit(":", 1)
            server = fields[3] == "0A" if table.startswith("tcp") else port != "0000"
            if server and fields[9] in inodes:
                addresses.add(address)
    return addresses


def _pids_with(variable: str) -> set[int]:
    """The processes whose environment holds ``variable`` (NAME=VALUE)."""
    pids = set()
    for pid in os.listdir("/proc"):
        if pid.isdigit():
            try:
                if variable.encode() in Path(f"/proc/{pid}/environ").read_bytes().split(b"\0"):
                    pids.add(int(pid))
            except OSError:
                continue
    return pids


def _group(pid: int) -> int | None:
    try:
        return os.getpgid(pid)
    except OSError:
        return None


NJORD_SUBSCRIBER = """
import sys, time
from seahelm.ros.ros1 import use_debian_messages

use_debian_messages()
from genpy.dynamic import generate_dynamic
import rospy

cls = generate_dynamic("ros_clients/GeneralizedForce", sys.argv[1])["ros_clients/GeneralizedForce"]
rospy.init_node("njord_bridge_test")
got = []
rospy.Subscriber("/force_control", cls, got.append)
deadline = time.monotonic() + 90.0
while not any(m.x != 0.0 for m in got) and time.monotonic() < deadline:
    time.sleep(0.05)
print(cls._md5sum, len(got), max((m.x for m in got), default=0.0))
"""


@pytest.mark.usefixtures("ros1")
def test_ros1_topics_are_njords_and_rosbag_records_them(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import rosgraph
    from rosbags.highlevel import AnyReader

    port = free_port()
    uri = f"http://127.0.0.1:{port}"
    monkeypatch.setenv("ROS_MASTER_URI", uri)
    env = loopback_env("ros1")
    procs = Processes(tmp_path / "test-logs", env)
    out = tmp_path / "run"
    seen: dict[str, str] = {}
    listening: set[str] = set()
    try:
        procs.start_master(uri)
        bag = tmp_path / "run.bag"
        procs.start("rosbag", ["rosbag", "record", "-O", str(bag), *NJORD, "/seahelm/path"])
        # a subscriber with the class Njord's package builds from its six float32 lines
        njord = subprocess.Popen(
            [sys.executable, "-c", NJORD_SUBSCRIBER, NJORD_FORCE_MSG],
            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        master = rosgraph.Master("/seahelm_test", master_uri=uri)
        # rosbag opens its bag at its first message: the run starts once it has subscribed (a
        # run that began before lost its messages on a loaded machine, and no bag was written)
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline:
            subscribed = {topic for topic, nodes in master.getSystemState()[1] if nodes}
            if set(NJORD) <= subscribed:
                break
            time.sleep(0.1)
        result: dict[str, Any] = {}
        run = threading.Thread(
            target=lambda: result.update(
                run_graph(SCENARIO, "ros1", out, duration_s=8.0, perception="camera")
            )
        )
        run.start()
        while run.is_alive() and not set(NJORD) <= set(seen):
            seen = dict(master.getTopicTypes())
            time.sleep(0.2)
        if run.is_alive():
            # rosbag record runs roscpp, which binds every interface: the test's, not seahelm's
            rosbag_group = procs.children[-1][1].pid
            ours = {p for p in _pids_with(f"ROS_MASTER_URI={uri}") if _group(p) != rosbag_group}
            listening = _bound_addresses(ours)
        run.join()
        assert result["fault"] is None
        rosbag = procs.children[-1][1]
        os.killpg(rosbag.pid, signal.SIGINT)
        rosbag.wait(20)
        received, errors = njord.communicate(timeout=90)
    finally:
        procs.stop()
    assert njord.returncode == 0, errors[-2000:]
    md5sum, count, surge_force_n = received.split()
    assert md5sum == NJORD_FORCE_MD5 and int(count) > 0 and float(surge_force_n) > 0.0, received
    assert {topic: seen.get(topic) for topic in NJORD} == NJORD
    assert listening and listening <= LOOPBACK  # rosmaster's and every node's servers
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        md5 = {c.topic: c.digest for c in reader.connections}
    # /seahelm/path: the run's one path, published at t = 0, perhaps before rosbag subscribed
    assert set(counts) == {*NJORD, "/seahelm/path"} and min(counts.values()) > 0, counts
    assert md5["/force_control"] == NJORD_FORCE_MD5  # Njord's six float32
    assert counts["/nav/pose"] >= 5 * 4  # 5 Hz for most of the 8 s


@pytest.mark.usefixtures("ros1")
def test_ros1_launch_file_runs_the_graph(tmp_path: Path) -> None:
    from importlib.resources import files

    package = Path(str(files("seahelm.ros") / "ros1_package"))
    port = free_port()
    env = loopback_env("ros1", {**os.environ, "ROS_MASTER_URI": f"http://127.0.0.1:{port}"})
    env["ROS_PACKAGE_PATH"] = str(package)
    env["SEAHELM_PYTHON"] = sys.executable
    out = tmp_path / "launch"
    launched = subprocess.run(
        ["roslaunch", "-p", str(port), "seahelm", "seahelm.launch", "duration:=5", f"out:={out}"],
        env=env,
        capture_output=True,
        timeout=120,
        check=False,
    )
    assert launched.returncode == 0, launched.stdout[-2000:]
    assert (out / "summary.json").exists() and len(_table(out)) == 50


LATE_SUBSCRIBER = """
from seahelm.messages import Header, Twist, TwistStamped, Vector3
from seahelm.ros.convert import ros_type
from seahelm.ros.ros1 import Ros1Transport, use_debian_messages

use_debian_messages()
import rospy

rospy.init_node("latch_test")
transport = Ros1Transport()
publish = transport.publisher("/seahelm/latched", TwistStamped)
rospy.sleep(0.5)
zero = Vector3(0.0, 0.0, 0.0)
publish(TwistStamped(Header(0.0, "base_link"), Twist(Vector3(0.7, 0.0, 0.0), zero)))
rospy.sleep(0.5)  # nobody listens yet: only a latched publisher keeps the message
cls = transport.types.get(ros_type(TwistStamped))
print(rospy.wait_for_message("/seahelm/latched", cls, timeout=5.0).twist.linear.x)
"""


@pytest.mark.usefixtures("ros1")
def test_ros1_publishers_latch_for_late_subscribers(tmp_path: Path) -> None:
    """rosbag record or rostopic echo started after a message (the one path of a calm run)
    still gets it, as on ROS 2 (transient local)."""
    uri = f"http://127.0.0.1:{free_port()}"
    env = loopback_env("ros1", {**os.environ, "ROS_MASTER_URI": uri})
    procs = Processes(tmp_path / "test-logs", env)
    try:
        procs.start_master(uri)
        done = subprocess.run(
            [sys.executable, "-c", LATE_SUBSCRIBER], env=env, capture_output=True, text=True,
            timeout=60,
        )  # fmt: skip
    finally:
        procs.stop()
    assert done.returncode == 0, done.stderr[-2000:]
    assert float(done.stdout.strip().splitlines()[-1]) == 0.7


def _vessel_side(procs: Processes, out: Path, *clock: str) -> subprocess.Popen[bytes]:
    """`seahelm graph --runtime ros2 --no-simulator`, as a user starts it."""
    argv = [sys.executable, "-m", "seahelm", "graph", SCENARIO, "--runtime", "ros2"]
    argv += ["--no-simulator", *clock, "--perception", "oracle", "--out", str(out)]
    return procs.start("vessel", argv)


def _interrupt_and_wait(proc: subprocess.Popen[bytes]) -> int:
    """Ctrl-C, as a user stops it (the command's own process group: its children are not)."""
    assert proc.poll() is None  # it serves until stopped
    os.killpg(proc.pid, signal.SIGINT)
    return proc.wait(30)


@pytest.mark.realtime
@pytest.mark.usefixtures("ros2")
def test_ros2_vessel_side_runs_free_against_another_simulator(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """As against Njord's simulator: only the vessel-side nodes, on ROS time; the other
    simulator (seahelm's, started on its own) publishes /clock at twice real time and Njord's
    topics. The loop closes through ROS 2."""
    domain = f"ROS_DOMAIN_ID={100 + (os.getpid() + 33) % 100}"
    monkeypatch.setenv(*domain.split("="))
    procs = Processes(tmp_path / "test-logs", loopback_env("ros2"))
    try:
        vessel = _vessel_side(procs, tmp_path / "vessel")
        sim = procs.start(
            "other-simulator",
            [sys.executable, "-m", "seahelm.ros.ros2", "simulator", SCENARIO,
             "--perception", "oracle", "--duration", "10", "--pace", "2.0",
             "--out", str(tmp_path / "sim")],
        )  # fmt: skip
        assert sim.wait(180) == 0, procs.tail("other-simulator")
        assert _interrupt_and_wait(vessel) == 0, procs.tail("vessel")
    finally:
        procs.stop()
    b = _table(tmp_path / "sim")
    assert b["surge_cmd_mps"].max() > 0.1 and b["surge_force_n"].max() > 1.0
    logs = {p.name for p in (tmp_path / "vessel" / "logs").iterdir()}
    assert logs >= {"sensor_fusion.log", "path_planner.log", "inner_loop.log"}
    assert "simulator.log" not in logs
    _assert_no_children_left(domain)


COUNT_FORCES = """
import time
from seahelm.messages import GeneralizedForce
from seahelm.nodes import FORCE
from seahelm.ros.ros2 import Ros2Transport

transport = Ros2Transport("force_counter")
got = []
transport.subscribe(FORCE, GeneralizedForce, got.append)
deadline = time.monotonic() + 60.0
while len(got) < 40 and time.monotonic() < deadline:
    time.sleep(0.05)
print(len(got))
transport.close()
"""


@pytest.mark.usefixtures("ros2")
def test_ros2_vessel_side_on_the_wall_clock_steps_without_clock(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """As on a vessel: nobody publishes /clock, and with --wall-time the nodes step all the
    same (inner_loop publishes its zero force at each step until it has a command; on ROS
    time without /clock it would step once)."""
    domain = f"ROS_DOMAIN_ID={100 + (os.getpid() + 66) % 100}"
    monkeypatch.setenv(*domain.split("="))
    env = loopback_env("ros2")
    procs = Processes(tmp_path / "test-logs", env)
    try:
        vessel = _vessel_side(procs, tmp_path / "vessel", "--wall-time")
        counted = subprocess.run(
            [sys.executable, "-c", COUNT_FORCES], env=env, capture_output=True, text=True,
            timeout=120,
        )  # fmt: skip
        assert _interrupt_and_wait(vessel) == 0, procs.tail("vessel")
    finally:
        procs.stop()
    assert counted.returncode == 0, counted.stderr[-2000:]
    assert int(counted.stdout.strip().splitlines()[-1]) >= 40
    _assert_no_children_left(domain)
