"""``seahelm bench ...``: benchmarks that print figures."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from seahelm.cli.checks import CAMERAS_HELP, parse_cameras, with_cameras
from seahelm.scenario import load_scenario

__all__ = [
    "bench_campaign",
    "bench_faults",
    "bench_loop",
    "bench_perception",
    "bench_planner",
    "bench_safety",
    "bench_signals",
    "bench_transport",
]


def bench_loop(
    json_out: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    scenario: str = "paper-single-obstacle",
    perception: Annotated[
        str | None, typer.Option(help="camera or oracle (default: the scenario's)")
    ] = None,
    cameras: Annotated[str | None, typer.Option(help=CAMERAS_HELP)] = None,
    one_core: Annotated[
        bool, typer.Option("--one-core", help="pin to one core, OpenCV on one thread")
    ] = False,
) -> None:
    """Closed-loop speed: simulated seconds per wall-clock second (with run.mcap, as `run`),
    and per second of this process's CPU time (what a shared machine's load moves less)."""
    import tempfile
    import time

    from seahelm.logs.mcap_log import RunLog
    from seahelm.runner import run_scenario

    if one_core:
        from seahelm.bench.perception import one_core as pin

        pin()
    sc = with_cameras(load_scenario(scenario), cameras)
    cpu0 = time.process_time()
    with (
        tempfile.TemporaryDirectory() as tmp,
        RunLog(Path(tmp) / "run.mcap", sc, sc.seed, perception) as log,
    ):
        s = run_scenario(sc, perception=perception, observe=log.attach).summary
    cpu_s = time.process_time() - cpu0
    figures = {k: s[k] for k in ("scenario", "sim_time_s", "wall_time_s", "real_time_factor")}
    figures["cpu_time_s"] = round(cpu_s, 2)
    figures["real_time_factor_cpu"] = round(s["sim_time_s"] / max(cpu_s, 1e-9), 1)
    figures["perception"] = perception or sc.perception.kind
    figures["cameras"] = list(sc.perception.cameras)
    figures["one_core"] = one_core
    print(json.dumps(figures) if json_out else json.dumps(figures, indent=2))


def bench_safety(
    json_out: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    samples: int = 2000,
) -> None:
    """Safety-filter QP solve time on random states."""
    from seahelm.bench.safety import run as run_bench

    figures = run_bench(samples=samples)
    print(json.dumps(figures) if json_out else json.dumps(figures, indent=2))


def bench_planner(
    json_out: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    problems: int = 100,
    seed: int = 0,
    scene: Annotated[
        str, typer.Option(help="random (the seeded suite) or omg-readme (OMG-tools' scene)")
    ] = "random",
) -> None:
    """Spline planner: cold and warm solves on a seeded suite, and SLSQP on the same NLP; or
    OMG-tools' README scene replanned every 0.1 s, before and after the soft goal."""
    from seahelm.bench.planner import run as run_bench
    from seahelm.bench.planner import run_scene_bench
    from seahelm.errors import lookup

    lookup({"random": None, "omg-readme": None}, scene, "--scene")
    if scene == "omg-readme":
        figures = run_scene_bench()
    else:
        figures = run_bench(seed=seed, problems=problems)
    print(json.dumps(figures) if json_out else json.dumps(figures, indent=2))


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


def bench_faults(
    out: Annotated[Path, typer.Option(help="folder for the fault scenarios and every run")],
    json_out: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    seeds: Annotated[str, typer.Option(help="seeds: a range 0-9 or a list 0,3,7")] = "0-1",
    perception: Annotated[
        str, typer.Option(help="oracle, camera, or both: oracle,camera")
    ] = "oracle,camera",
    jobs: Annotated[int, typer.Option(min=1, help="parallel worker processes")] = 2,
) -> None:
    """The fault-injection matrix: every bundled encounter with each fault (sensors, detector
    misses, forced planner failures) timed around its encounter; collisions, crashes, invalid
    summaries and the faults counted, per case."""
    from seahelm.bench.faults import run as run_bench
    from seahelm.cli.checks import output_folder, parse_seeds, worker_count
    from seahelm.errors import lookup
    from seahelm.graph import PERCEPTION

    modes = tuple(perception.split(","))
    for mode in modes:
        lookup(PERCEPTION, mode, "--perception")
    chosen = parse_seeds(seeds)
    jobs = worker_count(jobs, len(chosen))
    figures = run_bench(output_folder(out), chosen, modes, jobs=jobs)
    print(json.dumps(figures) if json_out else json.dumps(figures, indent=2))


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
    cameras: Annotated[
        str, typer.Option(help="the cameras, e.g. Front,Starboard,Back,Port")
    ] = "Front",
) -> None:
    """Camera perception on one core: stage times, real-time factor, detector mAP, range and
    footprint errors (Njord's cameras: --width 1920 --height 1080)."""
    from seahelm.bench.perception import one_core
    from seahelm.bench.perception import run as run_bench

    chosen = parse_cameras(cameras)
    one_core()
    figures = run_bench(
        seed,
        episodes,
        duration,
        heldout,
        search_every=search_every,
        camera_px=(width, height),
        cameras=chosen,
    )
    print(json.dumps(figures) if json_out else json.dumps(figures, indent=2))


def bench_transport(
    json_out: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    samples: Annotated[int, typer.Option(min=10, help="round trips per message type")] = 200,
) -> None:
    """Round-trip latency (TwistStamped, 960x540 Image) and messages/s: inprocess, ros1, ros2."""
    from seahelm.bench.transport import run as run_bench

    figures = run_bench(samples=samples)
    print(json.dumps(figures) if json_out else json.dumps(figures, indent=2))


def bench_campaign(
    json_out: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    family: Annotated[str, typer.Option(help="the generated family, or all")] = "all",
    count: Annotated[int, typer.Option(min=1, help="encounters per family")] = 20,
    targets: Annotated[str, typer.Option(help="target ships per encounter: 2, or 1-3")] = "1-3",
    seed: Annotated[int, typer.Option(help="the seed of the encounters")] = 0,
    jobs: Annotated[int, typer.Option(min=1, help="parallel worker processes")] = 2,
) -> None:
    """Campaign throughput: generated encounters (oracle, the files' four cameras) per hour of
    wall time on ``jobs`` workers, the median run's wall and simulated time, and each run's
    share of the time spent outside its closed loop (starting workers, handing work out)."""
    import time

    import numpy as np

    from seahelm.cli.campaign import family_runs
    from seahelm.cli.checks import worker_count

    run, count_runs = family_runs(family, count, targets, seed, None, 0.0)
    workers = worker_count(jobs, count_runs)
    t0 = time.perf_counter()
    summaries = run(workers, "oracle", None, None)
    wall_s = time.perf_counter() - t0
    runs = np.array([s["wall_time_s"] for s in summaries], dtype=float)
    figures = {
        "runs": len(summaries),
        "jobs": workers,
        "wall_s": round(wall_s, 2),
        "encounters_per_hour": round(len(summaries) / wall_s * 3600.0, 1),
        "run_wall_s_median": round(float(np.median(runs)), 3),
        "sim_time_s_median": float(np.median([s["sim_time_s"] for s in summaries])),
        # wall time x workers not spent inside the runs' closed loops, per run
        "overhead_s_per_run": round((wall_s * workers - float(runs.sum())) / len(runs), 3),
    }
    print(json.dumps(figures) if json_out else json.dumps(figures, indent=2))
