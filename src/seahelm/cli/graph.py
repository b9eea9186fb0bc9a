"""``seahelm graph``: the node graph, one process per node on ROS 1 or ROS 2."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from seahelm.cli.checks import check_seed, output_folder
from seahelm.cli.console import console
from seahelm.errors import SeahelmError
from seahelm.scenario import load_scenario

__all__ = ["graph"]


def graph(
    scenario: Annotated[str, typer.Argument(help="bundled scenario name or path to a YAML file")],
    runtime: Annotated[str, typer.Option(help="inprocess, ros1 or ros2")] = "inprocess",
    duration: Annotated[
        float | None, typer.Option(min=0.1, help="simulated seconds (default: the scenario's)")
    ] = None,
    seed: Annotated[int | None, typer.Option(help="seed (default: the scenario's)")] = None,
    out: Annotated[Path | None, typer.Option(help="output folder")] = None,
    perception: Annotated[
        str | None, typer.Option(help="camera or oracle (default: the scenario's)")
    ] = None,
    simulator: Annotated[
        bool,
        typer.Option(
            help="start seahelm's simulator; --no-simulator: only the vessel-side nodes, free, "
            "against another simulator or a vessel, until Ctrl-C"
        ),
    ] = True,
    sim_time: Annotated[
        bool,
        typer.Option(
            "--sim-time/--wall-time",
            help="--no-simulator: step on ROS time (/clock) or on the wall clock",
        ),
    ] = True,
) -> None:
    """Run the node graph, one process per node on ROS 1 or ROS 2; write summary.json."""
    from seahelm.ros.launch import run_graph, run_vessel_side

    sc = load_scenario(scenario)
    seed = check_seed(sc.seed if seed is None else seed)
    out = output_folder(out or Path("runs") / f"{sc.slug}-seed{seed}-{runtime}")
    if not simulator:
        if duration is not None:
            raise SeahelmError("--duration: the other simulator decides, drop it")
        run_vessel_side(scenario, runtime, out, seed, perception, sim_time, console.print)
        return
    if not sim_time:
        raise SeahelmError("--wall-time: only with --no-simulator (ours drives /clock)")
    s = run_graph(scenario, runtime, out, seed, duration, perception, console.print)
    console.print(
        f"goals {s['goals_reached']}/{s['goals_total']}, collision {s['collision']}, "
        f"sim {s['sim_time_s']:.0f} s in {s['wall_time_s']:.1f} s "
        f"({s['real_time_factor']}x real time); results in {out}/"
    )
    if s["fault"] is not None:
        console.print(f"seahelm: run ended by a fault: {s['fault']}")
        raise typer.Exit(1)
