"""The ``seahelm`` command line: run scenarios, list them, benchmark.

A user mistake (bad scenario file, unknown name) prints one line ``seahelm: error: ...`` and
exits with code 2, never a traceback.
"""

from __future__ import annotations

import json
import math
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from seahelm.errors import SeahelmError, UnknownNameError
from seahelm.scenario import bundled_scenarios, load_scenario

if TYPE_CHECKING:
    from seahelm.gemini.loop import GeminiLoop
    from seahelm.scenario import Scenario

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="seahelm: autonomous surface vessel navigation.",
)
bench_app = typer.Typer(no_args_is_help=True, help="Benchmarks that print figures.")
app.add_typer(bench_app, name="bench")
detector_app = typer.Typer(no_args_is_help=True, help="The boat detector: train and evaluate.")
app.add_typer(detector_app, name="detector")
console = Console(stderr=True)


@app.command()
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
    from seahelm.graph import PERCEPTION_MODES
    from seahelm.interrupt import signals_stop_runs

    if perception is not None and perception not in PERCEPTION_MODES:
        raise UnknownNameError(
            f"--perception: expected one of {', '.join(PERCEPTION_MODES)}, got {perception!r}"
        )
    sc = load_scenario(scenario)
    seed = _seed(sc.seed if seed is None else seed)
    if live and not (math.isfinite(live_rate) and live_rate > 0.0):
        raise SeahelmError(f"--live-rate: expected a positive number, got {live_rate}")
    if not 0 < live_port < 65536:
        raise SeahelmError(f"--live-port: expected a port from 1 to 65535, got {live_port}")
    _check_graph(sc, scenario, perception)  # nothing is written for a scenario that fails
    out = _output_folder(out or Path("runs") / f"{sc.slug}-seed{seed}")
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
    from seahelm.graph import Graph
    from seahelm.interrupt import exit_code
    from seahelm.logs.mcap_log import RunLog
    from seahelm.nodes.simulator import CameraNode
    from seahelm.results import write_results
    from seahelm.runner import run_scenario
    from seahelm.runtime.executor import Executor
    from seahelm.video import VideoRecorder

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
                recorders.append(VideoRecorder(out / "camera.mp4", camera.params))
                recorders[-1].attach(executor)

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
    write_results(result, out, sc.vessel.force_limit)
    s = result.summary
    clearance = "n/a" if s["min_clearance_m"] is None else f"{s['min_clearance_m']:.2f} m"
    console.print(
        f"goals {s['goals_reached']}/{s['goals_total']}, collision {s['collision']}, "
        f"min clearance {clearance}, sim {s['sim_time_s']:.0f} s in "
        f"{s['wall_time_s']:.1f} s ({s['real_time_factor']}x real time)"
    )
    files = "summary.json, timeseries.csv, trajectory.png, control.png, run.mcap" + (
        ", camera.mp4" if video else ""
    )
    console.print(f"results in {out}/ ({files})")
    if s["fault"] is not None:
        console.print(f"seahelm: run ended by a fault: {s['fault']}")
        raise typer.Exit(1)
    if s["interrupted_by"] is not None:
        console.print(f"seahelm: run stopped by {s['interrupted_by']} at t={s['sim_time_s']:.2f} s")
        raise typer.Exit(exit_code(s["interrupted_by"]))


@app.command()
def report(
    log: Annotated[
        Path, typer.Argument(help="a run.mcap, or a ROS 1 or ROS 2 bag (folder, .mcap, .db3)")
    ],
    out: Annotated[Path | None, typer.Option(help="output folder (default: LOG's /report)")] = None,
    scenario: Annotated[
        str | None, typer.Option(help="a bag's scenario (a run.mcap holds its own)")
    ] = None,
    seed: Annotated[int | None, typer.Option(help="a bag's seed (default: the scenario's)")] = None,
) -> None:
    """Re-create summary.json, timeseries.csv and the plots of a run from its log."""
    from seahelm.logs.report import read_log, replay
    from seahelm.results import write_results

    run = read_log(log, None if scenario is None else load_scenario(scenario), seed)
    result = replay(run)
    out = out or log.parent / "report"
    out.mkdir(parents=True, exist_ok=True)
    write_results(result, out, run.scenario.vessel.force_limit)
    console.print(f"report of {log} in {out}/ (summary.json, timeseries.csv, plots)")
    s = result.summary
    if run.cut_at_s is not None:
        console.print(
            f"seahelm: {log} is cut short at t={run.cut_at_s:.2f} s (no end record: the run was "
            f"killed): the figures are those up to there"
        )
    elif s["interrupted_by"] is not None:
        console.print(
            f"seahelm: the run was stopped by {s['interrupted_by']} at t={s['sim_time_s']:.2f} s"
        )


@app.command()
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
    seed = _seed(sc.seed if seed is None else seed)
    out = _output_folder(out or Path("runs") / f"{sc.slug}-seed{seed}-{runtime}")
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


#: the most runs one campaign takes
MAX_SEEDS = 1_000_000
#: results of an earlier run that a new run in the same folder must not leave beside its own
RUN_FILES = ("summary.json", "timeseries.csv", "trajectory.png", "control.png", "camera.mp4")


def _seed(seed: int) -> int:
    if not 0 <= seed < 2**63:
        raise SeahelmError(f"--seed: expected an integer from 0 to 2**63 - 1, got {seed}")
    return seed


def _seeds(text: str) -> list[int]:
    """``0-9`` or ``0,3,7`` or ``4``: each seed once, at most :data:`MAX_SEEDS`."""
    shape = f"expected a range like 0-9 or a list like 0,3,7, got {text!r}"
    try:
        if "-" in text.strip("-"):
            lo, hi = (int(v) for v in text.split("-", 1))
            if hi - lo + 1 > MAX_SEEDS:
                raise SeahelmError(f"--seeds: expected at most {MAX_SEEDS} seeds, got {text!r}")
            seeds = list(range(lo, hi + 1))
        else:
            seeds = [int(v) for v in text.split(",")]
    except ValueError:
        raise SeahelmError(f"--seeds: {shape}") from None
    if not seeds or min(seeds) < 0:
        raise SeahelmError(f"--seeds: {shape}")
    if len(set(seeds)) != len(seeds):
        raise SeahelmError(f"--seeds: expected each seed once, got {text!r}")
    if len(seeds) > MAX_SEEDS:
        raise SeahelmError(f"--seeds: expected at most {MAX_SEEDS} seeds, got {len(seeds)}")
    for seed in seeds:
        _seed(seed)
    return seeds


def _output_folder(out: Path) -> Path:
    """``out``, created and writable, without an earlier run's results; or a one-line error."""
    if out.exists() and not out.is_dir():
        raise SeahelmError(f"--out: expected a folder, got the file {out}")
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".seahelm-write-test"
        probe.write_bytes(b"")
        probe.unlink()
        for name in RUN_FILES:
            (out / name).unlink(missing_ok=True)
    except OSError as exc:
        why = exc.strerror or type(exc).__name__
        raise SeahelmError(f"--out: expected a writable folder, got {out} ({why})") from None
    return out


def _check_graph(sc: Scenario, source: str, perception: str | None) -> None:
    """Build the scenario's graph once (every parameter checked) before anything is written."""
    from seahelm.graph import build_graph

    try:
        build_graph(sc, perception)
    except UnknownNameError:
        raise
    except SeahelmError as exc:
        raise SeahelmError(f"{source}: {exc}") from None


@app.command()
def campaign(
    scenario: Annotated[str, typer.Argument(help="bundled scenario name or path to a YAML file")],
    seeds: Annotated[str, typer.Option(help="seeds: a range 0-9 or a list 0,3,7")] = "0-9",
    jobs: Annotated[int, typer.Option(help="parallel worker processes")] = 2,
    out: Annotated[Path | None, typer.Option(help="folder for every run's summary")] = None,
    perception: Annotated[
        str | None, typer.Option(help="camera or oracle (default: the scenario's)")
    ] = None,
) -> None:
    """Monte Carlo: run a scenario for many seeds and print one aggregate JSON object."""
    from seahelm.campaign import CampaignInterrupted, aggregate, run_campaign
    from seahelm.graph import PERCEPTION_MODES

    if perception is not None and perception not in PERCEPTION_MODES:
        raise UnknownNameError(
            f"--perception: expected one of {', '.join(PERCEPTION_MODES)}, got {perception!r}"
        )
    chosen = _seeds(seeds)
    if jobs < 1:
        raise SeahelmError(f"--jobs: expected at least 1, got {jobs}")
    jobs = min(jobs, len(chosen), os.cpu_count() or 1)
    if out is not None:
        out = _output_folder(out)
    try:
        summaries = run_campaign(scenario, chosen, jobs, perception, out)
    except CampaignInterrupted as stop:  # the finished runs' aggregate, and a failure
        if stop.summaries:
            print(json.dumps(aggregate(stop.summaries), indent=2))
        kept = f", their summaries in {out}" if out is not None and stop.summaries else ""
        print(
            f"seahelm: campaign {stop}: {len(stop.summaries)} of {len(chosen)} runs finished{kept}",
            file=sys.stderr,
        )
        raise typer.Exit(128 + stop.signum) from None
    print(json.dumps(aggregate(summaries), indent=2))


@app.command()
def scenarios() -> None:
    """List the bundled scenarios."""
    for name, path in bundled_scenarios().items():
        sc = load_scenario(path)
        print(f"{name:24s} {sc.description}")


@bench_app.command("loop")
def bench_loop(
    json_out: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    scenario: str = "paper-single-obstacle",
    perception: Annotated[
        str | None, typer.Option(help="camera or oracle (default: the scenario's)")
    ] = None,
) -> None:
    """Closed-loop speed: simulated seconds per wall-clock second (with run.mcap, as `run`)."""
    import tempfile

    from seahelm.logs.mcap_log import RunLog
    from seahelm.runner import run_scenario

    sc = load_scenario(scenario)
    with (
        tempfile.TemporaryDirectory() as tmp,
        RunLog(Path(tmp) / "run.mcap", sc, sc.seed, perception) as log,
    ):
        s = run_scenario(sc, perception=perception, observe=log.attach).summary
    figures = {k: s[k] for k in ("scenario", "sim_time_s", "wall_time_s", "real_time_factor")}
    figures["perception"] = perception or sc.perception.kind
    print(json.dumps(figures) if json_out else json.dumps(figures, indent=2))


@bench_app.command("safety")
def bench_safety(
    json_out: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    samples: int = 2000,
) -> None:
    """Safety-filter QP solve time on random states."""
    from seahelm.bench.safety import run as run_bench

    figures = run_bench(samples=samples)
    print(json.dumps(figures) if json_out else json.dumps(figures, indent=2))


@bench_app.command("planner")
def bench_planner(
    json_out: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    problems: int = 100,
    seed: int = 0,
) -> None:
    """Spline planner: cold and warm solves on a seeded suite, and SLSQP on the same NLP."""
    from seahelm.bench.planner import run as run_bench

    figures = run_bench(seed=seed, problems=problems)
    print(json.dumps(figures) if json_out else json.dumps(figures, indent=2))


@bench_app.command("signals")
def bench_signals(
    json_out: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    runs: Annotated[int, typer.Option(min=1, help="runs stopped by SIGINT or SIGTERM")] = 20,
    kills: Annotated[int, typer.Option(min=0, help="runs killed by SIGKILL")] = 4,
    seed: int = 0,
    max_delay: Annotated[
        float, typer.Option(min=0.0, help="the latest signal after the run's start [s]")
    ] = 5.0,
) -> None:
    """Ctrl-C, SIGTERM and SIGKILL at random times: time to stop, readable logs, reports."""
    from seahelm.bench.signals import run as run_bench

    figures = run_bench(runs=runs, kills=kills, seed=seed, max_delay_s=max_delay)
    print(json.dumps(figures) if json_out else json.dumps(figures, indent=2))


@bench_app.command("perception")
def bench_perception(
    json_out: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    episodes: Annotated[int, typer.Option(min=1, help="boats passed (one per episode)")] = 8,
    duration: Annotated[float, typer.Option(min=5.0, help="seconds per episode")] = 360.0,
    heldout: Annotated[int, typer.Option(min=10, help="held-out frames for the mAP")] = 200,
    seed: int = 0,
    search_every: Annotated[
        int, typer.Option(min=1, max=30, help="no boat ranged: the detector on 1 frame in N")
    ] = 2,
    width: Annotated[int, typer.Option(min=64, max=4096, help="camera image width [px]")] = 640,
    height: Annotated[int, typer.Option(min=48, max=4096, help="camera image height [px]")] = 360,
) -> None:
    """Camera perception on one core: stage times, real-time factor, detector mAP, range and
    footprint errors (Njord's cameras: --width 1920 --height 1080)."""
    from seahelm.bench.perception import one_core
    from seahelm.bench.perception import run as run_bench

    one_core()
    figures = run_bench(
        seed, episodes, duration, heldout, search_every=search_every, camera_px=(width, height)
    )
    print(json.dumps(figures) if json_out else json.dumps(figures, indent=2))


@bench_app.command("transport")
def bench_transport(
    json_out: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    samples: Annotated[int, typer.Option(min=10, help="round trips per message type")] = 200,
) -> None:
    """Round-trip latency (TwistStamped, 960x540 Image) and messages/s: inprocess, ros1, ros2."""
    from seahelm.bench.transport import run as run_bench

    figures = run_bench(samples=samples)
    print(json.dumps(figures) if json_out else json.dumps(figures, indent=2))


@detector_app.command("train")
def detector_train(
    seed: Annotated[int, typer.Option(help="seed of the weights, batch order, augmentation")] = 0,
    images: Annotated[int, typer.Option(help="training frames (seeds 0..images-1)")] = 3000,
    epochs: int = 40,
    threads: Annotated[int, typer.Option(help="torch threads (results depend on it)")] = 1,
    out: Annotated[
        Path | None, typer.Option(help="ONNX file (default: the packaged model)")
    ] = None,
) -> None:
    """Train the detector on rendered frames and export it to ONNX (needs the train extra)."""
    try:
        from seahelm.training.detector_train import train
    except ModuleNotFoundError as exc:
        raise SeahelmError(
            f"detector train: expected torch to be installed (pip install -e '.[train]'), "
            f"got no module {exc.name!r}"
        ) from None
    from seahelm.perception.detector import default_model_path

    figures = train(
        out or default_model_path(),
        seed=seed,
        train_images=images,
        epochs=epochs,
        threads=threads,
        log=lambda line: console.print(line),
    )
    print(json.dumps(figures, indent=2))


@detector_app.command("eval")
def detector_eval(
    model: Annotated[
        str, typer.Option(help="'model' (the packaged one) or an .onnx path")
    ] = "model",
    images: Annotated[int, typer.Option(help="held-out frames")] = 500,
    json_out: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    camera_height: Annotated[
        float, typer.Option(min=0.1, help="camera mount height above the water [m]")
    ] = 1.5,
    camera_pitch: Annotated[float, typer.Option(help="camera pitch, down positive [deg]")] = 0.0,
    width: Annotated[int, typer.Option(min=64, help="image width [px]")] = 640,
    height: Annotated[int, typer.Option(min=48, help="image height [px]")] = 360,
) -> None:
    """COCO mAP (pycocotools), precision, recall and latency on held-out rendered frames, from
    a camera at that height and pitch, the detector searching the rows the graph gives it."""
    from seahelm.perception.camera_model import CameraParams
    from seahelm.perception.detector import make_detector
    from seahelm.training.detector_eval import evaluate

    base = CameraParams()
    camera = CameraParams(
        width,
        height,
        base.hfov_deg,
        base.rate_hz,
        (base.x_body_m[0], base.x_body_m[1], camera_height),
        camera_pitch,
    )
    figures = evaluate(make_detector(model, camera=camera), n_images=images, camera=camera)
    print(json.dumps(figures) if json_out else json.dumps(figures, indent=2))


def main() -> None:
    """Entry point: usage errors exit 2 (click's own), user mistakes exit 2 with one line."""
    try:
        app()
    except SeahelmError as exc:
        print(f"seahelm: error: {exc}", file=sys.stderr)
        sys.exit(2)
