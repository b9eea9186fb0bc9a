"""ROS 1 runtime: one unchanged seahelm node per rospy node, or the simulator.

Run as ``python -m seahelm.ros.ros1 NODE SCENARIO [--seed N] [--perception P] [--free]``
(NODE a name of the graph: sensor_fusion, perception, obstacle_map, path_planner,
path_follower, safety_control, inner_loop) or ``... simulator SCENARIO [--out DIR]
[--duration S]`` (traffic, vessel_sim, sensors and camera in one rospy node that publishes
``/clock`` and drives the others in lock step, see :mod:`seahelm.ros.lockstep`; it writes
``summary.json``). ``--free`` steps the node at
its rate on ROS time instead: the mode for Njord's simulator, which replaces ours.

rospy and the ROS 1 messages come from Debian's packages (``/usr/lib/python3/dist-packages``,
seen by the venv through a ``.pth`` file after pip's site-packages). The ROS 2 wheels install
packages of the same names (std_msgs, geometry_msgs, ...) into site-packages, which would win;
:func:`use_debian_messages` makes the ROS 1 message packages that lie beside rospy win in this
process. ``/force_control``'s class is ``SEAHELM_FORCE_TYPE`` when that names an installed
type, else Njord's ``ros_clients/GeneralizedForce`` when its package is installed (a sourced
catkin workspace), else generated at run time under that name from
:data:`~seahelm.ros.convert.GENERALIZED_FORCE_MSG` (genpy's dynamic generation, as rosbag
does): the same md5sum and bytes.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import os
import sys
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

from seahelm.errors import SeahelmError
from seahelm.ros.convert import (
    GENERALIZED_FORCE_MSG,
    GENERALIZED_FORCE_TYPE,
    ConversionError,
    message_class,
    ros_type,
    to_ros,
)
from seahelm.ros.drops import receiver

__all__ = ["Ros1Transport", "Ros1Types", "available", "main", "use_debian_messages"]

FORCE_TYPE_ENV = "SEAHELM_FORCE_TYPE"


class _BesideRospy(importlib.abc.MetaPathFinder):
    """Finds the top-level packages in ``packages`` in ``folder`` before sys.path."""

    def __init__(self, folder: str, packages: frozenset[str]) -> None:
        self.folder, self.packages = folder, packages

    def find_spec(
        self, fullname: str, path: Sequence[str] | None, target: ModuleType | None = None
    ) -> importlib.machinery.ModuleSpec | None:
        if fullname not in self.packages:
            return None
        return importlib.machinery.PathFinder.find_spec(fullname, [self.folder])


def use_debian_messages() -> None:
    """Import the ROS 1 message packages that lie beside rospy, whatever else is installed."""
    if any(isinstance(f, _BesideRospy) for f in sys.meta_path):
        return
    spec = importlib.util.find_spec("rospy")
    if spec is None or spec.origin is None:
        raise SeahelmError(
            "ROS 1: expected rospy to be installed (Debian: python3-rospy, see README "
            "'Run on ROS'), got no module 'rospy'"
        )
    folder = Path(spec.origin).parent.parent
    packages = frozenset(p.name for p in folder.iterdir() if (p / "msg" / "__init__.py").exists())
    sys.meta_path.insert(0, _BesideRospy(str(folder), packages))


def available() -> str | None:
    """None when rospy and the message packages import, else why not."""
    try:
        use_debian_messages()
        for name in (
            "rospy",
            "rosgraph",
            "genpy",
            "geometry_msgs.msg",
            "nav_msgs.msg",
            "sensor_msgs.msg",
            "std_msgs.msg",
            "rosgraph_msgs.msg",
        ):
            importlib.import_module(name)
    except (ImportError, SeahelmError) as exc:
        return f"ROS 1 not installed: {exc}"
    return None


class Ros1Types:
    """ROS 1 message classes by ``pkg/Type``: Debian's, genpy.Time, the generated force."""

    def __init__(self) -> None:
        use_debian_messages()
        self._cache: dict[str, Any] = {}

    def get(self, name: str) -> Any:
        cls = self._cache.get(name)
        if cls is None:
            cls = self._cache[name] = self._load(name)
        return cls

    def _load(self, name: str) -> Any:
        if name == "builtin_interfaces/Time":
            import genpy

            return genpy.Time
        if name == GENERALIZED_FORCE_TYPE:
            own = os.environ.get(FORCE_TYPE_ENV)
            if own:
                return self.get(own)
            try:
                return message_class(name, "ROS 1")  # Njord's package, where it is installed
            except SeahelmError:
                pass
            from genpy.dynamic import generate_dynamic

            return generate_dynamic(GENERALIZED_FORCE_TYPE, GENERALIZED_FORCE_MSG)[
                GENERALIZED_FORCE_TYPE
            ]
        return message_class(name, "ROS 1")


class Ros1Transport:
    """seahelm messages over rospy (call ``rospy.init_node`` first)."""

    def __init__(self, types: Ros1Types | None = None) -> None:
        import rospy

        self.rospy = rospy
        self.types = types or Ros1Types()
        self._subs: dict[str, list[Any]] = {}
        self._clock: Any = None

    def publisher(self, topic: str, kind: type) -> Callable[[Any], None]:
        cls = self.types.get(ros_type(kind))
        # queue_size=None: publish() writes before it returns. latch: a late subscriber (rosbag
        # record, rostopic echo) still gets the last message, e.g. the one path of a calm run,
        # as ROS 2's transient-local durability does
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            pub = self.rospy.Publisher(topic, cls, queue_size=None, tcp_nodelay=True, latch=True)
        types = self.types
        return lambda msg: pub.publish(to_ros(msg, types))

    def subscribe(
        self,
        topic: str,
        kind: type,
        callback: Callable[[Any], None],
        on_drop: Callable[[ConversionError], None] | None = None,
    ) -> None:
        cls = self.types.get(ros_type(kind))
        sub = self.rospy.Subscriber(
            topic,
            cls,
            receiver(kind, callback, on_drop),
            queue_size=None,
            buff_size=1 << 24,
            tcp_nodelay=True,
        )
        self._subs.setdefault(topic, []).append(sub)

    def publishers(self, topic: str) -> int:
        """The fewest publishers that any subscription of ``topic`` here is connected to."""
        return min((int(s.get_num_connections()) for s in self._subs.get(topic, ())), default=0)

    def publish_clock(self, t_s: float) -> None:
        if self._clock is None:
            cls = self.types.get("rosgraph_msgs/Clock")
            self._clock = self.rospy.Publisher("/clock", cls, queue_size=10, tcp_nodelay=True)
        self._clock.publish(clock=self.rospy.Time.from_sec(t_s))

    def now_s(self) -> float:
        return float(self.rospy.get_time())

    def ok(self) -> bool:
        return not self.rospy.is_shutdown()


def main(argv: Sequence[str] | None = None) -> None:
    """A node of the graph, or the simulator, on ROS 1 (see the module's docstring)."""
    from seahelm.ros.node_process import node_main, parse_node_args

    use_debian_messages()
    import rospy

    args: argparse.Namespace = parse_node_args(rospy.myargv(list(argv or sys.argv))[1:])
    rospy.init_node(
        args.node if args.node != "simulator" else "seahelm_simulator", disable_signals=True
    )
    try:
        node_main(args, Ros1Transport())
    finally:
        rospy.signal_shutdown("done")


if __name__ == "__main__":
    from seahelm.ros.node_process import exit_on_error

    exit_on_error(main)
