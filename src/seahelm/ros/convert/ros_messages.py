"""seahelm messages <-> ROS messages, duck-typed on field names (see :mod:`seahelm.ros.convert`)."""

from __future__ import annotations

import array
import dataclasses
import importlib
import math
import typing
from collections.abc import Callable
from typing import Any, Protocol, TypeVar

import numpy as np

from seahelm.errors import SeahelmError
from seahelm.messages import (
    GeneralizedForce,
    Header,
    Image,
    Odometry,
    Point,
    PoseStamped,
    Quaternion,
    Twist,
    TwistStamped,
    Vector3,
)
from seahelm.ros.convert.json_codec import ECHO_CHARS, ConversionError, from_json, to_json

__all__ = [
    "GENERALIZED_FORCE_MSG",
    "GENERALIZED_FORCE_TYPE",
    "MessageTypes",
    "RosbagsTypes",
    "from_ros",
    "message_class",
    "ros_type",
    "to_ros",
]

T = TypeVar("T")

#: Njord's ``ros_clients/msg/GeneralizedForce.msg``, field for field
GENERALIZED_FORCE_MSG = "float32 x\nfloat32 y\nfloat32 z\nfloat32 k\nfloat32 m\nfloat32 n\n"
#: Njord's ROS 1 type name (the md5sum decides who connects; the name is what tools show)
GENERALIZED_FORCE_TYPE = "ros_clients/GeneralizedForce"
_STANDARD = {
    PoseStamped: "geometry_msgs/PoseStamped",
    TwistStamped: "geometry_msgs/TwistStamped",
    Odometry: "nav_msgs/Odometry",
    Image: "sensor_msgs/Image",
}
WORLD_FRAME = "world"
BODY_FRAME = "base_link"


class MessageTypes(Protocol):
    """Hands out the message class of a ROS type name ``pkg/Type`` (e.g. geometry_msgs/Pose)."""

    def get(self, name: str) -> Any: ...


def message_class(name: str, ros: str) -> Any:
    """The class of ROS message type ``pkg/Type`` from the installed ``pkg.msg`` module of the
    ``ros`` ("ROS 1", "ROS 2") in use; a one-line error names the type when it is missing."""
    pkg, _, base = name.partition("/")
    try:
        return getattr(importlib.import_module(f"{pkg}.msg"), base)
    except (ImportError, AttributeError):
        raise SeahelmError(f"{ros}: message type {name} is not installed") from None


def ros_type(kind: type, ros2: bool = False) -> str:
    """The ROS type name ``pkg/Type`` that carries seahelm message class ``kind``."""
    if kind in _STANDARD:
        return _STANDARD[kind]
    if kind is GeneralizedForce:
        return "geometry_msgs/Wrench" if ros2 else GENERALIZED_FORCE_TYPE
    if dataclasses.is_dataclass(kind):  # seahelm's own messages (and the lock-step protocol's)
        return "std_msgs/String"
    raise ConversionError(f"no ROS type for seahelm message {kind.__name__}")


# --- duck typing over genpy, rclpy and rosbags classes -------------------------------------


def _fields(cls: type) -> tuple[str, ...]:
    if dataclasses.is_dataclass(cls):  # rosbags
        return tuple(f.name for f in dataclasses.fields(cls))
    names = getattr(cls, "_fields_and_field_types", None)  # rclpy
    if names is not None:
        return tuple(names)
    return tuple(getattr(cls, "__slots__", ()))  # genpy messages and genpy.Time


def _make(types: MessageTypes, name: str, **values: Any) -> Any:
    cls = types.get(name)
    if name == "std_msgs/Header" and "seq" in _fields(cls):  # ROS 1's header
        values["seq"] = 0
    return cls(**values)


def _time(types: MessageTypes, stamp_s: float) -> Any:
    sec = math.floor(stamp_s)
    nsec = round((stamp_s - sec) * 1e9)
    if nsec >= 1_000_000_000:
        sec, nsec = sec + 1, nsec - 1_000_000_000
    cls = types.get("builtin_interfaces/Time")
    if "secs" in _fields(cls):  # genpy.Time
        return cls(secs=sec, nsecs=nsec)
    return cls(sec=sec, nanosec=nsec)


def _seconds(stamp: Any) -> float:
    if hasattr(stamp, "secs"):
        return float(stamp.secs) + 1e-9 * float(stamp.nsecs)
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def _header(types: MessageTypes, stamp_s: float, frame_id: str) -> Any:
    return _make(types, "std_msgs/Header", stamp=_time(types, stamp_s), frame_id=frame_id)


def _uint8s(cls: type, data: bytes) -> Any:
    """``uint8[]`` as ``cls`` wants it: numpy (rosbags), array.array (rclpy), bytes (genpy)."""
    if dataclasses.is_dataclass(cls):
        return np.frombuffer(data, dtype=np.uint8)
    if hasattr(cls, "_fields_and_field_types"):
        return array.array("B", data)
    return data


def _vector(types: MessageTypes, v: Vector3 | Point, name: str) -> Any:
    return _make(types, name, x=float(v.x), y=float(v.y), z=float(v.z))


def _quaternion(types: MessageTypes, q: Quaternion) -> Any:
    return _make(
        types, "geometry_msgs/Quaternion", x=float(q.x), y=float(q.y), z=float(q.z), w=float(q.w)
    )


def _twist(types: MessageTypes, t: Twist) -> Any:
    return _make(
        types,
        "geometry_msgs/Twist",
        linear=_vector(types, t.linear, "geometry_msgs/Vector3"),
        angular=_vector(types, t.angular, "geometry_msgs/Vector3"),
    )


# --- the two directions ---------------------------------------------------------------------


def to_ros(msg: Any, types: MessageTypes, ros2: bool = False) -> Any:
    """The ROS message that carries seahelm message ``msg``, built from ``types``' classes."""
    if isinstance(msg, PoseStamped):
        return _make(
            types,
            "geometry_msgs/PoseStamped",
            header=_header(types, msg.header.stamp_s, msg.header.frame_id),
            pose=_make(
                types,
                "geometry_msgs/Pose",
                position=_vector(types, msg.position, "geometry_msgs/Point"),
                orientation=_quaternion(types, msg.orientation),
            ),
        )
    if isinstance(msg, TwistStamped):
        return _make(
            types,
            "geometry_msgs/TwistStamped",
            header=_header(types, msg.header.stamp_s, msg.header.frame_id),
            twist=_twist(types, msg.twist),
        )
    if isinstance(msg, GeneralizedForce):
        if ros2:
            return _make(
                types,
                "geometry_msgs/Wrench",
                force=_vector(types, Vector3(msg.x, msg.y, msg.z), "geometry_msgs/Vector3"),
                torque=_vector(types, Vector3(msg.k, msg.m, msg.n), "geometry_msgs/Vector3"),
            )
        return _make(types, GENERALIZED_FORCE_TYPE, **{k: float(getattr(msg, k)) for k in "xyzkmn"})
    if isinstance(msg, Odometry):
        return _odometry_to_ros(msg, types)
    if isinstance(msg, Image):
        return _image_to_ros(msg, types)
    if dataclasses.is_dataclass(msg):
        return _make(types, "std_msgs/String", data=to_json(msg))
    raise ConversionError(f"no ROS type for seahelm message {type(msg).__name__}")


def _odometry_to_ros(msg: Odometry, types: MessageTypes) -> Any:
    cov_pose = np.zeros(36)
    cov_pose[0] = cov_pose[7] = msg.position_std_m**2
    half = 0.5 * msg.yaw_rad
    return _make(
        types,
        "nav_msgs/Odometry",
        header=_header(types, msg.stamp_s, WORLD_FRAME),
        child_frame_id=BODY_FRAME,
        pose=_make(
            types,
            "geometry_msgs/PoseWithCovariance",
            pose=_make(
                types,
                "geometry_msgs/Pose",
                position=_vector(types, Point(msg.x_world_m, msg.y_world_m), "geometry_msgs/Point"),
                orientation=_quaternion(
                    types, Quaternion(0.0, 0.0, math.sin(half), math.cos(half))
                ),
            ),
            covariance=cov_pose,
        ),
        twist=_make(
            types,
            "geometry_msgs/TwistWithCovariance",
            twist=_twist(
                types,
                Twist(Vector3(msg.surge_mps, msg.sway_mps), Vector3(z=msg.yaw_rate_rps)),
            ),
            covariance=np.zeros(36),
        ),
    )


def _image_to_ros(msg: Image, types: MessageTypes) -> Any:
    if msg.encoding != "bgr8" or msg.data.shape != (msg.height, msg.width, 3):
        raise ConversionError(
            f"Image: expected bgr8 data of shape ({msg.height}, {msg.width}, 3), got "
            f"{msg.encoding} {msg.data.shape}"
        )
    cls = types.get("sensor_msgs/Image")
    return _make(
        types,
        "sensor_msgs/Image",
        header=_header(types, msg.header.stamp_s, msg.header.frame_id),
        height=msg.height,
        width=msg.width,
        encoding="bgr8",
        is_bigendian=0,
        step=3 * msg.width,
        data=_uint8s(cls, np.ascontiguousarray(msg.data, dtype=np.uint8).tobytes()),
    )


def _header_from(h: Any) -> Header:
    return Header(_seconds(h.stamp), str(h.frame_id))


def _v3(v: Any) -> Vector3:
    return Vector3(float(v.x), float(v.y), float(v.z))


def _twist_from(t: Any) -> Twist:
    return Twist(_v3(t.linear), _v3(t.angular))


def _pose_stamped(m: Any) -> PoseStamped:
    p, q = m.pose.position, m.pose.orientation
    return PoseStamped(
        _header_from(m.header),
        Point(float(p.x), float(p.y), float(p.z)),
        Quaternion(float(q.x), float(q.y), float(q.z), float(q.w)),
    )


def _twist_stamped(m: Any) -> TwistStamped:
    return TwistStamped(_header_from(m.header), _twist_from(m.twist))


def _force(m: Any) -> GeneralizedForce:
    if hasattr(m, "force"):  # geometry_msgs/Wrench (ROS 2)
        f, t = m.force, m.torque
        return GeneralizedForce(*(float(v) for v in (f.x, f.y, f.z, t.x, t.y, t.z)))
    return GeneralizedForce(*(float(getattr(m, k)) for k in "xyzkmn"))


def _odometry(m: Any) -> Odometry:
    p, q = m.pose.pose.position, m.pose.pose.orientation
    t = m.twist.twist
    return Odometry(
        _seconds(m.header.stamp),
        float(p.x),
        float(p.y),
        2.0 * math.atan2(float(q.z), float(q.w)),
        float(t.linear.x),
        float(t.linear.y),
        float(t.angular.z),
        position_std_m=_std(0.5 * float(m.pose.covariance[0] + m.pose.covariance[7])),
    )


def _std(variance: float) -> float:
    """The standard deviation of ``variance``: a negative one (rounding) is 0, NaN stays NaN."""
    return math.sqrt(variance) if variance > 0.0 else math.nan if math.isnan(variance) else 0.0


def _image(m: Any) -> Image:
    height, width, step = int(m.height), int(m.width), int(m.step)
    if m.encoding not in ("bgr8", "rgb8"):
        raise ConversionError(f"Image: encoding: expected bgr8 or rgb8, got {m.encoding!r}")
    flat = np.frombuffer(memoryview(m.data), dtype=np.uint8)
    if flat.size < height * step or step < 3 * width:
        raise ConversionError(
            f"Image: expected {height} rows of {step} >= {3 * width} bytes, got {flat.size} bytes"
        )
    pixels = flat[: height * step].reshape(height, step)[:, : 3 * width].reshape(height, width, 3)
    if m.encoding == "rgb8":
        pixels = pixels[:, :, ::-1]
    return Image(_header_from(m.header), height, width, "bgr8", np.array(pixels))


_READERS: dict[type, Callable[[Any], Any]] = {
    PoseStamped: _pose_stamped,
    TwistStamped: _twist_stamped,
    GeneralizedForce: _force,
    Odometry: _odometry,
    Image: _image,
}


#: standard types whose every float must be finite (a node integrates or acts on each value)
_FINITE = (Odometry, GeneralizedForce)


def _check_finite(msg: Any) -> None:
    for f in dataclasses.fields(msg):
        value = getattr(msg, f.name)
        if isinstance(value, float) and not math.isfinite(value):
            raise ConversionError(
                f"{type(msg).__name__}.{f.name}: expected a finite float, got {value!r}"
            )


def from_ros(kind: type[T], msg: Any) -> T:
    """The seahelm message of class ``kind`` read from ROS message ``msg`` (any flavour);
    a :class:`ConversionError` when it cannot be (see the module's docstring)."""
    reader = _READERS.get(kind)
    try:
        if reader is not None:
            out = reader(msg)
            if isinstance(out, _FINITE):
                _check_finite(out)
            return typing.cast(T, out)
        if dataclasses.is_dataclass(kind):
            return from_json(kind, str(msg.data))
    except AttributeError as exc:
        raise ConversionError(
            f"{kind.__name__}: expected a {ros_type(kind)} message, got {type(msg).__name__} "
            f"without {exc.name!r}"
        ) from None
    except (TypeError, ValueError, OverflowError) as exc:  # a field of another type
        raise ConversionError(
            f"{kind.__name__}: expected a {ros_type(kind)} message: {type(exc).__name__}: "
            f"{str(exc)[:ECHO_CHARS]}"
        ) from None
    raise ConversionError(f"no ROS type for seahelm message {kind.__name__}")


class RosbagsTypes:
    """A :class:`MessageTypes` over a ``rosbags`` typestore (ROS 1 or ROS 2 flavour).

    Registers :data:`GENERALIZED_FORCE_TYPE` in the store, so that bags with /force_control
    recorded from seahelm (or Njord) read back.
    """

    def __init__(self, store: Any) -> None:
        from rosbags.typesys import get_types_from_msg

        self.store = store
        name = GENERALIZED_FORCE_TYPE.replace("/", "/msg/")
        if name not in store.types:
            store.register(get_types_from_msg(GENERALIZED_FORCE_MSG, name))

    def get(self, name: str) -> Any:
        pkg, _, base = name.partition("/")
        return self.store.types[f"{pkg}/msg/{base}"]
