"""seahelm messages <-> ROS messages, duck-typed on field names.

The same two functions serve rospy (genpy) classes, rclpy classes and the classes of the
``rosbags`` library: :func:`to_ros` builds a ROS message from a seahelm one with the classes a
:class:`MessageTypes` source hands out, and :func:`from_ros` reads any object that has the ROS
field names. The only differences between the three are absorbed here: a time is
``secs``/``nsecs`` (genpy) or ``sec``/``nanosec``; a ROS 1 header has ``seq``; ``uint8[]`` is
``bytes`` (genpy), ``array.array`` (rclpy) or a numpy array (rosbags).

Which ROS type carries which seahelm message (:func:`ros_type`):

- ``PoseStamped``, ``TwistStamped``, ``Image`` (bgr8): their geometry_msgs / sensor_msgs types.
- ``Odometry`` (``/seahelm/state``, ``/sim/ground_truth``): nav_msgs/Odometry in the world frame
  ("world" -> "base_link"): pose.position x/y, the yaw as a quaternion about z, the body
  twist, and the position variance ``position_std_m**2`` in pose.covariance[0] and [7]. The
  world acceleration has no place in nav_msgs/Odometry and is not carried (reads back as 0; no
  node reads it from a topic).
- ``GeneralizedForce`` (``/force_control``): on ROS 1 Njord's ``ros_clients/GeneralizedForce``
  exactly as its package defines it, six ``float32 x, y, z, k, m, n``
  (:data:`GENERALIZED_FORCE_MSG`, generated at run time under Njord's type name, so its md5sum
  and its 24-byte wire format are those of Njord's); on ROS 2, where rclpy loads no type
  without a rosidl build, geometry_msgs/Wrench (force x y z = x y z, torque x y z = k m n,
  float64). The values are rounded to float32 on ROS 1, as Njord's bridge and Gemini take
  them (an in-process run keeps float64). Their signs are those of the boundary
  (:mod:`seahelm.interface`), not seahelm's internal frame.
- seahelm's own messages (``ObstacleArray``, ``BSplinePath``, ``SafetyStatus``,
  ``MissionStatus``, ``PlannerStatus``, ``CameraTruth``, ``MissionGoal``, ... every other
  dataclass), which no standard type fits and rclpy could not load as custom types without a
  rosidl build: std_msgs/String whose ``data`` is one JSON object, ``{"type": CLASS_NAME,
  FIELD: VALUE, ...}`` with the dataclass's field names and units; tuples are arrays, nested
  messages objects, numpy arrays ``{"shape": [...], "data": [...]}`` (row-major), and floats
  keep every bit (Python's repr; non-finite values as NaN / Infinity).

What is refused on the way in: :func:`from_ros` and :func:`from_json` raise
:class:`ConversionError` and nothing else for any input (not JSON, another type, a missing
field, a value of the wrong type or shape, nesting too deep for the parser), with the field's
path and at most :data:`ECHO_CHARS` of the value. A non-finite float is refused wherever a node
would consume it: in seahelm's own messages everywhere but :data:`NON_FINITE_FIELDS` (values
that are NaN or infinite by design), and in ``Odometry`` and ``GeneralizedForce``.
``PoseStamped`` and ``TwistStamped`` pass non-finite values through: on Njord's ``/nav/pose``
and ``/nav/twist`` the fusion refuses and counts them (``fusion_rejected``). The runtimes drop
a refused message, count it and carry on (:mod:`seahelm.ros.drops`).
"""

from __future__ import annotations

import array
import dataclasses
import functools
import importlib
import json
import math
import types
import typing
from collections.abc import Callable, Hashable
from typing import Any, Protocol, TypeVar, get_args, get_origin

import numpy as np

from seahelm.errors import SeahelmError
from seahelm.messages import (
    CameraDetections,
    GeneralizedForce,
    Header,
    Image,
    Odometry,
    Point,
    PoseStamped,
    Quaternion,
    SafetyStatus,
    Twist,
    TwistStamped,
    Vector3,
)

__all__ = [
    "ECHO_CHARS",
    "GENERALIZED_FORCE_MSG",
    "GENERALIZED_FORCE_TYPE",
    "NON_FINITE_FIELDS",
    "ConversionError",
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
#: the fields of seahelm's own messages whose floats may be NaN or infinite by design (see
#: their classes' docstrings); every other float of a JSON message must be finite
NON_FINITE_FIELDS: frozenset[tuple[type, str]] = frozenset(
    {
        (SafetyStatus, "barrier_values"),  # NaN when the filter stopped the vessel
        (CameraDetections, "rejected_px"),  # features the tracker lost
    }
)
#: the most characters of an offending value that an error message echoes
ECHO_CHARS = 80


class ConversionError(SeahelmError):
    """A ROS message that cannot become a seahelm message (or the reverse)."""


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


# --- JSON for seahelm's own messages ---------------------------------------------------------


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, np.ndarray):
        return {"shape": list(value.shape), "data": value.ravel().tolist()}
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _echo(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= ECHO_CHARS else f"{text[: ECHO_CHARS - 3]}..."


def _build(hint: Any, value: Any, where: str, finite: bool) -> Any:
    origin = get_origin(hint)
    args = get_args(hint)
    if origin in (typing.Union, types.UnionType) and len(args) == 2 and type(None) in args:
        if value is None:  # an optional field: ``X | None``
            return None
        return _build(next(a for a in args if a is not type(None)), value, where, finite)
    if dataclasses.is_dataclass(hint):
        return _dataclass_from(typing.cast(type, hint), value, where)
    if origin is tuple:
        args = get_args(hint)
        if not isinstance(value, list):
            raise ConversionError(f"{where}: expected an array, got {_echo(value)}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_build(args[0], v, f"{where}[{i}]", finite) for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConversionError(
                f"{where}: expected an array of {len(args)}, got {len(value)}: {_echo(value)}"
            )
        return tuple(
            _build(a, v, f"{where}[{i}]", finite)
            for i, (a, v) in enumerate(zip(args, value, strict=True))
        )
    if origin is np.ndarray:
        return _array(get_args(get_args(hint)[1])[0], value, where, finite)
    if hint is float:
        if not isinstance(value, int | float) or isinstance(value, bool):
            raise ConversionError(f"{where}: expected float, got {_echo(value)}")
        try:
            number = float(value)
        except OverflowError:
            raise ConversionError(f"{where}: expected float, got {_echo(value)}") from None
        if finite and not math.isfinite(number):
            raise ConversionError(f"{where}: expected a finite float, got {number!r}")
        return number
    if hint in (int, str, bool):
        if isinstance(value, hint) and not (hint is int and isinstance(value, bool)):
            return value
        raise ConversionError(f"{where}: expected {hint.__name__}, got {_echo(value)}")
    raise ConversionError(f"{where}: cannot decode a field of type {hint}")


def _array(dtype: Any, value: Any, where: str, finite: bool) -> np.ndarray:
    if not (isinstance(value, dict) and isinstance(value.get("data"), list)):
        raise ConversionError(
            f"{where}: expected {{'shape': [...], 'data': [...]}}, got {_echo(value)}"
        )
    shape = value.get("shape")
    if not (isinstance(shape, list) and all(type(n) is int and n >= 0 for n in shape)):
        raise ConversionError(f"{where}.shape: expected sizes, got {_echo(shape)}")
    data = value["data"]
    if len(data) != math.prod(shape):
        raise ConversionError(
            f"{where}: expected {math.prod(shape)} values for {shape}, got {len(data)}"
        )
    if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in data):
        raise ConversionError(f"{where}.data: expected numbers, got {_echo(data)}")
    try:
        out = np.asarray(data, dtype=dtype).reshape(shape)
    except (OverflowError, ValueError, TypeError):
        raise ConversionError(
            f"{where}.data: expected {np.dtype(dtype).name} values, got {_echo(data)}"
        ) from None
    if finite and out.dtype.kind == "f" and not np.isfinite(out).all():
        raise ConversionError(f"{where}.data: expected finite values, got {_echo(data)}")
    return out


@functools.cache
def _hints(kind: Hashable) -> dict[str, Any]:
    return typing.get_type_hints(kind)


def _dataclass_from(kind: type[T], obj: Any, where: str) -> T:
    if not isinstance(obj, dict):
        raise ConversionError(f"{where}: expected a JSON object, got {obj!r}")
    hints = _hints(typing.cast(Hashable, kind))
    values = {}
    for f in dataclasses.fields(kind):  # type: ignore[arg-type]
        if f.name not in obj:
            raise ConversionError(f"{where}.{f.name}: missing")
        finite = (kind, f.name) not in NON_FINITE_FIELDS
        values[f.name] = _build(hints[f.name], obj[f.name], f"{where}.{f.name}", finite)
    return kind(**values)


def to_json(msg: Any) -> str:
    """The JSON text of one of seahelm's own messages (see the module's docstring)."""
    return json.dumps({"type": type(msg).__name__, **_plain(msg)})


def from_json(kind: type[T], text: str) -> T:
    """The seahelm message of class ``kind`` from :func:`to_json`'s text; a
    :class:`ConversionError` for anything else (see the module's docstring)."""
    name = kind.__name__
    try:
        obj = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConversionError(f"{name}: not JSON: {exc}") from None
    except RecursionError:
        raise ConversionError(f"{name}: not JSON: nested too deep") from None
    if not isinstance(obj, dict) or obj.get("type") != name:
        got = obj.get("type") if isinstance(obj, dict) else obj
        raise ConversionError(f"{name}: type: expected {name!r}, got {_echo(got)}")
    try:
        return _dataclass_from(kind, obj, name)
    except RecursionError:  # nesting the message's fields do not have, in a field of any type
        raise ConversionError(f"{name}: nested too deep") from None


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
