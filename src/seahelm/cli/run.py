"""``seahelm run``: one closed-loop run headless, its log, results and plots."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from seahelm.cli.checks import check_graph, check_seed, output_folder
from seahelm.cli.console import console
from seahelm.errors import SeahelmError, UnknownNameError
from seahelm.scenario import load_scenario

if TYPE_CHECKING:
    from seahelm.gemini.loop import GeminiLoop
    from seahelm.graph import Graph
    from seahelm.logs.mcap_log import RunLog
    from seahelm.runtime.executor import Executor
    from seahelm.scenario import Scenario
    from seahelm.video import VideoRecorder

__all__ = ["run"]


def run(
    scenario: Annotated[str, typer.Argument(help="bundled scenario name or path to a YAML file")],
    out: Annotated[Path | None, typer.Option(help="output folder")] = None,
    seed: Annotated[int | None, typer.Option(help="seed (default: the scenario's)")] = None,
    perception: Annotated[
        str | None,
        typer.Option(help="camera or oracle (default: the scenario's perception.kind, camera)"),
    ] = None,
    quiet: Annotated[bool, typer.Option(help="no progress bar")] = False,
    video: Annotated[
        bool, typer.Option(help="also write camera.mp4: annotated camera frames (camera only)")
    ] = False,
    live: Annotated[
        bool, typer.Option(help="serve the log live to Foxglove (ws://127.0.0.1:PORT), paced")
    ] = False,
    live_port: Annotated[int, typer.Option(help="--live: the port on 127.0.0.1")] = 8765,
    live_rate: Annotated[
        float, typer.Option(help="--live: simulated seconds per wall-clock second")
    ] = 1.0,
    gemini_port: Annotated[
        int | None,
        typer.Option(
            min=0,
            max=65535,
            help="send /force_control through Gemini's gRPC ApplyForce, served by the "
            "simulator on 127.0.0.1:PORT (0: a free port)",
        ),
    ] = None,
) -> None:
    """Run the closed loop headless and write summary.json, timeseries.csv, plots and run.mcap.

    Ctrl-C or SIGTERM ends the run at once with all of them, up to there (exit 130, 143)."""
    from seahelm.errors import lookup
    from seahelm.graph import PERCEPTION
    from seahelm.interrupt import signals_stop_runs

    if perception is not None:
        lookup(PERCEPTION, perception, "--perception")
    sc = load_scenario(scenario)
    seed = check_seed(sc.seed if seed is None else seed)
    if live and not (math.isfinite(live_rate) and live_rate > 0.0):
        raise SeahelmError(f"--live-rate: expected a positive number, got {live_rate}")
    if not 0 < live_port < 65536:
        raise SeahelmError(f"--live-port: expected a port from 1 to 65535, got {live_port}")
    check_graph(sc, scenario, perception)  # nothing is written for a scenario that fails
    out = output_folder(out or Path("runs") / f"{sc.slug}-seed{seed}")
    with signals_stop_runs():  # Ctrl-C, SIGTERM: the run ends at that tick, its record whole
        _run(sc, seed, out, perception, quiet, video, live, live_port, live_rate, gemini_port)


def _run(
    sc: Scenario,
    seed: int,
    out: Path,
    perception: str | None,
    quiet: bool,
    video: bool,
    live: bool,
    live_port: int,
    live_rate: float,
    gemini_port: int | None,
) -> None:
    """`seahelm run` once its options are checked: run, log, write the results."""
    from seahelm.logs.mcap_log import RunLog
    from seahelm.results import write_results
    from seahelm.runner import run_scenario

    log = RunLog(out / "run.mcap", sc, seed, perception, live_port if live else None, live_rate)
    if log.live_port is not None:
        console.print(f"live: Foxglove WebSocket on ws://127.0.0.1:{log.live_port}, {live_rate}x")
    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.fields[t]}"),
        TimeElapsedColumn(),
        console=console,
        disable=quiet,
    ) as bar:
        task = bar.add_task(f"{sc.name} seed {seed}", total=sc.duration_s, t="")

        def progress(t_s: float, total_s: float) -> None:
            if int(t_s) % 20 == 0:
                bar.update(task, completed=t_s, t=f"{t_s:.0f}/{total_s:.0f} s")

        recorders: list[VideoRecorder] = []
        gemini: list[GeminiLoop] = []  # grpc is imported only with --gemini-port
        observe = _observer(log, out, video, gemini_port, recorders, gemini)
        try:
            result = run_scenario(sc, seed, perception, progress, observe)
            log.finish(result.summary)
        finally:
            log.close()
            for recorder in recorders:
                recorder.close()
            for loop in gemini:
                loop.close()
        bar.update(task, completed=sc.duration_s)
    stopped = result.summary["interrupted_by"] is not None
    write_results(result, out, sc.vessel.force_limit, plots=not stopped)
    _print_outcome(result.summary, out, video)


def _observer(
    log: RunLog,
    out: Path,
    video: bool,
    gemini_port: int | None,
    recorders: list[VideoRecorder],
    gemini: list[GeminiLoop],
) -> Callable[[Graph, Executor], None]:
    """What attaches to the run's graph: the log, the Gemini loop, the video recorder."""
    from seahelm.nodes.simulator import CameraNode
    from seahelm.video import VideoRecorder

    def observe(graph: Graph, executor: Executor) -> None:
        log.attach(graph, executor)
        if gemini_port is not None:
            from seahelm.gemini.loop import GeminiLoop

            gemini.append(GeminiLoop(executor, gemini_port))
            console.print(f"gemini: ApplyForce served on {gemini[-1].server.address}")
        if video:
            camera = next((n for n in graph.nodes if isinstance(n, CameraNode)), None)
            if camera is None:
                raise UnknownNameError("--video: needs camera perception (--perception camera)")
            name = "Front" if "Front" in camera.cameras else next(iter(camera.cameras))
            recorders.append(VideoRecorder(out / "camera.mp4", camera.cameras[name], name))
            recorders[-1].attach(executor)

    return observe


def _print_outcome(s: dict[str, Any], out: Path, video: bool) -> None:
    """The run's figures and files on the console; exit 1 on a fault, 130/143 when stopped."""
    from seahelm.interrupt import exit_code

    clearance = "n/a" if s["min_clearance_m"] is None else f"{s['min_clearance_m']:.2f} m"
    console.print(
        f"goals {s['goals_reached']}/{s['goals_total']}, collision {s['collision']}, "
        f"min clearance {clearance}, sim {s['sim_time_s']:.0f} s in "
        f"{s['wall_time_s']:.1f} s ({s['real_time_factor']}x real time)"
    )
    stopped = s["interrupted_by"] is not None
    plots = "" if stopped else "trajectory.png, control.png, "
    files = f"summary.json, timeseries.csv, {plots}run.mcap" + (", camera.mp4" if video else "")
    console.print(f"results in {out}/ ({files})")
    if stopped:
        console.print(f"plots: seahelm report {out}/run.mcap")
    if s["fault"] is not None:
        console.print(f"seahelm: run ended by a fault: {s['fault']}")
        raise typer.Exit(1)
    if s["interrupted_by"] is not None:
        console.print(f"seahelm: run stopped by {s['interrupted_by']} at t={s['sim_time_s']:.2f} s")
        raise typer.Exit(exit_code(s["interrupted_by"]))
