"""ROS 2 runtime: one unchanged seahelm node per rclpy node, or the simulator.

The same processes as :mod:`seahelm.ros.ros1` (``python -m seahelm.ros.ros2 NODE
SCENARIO ...``), on the PyPI wheels ``ros-kilted-rclpy[fastrtps]`` and the kilted message
wheels (the ``ros2`` extra). The wheels need no sourced workspace and no variable: a ``.pth``
of theirs re-executes the venv's Python with LD_LIBRARY_PATH set to their libraries.
``seahelm graph`` keeps everything on the loopback (see
:func:`seahelm.ros.launch.loopback_env` and ``fastdds_loopback.xml``) and sets
RMW_IMPLEMENTATION=rmw_fastrtps_cpp; ROS_DOMAIN_ID is left to the caller.
QoS: every publisher is reliable and transient-local, keeping the last 100 messages (10
images), which any subscriber matches. Subscriptions are the same in lock step (DDS matches a
reader and a writer independently on each side, so a subscription that sees its publisher may
still miss that publisher's first message; transient-local hands it over, and the lock step
counts every message). Running free, against another simulator or a vessel, the inputs that
Njord's side publishes (``/nav/pose``, ``/nav/twist``, the cameras, and for a simulator hosted
free, ``/force_control``) subscribe best-effort and volatile instead, the QoS that matches
every publisher: a driver's sensor-data QoS (best effort) and the default (reliable, volatile)
alike; the other subscriptions (paths, missions, obstacles: seahelm's own
publishers) stay reliable and transient-local, so a late joiner gets the last one.
``/force_control`` is geometry_msgs/Wrench (see :mod:`seahelm.ros.convert`). Vessel-side
nodes run with use_sim_time (``/clock``, rosgraph_msgs/Clock).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import sys
import threading
from collections.abc import Callable, Sequence
from typing import Any

from seahelm.interface import CAMERA_NAMES
from seahelm.messages import Image
from seahelm.nodes import FORCE, POSE, TWIST, camera_topic
from seahelm.ros.convert import ConversionError, message_class, ros_type, to_ros
from seahelm.ros.drops import receiver

__all__ = ["NJORD_TOPICS", "Ros2Transport", "Ros2Types", "available", "main"]

#: the topics that Njord's side (its drivers, bridge, simulator) publishes: subscribed to with
#: any publisher's QoS when free
NJORD_TOPICS = frozenset({POSE, TWIST, FORCE, *(camera_topic(name) for name in CAMERA_NAMES)})


def available() -> str | None:
    """None when rclpy and the message wheels import, else why not."""
    try:
        for name in (
            "rclpy",
            "geometry_msgs.msg",
            "nav_msgs.msg",
            "sensor_msgs.msg",
            "std_msgs.msg",
            "rosgraph_msgs.msg",
            "builtin_interfaces.msg",
        ):
            module = importlib.import_module(name)
            ros1 = not hasattr(getattr(module, "Twist", None), "get_fields_and_field_types")
            if name == "geometry_msgs.msg" and ros1:
                return "ROS 2 not installed: geometry_msgs is ROS 1's (pip install -e '.[ros2]')"
    except ImportError as exc:
        return f"ROS 2 not installed: {exc} (pip install -e '.[ros2]')"
    return None


class Ros2Types:
    """rclpy message classes by ``pkg/Type``."""

    def get(self, name: str) -> Any:
        return message_class(name, "ROS 2")


class Ros2Transport:
    """seahelm messages over rclpy; spins its node in a background thread."""

    def __init__(self, node_name: str, use_sim_time: bool = False, free: bool = False) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.parameter import Parameter
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

        self.rclpy = rclpy
        if not rclpy.ok():
            rclpy.init()
        self.node: Any = rclpy.create_node(
            node_name,
            parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, use_sim_time)],
        )
        self.qos, self.image_qos = (
            QoSProfile(
                history=HistoryPolicy.KEEP_LAST,
                depth=depth,
                reliability=ReliabilityPolicy.RELIABLE,
                durability=DurabilityPolicy.TRANSIENT_LOCAL,
            )
            for depth in (100, 10)
        )
        self.sensor_qos = (
            QoSProfile(
                history=HistoryPolicy.KEEP_LAST,
                depth=10,
                reliability=ReliabilityPolicy.BEST_EFFORT,
                durability=DurabilityPolicy.VOLATILE,
            )
            if free
            else None
        )
        self.types = Ros2Types()
        self._subs: dict[str, list[Any]] = {}
        self._clock: Any = None
        self._executor = SingleThreadedExecutor()
        self._executor.add_node(self.node)
        self._spin = threading.Thread(target=self._spin_forever, daemon=True)
        self._spin.start()

    def _spin_forever(self) -> None:
        from rclpy.executors import ExternalShutdownException

        with contextlib.suppress(ExternalShutdownException):
            self._executor.spin()

    def publisher(self, topic: str, kind: type) -> Callable[[Any], None]:
        pub = self.node.create_publisher(
            self.types.get(ros_type(kind, ros2=True)), topic, self._qos(kind)
        )
        types = self.types
        return lambda msg: pub.publish(to_ros(msg, types, ros2=True))

    def subscribe(
        self,
        topic: str,
        kind: type,
        callback: Callable[[Any], None],
        on_drop: Callable[[ConversionError], None] | None = None,
    ) -> None:
        self._subs.setdefault(topic, []).append(
            self.node.create_subscription(
                self.types.get(ros_type(kind, ros2=True)),
                topic,
                receiver(kind, callback, on_drop),
                self.sensor_qos if self.sensor_qos and topic in NJORD_TOPICS else self._qos(kind),
            )
        )

    def _qos(self, kind: type) -> Any:
        return self.image_qos if kind is Image else self.qos

    def publishers(self, topic: str) -> int:
        """The fewest publishers that any subscription of ``topic`` here is matched with."""
        return min((int(s.get_publisher_count()) for s in self._subs.get(topic, ())), default=0)

    def publish_clock(self, t_s: float) -> None:
        if self._clock is None:
            cls = self.types.get("rosgraph_msgs/Clock")
            self._clock = (cls, self.node.create_publisher(cls, "/clock", 10))
        cls, pub = self._clock
        sec = int(t_s)
        pub.publish(
            cls(
                clock=self.types.get("builtin_interfaces/Time")(
                    sec=sec, nanosec=min(999_999_999, round((t_s - sec) * 1e9))
                )
            )
        )

    def now_s(self) -> float:
        return float(self.node.get_clock().now().nanoseconds) * 1e-9

    def ok(self) -> bool:
        return bool(self.rclpy.ok())

    def close(self) -> None:
        self._executor.shutdown()
        self._spin.join(timeout=5.0)
        self.node.destroy_node()
        if self.rclpy.ok():
            self.rclpy.shutdown()


def main(argv: Sequence[str] | None = None) -> None:
    """A node of the graph, or the simulator, on ROS 2 (see :mod:`seahelm.ros.ros1`)."""
    from seahelm.ros.node_process import node_main, parse_node_args

    args: argparse.Namespace = parse_node_args(list(argv or sys.argv)[1:])
    simulator = args.node == "simulator"
    transport = Ros2Transport(
        "seahelm_simulator" if simulator else args.node,
        use_sim_time=not (simulator or args.wall_time),
        free=bool(args.free),
    )
    try:
        node_main(args, transport)
    finally:
        transport.close()


if __name__ == "__main__":
    from seahelm.ros.node_process import exit_on_error

    exit_on_error(main)
