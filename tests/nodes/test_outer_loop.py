from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from functools import cache

import numpy as np
import pytest

from seahelm.control.path_following import PathFollowingParams
from seahelm.control.safety_filter import SafetyEllipse, ellipse_for_obstacle
from seahelm.messages import MissionGoal, Obstacle, ObstacleArray, Odometry
from seahelm.nodes import CMD_NOMINAL, GOAL, MISSION, OBSTACLES, PATH, PLANNER, STATE
from seahelm.nodes.outer_loop import MissionPlan, OuterLoopNode, PlanningOptions, shorter_problem
from seahelm.planning.spline_planner import (
    PlannerParams,
    PlanningProblem,
    PlanResult,
    SplinePlanner,
)
from seahelm.planning.verification import MovingPolygon
from seahelm.runtime.node import Inputs


def _ellipses(obstacles: ObstacleArray) -> tuple[SafetyEllipse, ...]:
    return tuple(ellipse_for_obstacle(o, 0.6, 3.6) for o in obstacles.obstacles)


@cache
def _planner() -> SplinePlanner:
    return SplinePlanner()


def _node(waypoints: tuple[tuple[float, float], ...], planner: str = "spline") -> OuterLoopNode:
    n = len(waypoints)
    mission = MissionPlan(waypoints, (False,) * (n - 1) + (True,), (1.0,) * n, (2.0,) * n)
    return OuterLoopNode(
        mission, PathFollowingParams(), _planner(), PlanningOptions(planner=planner), _ellipses
    )


def _inputs(
    est: Odometry, goals: tuple[MissionGoal, ...] = (), obstacles: ObstacleArray | None = None
) -> Inputs:
    return Inputs(
        {STATE: (est,), GOAL: goals, OBSTACLES: (obstacles,) if obstacles else ()},
        {STATE: est, GOAL: goals[-1] if goals else None, OBSTACLES: obstacles},
    )


def _at(x: float, y: float, t: float = 0.0, surge: float = 0.0) -> Odometry:
    return Odometry(t, x, y, 0.0, surge, 0.0, 0.0)


def _fail_when(
    monkeypatch: pytest.MonkeyPatch, unsolvable: Callable[[PlanningProblem], bool]
) -> None:
    """Every planner's paths for the problems ``unsolvable`` picks fail the dense check."""
    original = SplinePlanner.solve

    def solve(self: SplinePlanner, problem: PlanningProblem, **kwargs: object) -> PlanResult:
        result = original(self, problem, **kwargs)  # type: ignore[arg-type]
        if unsolvable(problem):
            bad = replace(result.verification, ok=False, reason="planted")
            return replace(result, verification=bad)
        return result

    monkeypatch.setattr(SplinePlanner, "solve", solve)


@pytest.mark.parametrize("planner", ["spline", "waypoints"])
def test_new_goal_replans_and_resets_gamma(planner: str) -> None:
    node = _node(((100.0, 0.0),), planner)
    step = node.step(0.0, node.initial_state(np.random.default_rng(0)), _inputs(_at(0.0, 0.0)))
    assert step.outputs[PATH].id == 0
    for k in range(1, 50):
        step = node.step(k / 10, step.state, _inputs(_at(0.1 * k, 0.0, k / 10, 1.0)))
        assert PATH not in step.outputs
    assert step.state.gamma > 4.0
    goal = MissionGoal(5.0, ((0.0, 80.0), (50.0, 80.0)))
    step = node.step(5.0, step.state, _inputs(_at(5.0, 0.0, 5.0), (goal,)))
    assert step.outputs[PATH].id == 1
    assert 0.0 < step.state.gamma <= 0.1 + 1e-9  # reset to 0, then one step
    assert step.outputs[MISSION].waypoints_reached == 0


def test_goal_reached_means_stop() -> None:
    node = _node(((10.0, 0.0), (20.0, 0.0)))
    step = node.step(0.0, node.initial_state(np.random.default_rng(0)), _inputs(_at(0.0, 0.0)))
    step = node.step(0.1, step.state, _inputs(_at(0.0, 0.0)))
    assert step.outputs[CMD_NOMINAL].twist.linear.x > 0.0
    step = node.step(1.0, step.state, _inputs(_at(9.0, 0.5)))
    assert step.outputs[MISSION].waypoints_reached == 1 and not step.outputs[MISSION].finished
    step = node.step(2.0, step.state, _inputs(_at(19.5, 0.0)))
    assert step.outputs[MISSION].finished
    cmd = step.outputs[CMD_NOMINAL].twist
    assert (cmd.linear.x, cmd.angular.z) == (0.0, 0.0)


def test_new_obstacle_triggers_a_replan_around_it() -> None:
    node = _node(((100.0, 0.0),))
    step = node.step(0.0, node.initial_state(np.random.default_rng(0)), _inputs(_at(0.0, 0.0)))
    boat = ObstacleArray(1.0, (Obstacle(7, 50.0, 0.0, 0.3, 10.0, 4.0),))
    step = node.step(1.0, step.state, _inputs(_at(1.0, 0.0, 1.0, 1.0), obstacles=boat))
    assert step.outputs[PATH].id == 1 and step.outputs[PLANNER].usable
    status = step.outputs[PLANNER]
    assert status.fallback == "none"
    # the same obstacle again: no new plan
    step = node.step(1.1, step.state, _inputs(_at(1.1, 0.0, 1.1, 1.0), obstacles=boat))
    assert PATH not in step.outputs


def test_an_unverified_path_is_never_used(monkeypatch: pytest.MonkeyPatch) -> None:
    """The solver 'succeeds' but its path fails the check: the old path stays, or we hold."""
    node = _node(((100.0, 0.0),))
    step = node.step(0.0, node.initial_state(np.random.default_rng(0)), _inputs(_at(0.0, 0.0)))
    first_path = step.state.path
    _fail_when(monkeypatch, lambda problem: True)
    boat = ObstacleArray(1.0, (Obstacle(7, 50.0, 30.0, 0.3, 10.0, 4.0),))  # off the path
    step = node.step(1.0, step.state, _inputs(_at(1.0, 0.0, 1.0, 1.0), obstacles=boat))
    assert PATH not in step.outputs
    assert step.outputs[PLANNER].fallback == "kept" and step.state.path is first_path
    across = ObstacleArray(2.0, (Obstacle(8, 50.0, 0.0, 0.3, 10.0, 4.0),))  # on the path
    step = node.step(2.0, step.state, _inputs(_at(2.0, 0.0, 2.0, 1.0), obstacles=across))
    assert PATH not in step.outputs
    assert step.outputs[PLANNER].fallback == "hold"
    cmd = step.outputs[CMD_NOMINAL].twist
    assert (cmd.linear.x, cmd.angular.z) == (0.0, 0.0)


def test_the_node_plans_halfway_when_the_horizon_fails(monkeypatch: pytest.MonkeyPatch) -> None:
    """The warm/cold solves of the horizon fail: the path to the halfway goal is published and
    its status says "shorter"."""
    node = _node(((100.0, 0.0),))
    original = SplinePlanner.solve
    goals: list[float] = []

    def far_fails(self: SplinePlanner, problem: PlanningProblem, **kwargs: object) -> PlanResult:
        result = original(self, problem, **kwargs)  # type: ignore[arg-type]
        goals.append(float(np.hypot(*problem.goal_world_m)))
        if goals[-1] > 75.0:
            return replace(result, verification=replace(result.verification, ok=False))
        return result

    monkeypatch.setattr(SplinePlanner, "solve", far_fails)
    step = node.step(0.0, node.initial_state(np.random.default_rng(0)), _inputs(_at(0.0, 0.0)))
    assert step.outputs[PLANNER].usable and step.outputs[PLANNER].fallback == "shorter"
    assert PATH in step.outputs and step.outputs[PATH].id == step.outputs[PLANNER].path_id
    assert goals[0] == pytest.approx(100.0, abs=1.0) and goals[-1] == pytest.approx(50.0, abs=1.0)


def test_a_goal_halfway_along_the_route_when_the_horizon_has_no_solution() -> None:
    """paper-single-obstacle, camera, seed 2: heading for a boat's grown footprint
    11 m ahead, the 120 m horizon's spline has no solution; halfway along the same route it has."""
    octagon = np.array([[560.3, 1.9], [553.5, 7.7], [543.1, 8.6], [535.4, 4.1], [534.7, -3.1],
                        [541.6, -8.8], [551.9, -9.8], [559.7, -5.3]])  # fmt: skip
    route = np.array([[523.6, 1.7], [542.5, 11.7], [554.7, 10.6], [643.6, 1.4]])
    boat = (MovingPolygon(octagon, np.zeros(2)),)
    problem = PlanningProblem(
        route[0],
        np.array([0.99, -0.31]),
        route[-1],
        np.array([0.99, -0.1]),
        boat,
        2.0,
        123.0,
        route,
    )
    planner = SplinePlanner(PlannerParams())
    assert not planner.solve(problem).usable
    short = shorter_problem(problem, 1.0, planner.params.max_accel_mps2)
    assert short.route_world_m is not None
    length = np.hypot(*np.diff(route, axis=0).T).sum()
    assert np.hypot(*np.diff(short.route_world_m, axis=0).T).sum() == pytest.approx(length / 2)
    assert np.array_equal(short.route_world_m[-1], short.goal_world_m)
    assert np.array_equal(short.route_world_m[:3], route[:3])  # cut on the last leg
    assert np.hypot(*short.goal_velocity_world_mps) == pytest.approx(1.0)
    assert short.duration_s < problem.duration_s
    assert planner.solve(short).usable


def test_an_obstacle_that_covers_the_start_does_not_stop_the_vessel() -> None:
    """A footprint next to the vessel (its keep-out zone contains the start): the planner plans
    with the clearance it has, away from the obstacle, instead of holding."""
    node = _node(((100.0, 0.0),))
    step = node.step(0.0, node.initial_state(np.random.default_rng(0)), _inputs(_at(0.0, 0.0)))
    boat = ObstacleArray(1.0, (Obstacle(7, 5.0, 6.0, 0.0, 10.0, 4.0),))  # 6 m to port
    step = node.step(1.0, step.state, _inputs(_at(1.0, 0.0, 1.0, 1.0), obstacles=boat))
    status = step.outputs[PLANNER]
    assert status.usable and status.fallback == "none"
    path = step.outputs[PATH]
    end = np.asarray(path.control_points_world_m)[-1]
    assert end[0] > 20.0  # it goes on towards the waypoint
    assert np.all(np.asarray(path.control_points_world_m)[:, 1] < 6.0)  # not through the boat


def test_clear_of_start_shrinks_only_as_much_as_needed() -> None:
    from seahelm.planning.local_goal import clear_of_start
    from seahelm.planning.verification import MovingPolygon, point_polygon_distance

    square = MovingPolygon(np.array([[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]]))
    far = np.array([10.0, 0.0])
    assert clear_of_start(square, far, 2.0) is square
    start = np.array([4.0, 0.0])  # inside, 1 m from the edge
    shrunk = clear_of_start(square, start, 2.0)
    assert shrunk is not None
    gap = float(point_polygon_distance(start, shrunk.vertices_world_m)[0])
    assert 2.0 <= gap < 2.01
    assert clear_of_start(square, np.array([0.0, 0.0]), 2.0) is None  # at its centre


def test_a_boat_coming_too_close_to_plan_around_its_motion_is_passed_where_it_is() -> None:
    """No path clears the predicted motion of a boat coming at the vessel (at rest, the boat
    14 m ahead and 6.5 m to port, at 1 m/s): the node plans around where the boat is now, which
    the safety filter guards, instead of holding in its way. A boat 10 m ahead going away at
    0.9 m/s leaves no path either, but it never comes at a vessel that holds: the node holds."""
    node = _node(((120.0, 0.0),))
    cases = (
        (Obstacle(3, 14.0, 5.5, 0.3, 6.0, 5.5, -1.0, 0.0), (0.0, -1.0), "static"),
        (Obstacle(3, 14.0, 5.5, 0.3, 6.0, 5.5, 0.0, 0.0), (0.0, -1.0), "none"),
        (Obstacle(3, 10.0, 0.0, 0.0, 4.0, 4.0, 0.9, 0.0), (0.0, 0.0), "hold"),
    )
    for boat, (x, y), fallback in cases:
        state = node.initial_state(np.random.default_rng(0))
        obstacles = ObstacleArray(0.0, (boat,))
        step = node.step(0.0, state, _inputs(_at(x, y), obstacles=obstacles))
        status = step.outputs[PLANNER]
        assert status.fallback == fallback
        assert status.usable == (PATH in step.outputs) == (fallback != "hold")
        assert step.outputs[CMD_NOMINAL].twist.linear.x >= 0.0


def test_a_static_path_is_replanned_once_the_boat_has_moved_from_where_it_assumed() -> None:
    """A "static" path assumed the boat stays put: the boat moving on as predicted is more than
    ``moved_m`` from that within a second or two, and the node plans again."""
    node = _node(((120.0, 0.0),))
    boat = Obstacle(3, 14.0, 5.5, 0.3, 6.0, 5.5, -1.0, 0.0)
    obstacles = ObstacleArray(0.0, (boat,))
    step = node.step(
        0.0,
        node.initial_state(np.random.default_rng(0)),
        _inputs(_at(0.0, -1.0), obstacles=obstacles),
    )
    assert step.outputs[PLANNER].fallback == "static"
    attempts = []
    for k in range(1, 16):
        t = k / 10
        moved = ObstacleArray(t, (replace(boat, x_world_m=14.0 - t),))
        step = node.step(t, step.state, _inputs(_at(0.0, -1.0, t), obstacles=moved))
        attempts += [t] if PLANNER in step.outputs else []
    assert attempts and attempts[0] <= 1.2  # moved_m 1 m at 1 m/s


def test_a_holding_vessel_does_not_keep_the_path_it_dropped(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """While the vessel holds, the path it dropped is no "kept" path (nothing follows it): with
    a boat coming at it and no path clearing the boat's motion, the node plans around where the
    boat is now."""
    node = _node(((0.0, -150.0),))
    step = node.step(0.0, node.initial_state(np.random.default_rng(0)), _inputs(_at(0.0, -30.0)))
    state = step.state
    state.holding, state.path, state.next_attempt_s = True, None, 0.0  # it held since
    _fail_when(
        monkeypatch,
        lambda problem: any(np.any(p.velocity_world_mps != 0.0) for p in problem.obstacles),
    )
    boat = ObstacleArray(1.0, (Obstacle(3, 14.0, 5.5, 0.3, 6.0, 5.5, -1.0, 0.0),))
    step = node.step(1.0, state, _inputs(_at(0.0, -1.0, 1.0), obstacles=boat))
    assert step.outputs[PLANNER].fallback == "static" and PATH in step.outputs


def test_a_path_to_a_halfway_goal_is_renewed_though_its_leg_is_the_last(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The waypoint is within the horizon (the last leg), but only the halfway problem solves:
    that path ends halfway, so it is renewed like a horizon's path, not followed to its end."""
    node = _node(((60.0, 0.0),))
    _fail_when(monkeypatch, lambda problem: bool(np.allclose(problem.goal_world_m, (60.0, 0.0))))
    step = node.step(0.0, node.initial_state(np.random.default_rng(0)), _inputs(_at(0.0, 0.0)))
    assert step.outputs[PLANNER].fallback == "shorter" and PATH in step.outputs
    state = step.state
    assert state.problem is not None and state.problem.goal_world_m[0] < 40.0
    state.gamma = 0.6 * state.problem.duration_s  # more than renew_fraction of it used
    step = node.step(1.0, state, _inputs(_at(20.0, 0.0, 1.0, 1.0)))
    assert PLANNER in step.outputs
