"""The closed loop on the bundled scenarios: the acceptance figures of the control half."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from seahelm.control.mrac import MRACController
from seahelm.control.pi_baseline import PIController
from seahelm.graph import build_graph
from seahelm.nodes import POSE
from seahelm.nodes.control import InnerLoopNode
from seahelm.nodes.simulator import VesselSimNode
from seahelm.runner import RunResult, run_scenario
from seahelm.runtime.executor import Executor
from seahelm.scenario import Scenario, bundled_scenarios, load_scenario, parse_scenario
from seahelm.summary import COLUMNS

# The tests marked `acceptance` are the acceptance campaign's closed-loop runs: with
# SEAHELM_ACCEPTANCE=full (`make acceptance`) on its seeds 0-9, as
# `seahelm campaign NAME --seeds 0-9 --perception oracle` (the filter alone: a copy of the
# scenario with `control: {planner: {kind: waypoints}}`); otherwise (`make test`) on seed 0.
FULL = os.environ.get("SEAHELM_ACCEPTANCE") == "full"
SEEDS = range(10) if FULL else range(1)


@cache
def _run(name: str, seed: int) -> RunResult:
    """The planner and the filter on the true obstacles (tests/test_camera_loop.py: on images)."""
    return run_scenario(load_scenario(name), seed, "oracle")


@cache
def _run_filter_only(name: str, seed: int) -> RunResult:
    """The plain waypoint spline through the boats: only the safety filter avoids them."""
    return run_scenario(_variant(name, control__planner__kind="waypoints"), seed, "oracle")


def _variant(name: str, **sections: Any) -> Scenario:
    data = yaml.safe_load(bundled_scenarios()[name].read_text())
    for key, value in sections.items():
        node = data
        *parents, leaf = key.split("__")
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return parse_scenario(data, name)


@pytest.mark.acceptance
@pytest.mark.parametrize("seed", SEEDS)
def test_open_water_reaches_every_goal(seed: int) -> None:
    s = _run("open-water", seed).summary
    assert s["all_goals_reached"], s
    assert s["fault"] is None
    assert s["path_error_rms_m"] < 1.0


@pytest.mark.acceptance
@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", ["paper-single-obstacle", "paper-multi-obstacle"])
def test_safety_filter_alone_keeps_hull_clear(name: str, seed: int) -> None:
    """The path runs through the boats; only the CBF-QP keeps the vessel off them."""
    result = _run_filter_only(name, seed)
    s = result.summary
    assert s["fault"] is None
    assert not s["collision"]
    assert s["min_clearance_m"] > 0.0
    assert s["safety_filter_active_fraction"] > 0.0  # it really had to act
    h_est = result.table[:, COLUMNS.index("barrier_min_est")]
    h_true = result.table[:, COLUMNS.index("barrier_min_true")]
    assert h_est.min() >= 0.0, f"barrier on the estimate went to {h_est.min():.4f}"
    assert h_true.min() >= 0.0, f"barrier on the true state went to {h_true.min():.4f}"
    assert s["all_goals_reached"]


@pytest.mark.acceptance
def test_single_obstacle_timeline_resembles_the_report() -> None:
    table = _run_filter_only("paper-single-obstacle", 0).table
    t = table[:, COLUMNS.index("t_s")]
    active = table[:, COLUMNS.index("safety_active")] > 0
    reached = table[:, COLUMNS.index("waypoints_reached")]
    assert 400.0 < t[active][0] < 650.0  # the obstacle is met after roughly 500 s
    assert 1300.0 < t[reached >= 1][0] < 1700.0  # waypoint 1 at roughly 1500 s


def test_same_seed_same_summary_and_other_seed_differs() -> None:
    """With camera perception: rendering, detector, tracking and map are seeded too (the
    report's scenario 1 from 110 m before its boat: the camera sees it)."""
    sc = _variant(
        "paper-single-obstacle",
        vessel__start={"east_m": 440.0, "north_m": 0.0, "heading_deg": 90.0},
        duration_s=70.0,
    )
    a = run_scenario(sc, 4, "camera").summary
    b = run_scenario(sc, 4, "camera").summary
    c = run_scenario(sc.model_copy(update={"duration_s": 40.0}), 5, "camera").summary
    assert a["detections"] > 0 and a["obstacles_mapped"] >= 1  # not vacuous: a boat was seen
    for s in (a, b):  # the wall-clock timings, and only those, may differ
        for key in (
            "wall_time_s",
            "real_time_factor",
            "planner_solve_ms_median",
            "planner_solve_ms_max",
        ):
            s.pop(key)
    assert a == b
    assert a["fusion_position_rms_m"] != c["fusion_position_rms_m"]


def test_fusion_beats_raw_gnss_and_survives_dropout() -> None:
    sc = _variant(
        "open-water",
        sensors__dropouts=[{"topic": "/nav/pose", "start_s": 100.0, "end_s": 140.0}],
        sensors__drop_probability=0.05,
    )
    result = run_scenario(sc, 0, "oracle")
    s = result.summary
    assert s["all_goals_reached"] and s["fault"] is None
    assert s["fusion_position_rms_m"] < sc.sensors.gnss.noise_std_m
    t = result.table[:, COLUMNS.index("t_s")]
    err = (
        result.table[:, [COLUMNS.index("x_est_m"), COLUMNS.index("y_est_m")]]
        - result.table[:, [COLUMNS.index("x_true_m"), COLUMNS.index("y_true_m")]]
    )
    in_dropout = (t > 100.0) & (t < 140.0)
    assert float(abs(err[in_dropout]).max()) < 3.0  # dead reckoning on /nav/twist


@pytest.mark.parametrize("topic", ["/nav/pose", "/nav/twist"])
def test_a_frozen_sensor_is_fused_as_a_dropout(topic: str) -> None:
    """A hung receiver (``frozen``) repeats its last message under new stamps; the fusion skips
    the repeats, so the run is the run with that sensor silent, to the last bit."""
    window = {"topic": topic, "start_s": 100.0, "end_s": 140.0}
    frozen = _variant("open-water", sensors__dropouts=[{**window, "frozen": True}])
    sent: list[tuple[float, object]] = []

    def observe(graph: object, executor: Executor) -> None:
        def keep(t_s: float, msg: Any) -> None:
            if 100.0 <= msg.header.stamp_s < 140.0:
                sent.append((msg.header.stamp_s, msg.position if topic == POSE else msg.twist))

        executor.tap(topic, keep)

    a = run_scenario(frozen, 0, "oracle", observe=observe)
    stamps = [t for t, _ in sent]
    assert len(sent) > 100 and stamps == sorted(set(stamps))  # sent on, with new stamps
    assert all(values == sent[0][1] for _, values in sent)  # the last message before, again
    b = run_scenario(_variant("open-water", sensors__dropouts=[window]), 0, "oracle")
    assert a.summary["all_goals_reached"] and a.summary["fault"] is None
    assert np.array_equal(a.table, b.table)
    assert (a.summary["fusion_stale"], b.summary["fusion_stale"]) == (len(sent), 0)


@pytest.mark.parametrize("kind", ["pi", "mrac"])
@pytest.mark.parametrize("model", ["surge-yaw", "rigid-body-3dof"])
def test_inner_loop_and_model_are_selected_by_name(kind: str, model: str) -> None:
    """The graph that runs holds the controller and the vessel model the scenario names."""
    graph = build_graph(_variant("open-water", control__inner_loop__kind=kind, vessel__model=model))
    (inner,) = [node for node in graph.nodes if isinstance(node, InnerLoopNode)]
    (vessel,) = [node for node in graph.nodes if isinstance(node, VesselSimNode)]
    assert isinstance(inner.controller, {"pi": PIController, "mrac": MRACController}[kind])
    assert vessel.params.model == model


# in full every combination; reduced every name once, (pi, surge-yaw) and (mrac, rigid-body-3dof)
KINDS, MODELS = ("pi", "mrac"), ("surge-yaw", "rigid-body-3dof")
PAIRS = list(zip(KINDS, MODELS, strict=True))
COMBINATIONS = [(k, m) for k in KINDS for m in MODELS] if FULL else PAIRS


@pytest.mark.acceptance
@pytest.mark.parametrize(("kind", "model"), COMBINATIONS)
def test_every_inner_loop_tracks_the_surge_on_every_model(kind: str, model: str) -> None:
    sc = _variant("open-water", control__inner_loop__kind=kind, vessel__model=model)
    s = run_scenario(sc, 1, "oracle").summary
    assert s["all_goals_reached"], (kind, model, s)
    assert s["surge_error_rms_mps"] < 0.2


@pytest.mark.acceptance
def test_goal_reached_means_stop() -> None:
    table = _run("open-water", 0).table
    t = table[:, COLUMNS.index("t_s")]
    done = table[:, COLUMNS.index("waypoints_reached")] == 4
    assert done.any()
    tail = t >= t[done][0] + 8.0
    assert (table[tail, COLUMNS.index("surge_cmd_mps")] == 0.0).all()
    assert abs(table[tail, COLUMNS.index("surge_true_mps")]).max() < 0.3


def test_cli_run_writes_results(tmp_path: Path) -> None:
    scenario = tmp_path / "short.yaml"
    scenario.write_text(
        "name: short\nduration_s: 30\nmission:\n  waypoints:\n    - {east_m: 0, north_m: 40}\n"
        "obstacles:\n  - {east_m: 5, north_m: 15, length_m: 6, width_m: 2}\n"
    )
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "seahelm", "run", str(scenario), "--out", str(out), "--quiet"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"] == "short" and summary["seed"] == 0
    for key in ("real_time_factor", "min_clearance_m", "fusion_position_rms_m", "goals_total"):
        assert key in summary
    header = (out / "timeseries.csv").read_text().splitlines()[0]
    assert header.split(",") == list(COLUMNS)
    for name in ("trajectory.png", "control.png"):
        assert (out / name).stat().st_size > 10_000
    assert math.isfinite(summary["min_clearance_m"])


@pytest.mark.acceptance
@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize(
    "name", ["paper-single-obstacle", "paper-multi-obstacle", "dock", "crossing", "head-on"]
)
def test_planner_does_the_avoiding(name: str, seed: int) -> None:
    """Report IV-A in the loop: the planned path goes round; the filter is the last line."""
    sc = load_scenario(name)
    s = _run(name, seed).summary
    assert s["fault"] is None
    assert s["all_goals_reached"], s
    assert not s["collision"]
    assert s["min_clearance_m"] >= 0.5 * sc.control.planner.safety_distance_m
    assert s["safety_filter_active_fraction"] < 0.05
    assert s["replans"] >= 1
    assert s["planner_fallbacks"]["hold"] == 0 or s["all_goals_reached"]


@pytest.mark.acceptance
@pytest.mark.parametrize("seed", SEEDS)
def test_dock_ends_at_the_berth(seed: int) -> None:
    s = _run("dock", seed).summary
    assert s["final_position_error_m"] <= 1.0
    assert s["final_heading_error_deg"] <= 5.0
    assert s["final_speed_mps"] <= 0.1
