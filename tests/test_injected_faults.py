"""Detector misses (``perception.faults``) and forced planner failures
(``control.planner.faults``): declared in the scenario, off by default, on only in their
windows, every draw from the run's seed."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from seahelm.errors import ScenarioError
from seahelm.graph import Graph
from seahelm.messages import FORCED_FAILURE, Obstacle, ObstacleArray, Odometry, PlannerStatus
from seahelm.nodes import DETECTIONS, GROUND_TRUTH, OBSTACLES, PLANNER, TRUE_OBSTACLES
from seahelm.nodes.perception import OraclePerceptionNode
from seahelm.perception.oracle import OracleParams
from seahelm.runner import run_scenario
from seahelm.runtime.executor import Executor
from seahelm.runtime.node import Inputs
from seahelm.scenario import Scenario, parse_scenario

#: 150 s east at 1 m/s past a boat 25 m off the track, in view from the start
BASE: dict[str, Any] = {
    "name": "faults",
    "duration_s": 150,
    "mission": {"waypoints": [{"east_m": 150, "north_m": 0}]},
    "obstacles": [{"east_m": 120, "north_m": 25, "length_m": 10, "width_m": 4}],
}


def _scenario(
    perception: dict[str, Any] | None = None, planner: dict[str, Any] | None = None
) -> Scenario:
    doc = {**BASE, "perception": {"kind": "oracle", **(perception or {})}}
    if planner is not None:
        doc["control"] = {"planner": planner}
    return parse_scenario(doc, "faults.yaml")


def test_both_faults_are_off_by_default_and_refused_when_malformed() -> None:
    plain = _scenario()
    assert plain.perception.faults == () and plain.control.planner.faults == ()
    given = _scenario(
        {"faults": [{"start_s": 40, "end_s": 80}]}, {"faults": [{"start_s": 0, "end_s": 10}]}
    )
    (miss,), (fail,) = given.perception.faults, given.control.planner.faults
    assert (miss.kind, miss.probability, fail.kind) == ("miss", 1.0, "fail")
    bad = (
        ({"faults": [{"start_s": 50, "end_s": 40}]}, None),  # window backwards
        ({"faults": [{"start_s": 0, "end_s": 9, "probability": 1.5}]}, None),
        ({"faults": [{"start_s": 0, "end_s": 9, "kind": "nan"}]}, None),
        (None, {"faults": [{"start_s": 0, "end_s": math.inf}]}),
        (None, {"kind": "waypoints", "faults": [{"start_s": 0, "end_s": 9}]}),  # no solver
    )
    for perception, planner in bad:
        with pytest.raises(ScenarioError):
            _scenario(perception, planner)


def _oracle_outputs(misses: tuple[tuple[float, float, float], ...], seed: int = 0) -> list[int]:
    """The obstacles of each update of an oracle 10 m behind a boat, 30 s at 3 Hz."""
    node = OraclePerceptionNode(OracleParams(150.0, math.radians(100.0), 0.5, (0.0,)), 3.0, misses)
    state = node.initial_state(np.random.default_rng(seed))
    own = Odometry(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    truth = ObstacleArray(0.0, (Obstacle(0, 10.0, 0.0, 0.0, 4.0, 2.0),))
    latest = {GROUND_TRUTH: own, TRUE_OBSTACLES: truth}
    seen: list[Any] = []
    for k in range(90):
        step = node.step(k / 3.0, state, Inputs({}, latest))
        state = step.state
        seen.append(step.outputs[DETECTIONS].obstacles)
    return seen


def test_an_oracle_update_in_a_miss_window_sees_nothing_and_the_noise_is_kept() -> None:
    clean, missed = _oracle_outputs(()), _oracle_outputs(((10.0, 20.0, 1.0),))
    lost = [k for k, seen in enumerate(missed) if not seen]
    assert lost == list(range(30, 60))  # updates at 10.0 .. 19.67 s
    # the other updates are those of a run without misses, noise and all
    assert all(missed[k] == clean[k] for k in range(90) if k not in lost)


def test_a_miss_probability_is_drawn_from_the_seed() -> None:
    half = ((0.0, 30.0, 0.5),)
    lost = [sum(not seen for seen in _oracle_outputs(half, seed)) for seed in (0, 1)]
    assert all(25 < n < 65 for n in lost)  # about half of 90
    assert _oracle_outputs(half, 0) == _oracle_outputs(half, 0)
    assert [not s for s in _oracle_outputs(half, 0)] != [not s for s in _oracle_outputs(half, 1)]


def _taps(log: dict[str, list[Any]]) -> Callable[[Graph, Executor], None]:
    def observe(graph: Graph, executor: Executor) -> None:
        executor.tap(DETECTIONS, lambda t, m: log["detections"].append((t, len(m.obstacles))))
        executor.tap(OBSTACLES, lambda t, m: log["map"].append((t, len(m.obstacles))))
        executor.tap(PLANNER, lambda t, m: log["planner"].append(m))

    return observe


def test_detector_misses_leave_the_map_empty_and_are_missing_from_the_count() -> None:
    """Misses from 40 to 80 s with a map that forgets a boat after 10 s unseen: the map is
    empty from 50 to 80 s, and the run counts about the window's detections fewer."""
    forget = {"advanced": {"oracle_map": {"forget_after_s": 10.0}}}
    faults = {"faults": [{"start_s": 40, "end_s": 80, "kind": "miss", "probability": 1.0}]}
    counts, logs = [], []
    for perception in (forget, {**forget, **faults}):
        log: dict[str, list[Any]] = {"detections": [], "map": [], "planner": []}
        counts.append(run_scenario(_scenario(perception), 0, observe=_taps(log)).summary)
        logs.append(log)
    clean, missed = logs
    assert any(n for t, n in clean["map"] if 50.5 <= t < 80.0)
    assert not any(n for t, n in missed["detections"] if 40.0 <= t < 80.0)
    assert not any(n for t, n in missed["map"] if 50.5 <= t < 80.0)
    assert any(n for t, n in missed["map"] if t >= 80.5)  # seen again after the window
    # about the window's share: the clean run's detections in the window (one boat at 3 Hz),
    # less those the vessel, going its own way after the window, sees more or fewer
    share = sum(n for t, n in clean["detections"] if 40.0 <= t < 80.0)
    assert share == 120
    assert 0.75 * share <= counts[0]["detections"] - counts[1]["detections"] <= 1.1 * share
    assert counts[0]["planner_failures_forced"] == counts[1]["planner_failures_forced"] == 0


def test_forced_planner_failures_fail_only_in_their_window_and_are_counted() -> None:
    log: dict[str, list[Any]] = {"detections": [], "map": [], "planner": []}
    scenario = _scenario(planner={"faults": [{"start_s": 0, "end_s": 10}]})
    summary = run_scenario(scenario, 0, observe=_taps(log)).summary
    statuses: list[PlannerStatus] = log["planner"]
    forced = [s for s in statuses if s.solver_status == FORCED_FAILURE]
    assert [s.stamp_s for s in forced] == pytest.approx([float(k) for k in range(10)])
    assert all(not s.usable and s.fallback == "hold" for s in forced)
    assert all(s.usable for s in statuses if s.stamp_s >= 10.0)
    assert summary["planner_failures_forced"] == 10 and summary["planner_failures"] == 10
