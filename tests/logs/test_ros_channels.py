"""Njord's topics in run.mcap as ROS 2 messages: what `ros2 bag play` of the file publishes.

The file is decoded as a ROS 2 tool does it, from the message definitions the file itself
carries (rosbags parses them into an empty typestore), not from seahelm's own conversion.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from seahelm.graph import Graph
from seahelm.logs.mcap_log import CAMERA_VIEW_HZ, RunLog
from seahelm.messages import Image, PoseStamped, TwistStamped
from seahelm.nodes import CAMERA, POSE, TWIST, camera_topic
from seahelm.ros.convert import from_ros
from seahelm.runner import run_scenario
from seahelm.runtime.executor import Executor
from seahelm.scenario import load_scenario

SCENARIO = Path(__file__).parents[1] / "data" / "boat-ahead.yaml"
ROS_TYPES = {
    POSE: ("geometry_msgs/msg/PoseStamped", PoseStamped),
    TWIST: ("geometry_msgs/msg/TwistStamped", TwistStamped),
    CAMERA: ("sensor_msgs/msg/CompressedImage", Image),
}
COMPRESSED = CAMERA + "/compressed"


@pytest.fixture(scope="module")
def logged(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, list[Any]]]:
    """A camera run's run.mcap and the messages published on Njord's topics in that run."""
    scenario = load_scenario(SCENARIO).model_copy(update={"duration_s": 4.0})
    path = tmp_path_factory.mktemp("ros-channels") / "run.mcap"
    published: dict[str, list[Any]] = {topic: [] for topic in ROS_TYPES}
    with RunLog(path, scenario, 0) as log:

        def observe(graph: Graph, executor: Executor) -> None:
            log.attach(graph, executor)
            for topic in published:
                executor.tap(topic, lambda t, m, topic=topic: published[topic].append((t, m)))

        result = run_scenario(scenario, 0, observe=observe)
        log.finish(result.summary)
    assert result.summary["fault"] is None
    return path, published


def _decoded(path: Path) -> dict[str, list[tuple[int, str, Any]]]:
    """(log time, type name, message) of every ROS 2 channel, decoded from its own schema."""
    store = get_typestore(Stores.EMPTY)
    by_topic: dict[str, list[tuple[int, str, Any]]] = {}
    with path.open("rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
            if channel.message_encoding != "cdr":
                continue
            assert schema is not None and schema.encoding == "ros2msg", channel.topic
            if schema.name not in store.types:
                store.register(get_types_from_msg(schema.data.decode(), schema.name))
            msg = store.deserialize_cdr(message.data, schema.name)
            by_topic.setdefault(channel.topic, []).append((message.log_time, schema.name, msg))
    return by_topic


def test_njords_topics_are_ros2_messages_of_the_published_values(
    logged: tuple[Path, dict[str, list[Any]]],
) -> None:
    path, published = logged
    decoded = _decoded(path)
    cameras = load_scenario(SCENARIO).perception.cameras  # each camera's compressed stream
    assert set(decoded) == {POSE, TWIST, *(camera_topic(name) + "/compressed" for name in cameras)}
    for topic in (POSE, TWIST):
        name, kind = ROS_TYPES[topic]
        assert {n for _, n, _ in decoded[topic]} == {name}, topic
        assert len(decoded[topic]) == len(published[topic]) > 10, topic
        for (log_ns, _, ros), (t_s, msg) in zip(decoded[topic], published[topic], strict=True):
            assert log_ns == round(t_s * 1e9)
            stamp = ros.header.stamp
            assert stamp.sec * 10**9 + stamp.nanosec == round(msg.header.stamp_s * 1e9)
            got = from_ros(kind, ros)  # every other field to the bit
            assert dataclasses.replace(got, header=msg.header) == msg
            assert got.header.frame_id == msg.header.frame_id
    pose = decoded[POSE][-1][2]  # Njord's convention: latitude, longitude, heading in degrees
    assert pose.pose.position.x == published[POSE][-1][1].position.x
    assert 0.0 <= pose.pose.position.z < 360.0


def test_camera_frames_are_full_size_jpeg_at_the_view_rate(
    logged: tuple[Path, dict[str, list[Any]]],
) -> None:
    """image_transport's compressed stream of the camera topic: what `republish compressed
    raw` turns back into the frames sent, to JPEG's rounding."""
    path, published = logged
    frames = _decoded(path)[COMPRESSED]
    by_time = {round(t_s * 1e9): msg for t_s, msg in published[CAMERA]}
    assert len(published[CAMERA]) > len(frames) >= 4.0 * CAMERA_VIEW_HZ
    for log_ns, name, ros in frames:
        sent = by_time[log_ns]
        assert name == ROS_TYPES[CAMERA][0] and ros.format == "jpeg"
        assert ros.header.frame_id == sent.header.frame_id
        pixels = cv2.imdecode(np.asarray(ros.data, dtype=np.uint8), cv2.IMREAD_COLOR)
        assert pixels.shape == sent.data.shape
        error = np.abs(pixels.astype(float) - sent.data.astype(float))
        assert error.mean() < 3.0, error.mean()  # grey levels of 255
    gaps_s = np.diff([log_ns for log_ns, _, _ in frames]) * 1e-9
    assert gaps_s.min() >= 1.0 / CAMERA_VIEW_HZ - 0.35  # one frame per view period
