"""run.mcap of every run, `seahelm report` from it (or from a ROS 1 bag), `seahelm run --live`."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.reader import make_reader
from typer.testing import CliRunner

from seahelm.cli import app
from seahelm.errors import SeahelmError
from seahelm.graph import Graph
from seahelm.logs.mcap_log import RunLog
from seahelm.logs.report import read_log, replay
from seahelm.runner import Recorder, run_scenario
from seahelm.runtime.executor import Executor
from seahelm.scenario import load_scenario
from seahelm.summary import COLUMNS, WALL_CLOCK_FIGURES

SCENARIO = Path(__file__).parents[1] / "data" / "boat-ahead.yaml"
# what seahelm.runner.Recorder reads, lossless, and the Foxglove views
LOSSLESS = {
    "/sim/ground_truth": "seahelm.Odometry",
    "/seahelm/state": "seahelm.Odometry",
    "/seahelm/cmd_vel": "seahelm.TwistStamped",
    "/force_control": "seahelm.GeneralizedForce",
    "/sim/obstacles": "seahelm.ObstacleArray",
    "/seahelm/mission": "seahelm.MissionStatus",
    "/seahelm/path": "seahelm.BSplinePath",
    "/seahelm/planner": "seahelm.PlannerStatus",
    "/seahelm/detections": "seahelm.ObstacleArray",
    "/seahelm/obstacles": "seahelm.ObstacleArray",
    "/seahelm/safety": "seahelm.SafetyStatus",
}
VIEWS = {
    "/viz/vessel/true": "foxglove.PoseInFrame",
    "/viz/vessel/estimate": "foxglove.PoseInFrame",
    "/viz/gnss": "foxglove.LocationFix",
    "/viz/path": "foxglove.SceneUpdate",
    "/viz/obstacles": "foxglove.SceneUpdate",
    "/viz/tracks": "foxglove.SceneUpdate",
    "/viz/camera/image": "foxglove.CompressedImage",
    "/viz/camera/annotations": "foxglove.ImageAnnotations",
}
WALL_NS = 1_765_000_000 * 10**9  # a wall-clock time in 2025, as a bag's record time
WALL_CLOCK = WALL_CLOCK_FIGURES


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "seahelm", *args], capture_output=True, text=True, timeout=120
    )


@pytest.fixture(scope="module")
def camera_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """`seahelm run` of SCENARIO: the folder of its outputs."""
    tmp = tmp_path_factory.mktemp("camera-run")
    done = CliRunner().invoke(app, ["run", str(SCENARIO), "--quiet", "--out", str(tmp / "out")])
    assert done.exit_code == 0, done.output
    return tmp / "out"


def _read(path: Path) -> dict[str, list[tuple[Any, Any, Any]]]:
    """Every message of an MCAP file by topic (the reader needs the file's summary: closed)."""
    by_topic: dict[str, list[tuple[Any, Any, Any]]] = {}
    with path.open("rb") as f:
        reader = make_reader(f, validate_crcs=True)
        assert reader.get_summary() is not None
        for schema, channel, message in reader.iter_messages():
            by_topic.setdefault(channel.topic, []).append((schema, channel, message))
    return by_topic


def _protobuf(schema: Any, data: bytes) -> Any:
    """Decode a Foxglove-schema message with the FileDescriptorSet its channel carries."""
    pool = descriptor_pool.DescriptorPool()
    for file in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
        pool.Add(file)
    kind = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))
    return kind.FromString(data)


def test_run_mcap_has_every_channel_with_messages(camera_run: Path) -> None:
    by_topic = _read(camera_run / "run.mcap")
    for topic, name in {**LOSSLESS, **VIEWS}.items():
        assert by_topic.get(topic), f"no messages on {topic}"
        schema, channel, _ = by_topic[topic][0]
        assert schema.name == name, topic
    for topic in LOSSLESS:  # JSON that Foxglove plots: field names of the seahelm message
        schema, channel, message = by_topic[topic][-1]
        assert (schema.encoding, channel.message_encoding) == ("jsonschema", "json")
        assert set(json.loads(message.data)) == set(json.loads(schema.data)["properties"])
    # the views agree with the lossless messages they show
    truth = {m.log_time: json.loads(m.data) for _, _, m in by_topic["/sim/ground_truth"]}
    schema, _, message = by_topic["/viz/vessel/true"][-1]
    pose = _protobuf(schema, message.data).pose
    assert pose.position.x == truth[message.log_time]["x_world_m"]
    schema, _, message = by_topic["/viz/obstacles"][-1]
    entities = {e.id: e for e in _protobuf(schema, message.data).entities}
    assert len(entities["true"].lines) == 1 and len(entities["ellipses"].lines) >= 1
    assert len(entities["estimated"].lines) >= 1
    schema, _, message = by_topic["/viz/tracks"][-1]
    tracks = {e.id: e for e in _protobuf(schema, message.data).entities}
    assert set(tracks) == {"own"}  # the boat lies still: no track of it
    # camera frames: half-size JPEG at 1 Hz, each with the true and the detected boxes
    frames = by_topic["/viz/camera/image"]
    assert 6 <= len(frames) <= 9
    schema, _, message = frames[-1]
    image = _protobuf(schema, message.data)
    assert image.format == "jpeg"
    pixels = cv2.imdecode(np.frombuffer(image.data, np.uint8), cv2.IMREAD_COLOR)
    assert pixels.shape == (180, 320, 3)
    annotations = by_topic["/viz/camera/annotations"]
    schema, _, message = annotations[-1]
    marks = _protobuf(schema, message.data)
    assert len(marks.points) >= 2 and all(len(p.points) == 4 for p in marks.points)
    assert marks.timestamp.SerializeToString() == image.timestamp.SerializeToString()


def test_report_reproduces_the_summary_and_table(camera_run: Path, tmp_path: Path) -> None:
    done = CliRunner().invoke(app, ["report", str(camera_run / "run.mcap"), "--out", str(tmp_path)])
    assert done.exit_code == 0, done.output
    run = json.loads((camera_run / "summary.json").read_text())
    again = json.loads((tmp_path / "summary.json").read_text())
    assert run["detections"] > 0 and run["control_steps"] > 50
    assert {k: v for k, v in again.items() if k not in WALL_CLOCK} == {
        k: v for k, v in run.items() if k not in WALL_CLOCK
    }
    assert (tmp_path / "timeseries.csv").read_text() == (camera_run / "timeseries.csv").read_text()
    assert (tmp_path / "trajectory.png").stat().st_size > 0
    assert (tmp_path / "control.png").stat().st_size > 0


def test_the_scene_holds_each_boats_track_and_the_report_replays_the_tracks(
    tmp_path: Path,
) -> None:
    """/viz/tracks: a line strip of where each boat has been, from its start to where it is
    at the message's time; `seahelm report` of the log has the run's tracks, row for row."""
    scenario = load_scenario("head-on").model_copy(update={"duration_s": 40.0})
    with RunLog(tmp_path / "run.mcap", scenario, 0, "oracle") as log:
        result = run_scenario(scenario, 0, "oracle", observe=log.attach)
        log.finish(result.summary)
    (start,) = scenario.obstacles
    (boat,) = result.obstacles
    messages = _read(tmp_path / "run.mcap")["/viz/tracks"]
    assert 35 <= len(messages) <= 41  # 1 Hz
    schema, _, message = messages[-1]
    entities = {e.id: e for e in _protobuf(schema, message.data).entities}
    assert set(entities) == {"own", f"boat/{boat.id}"}
    (line,) = entities[f"boat/{boat.id}"].lines
    t_s = message.log_time * 1e-9
    # a straight course at the scenario's velocity: two points, the start and the boat now
    assert [(p.x, p.y) for p in line.points] == [
        pytest.approx((start.east_m, start.north_m)),
        pytest.approx((start.east_m + start.velocity.east_mps * t_s, start.north_m)),
    ]
    (own,) = entities["own"].lines
    assert own.points[0].x == pytest.approx(scenario.vessel.start.east_m, abs=0.1)
    again = replay(read_log(tmp_path / "run.mcap"))
    assert set(again.tracks) == set(result.tracks) == {boat.id}
    # the same rows; the times as logged, in nanoseconds
    np.testing.assert_allclose(again.tracks[boat.id], result.tracks[boat.id], rtol=0, atol=1e-9)


def test_report_of_a_bad_log_is_one_line_and_exit_2(tmp_path: Path) -> None:
    done = _cli("report", str(tmp_path / "missing.mcap"))
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "missing.mcap" in done.stderr, done.stderr
    (tmp_path / "junk.mcap").write_bytes(b"not a log at all")
    (tmp_path / "cut.mcap").write_bytes(b"\x89MCAP0\r\n" + b"\x00" * 40)
    (tmp_path / "cut.bag").write_bytes(b"#ROSBAG V2.0\n" + b"\x00" * 40)
    for path in (tmp_path / "junk.mcap", tmp_path / "cut.mcap", tmp_path / "cut.bag"):
        scenario = load_scenario("open-water") if path.suffix == ".bag" else None
        with pytest.raises(SeahelmError, match=str(path)) as error:
            read_log(path, scenario)
        assert "\n" not in str(error.value)


def test_a_run_that_faults_leaves_a_closed_readable_log(
    tmp_path: Path, fusion_fails_at: Callable[[float], None]
) -> None:
    fusion_fails_at(3.0)
    done = CliRunner().invoke(app, ["run", "open-water", "--quiet", "--out", str(tmp_path)])
    assert done.exit_code == 1, done.output
    by_topic = _read(tmp_path / "run.mcap")
    last = max(m.log_time for _, _, m in by_topic["/seahelm/state"])
    assert 2.8e9 <= last < 3.0e9  # everything up to the fault, nothing after it
    assert by_topic["/viz/vessel/true"] and by_topic["/seahelm/safety"]
    result = replay(read_log(tmp_path / "run.mcap"))
    assert result.summary["fault"] == "RuntimeError at t=3.00 s: simulated bug"
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert result.summary == summary


def _listening(port: int) -> list[str]:
    """Local addresses (hex, as /proc/net/tcp*) of the sockets that listen on ``port``."""
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, _, hex_port = local.rpartition(":")
            if state == "0A" and int(hex_port, 16) == port:  # 0A: LISTEN
                found.append(address)
    return found


def test_live_serves_foxglove_on_loopback_only_and_paces_the_run(tmp_path: Path) -> None:
    scenario = load_scenario("open-water").model_copy(update={"duration_s": 1.6})
    with RunLog(tmp_path / "run.mcap", scenario, 0, live_port=0, live_rate=4.0) as log:
        port = log.live_port
        assert port is not None
        assert _listening(port) == ["0100007F"]  # 127.0.0.1, and nothing else
        with socket.create_connection(("127.0.0.1", port), timeout=5.0) as client:
            client.sendall(
                b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\n"
                b"Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                b"Sec-WebSocket-Version: 13\r\nSec-WebSocket-Protocol: foxglove.sdk.v1\r\n\r\n"
            )
            reply = client.recv(4096)
            assert reply.startswith(b"HTTP/1.1 101"), reply
            start = time.perf_counter()
            result = run_scenario(scenario, 0, observe=log.attach)
            wall = time.perf_counter() - start
            client.settimeout(5.0)
            received = client.recv(65536)
    assert result.summary["fault"] is None
    assert wall >= 1.5 / 4.0  # 1.6 s of simulated time at 4x real time
    assert b"serverInfo" in reply + received or b"advertise" in received


def _assert_same_figures(again: dict[str, Any], summary: dict[str, Any]) -> None:
    """Every figure of ``summary`` but the wall-clock ones, to a bag's float rounding."""
    for key, value in summary.items():
        if key in WALL_CLOCK:
            continue
        if isinstance(value, float):
            assert again[key] == pytest.approx(value, rel=1e-9, abs=1e-5), key
        else:
            assert again[key] == value, key


def test_report_reads_a_ros1_bag_of_the_same_messages(tmp_path: Path) -> None:
    """A bag as `rosbag record` writes it: ROS types, wall-clock record times in publication
    order (the replay takes each message's own stamp)."""
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    from seahelm.ros.convert import RosbagsTypes, to_ros

    scenario = load_scenario("paper-single-obstacle").model_copy(update={"duration_s": 20.0})
    types = RosbagsTypes(get_typestore(Stores.ROS1_NOETIC))
    published: list[tuple[float, str, Any]] = []

    def observe(graph: Graph, executor: Executor) -> None:
        recorder = Recorder(graph)  # what the recorder reads, the sensor topics too
        for topic in {**recorder.taps(), **recorder.sensor_taps()}:
            executor.tap(topic, lambda t, m, topic=topic: published.append((t, topic, m)))

    result = run_scenario(scenario, 0, observe=observe)
    bag = tmp_path / "run.bag"
    with Writer(bag) as writer:
        connections: dict[str, Any] = {}
        for i, (t_s, topic, msg) in enumerate(published):
            ros = to_ros(msg, types)
            if topic not in connections:
                connections[topic] = writer.add_connection(
                    topic, ros.__msgtype__, typestore=types.store
                )
            raw = types.store.serialize_ros1(ros, ros.__msgtype__)
            writer.write(
                connections[topic], WALL_NS + round(t_s * 1e9) + i, raw
            )  # publication order
    again = replay(read_log(bag, scenario))
    assert again.table.shape == result.table.shape
    np.testing.assert_allclose(again.table, result.table, rtol=1e-9, atol=1e-5)
    _assert_same_figures(again.summary, result.summary)
    assert again.summary["control_steps"] == len(again.table) > 100
    assert again.table[-1, COLUMNS.index("t_s")] == pytest.approx(scenario.duration_s - 0.1)


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_report_reads_a_ros2_bag_of_the_same_messages(
    tmp_path: Path, storage: str, write_ros2_bag: Callable[[Path, Any, str], Path]
) -> None:
    """A rosbag2 as `ros2 bag record` writes it, read as its folder and as its storage file."""
    scenario = load_scenario("paper-single-obstacle").model_copy(update={"duration_s": 20.0})
    published: list[tuple[float, str, Any]] = []

    def observe(graph: Graph, executor: Executor) -> None:
        recorder = Recorder(graph)  # what the recorder reads, the sensor topics too
        for topic in {**recorder.taps(), **recorder.sensor_taps()}:
            executor.tap(topic, lambda t, m, topic=topic: published.append((t, topic, m)))

    result = run_scenario(scenario, 0, observe=observe)
    bag = write_ros2_bag(tmp_path / "bag", published, storage)
    (file,) = (p for p in bag.iterdir() if p.suffix in (".mcap", ".db3"))
    for log in (bag, file):
        again = replay(read_log(log, scenario))
        np.testing.assert_allclose(again.table, result.table, rtol=1e-9, atol=1e-5)
        _assert_same_figures(again.summary, result.summary)
        assert again.summary["control_steps"] == len(again.table) > 100
    with pytest.raises(SeahelmError, match="holds no scenario"):
        read_log(file)
