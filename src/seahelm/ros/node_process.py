"""One process of the ROS graph: a vessel-side node, or seahelm's simulator.

``python -m seahelm.ros.ros1|ros2 NODE SCENARIO [--seed N] [--perception P] [--free] ...``
(:func:`parse_node_args`) runs :func:`node_main` on that runtime's transport. The simulator
hosts traffic, vessel_sim, sensors and camera, drives the others in lock step
(:class:`~seahelm.ros.lockstep.Coordinator`) and writes ``summary.json``, ``timeseries.csv``,
the plots and ``run.mcap``, as ``seahelm run`` does; a vessel-side node answers its step
requests, or with ``--free`` steps at its rate on ROS time.
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from seahelm.errors import SeahelmError, UnknownNameError
from seahelm.graph import build_graph
from seahelm.logs.mcap_log import RunLog
from seahelm.messages import GeneralizedForce
from seahelm.nodes import FORCE
from seahelm.results import write_results
from seahelm.ros.host import NodeHost, Transport, node_rng
from seahelm.ros.lockstep import (
    SIMULATOR_NODES,
    Coordinator,
    run_coordinated,
    run_free,
    serve_lockstep,
)
from seahelm.runner import Recorder
from seahelm.scenario import Scenario, load_scenario

__all__ = ["STEP_TIMEOUT_S", "exit_on_error", "node_main", "parse_node_args", "scenario_for"]

STEP_TIMEOUT_S = 60.0


def parse_node_args(argv: Sequence[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="seahelm-node", description="one process of the graph")
    p.add_argument("node", help="a node of the graph, or 'simulator'")
    p.add_argument("scenario", help="bundled scenario name or YAML path")
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--perception", default=None)
    p.add_argument("--free", action="store_true", help="step on ROS time, not in lock step")
    p.add_argument(
        "--wall-time",
        action="store_true",
        help="ROS 2, with --free: step on the wall clock, not /clock (ROS 1: /use_sim_time)",
    )
    p.add_argument("--out", type=Path, default=None, help="simulator: where to write results")
    p.add_argument("--duration", type=float, default=None, help="simulator: sim seconds")
    p.add_argument(
        "--pace", type=float, default=None, help="simulator: real-time factor, nodes run free"
    )
    p.add_argument("--timeout", type=float, default=STEP_TIMEOUT_S)
    p.add_argument(
        "--gemini",
        default=None,
        metavar="HOST:PORT",
        help="inner_loop, free: send /force_control to Gemini by gRPC ApplyForce, not on ROS",
    )
    return p.parse_args(list(argv))


def scenario_for(name: str, duration_s: float | None) -> Scenario:
    """The scenario ``name`` (bundled name or YAML path), with ``duration_s`` when given."""
    sc = load_scenario(name)
    return sc if duration_s is None else sc.model_copy(update={"duration_s": duration_s})


def _watch_parent() -> None:
    """End this process when the one that started it goes (no orphans after a SIGKILL)."""
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(3)

    threading.Thread(target=watch, daemon=True).start()


def node_main(args: argparse.Namespace, transport: Transport) -> None:
    """One process of the graph on ``transport``: a vessel-side node, or the simulator."""
    _watch_parent()
    sc = scenario_for(args.scenario, args.duration)
    seed = sc.seed if args.seed is None else args.seed
    graph = build_graph(sc, args.perception, wall_clock=bool(args.free))
    names = [n.name for n in graph.nodes]
    if args.node == "simulator":
        remote = [n for n in names if n not in SIMULATOR_NODES]
        out = args.out or Path("runs") / f"{sc.slug}-seed{seed}"
        out.mkdir(parents=True, exist_ok=True)
        coordinator = Coordinator(graph.nodes, seed, transport, remote, args.timeout, args.pace)
        with RunLog(out / "run.mcap", sc, seed, args.perception) as log:
            log.attach(graph, coordinator)
            result = run_coordinated(coordinator, sc, Recorder(graph), seed, sc.duration_s)
            log.finish(result.summary)
        write_results(result, out, sc.vessel.force_limit)
        return
    if args.node not in names or args.node in SIMULATOR_NODES:
        choices = [n for n in names if n not in SIMULATOR_NODES]
        raise UnknownNameError(
            f"node: expected simulator or one of {', '.join(choices)}, got {args.node!r}"
        )
    i = names.index(args.node)
    node = graph.nodes[i]
    host = NodeHost(node, node_rng(seed, i, len(names)), transport)
    published = [t for t in node.inputs if any(t in n.outputs for n in graph.nodes)]
    if args.gemini is not None:
        _forces_to_gemini(host, args.gemini, bool(args.free))
    if args.free:
        run_free(host, transport, published)
    else:
        serve_lockstep(host, transport, published, args.timeout)


def _forces_to_gemini(host: NodeHost, target: str, free: bool) -> None:
    """The inner loop's forces go to a Gemini by ``ApplyForce`` (Njord's bridge does that
    from ROS; here it is skipped: run one or the other, or each force acts twice)."""
    if FORCE not in host.node.outputs or not free:
        raise SeahelmError(
            f"--gemini: expected the inner_loop node with --free, got {host.node.name}"
            + ("" if free else " in lock step")
        )
    from seahelm.gemini.force_service import ForceClient, GeminiError

    client = ForceClient(target)

    def send(force: GeneralizedForce) -> None:
        if not client.apply_force(force):
            raise GeminiError(f"ApplyForce to {target}: refused {force}")

    host.send(FORCE, send)


def exit_on_error(main: Callable[[], None]) -> None:
    """Run a node process's ``main``: a SeahelmError is one line on stderr and exit 2."""
    try:
        main()
    except SeahelmError as exc:
        print(f"seahelm: error: {exc}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        sys.exit(130)
