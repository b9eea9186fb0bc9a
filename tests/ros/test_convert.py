"""Round trips of every seahelm message through its ROS type, on each flavour of ROS classes:
rosbags' ROS 1 and ROS 2 typestores (always), genpy classes generated from the ROS 1
definitions (ROS 1 installed), rclpy's classes (ROS 2 installed). Each goes through the wire
format (ROS 1 serialization or CDR), not only through the Python objects."""

from __future__ import annotations

import dataclasses
import hashlib
import io
import math
from typing import Any

import numpy as np
import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

import seahelm.messages as M  # noqa: N812
from seahelm.ros.convert import (
    GENERALIZED_FORCE_MSG,
    GENERALIZED_FORCE_TYPE,
    ConversionError,
    RosbagsTypes,
    from_json,
    from_ros,
    ros_type,
    to_json,
    to_ros,
)

RNG = np.random.default_rng(7)
SAMPLES: dict[type, Any] = {
    M.PoseStamped: M.PoseStamped(
        M.Header(12.3456789, "gnss"),
        M.Point(63.4305, 10.3951, 271.5),
        M.Quaternion(0.0, 0.0, 0.0, 1.0),
    ),
    M.TwistStamped: M.TwistStamped(
        M.Header(1e6 + 0.25), M.Twist(M.Vector3(1.1, -0.2, 0.0), M.Vector3(0.0, 0.0, -0.07))
    ),
    M.GeneralizedForce: M.GeneralizedForce(61.5, -3.25, 0.5, 0.125, -1.0, 17.0),
    M.Odometry: M.Odometry(42.05, 512.5, -3.75, -2.9, 0.97, -0.05, 0.031, position_std_m=0.31),
    M.Image: M.Image(
        M.Header(3.0, "camera_front"),
        54,
        96,
        "bgr8",
        RNG.integers(0, 256, (54, 96, 3), dtype=np.uint8),
    ),
    M.ObstacleArray: M.ObstacleArray(
        7.5,
        (
            M.Obstacle(0, 550.0, 0.0, 0.5235987755982988, 12.0, 4.0),
            M.Obstacle(3, -1.5, 2e-17, -3.0, 8.0, 3.0, 0.4, -0.1),
        ),
    ),
    M.BSplinePath: M.BSplinePath(
        1.0,
        4,
        3,
        (0.0, 0.0, 0.0, 0.0, 10.5, 21.0, 21.0, 21.0, 21.0),
        ((0.0, 0.0), (3.5, 0.1), (7.0, 0.3), (10.5, 0.2), (14.0, 0.0), (21.0, 0.0)),
    ),
    M.SafetyStatus: M.SafetyStatus(2.0, True, (0.75, math.inf, 1e-12), "solved", 1.0, -0.02),
    M.MissionGoal: M.MissionGoal(9.0, ((100.0, 5.0), (150.25, -20.0))),
    M.MissionStatus: M.MissionStatus(10.0, 1, False, 0.33, 123.4),
    M.MissionProgress: M.MissionProgress(10.1, 2, False, 7, 1.5707963267948966),
    M.PlannerStatus: M.PlannerStatus(11.0, 5, 38.2, "Solve_Succeeded", True, "none", True),
    M.FusionStatus: M.FusionStatus(11.1, 3, 1, 42),
    M.CameraTruth: M.CameraTruth(
        12.0, (0, 2), RNG.random((2, 4)), RNG.random((2, 4, 2)), RNG.random(2)
    ),
    M.CameraDetections: M.CameraDetections(
        12.0, RNG.random((1, 6)), RNG.random((5, 2)), np.zeros((0, 2))
    ),
}
PARTS = {M.Header, M.Point, M.Quaternion, M.Vector3, M.Twist, M.Obstacle}


def same(a: Any, b: Any) -> bool:
    """Equal up to the nanosecond of a stamp and the rounding of yaw through a quaternion."""
    if dataclasses.is_dataclass(a):
        return type(a) is type(b) and all(
            same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a)
        )
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and bool(np.array_equal(a, b))
    if isinstance(a, tuple):
        return isinstance(b, tuple) and len(a) == len(b) and all(map(same, a, b))
    if isinstance(a, float) and not isinstance(b, bool):
        return a == b or abs(a - b) <= 1e-9 * max(1.0, abs(a))
    return type(a) is type(b) and a == b


def expected(msg: Any) -> Any:
    """What comes back: nav_msgs/Odometry carries no acceleration."""
    if isinstance(msg, M.Odometry):
        return dataclasses.replace(msg, ax_world_mps2=0.0, ay_world_mps2=0.0)
    return msg


def test_every_message_has_a_sample() -> None:
    messages = {getattr(M, n) for n in M.__all__} - PARTS
    assert messages == set(SAMPLES)
    for kind in messages:
        assert ros_type(kind)  # every message has a ROS type


@pytest.mark.parametrize("kind", list(SAMPLES), ids=lambda k: k.__name__)
@pytest.mark.parametrize("store", [Stores.ROS1_NOETIC, Stores.ROS2_KILTED], ids=["ros1", "ros2"])
def test_round_trip_through_rosbags_wire_format(kind: type, store: Stores) -> None:
    ros2 = store is Stores.ROS2_KILTED
    typestore = get_typestore(store)
    types = RosbagsTypes(typestore)
    ros = to_ros(SAMPLES[kind], types, ros2=ros2)
    name = ros.__msgtype__
    assert name == ros_type(kind, ros2).replace("/", "/msg/")
    if ros2:
        wire = typestore.deserialize_cdr(typestore.serialize_cdr(ros, name), name)
    else:
        wire = typestore.deserialize_ros1(typestore.serialize_ros1(ros, name), name)
    back = from_ros(kind, wire)
    assert same(expected(SAMPLES[kind]), back), back


def test_odometry_fields_follow_ros_conventions() -> None:
    types = RosbagsTypes(get_typestore(Stores.ROS1_NOETIC))
    ros = to_ros(SAMPLES[M.Odometry], types)
    q = ros.pose.pose.orientation
    assert (ros.header.frame_id, ros.child_frame_id) == ("world", "base_link")
    assert math.isclose(2.0 * math.atan2(q.z, q.w), -2.9)
    assert ros.pose.covariance[0] == ros.pose.covariance[7] == pytest.approx(0.31**2)
    assert ros.twist.twist.linear.x == 0.97 and ros.twist.twist.angular.z == 0.031
    assert (ros.header.stamp.sec, ros.header.stamp.nanosec) == (42, 50_000_000)


#: Njord's ros_clients/msg/GeneralizedForce.msg, as its repository writes it
NJORD_FORCE_MSG = "float32 x\nfloat32 y\nfloat32 z\nfloat32 k\nfloat32 m\nfloat32 n\n"
NJORD_FORCE_MD5 = "08274a210ed890f8a1e3089a4fd962ac"


def test_njords_force_md5sum_is_that_of_its_six_float32_lines() -> None:
    """ROS 1's md5sum of a message of builtin fields: the md5 of its "TYPE NAME" lines."""
    text = "\n".join(line for line in NJORD_FORCE_MSG.splitlines())
    assert hashlib.md5(text.encode()).hexdigest() == NJORD_FORCE_MD5


def test_generalized_force_is_njords_wire_format() -> None:
    """ROS 1: Njord's type, six little-endian float32 in the order x y z k m n (24 bytes);
    ROS 2 (as Wrench): the same values as float64."""
    force = SAMPLES[M.GeneralizedForce]
    values = [force.x, force.y, force.z, force.k, force.m, force.n]
    ros1 = get_typestore(Stores.ROS1_NOETIC)
    msg = to_ros(force, RosbagsTypes(ros1))
    assert msg.__msgtype__ == "ros_clients/msg/GeneralizedForce"
    wire = ros1.serialize_ros1(msg, msg.__msgtype__).tobytes()
    assert len(wire) == 24 and wire == np.array(values, "<f4").tobytes()
    assert ros1.generate_msgdef(msg.__msgtype__)[1] == NJORD_FORCE_MD5
    njord = get_typestore(Stores.ROS1_NOETIC)  # a store that knows Njord's text, not seahelm's
    njord.register(get_types_from_msg(NJORD_FORCE_MSG, "ros_clients/msg/GeneralizedForce"))
    assert from_ros(M.GeneralizedForce, njord.deserialize_ros1(wire, msg.__msgtype__)) == force
    ros2 = get_typestore(Stores.ROS2_KILTED)
    wrench = to_ros(force, RosbagsTypes(ros2), ros2=True)
    assert (
        ros2.serialize_cdr(wrench, "geometry_msgs/msg/Wrench").tobytes()[4:]
        == np.array(values, "<f8").tobytes()
    )


@pytest.mark.usefixtures("genpy_available")
def test_a_class_genpy_builds_from_njords_text_reads_seahelms_force() -> None:
    """As a subscriber built from Njord's package would: its md5sum, and seahelm's bytes."""
    from genpy.dynamic import generate_dynamic

    njord = generate_dynamic("ros_clients/GeneralizedForce", NJORD_FORCE_MSG)
    cls = njord["ros_clients/GeneralizedForce"]
    assert cls._md5sum == NJORD_FORCE_MD5 and cls._type == GENERALIZED_FORCE_TYPE
    ours = to_ros(SAMPLES[M.GeneralizedForce], _GenpyTypes())
    assert type(ours)._md5sum == NJORD_FORCE_MD5
    buffer = io.BytesIO()
    ours.serialize(buffer)
    assert len(buffer.getvalue()) == 24
    back = cls().deserialize(buffer.getvalue())
    assert from_ros(M.GeneralizedForce, back) == SAMPLES[M.GeneralizedForce]


def test_images_in_rgb8_and_padded_rows_read_as_bgr8() -> None:
    typestore = get_typestore(Stores.ROS1_NOETIC)
    cls = typestore.types["sensor_msgs/msg/Image"]
    header = to_ros(SAMPLES[M.TwistStamped], RosbagsTypes(typestore)).header
    pixels = RNG.integers(0, 256, (2, 3, 3), dtype=np.uint8)
    rows = np.zeros((2, 12), np.uint8)
    rows[:, :9] = pixels[:, :, ::-1].reshape(2, 9)  # rgb8, then 3 bytes of padding a row
    image = from_ros(M.Image, cls(header, 2, 3, "rgb8", 0, 12, rows.ravel()))
    assert image.encoding == "bgr8" and np.array_equal(image.data, pixels)
    with pytest.raises(ConversionError, match="encoding"):
        from_ros(M.Image, cls(header, 2, 3, "mono8", 0, 3, np.zeros(6, np.uint8)))


def test_json_names_the_type_and_rejects_another() -> None:
    text = to_json(SAMPLES[M.MissionStatus])
    assert '"type": "MissionStatus"' in text and '"path_error_m": 0.33' in text
    with pytest.raises(ConversionError, match="type: expected 'MissionGoal'"):
        from_json(M.MissionGoal, text)
    with pytest.raises(ConversionError, match=r"MissionStatus.gamma: missing"):
        from_json(M.MissionStatus, text.replace('"gamma"', '"gama"'))
    with pytest.raises(ConversionError, match=r"MissionStatus.finished: expected bool"):
        from_json(M.MissionStatus, text.replace("false", '"no"'))


class _GenpyTypes:
    """genpy classes generated from rosbags' ROS 1 definitions, as rospy would load them."""

    def __init__(self) -> None:
        from genpy.dynamic import generate_dynamic

        self.store = get_typestore(Stores.ROS1_NOETIC)
        RosbagsTypes(self.store)
        self.classes: dict[str, Any] = {}
        self.generate = generate_dynamic

    def get(self, name: str) -> Any:
        import genpy

        if name == "builtin_interfaces/Time":
            return genpy.Time
        if name not in self.classes:
            pkg, _, base = name.partition("/")
            text, _ = self.store.generate_msgdef(f"{pkg}/msg/{base}")
            if name == GENERALIZED_FORCE_TYPE:
                text = GENERALIZED_FORCE_MSG
            self.classes.update(self.generate(name, text))
        return self.classes[name]


@pytest.mark.usefixtures("genpy_available")
@pytest.mark.parametrize("kind", list(SAMPLES), ids=lambda k: k.__name__)
def test_round_trip_through_genpy(kind: type) -> None:
    types = _GenpyTypes()
    ros = to_ros(SAMPLES[kind], types)
    buffer = io.BytesIO()
    ros.serialize(buffer)
    back = from_ros(kind, type(ros)().deserialize(buffer.getvalue()))
    assert same(expected(SAMPLES[kind]), back), back
    # the bytes and md5sum are those of the rosbags (ROS 1) serializer: one wire format
    store = types.store
    name = ros_type(kind).replace("/", "/msg/")
    mirror = to_ros(SAMPLES[kind], RosbagsTypes(store))
    assert bytes(store.serialize_ros1(mirror, name)) == buffer.getvalue()
    assert type(ros)._md5sum == store.generate_msgdef(name)[1]


@pytest.mark.usefixtures("ros2")
@pytest.mark.parametrize("kind", list(SAMPLES), ids=lambda k: k.__name__)
def test_round_trip_through_rclpy(kind: type) -> None:
    from rclpy.serialization import deserialize_message, serialize_message

    from seahelm.ros.ros2 import Ros2Types

    types = Ros2Types()
    ros = to_ros(SAMPLES[kind], types, ros2=True)
    assert type(ros).__module__.startswith(ros_type(kind, True).split("/")[0])
    wire = serialize_message(ros)
    back = from_ros(kind, deserialize_message(wire, type(ros)))
    assert same(expected(SAMPLES[kind]), back), back
    # rclpy's bytes read back with rosbags (and the reverse): one wire format, whose padding
    # bytes alone may differ
    store = get_typestore(Stores.ROS2_KILTED)
    name = ros_type(kind, True).replace("/", "/msg/")
    assert same(expected(SAMPLES[kind]), from_ros(kind, store.deserialize_cdr(wire, name)))
    mirror = bytes(store.serialize_cdr(to_ros(SAMPLES[kind], RosbagsTypes(store), True), name))
    assert same(expected(SAMPLES[kind]), from_ros(kind, deserialize_message(mirror, type(ros))))
