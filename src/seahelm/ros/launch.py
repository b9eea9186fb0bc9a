"""``seahelm graph``: the node graph as separate processes on ROS 1 or ROS 2, or in process.

For ``ros1`` and ``ros2`` this starts (and, whatever happens, stops) every process itself:
a rosmaster for ROS 1 when none answers at ``ROS_MASTER_URI``, one process per
vessel-side node (``python -m seahelm.ros.ros1|ros2 NODE SCENARIO``) and the simulator
process, which drives the run in lock step and writes ``summary.json``, ``timeseries.csv``, the
plots and ``run.mcap`` (the same as ``seahelm run``). Everything is bound to the loopback:
ROS 1 with ROS_IP=ROS_HOSTNAME=127.0.0.1 and the master on 127.0.0.1 (a rosmaster, not
roscore: roscore's rosout is roscpp, which binds every interface), ROS 2 with the Fast DDS
profile ``fastdds_loopback.xml``. Each process's output goes to ``OUT/logs/NAME.log``.

Without seahelm's simulator (:func:`run_vessel_side`, ``seahelm graph --no-simulator``, as
``simulator:=false`` of the launch files) only the vessel-side nodes start, free: each steps
at its rate on ROS time (``/clock`` from the other simulator) or on the wall clock (a vessel),
until stopped. :func:`graph_commands` gives the processes of either, for ``seahelm graph`` and
the ROS 2 launch file (``ros2_launch/seahelm.launch.py``) alike. Each process runs
:func:`seahelm.ros.node_process.node_main`.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any
from urllib.parse import urlparse

from seahelm.errors import SeahelmError, UnknownNameError
from seahelm.graph import build_graph
from seahelm.logs.mcap_log import RunLog
from seahelm.results import write_results
from seahelm.ros.lockstep import SIMULATOR_NODES
from seahelm.ros.node_process import scenario_for
from seahelm.runner import run_scenario

__all__ = [
    "ROS2_LAUNCH_FILE",
    "RUNTIMES",
    "Processes",
    "check_runtime",
    "graph_commands",
    "loopback_env",
    "master_online",
    "missing_runtime",
    "run_graph",
    "run_vessel_side",
]

RUNTIMES = ("inprocess", "ros1", "ros2")
DEFAULT_MASTER = "http://127.0.0.1:11311"
FASTDDS_PROFILE = Path(__file__).with_name("fastdds_loopback.xml")
#: the ROS 2 launch file of the graph (``ros2 launch FILE``), beside the ROS 1 package
ROS2_LAUNCH_FILE = Path(__file__).with_name("ros2_launch") / "seahelm.launch.py"


def loopback_env(runtime: str, base: Mapping[str, str] | None = None) -> dict[str, str]:
    """The environment of the graph's processes: ROS on the loopback only, by default."""
    env = dict(os.environ if base is None else base)
    if runtime == "ros1":
        env.setdefault("ROS_MASTER_URI", DEFAULT_MASTER)
        if "ROS_IP" not in env and "ROS_HOSTNAME" not in env:
            env["ROS_IP"] = env["ROS_HOSTNAME"] = "127.0.0.1"
        env.setdefault("ROS_HOME", str(Path.home() / ".ros"))
    elif runtime == "ros2":  # see fastdds_loopback.xml for why not LOCALHOST
        if "ROS_AUTOMATIC_DISCOVERY_RANGE" not in env:
            env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SYSTEM_DEFAULT"
            env.setdefault("FASTDDS_DEFAULT_PROFILES_FILE", str(FASTDDS_PROFILE))
        env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    env["PYTHONUNBUFFERED"] = "1"
    return env


class Processes:
    """The children of one run: started in their own session, stopped in reverse order."""

    def __init__(self, logs: Path, env: Mapping[str, str]) -> None:
        self.logs, self.env = logs, dict(env)
        self.children: list[tuple[str, subprocess.Popen[bytes]]] = []
        logs.mkdir(parents=True, exist_ok=True)

    def start(self, name: str, argv: Sequence[str]) -> subprocess.Popen[bytes]:
        with open(self.logs / f"{name}.log", "wb") as log:
            proc = subprocess.Popen(
                list(argv),
                env=self.env,
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        self.children.append((name, proc))
        return proc

    def failed(self) -> str | None:
        for name, proc in self.children:
            if proc.poll() not in (None, 0):
                return f"{name} exited with code {proc.returncode}: {self.tail(name)}"
        return None

    def tail(self, name: str) -> str:
        lines = (self.logs / f"{name}.log").read_text(errors="replace").strip().splitlines()
        errors = [line for line in lines if "error" in line.lower()]
        return (errors or lines or ["(no output)"])[-1]

    def start_master(self, uri: str) -> None:
        """A rosmaster on the loopback port of ``uri``; returns once it answers.

        Not ``roscore``: that also starts rosout, a roscpp node, and roscpp binds every
        interface whatever ROS_IP says. rospy nodes log to /rosout without it.
        """
        url = urlparse(uri)
        if url.hostname not in ("127.0.0.1", "localhost"):
            raise SeahelmError(
                f"ROS_MASTER_URI: no master answers at {uri} (only a local one is started)"
            )
        self.start("rosmaster", ["rosmaster", "--core", "-p", str(url.port or 11311)])
        deadline = time.monotonic() + 30.0
        while not master_online(uri):
            if (why := self.failed()) is not None or time.monotonic() > deadline:
                raise SeahelmError(f"rosmaster: did not start at {uri}: {why or 'timeout'}")
            time.sleep(0.2)

    def stop(self) -> None:
        for _, proc in reversed(self.children):
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGINT)
        deadline = time.monotonic() + 10.0
        for _, proc in reversed(self.children):
            try:
                proc.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()


def master_online(uri: str) -> bool:
    from xmlrpc.client import ServerProxy

    try:
        answer: Any = ServerProxy(uri).getPid("/seahelm_graph")
    except OSError:
        return False
    return bool(answer[0] == 1)


def _set_sim_time(uri: str, use_sim_time: bool = True) -> None:
    from xmlrpc.client import ServerProxy

    ServerProxy(uri).setParam("/seahelm_graph", "/use_sim_time", use_sim_time)


def graph_commands(
    runtime: str,
    scenario: str,
    out: Path,
    seed: int | None = None,
    duration_s: float | None = None,
    perception: str | None = None,
    free_pace: float | None = None,
    simulator: bool = True,
    use_sim_time: bool = True,
    python: str = sys.executable,
) -> list[tuple[str, list[str]]]:
    """(name, argv) of each process of the graph on ``runtime`` ("ros1", "ros2"): the
    vessel-side nodes and, with ``simulator``, seahelm's simulator last.

    Without the simulator, or with ``free_pace``, the nodes run free. ``use_sim_time=False``
    (without the simulator only) has them step on the wall clock instead of /clock: on ROS 2
    a flag of each node's, on ROS 1 the master's ``/use_sim_time``, which the caller sets.
    """
    if not (simulator or free_pace is None):
        raise SeahelmError("--pace: paces seahelm's simulator, which is left out")
    if not (use_sim_time or not simulator):
        raise SeahelmError("wall time: only without seahelm's simulator, which drives /clock")
    module = f"seahelm.ros.{runtime}"
    common = [] if seed is None else ["--seed", str(seed)]
    common += ["--perception", perception] if perception else []
    free = [] if simulator and free_pace is None else ["--free"]
    free += [] if use_sim_time or runtime != "ros2" else ["--wall-time"]
    graph = build_graph(scenario_for(scenario, duration_s), perception)
    commands = [
        (node.name, [python, "-m", module, node.name, scenario, *common, *free])
        for node in graph.nodes
        if node.name not in SIMULATOR_NODES
    ]
    if simulator:
        extra = [] if duration_s is None else ["--duration", repr(duration_s)]
        extra += [] if free_pace is None else ["--pace", repr(free_pace)]
        argv = [python, "-m", module, "simulator", scenario, *common, "--out", str(out), *extra]
        commands.append(("simulator", argv))
    return commands


def run_graph(
    scenario: str,
    runtime: str,
    out: Path,
    seed: int | None = None,
    duration_s: float | None = None,
    perception: str | None = None,
    progress: Callable[[str], None] | None = None,
    free_pace: float | None = None,
) -> dict[str, Any]:
    """Run the graph on ``runtime`` and return the summary (also in ``out/summary.json``).

    ``free_pace``: the nodes run free on ROS time, as against Njord's simulator, and ours
    publishes ``/clock`` at this real-time factor (the run is then not the in-process one).
    """
    if runtime not in RUNTIMES:
        raise UnknownNameError(f"--runtime: expected one of {', '.join(RUNTIMES)}, got {runtime!r}")
    sc = scenario_for(scenario, duration_s)
    seed = sc.seed if seed is None else seed
    if runtime == "inprocess":
        out.mkdir(parents=True, exist_ok=True)
        with RunLog(out / "run.mcap", sc, seed, perception) as log:
            result = run_scenario(sc, seed, perception, observe=log.attach)
            log.finish(result.summary)
        write_results(result, out, sc.vessel.force_limit)
        return result.summary
    check_runtime(runtime)
    env = loopback_env(runtime)
    procs = Processes(out / "logs", env)
    commands = graph_commands(runtime, scenario, out, seed, duration_s, perception, free_pace)
    (out / "summary.json").unlink(missing_ok=True)
    if threading.current_thread() is threading.main_thread():  # SIGTERM stops children too
        signal.signal(signal.SIGTERM, _interrupt)
    try:
        if runtime == "ros1":
            uri = env["ROS_MASTER_URI"]
            if not master_online(uri):
                procs.start_master(uri)
            _set_sim_time(uri)
        for name, argv in commands[:-1]:
            procs.start(name, argv)
        sim = procs.start(*commands[-1])
        if progress is not None:
            progress(f"{runtime}: {len(procs.children)} processes, logs in {out / 'logs'}/")
        while sim.poll() is None:
            if (why := procs.failed()) is not None:
                raise SeahelmError(f"{runtime}: {why}")
            time.sleep(0.2)
        if sim.returncode != 0:
            raise SeahelmError(f"{runtime}: simulator: {procs.tail('simulator')}")
    finally:
        procs.stop()
    summary: dict[str, Any] = json.loads((out / "summary.json").read_text())
    return summary


def run_vessel_side(
    scenario: str,
    runtime: str,
    out: Path,
    seed: int | None = None,
    perception: str | None = None,
    use_sim_time: bool = True,
    progress: Callable[[str], None] | None = None,
) -> None:
    """The vessel-side nodes on ``runtime``, free, against another simulator or a vessel,
    until interrupted (Ctrl-C, SIGTERM) or one of them fails; then stops them all.

    They read Njord's topics (``/nav/pose``, ``/nav/twist``, the camera) and publish
    ``/force_control``; ``use_sim_time``: on ROS time (``/clock``), else the wall clock (ROS 1:
    the master's ``/use_sim_time``, set here). ROS 1 starts a master only on the loopback.
    """
    if runtime not in ("ros1", "ros2"):
        raise UnknownNameError(
            f"--runtime: without the simulator expected ros1 or ros2, got {runtime!r}"
        )
    sc = scenario_for(scenario, None)
    seed = sc.seed if seed is None else seed
    commands = graph_commands(
        runtime, scenario, out, seed, perception=perception, simulator=False,
        use_sim_time=use_sim_time,
    )  # fmt: skip
    check_runtime(runtime)
    env = loopback_env(runtime)
    procs = Processes(out / "logs", env)
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _interrupt)
    try:
        if runtime == "ros1":
            uri = env["ROS_MASTER_URI"]
            if not master_online(uri):
                procs.start_master(uri)
            _set_sim_time(uri, use_sim_time)
        for name, argv in commands:
            procs.start(name, argv)
        if progress is not None:
            clock = "ROS time (/clock)" if use_sim_time else "the wall clock"
            progress(f"{runtime}: {len(commands)} vessel-side nodes on {clock}, logs in "
                     f"{out / 'logs'}/; Ctrl-C stops them")  # fmt: skip
        while any(proc.poll() is None for _, proc in procs.children):
            if (why := procs.failed()) is not None:
                raise SeahelmError(f"{runtime}: {why}")
            time.sleep(0.2)
    except KeyboardInterrupt:
        pass
    finally:
        procs.stop()


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def missing_runtime(runtime: str) -> str | None:
    """Why ``runtime``'s middleware cannot be used here, in one line, or None when it can
    (asked in a child process, so that this one stays clean)."""
    check = subprocess.run(
        [
            sys.executable,
            "-c",
            f"import seahelm.ros.{runtime} as m; print(m.available() or '')",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    why = check.stdout.strip() if check.returncode == 0 else check.stderr.strip()
    if why:
        return why.splitlines()[-1]
    return None if check.returncode == 0 else f"the check exited with {check.returncode}"


def check_runtime(runtime: str) -> None:
    """Fail in one line when ``runtime``'s middleware is not installed."""
    why = missing_runtime(runtime)
    if why is not None:
        raise SeahelmError(f"--runtime {runtime}: {why}")
