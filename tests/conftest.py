"""Fixtures shared across the test folders."""

from __future__ import annotations

import signal
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from seahelm.nodes.fusion import FusionNode
from seahelm.runtime.node import Inputs, Step


def pytest_configure(config: pytest.Config) -> None:
    """Ctrl-C as Python's default in the test processes and the processes they start: a shell
    starts a background job (``make test &``, a CI step's ``cmd &``) with SIGINT ignored, which
    its children inherit, and the tests of what SIGINT does would then see nothing happen."""
    if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture
def tiny_scenario(tmp_path: Path) -> Path:
    """A scenario file of a 20 s run to a waypoint 15 m ahead, no boat: a campaign's quickest
    honest run."""
    path = tmp_path / "tiny.yaml"
    path.write_text(
        "name: tiny\nduration_s: 20\nmission:\n  waypoints:\n    - {east_m: 15.0, north_m: 0.0}\n"
    )
    return path


@pytest.fixture
def fusion_fails_at(monkeypatch: pytest.MonkeyPatch) -> Callable[[float], None]:
    """``fusion_fails_at(t)``: from ``t`` seconds on the sensor-fusion node raises
    RuntimeError("simulated bug"), a bug in a node in the middle of a run."""

    def patch(t_fault_s: float) -> None:
        original = FusionNode.step

        def crashing(self: FusionNode, t_s: float, state: Any, inputs: Inputs) -> Step[Any]:
            if t_s >= t_fault_s:
                raise RuntimeError("simulated bug")
            return original(self, t_s, state, inputs)

        monkeypatch.setattr(FusionNode, "step", crashing)

    return patch


#: (t_s, topic, seahelm message): what a run published, in publication order
Published = list[tuple[float, str, Any]]


@pytest.fixture
def write_ros2_bag() -> Callable[[Path, Published, str], Path]:
    """``write_ros2_bag(path, published, storage)``: the rosbag2 folder (storage "mcap" or
    "sqlite3") that ``ros2 bag record`` of a ``--runtime ros2`` run holds: each message as
    the ROS 2 runtime puts it on the wire, at a wall-clock record time in publication order."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    from seahelm.ros.convert import RosbagsTypes, to_ros

    def write(path: Path, published: Published, storage: str) -> Path:
        types = RosbagsTypes(get_typestore(Stores.ROS2_KILTED))
        plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        with Writer(path, version=9, storage_plugin=plugin) as writer:
            connections: dict[str, Any] = {}
            for i, (t_s, topic, msg) in enumerate(published):
                ros = to_ros(msg, types, ros2=True)
                if topic not in connections:
                    connections[topic] = writer.add_connection(
                        topic, ros.__msgtype__, typestore=types.store
                    )
                raw = types.store.serialize_cdr(ros, ros.__msgtype__)
                writer.write(connections[topic], WALL_NS + round(t_s * 1e9) + i, raw)
        return path

    return write


WALL_NS = 1_765_000_000 * 10**9  # a wall-clock time in 2025, as a bag's record time
