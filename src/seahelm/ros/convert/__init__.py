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

from seahelm.ros.convert.json_codec import (
    ECHO_CHARS,
    NON_FINITE_FIELDS,
    ConversionError,
    from_json,
    to_json,
)
from seahelm.ros.convert.ros_messages import (
    GENERALIZED_FORCE_MSG,
    GENERALIZED_FORCE_TYPE,
    MessageTypes,
    RosbagsTypes,
    from_ros,
    message_class,
    ros_type,
    to_ros,
)

__all__ = [
    "ECHO_CHARS",
    "GENERALIZED_FORCE_MSG",
    "GENERALIZED_FORCE_TYPE",
    "NON_FINITE_FIELDS",
    "ConversionError",
    "MessageTypes",
    "RosbagsTypes",
    "from_json",
    "from_ros",
    "message_class",
    "ros_type",
    "to_json",
    "to_ros",
]
