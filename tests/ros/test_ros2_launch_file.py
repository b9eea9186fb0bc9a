"""The ROS 2 launch file: the processes it asks `ros2 launch` for, against `seahelm graph`'s.

The launch packages (ros-kilted-launch) have no PyPI wheel, so the file is loaded here with
stand-ins for the four launch classes it uses, which record their arguments. The processes
it yields are compared with those that `seahelm graph --runtime ros2` starts.
"""

from __future__ import annotations

import importlib.util
import sys
import types
from pathlib import Path
from typing import Any

import pytest

from seahelm.errors import SeahelmError
from seahelm.graph import build_graph
from seahelm.ros.launch import ROS2_LAUNCH_FILE, graph_commands
from seahelm.ros.lockstep import SIMULATOR_NODES
from seahelm.scenario import load_scenario


class _Recorded:
    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.args, self.kwargs = args, kwargs


class _Configuration:
    def __init__(self, name: str) -> None:
        self.name = name

    def perform(self, context: Any) -> str:
        return str(context.launch_configurations[self.name])


@pytest.fixture
def launch_file(monkeypatch: pytest.MonkeyPatch) -> Any:
    """The launch file as a module, over stand-in launch packages."""
    launch = types.ModuleType("launch")
    actions = types.ModuleType("launch.actions")
    substitutions = types.ModuleType("launch.substitutions")
    for name in ("LaunchDescription",):
        setattr(launch, name, type(name, (_Recorded,), {}))
    for name in ("DeclareLaunchArgument", "ExecuteProcess", "OpaqueFunction", "Shutdown"):
        setattr(actions, name, type(name, (_Recorded,), {}))
    substitutions.LaunchConfiguration = _Configuration  # type: ignore[attr-defined]
    for module in (launch, actions, substitutions):
        monkeypatch.setitem(sys.modules, module.__name__, module)
    spec = importlib.util.spec_from_file_location("seahelm_ros2_launch", ROS2_LAUNCH_FILE)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _launch(module: Any, **arguments: str) -> list[Any]:
    """The process actions of ``ros2 launch FILE NAME:=VALUE ...``."""
    description = module.generate_launch_description()
    declared = {a.args[0]: a.kwargs["default_value"] for a in description.args[0][:-1]}
    unknown = set(arguments) - set(declared)
    assert not unknown, unknown
    context = types.SimpleNamespace(launch_configurations={**declared, **arguments})
    opaque = description.args[0][-1]
    return list(opaque.kwargs["function"](context))


def test_launch_file_starts_the_processes_of_seahelm_graph(
    launch_file: Any, tmp_path: Path
) -> None:
    actions = _launch(
        launch_file, scenario="open-water", seed="3", duration="20", out=str(tmp_path)
    )
    expected = graph_commands("ros2", "open-water", tmp_path, seed=3, duration_s=20.0)
    assert [(a.kwargs["name"], a.kwargs["cmd"]) for a in actions] == expected
    graph = build_graph(load_scenario("open-water"))
    vessel_side = [n.name for n in graph.nodes if n.name not in SIMULATOR_NODES]
    assert [a.kwargs["name"] for a in actions] == [*vessel_side, "simulator"]
    ends = {a.kwargs["name"]: a.kwargs["on_exit"] for a in actions}
    assert ends.pop("simulator") and not any(ends.values())  # the run ends with the simulator
    env = actions[0].kwargs["additional_env"]
    assert env["RMW_IMPLEMENTATION"] == "rmw_fastrtps_cpp"


@pytest.mark.parametrize(("use_sim_time", "clock"), [("true", []), ("false", ["--wall-time"])])
def test_launch_file_without_the_simulator_runs_the_nodes_free(
    launch_file: Any, use_sim_time: str, clock: list[str]
) -> None:
    actions = _launch(launch_file, simulator="false", use_sim_time=use_sim_time)
    names = [a.kwargs["name"] for a in actions]
    assert "simulator" not in names and "path_planner" in names and "inner_loop" in names
    for action in actions:
        cmd = action.kwargs["cmd"]
        assert cmd[1:4] == ["-m", "seahelm.ros.ros2", action.kwargs["name"]]
        assert [a for a in cmd if a in ("--free", "--wall-time")] == ["--free", *clock]
        assert action.kwargs["on_exit"] is None


def test_launch_file_rejects_wall_time_with_its_own_simulator(launch_file: Any) -> None:
    with pytest.raises(SeahelmError, match="wall time"):
        _launch(launch_file, use_sim_time="false")
