"""seahelm's node graph (report Fig. 5) on ROS 2, one process per node, for ``ros2 launch``.

The processes are those of ``seahelm graph --runtime ros2``
(:func:`seahelm.ros.launch.graph_commands`), run with the Python that runs the launch, which
must import seahelm (and the ``launch`` package). ``simulator:=false`` leaves seahelm's
simulator (traffic, vessel_sim, sensors, camera) out for another simulator or the vessel, as
``seahelm graph --no-simulator``: the vessel-side nodes then step at their rates on ROS time
(``use_sim_time:=true``, the default: ``/clock``) or on the wall clock
(``use_sim_time:=false``). The environment is that of ``seahelm graph``
(:func:`seahelm.ros.launch.loopback_env`: Fast DDS on the loopback unless
``ROS_AUTOMATIC_DISCOVERY_RANGE`` is set). With the simulator, the launch ends when it does.

    ros2 launch "$(python -c 'import seahelm.ros.launch as m; print(m.ROS2_LAUNCH_FILE)')" \
        scenario:=paper-single-obstacle duration:=60
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, OpaqueFunction, Shutdown
from launch.substitutions import LaunchConfiguration

from seahelm.ros.launch import graph_commands, loopback_env

#: name: (default, description), as the ROS 1 launch file's arguments
ARGUMENTS = {
    "scenario": ("paper-single-obstacle", "bundled scenario name or YAML path"),
    "seed": ("", "seed (default: the scenario's)"),
    "perception": ("", "camera or oracle (default: the scenario's)"),
    "simulator": ("true", "false: leave seahelm's simulator out (another simulator, a vessel)"),
    "use_sim_time": ("true", "with simulator:=false: ROS time (/clock); false: the wall clock"),
    "duration": ("", "simulated seconds, with the simulator (default: the scenario's)"),
    "out": (str(Path.cwd() / "runs" / "ros2-launch"), "where the simulator writes its results"),
}


def _flag(name: str, text: str) -> bool:
    if text.strip().lower() not in ("true", "false"):
        raise ValueError(f"{name}: expected true or false, got {text!r}")
    return text.strip().lower() == "true"


def processes(values: dict[str, str]) -> list[ExecuteProcess]:
    """The processes of the graph for the launch arguments ``values`` (name: text)."""
    commands = graph_commands(
        "ros2",
        values["scenario"],
        Path(values["out"]),
        seed=int(values["seed"]) if values["seed"] else None,
        duration_s=float(values["duration"]) if values["duration"] else None,
        perception=values["perception"] or None,
        simulator=_flag("simulator", values["simulator"]),
        use_sim_time=_flag("use_sim_time", values["use_sim_time"]),
    )
    base = dict(os.environ)
    env = {k: v for k, v in loopback_env("ros2", base).items() if base.get(k) != v}
    return [
        ExecuteProcess(
            cmd=argv,
            name=name,
            output="screen",
            additional_env=env,
            on_exit=[Shutdown(reason="seahelm's simulator ended")] if name == "simulator" else None,
        )
        for name, argv in commands
    ]


def _opaque(context: Any, *args: Any, **kwargs: Any) -> list[ExecuteProcess]:
    return processes({name: LaunchConfiguration(name).perform(context) for name in ARGUMENTS})


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription(
        [
            *(
                DeclareLaunchArgument(name, default_value=default, description=text)
                for name, (default, text) in ARGUMENTS.items()
            ),
            OpaqueFunction(function=_opaque),
        ]
    )
