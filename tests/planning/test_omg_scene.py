"""OMG-tools' README scene (seahelm.bench.omg_scene), replanned every 0.1 s: a verified plan at
every update and the goal reached, and no plan point in a wall, the room's walls or the circle,
checked here by sampling against the exact shapes (not the planner's octagons or verifier)."""

from __future__ import annotations

import os
from functools import cache

import numpy as np
import pytest
from typer.testing import CliRunner

from seahelm.bench import omg_scene as scene
from seahelm.cli import app
from seahelm.errors import UnknownNameError
from seahelm.planning import bspline
from seahelm.planning.spline_planner import PlanResult, SplinePlanner

# With SEAHELM_ACCEPTANCE=full (`make acceptance`) the whole run, until the goal is reached
# (147 updates; 16 s of CPU); otherwise (`make test`) its first second.
FULL = os.environ.get("SEAHELM_ACCEPTANCE") == "full"
TOLERANCE_M = 1e-3  # the solver's constraint tolerance and the sampling between samples


@cache
def _planner() -> SplinePlanner:
    return SplinePlanner(scene.scene_planner_params())


def _points(planner: SplinePlanner, plan: PlanResult, t_s: np.ndarray) -> np.ndarray:
    s = t_s / plan.duration_s
    return bspline.evaluate(planner.knots, planner.params.degree, plan.control_points_world_m, s)


def _wall_distance(points: np.ndarray) -> np.ndarray:
    """Least distance from each point to the two walls (axis-aligned rectangles; 0 inside)."""
    out = np.full(len(points), np.inf)
    for cx, cy, width, height in scene.WALLS:
        dx = np.maximum(np.abs(points[:, 0] - cx) - width / 2, 0.0)
        dy = np.maximum(np.abs(points[:, 1] - cy) - height / 2, 0.0)
        out = np.minimum(out, np.hypot(dx, dy))
    return out


def _check_plan(planner: SplinePlanner, plan: PlanResult, t0_s: float, gamma_s: float) -> None:
    """The plan from ``gamma_s`` on (the update at ``t0_s``) keeps the clearance from the walls,
    stays that far inside the room and clear of the circle as predicted at ``t0_s``."""
    tau = np.linspace(gamma_s, plan.duration_s, 3000)
    p = _points(planner, plan, tau)
    clearance = scene.CLEARANCE_M - TOLERANCE_M
    assert _wall_distance(p).min() >= clearance
    assert np.abs(p).max() <= scene.ROOM_HALF_M - clearance
    centre, velocity = scene.circle_at(t0_s)
    predicted = centre + np.outer(tau - gamma_s, velocity)
    assert (np.hypot(*(p - predicted).T) - 0.4).min() >= clearance


def test_when_the_circle_starts_moving_the_vehicle_at_the_start_gets_a_soft_goal_plan() -> None:
    """At 3 s the circle starts to move across the way out of the gap: from rest at the start,
    no path reaches the goal clear of its predicted motion, nor the halfway goal (the fallback
    is "soft" only then; without it the vehicle would hold), and the soft goal gives a plan
    that keeps the clearance and arrives at rest short of the goal."""
    planner = _planner()
    state = np.vstack([scene.START, np.zeros(2), np.zeros(2)])
    outcome, _, _ = scene.update(planner, "soft goal", scene.scene_problem(state, 3.0), None)
    assert outcome.fallback == "soft" and outcome.result.usable
    _check_plan(planner, outcome.result, 3.0, 0.0)
    end = scene.state_at(planner, outcome.result, outcome.result.duration_s)
    assert np.hypot(*(end[0] - scene.GOAL)) > TOLERANCE_M
    assert np.hypot(*end[1]) <= 1e-9


@pytest.mark.acceptance
def test_replanned_every_tenth_of_a_second_it_always_has_a_verified_plan_and_arrives() -> None:
    """Every update has a plan verified from where the vehicle is (a new one or the one it
    follows, still verified), clear of the walls, the room and the predicted circle; the path
    the vehicle drives keeps its radius from the circle as it really moves; it arrives."""
    planner = _planner()
    updates = scene.run_scene(planner, "soft goal", 30.0 if FULL else 1.0)
    for u in updates:
        assert u.plan is not None, f"no plan at {u.t_s:.1f} s ({u.outcome.fallback})"
        _check_plan(planner, u.plan, u.t_s, u.gamma_s)
        tau = np.linspace(u.gamma_s, u.gamma_s + scene.UPDATE_S, 50)
        driven = _points(planner, u.plan, tau)
        circle = np.array([scene.circle_at(u.t_s + t - u.gamma_s)[0] for t in tau])
        gap = np.hypot(*(driven - circle).T) - scene.CIRCLE_RADIUS_M
        assert gap.min() >= scene.VEHICLE_RADIUS_M
    if FULL:
        final = updates[-1]
        assert final.plan is not None
        last = scene.state_at(planner, final.plan, final.gamma_s + scene.UPDATE_S)
        assert np.hypot(*(last[0] - scene.GOAL)) < 0.01 and np.hypot(*last[1]) < 0.01


def test_an_unknown_scene_of_the_planner_bench_is_named_with_the_known_ones() -> None:
    """`seahelm bench planner --scene omg` fails before any solve, naming the option and the
    scenes (the CLI's entry point prints it on one line and exits 2)."""
    result = CliRunner().invoke(app, ["bench", "planner", "--scene", "omg"])
    assert isinstance(result.exception, UnknownNameError)
    assert "--scene" in str(result.exception) and "omg-readme" in str(result.exception)
