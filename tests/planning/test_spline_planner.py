"""The spline planner on a seeded random suite: every usable path is really safe."""

from __future__ import annotations

import signal
from dataclasses import replace
from functools import cache

import numpy as np
import pytest

from seahelm import interrupt
from seahelm.bench.planner import random_problem, shifted
from seahelm.parameters import planner_params
from seahelm.planning import bspline
from seahelm.planning.spline_planner import SplinePlanner
from seahelm.planning.verification import MovingPolygon, point_polygon_distance
from seahelm.schema.planning import Planner

PARAMS = planner_params(Planner())  # the scenario schema's defaults


@cache
def _planner() -> SplinePlanner:
    return SplinePlanner(PARAMS)


@pytest.mark.parametrize("obstacles", [1, 3])
def test_random_suite_paths_keep_clearance_everywhere(obstacles: int) -> None:
    planner = _planner()
    rng = np.random.default_rng(123 + obstacles)
    usable = 0
    for _ in range(12):
        prob = random_problem(rng, obstacles, planner.params)
        result = planner.solve(prob)
        if not result.usable:
            continue
        usable += 1
        # independent check at 100 samples per knot interval
        T = result.duration_s
        s = np.linspace(0.0, 1.0, planner.params.intervals * 100 + 1)
        pts = bspline.evaluate(
            planner.knots, planner.params.degree, result.control_points_world_m, s
        )
        for o in prob.obstacles:
            d = point_polygon_distance(pts, o.vertices_world_m)
            assert d.min() >= prob.safety_distance_m - 1e-6
        speed = (
            np.linalg.norm(
                bspline.evaluate(
                    planner.knots[1:-1],
                    planner.params.degree - 1,
                    planner.M1 @ result.control_points_world_m,
                    s,
                ),
                axis=1,
            )
            / T
        )
        assert speed.max() <= planner.params.max_speed_mps * (1 + 1e-6)
        assert np.allclose(pts[0], prob.start_world_m, atol=1e-6)
        assert np.allclose(pts[-1], prob.goal_world_m, atol=1e-6)
    assert usable >= 11


def test_warm_start_is_faster_and_matches_cold() -> None:
    planner = _planner()
    rng = np.random.default_rng(5)
    prob = random_problem(rng, 3, planner.params)
    first = planner.solve(prob)
    assert first.usable
    nxt = shifted(prob, first, planner, rng)
    warm = planner.solve(nxt, warm_from=first)
    cold = planner.solve(nxt)
    assert warm.warm and not cold.warm
    assert warm.usable and cold.usable
    assert warm.iterations < cold.iterations


def test_moving_obstacle_is_avoided_over_time() -> None:
    """A boat crossing at 1 m/s: safe at every time of the path, not only at t = 0."""
    planner = _planner()
    boat = np.array([[-6.0, -2.0], [6.0, -2.0], [6.0, 2.0], [-6.0, 2.0]])[:, ::-1]
    crossing = MovingPolygon(boat + np.array([60.0, -40.0]), np.array([0.0, 1.0]))
    base = random_problem(np.random.default_rng(0), 0, planner.params)
    prob = replace(
        base,
        start_world_m=np.zeros(2),
        start_velocity_world_mps=np.array([1.0, 0.0]),
        goal_world_m=np.array([110.0, 0.0]),
        obstacles=(crossing,),
        duration_s=110.0,
    )
    result = planner.solve(prob)
    assert result.usable, result.solver_status
    static = replace(prob, obstacles=(MovingPolygon(crossing.vertices_world_m),))
    # the same boat frozen at t = 0 would be a different (wrong) problem: the check sees it
    assert planner.verify(result.control_points_world_m, prob).ok
    assert planner.verify(result.control_points_world_m, static).min_clearance_m != (
        planner.verify(result.control_points_world_m, prob).min_clearance_m
    )


def test_infeasible_problem_is_reported_not_raised() -> None:
    planner = _planner()
    base = random_problem(np.random.default_rng(1), 0, planner.params)
    wall = MovingPolygon(
        np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]) * 3 + base.goal_world_m
    )
    prob = replace(base, obstacles=(wall,))  # the goal is inside the obstacle
    result = planner.solve(prob)
    assert not result.usable


def test_a_stop_request_ends_a_solve_at_its_next_iteration() -> None:
    planner = _planner()
    base = random_problem(np.random.default_rng(1), 0, planner.params)
    wall = MovingPolygon(
        np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]) * 3 + base.goal_world_m
    )
    prob = replace(base, obstacles=(wall,))  # infeasible: IPOPT iterates until its limits
    whole = planner.solve(prob)
    interrupt.request(signal.SIGINT)
    try:
        stopped = planner.solve(prob)
    finally:
        interrupt.reset()
    assert stopped.solver_status == "User_Requested_Stop" and not stopped.usable
    assert stopped.iterations < whole.iterations
    again = planner.solve(prob)  # the request is gone: solves as before
    assert again.iterations == whole.iterations


def test_wall_time_bounds_a_solve_only_when_asked() -> None:
    """A tiny ``max_solve_s`` stops IPOPT; without one (simulated time) the same problem solves,
    and a scenario's graph in simulated time carries none, whatever the scenario says."""
    from seahelm.graph import build_graph
    from seahelm.nodes.path_planner import PathPlannerNode
    from seahelm.scenario import load_scenario

    prob = random_problem(np.random.default_rng(7), 1, PARAMS)
    assert _planner().solve(prob).usable
    assert not SplinePlanner(replace(PARAMS, max_solve_s=1e-6)).solve(prob).usable

    scenario = load_scenario("paper-single-obstacle")
    for wall_clock, expected in ((False, None), (True, scenario.control.planner.max_solve_s)):
        graph = build_graph(scenario, "oracle", wall_clock=wall_clock)
        (node,) = [n for n in graph.nodes if isinstance(n, PathPlannerNode)]
        assert node.planner is not None and node.planner.params.max_solve_s == expected
