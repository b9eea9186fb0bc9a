"""Replanning without a node: the triggers, the fallback cascade and the problems it solves."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from functools import cache
from typing import Any

import numpy as np
import pytest

from seahelm.messages import Obstacle
from seahelm.parameters import planner_params, replanning_params
from seahelm.planning.fallbacks import shorter_problem, static_problem
from seahelm.planning.forced_failure import forced_failure
from seahelm.planning.keep_out import KeepOut
from seahelm.planning.local_goal import Leg
from seahelm.planning.mission import MissionPlan
from seahelm.planning.problem import PlanningProblem
from seahelm.planning.replanning import (
    Current,
    ReplanState,
    Situation,
    obstacles_changed,
    plan_step,
    start_velocity,
)
from seahelm.planning.spline_planner import PlanResult, SplinePlanner
from seahelm.planning.verification import MovingPolygon
from seahelm.schema.control import Safety
from seahelm.schema.planning import Planner
from seahelm.schema.world import Vessel

PARAMS = replanning_params(Planner(), Safety(), Vessel())  # the scenario schema's defaults
KEEP_OUT = KeepOut(0.6, 3.6)


@cache
def _planner() -> SplinePlanner:
    return SplinePlanner(planner_params(Planner()))


def _now(
    x: tuple[float, float],
    goal: tuple[float, float] = (100.0, 0.0),
    t: float = 0.0,
    obstacles: tuple[Obstacle, ...] = (),
    gamma: float = 0.0,
    v: tuple[float, float] = (0.0, 0.0),
) -> Situation:
    mission = MissionPlan((goal,), (True,), (1.0,), (2.0,))
    return Situation(
        t, np.array(x), np.array(v), mission, list(mission.waypoints_world_m), 0, obstacles, gamma
    )


def _step(
    state: ReplanState, now: Situation, requested: bool = False
) -> tuple[ReplanState, Any, Any]:
    return plan_step(_planner(), PARAMS, KEEP_OUT, state, now, requested)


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


def test_nothing_is_attempted_until_a_plan_is_due() -> None:
    state, path, status = _step(ReplanState(), _now((1.0, 0.0)), requested=True)
    assert status is not None and path is not None and state.path_id == 0
    same, path, status = _step(state, _now((1.1, 0.0), t=0.1, gamma=0.1))
    assert (same, path, status) == (state, None, None)


def test_an_unverified_path_is_never_used(monkeypatch: pytest.MonkeyPatch) -> None:
    """The solver 'succeeds' but its path fails the check: the old path stays, or it holds."""
    state, _, _ = _step(ReplanState(), _now((1.0, 0.0)), requested=True)
    first = state.current
    _fail_when(monkeypatch, lambda problem: True)
    off = (Obstacle(7, 50.0, 30.0, 0.3, 10.0, 4.0),)  # off the path: a new obstacle
    state, path, status = _step(state, _now((2.0, 0.0), t=1.0, obstacles=off, gamma=1.0))
    assert path is None and status.fallback == "kept" and state.current is first
    assert state.next_attempt_s == 1.0 + PARAMS.retry_s
    across = (Obstacle(8, 50.0, 0.0, 0.3, 10.0, 4.0),)  # on the path
    state, path, status = _step(state, _now((3.0, 0.0), t=2.0, obstacles=across, gamma=2.0))
    assert path is None and status.fallback == "hold"
    assert state.holding and state.current is None and state.path_id == 0


def test_the_halfway_goal_when_the_horizon_fails(monkeypatch: pytest.MonkeyPatch) -> None:
    """The warm and cold solves of the horizon fail: the path to the halfway goal is
    published, and its status says "shorter"."""
    goals: list[float] = []
    original = SplinePlanner.solve

    def far_fails(self: SplinePlanner, problem: PlanningProblem, **kwargs: object) -> PlanResult:
        result = original(self, problem, **kwargs)  # type: ignore[arg-type]
        goals.append(float(np.hypot(*problem.goal_world_m)))
        if goals[-1] > 75.0:
            return replace(result, verification=replace(result.verification, ok=False))
        return result

    monkeypatch.setattr(SplinePlanner, "solve", far_fails)
    state, path, status = _step(ReplanState(), _now((0.0, 0.0)), requested=True)
    assert status.usable and status.fallback == "shorter"
    assert path is not None and path.id == status.path_id == 0
    assert goals[0] == pytest.approx(100.0, abs=1.0) and goals[-1] == pytest.approx(50.0, abs=1.0)
    assert state.current is not None and not state.current.leg.final  # halfway: not the last


def test_a_goal_halfway_along_the_route_when_the_horizon_has_no_solution() -> None:
    """Heading for a boat's grown footprint 11 m ahead, the 120 m horizon's spline has no
    solution; halfway along the same route it has."""
    octagon = np.array([[560.3, 1.9], [553.5, 7.7], [543.1, 8.6], [535.4, 4.1], [534.7, -3.1],
                        [541.6, -8.8], [551.9, -9.8], [559.7, -5.3]])  # fmt: skip
    route = np.array([[523.6, 1.7], [542.5, 11.7], [554.7, 10.6], [643.6, 1.4]])
    boat = (MovingPolygon(octagon, np.zeros(2)),)
    v0, v1 = np.array([0.99, -0.31]), np.array([0.99, -0.1])
    problem = PlanningProblem(route[0], v0, route[-1], v1, boat, 2.0, 123.0, route)
    planner = _planner()
    assert not planner.solve(problem).usable
    short = shorter_problem(problem, 1.0, planner, PARAMS.shorter_fraction)
    assert short.route_world_m is not None
    length = np.hypot(*np.diff(route, axis=0).T).sum()
    assert np.hypot(*np.diff(short.route_world_m, axis=0).T).sum() == pytest.approx(length / 2)
    assert np.array_equal(short.route_world_m[-1], short.goal_world_m)
    assert np.array_equal(short.route_world_m[:3], route[:3])  # cut on the last leg
    assert np.hypot(*short.goal_velocity_world_mps) == pytest.approx(1.0)
    assert short.duration_s < problem.duration_s
    assert planner.solve(short).usable


def test_the_static_problem_stops_every_obstacle_and_keeps_the_rest() -> None:
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    moving = MovingPolygon(square, np.array([-1.0, 0.5]))
    problem = PlanningProblem(np.zeros(2), np.zeros(2), np.ones(2), np.zeros(2), (moving,), 2, 9)
    still = static_problem(problem)
    assert np.array_equal(still.obstacles[0].velocity_world_mps, np.zeros(2))
    assert np.array_equal(still.obstacles[0].vertices_world_m, square)
    assert replace(still, obstacles=problem.obstacles) == problem


def test_a_boat_coming_too_close_to_plan_around_its_motion_is_escaped() -> None:
    """No path clears the predicted motion of a boat coming at the vessel (at rest, the boat
    14 m ahead and 6.5 m to port, at 1 m/s; a soft goal does not help: no path clears that
    boat at all), nor would holding in its way: the emergency manoeuvre is published, a
    straight path away from the boat's track to starboard whose points, each at its time, keep
    the safety distance from the boat's hull moving on. The same boat at anchor is planned
    around ("none"). A boat 10 m ahead going away at 0.9 m/s leaves no path to the goal
    either, but one that follows it and stops short of the goal clears it: "soft"."""
    coming = Obstacle(3, 14.0, 5.5, 0.3, 6.0, 5.5, -1.0, 0.0)
    cases = (
        (coming, (1.0, -1.0), "emergency"),
        (replace(coming, vx_world_mps=0.0), (1.0, -1.0), "none"),
        (Obstacle(3, 10.0, 0.0, 0.0, 4.0, 4.0, 0.9, 0.0), (1.0, 0.0), "soft"),
    )
    for boat, x, fallback in cases:
        now = _now(x, (120.0, 0.0), obstacles=(boat,))
        state, path, status = _step(ReplanState(), now, requested=True)
        assert status.fallback == fallback
        assert path is not None and state.current is not None
        assert state.holding == (fallback == "emergency")  # the escape holds until a retry
        assert status.usable == (fallback != "emergency")
    points = np.array(path_of(coming).control_points_world_m)
    heading = points[-1] - points[0]
    assert heading[1] < 0.0  # away from the boat's track, to starboard
    times = np.linspace(0.0, 60.0, 601)
    line = points[0] + np.outer(times / 60.0, heading)  # constant speed: Greville control points
    hull = coming.x_world_m - times * 1.0, coming.y_world_m
    gap_x = np.maximum(np.abs(line[:, 0] - hull[0]) - coming.length_m / 2, 0.0)
    gap_y = np.maximum(np.abs(line[:, 1] - hull[1]) - coming.width_m / 2, 0.0)
    assert np.hypot(gap_x, gap_y).min() >= PARAMS.safety_distance_m


def path_of(boat: Obstacle) -> Any:
    _, path, _ = _step(ReplanState(), _now((1.0, -1.0), (120.0, 0.0), obstacles=(boat,)), True)
    return path


def test_a_static_path_is_replanned_once_the_boat_has_moved_from_where_it_assumed() -> None:
    """A "static" path assumed the boat stays put: the boat moving on as predicted is more than
    ``moved_m`` from that within a second or two, and a new plan is due; a path that assumed
    its motion sees no change."""
    boat = Obstacle(3, 14.0, 5.5, 0.3, 6.0, 5.5, -1.0, 0.0)
    zero = np.zeros(2)
    problem = PlanningProblem(zero, zero, zero, zero, (), 2.0, 9.0)
    plan, leg = forced_failure(_planner(), problem), Leg(zero, zero, True, 1.0)
    for moving, first in ((False, 1.1), (True, None)):
        current = Current(plan, problem, leg, 0.0, {3: (14.0, 5.5, moving)})
        changed = [
            k / 10
            for k in range(1, 31)
            if obstacles_changed(current, (replace(boat, x_world_m=14.0 - k / 10),), k / 10, 1.0)
        ]
        assert (changed[0] if changed else None) == first  # moved_m 1 m at 1 m/s


def test_a_holding_vessel_does_not_keep_the_path_it_dropped(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """While the vessel holds, the path it dropped is no "kept" path (nothing follows it): with
    a boat coming at it and no path clearing the boat's motion, it takes the emergency
    manoeuvre, a new path."""
    state, _, _ = _step(ReplanState(), _now((1.0, -30.0), (0.0, -150.0)), requested=True)
    held = replace(state, current=None, holding=True, next_attempt_s=0.0)  # it held since
    _fail_when(
        monkeypatch,
        lambda problem: any(np.any(p.velocity_world_mps != 0.0) for p in problem.obstacles),
    )
    boat = (Obstacle(3, 14.0, 5.5, 0.3, 6.0, 5.5, -1.0, 0.0),)
    state, path, status = _step(held, _now((1.0, -1.0), (0.0, -150.0), 1.0, boat))
    assert status.fallback == "emergency" and path is not None
    assert state.path_id == 1 and state.current is not None


def test_a_path_about_to_end_is_not_kept_against_a_boat_that_arrives_after(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Every solve fails 10 s before the path's end, a boat 60 m astern on the track: its
    remainder clears the boat (3 m/s closes 30 m in 10 s), but the vessel, stopped at the end,
    would be run down about 20 s later, so the path is not kept; the same boat going away
    leaves the path kept."""
    state, _, _ = _step(ReplanState(), _now((1.0, 0.0)), requested=True)
    assert state.current is not None
    plan, planner = state.current.plan, _planner()
    gamma = plan.duration_s - 10.0
    along = planner.B0 @ plan.control_points_world_m
    k = int(np.argmin(np.abs(planner.sample_s * plan.duration_s - gamma)))
    x = (float(along[k, 0]), float(along[k, 1]))
    _fail_when(monkeypatch, lambda problem: True)
    for speed, kept in ((3.0, False), (-3.0, True)):
        boat = (Obstacle(4, x[0] - 60.0, 0.0, 0.0, 12.0, 4.0, speed, 0.0),)
        later = replace(state, next_attempt_s=0.0)
        now = _now(x, t=gamma, obstacles=boat, gamma=gamma, v=(0.5, 0.0))
        _, _, status = _step(later, now, requested=True)
        assert (status.fallback == "kept") == kept, status


def test_a_path_to_a_halfway_goal_is_renewed_though_its_leg_is_the_last(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The waypoint is within the horizon (the last leg), but only the halfway problem solves:
    that path ends halfway, so it is renewed like a horizon's path, not followed to its end."""
    _fail_when(monkeypatch, lambda problem: bool(np.allclose(problem.goal_world_m, (60.0, 0.0))))
    state, path, status = _step(ReplanState(), _now((1.0, 0.0), (60.0, 0.0)), requested=True)
    assert status.fallback == "shorter" and path is not None
    assert state.current is not None and state.current.problem.goal_world_m[0] < 40.0
    used = 0.6 * state.current.problem.duration_s  # more than renew_fraction of it
    _, _, status = _step(state, _now((21.0, 0.0), (60.0, 0.0), 1.0, gamma=used))
    assert status is not None


def test_a_new_path_starts_along_the_followed_one_at_the_estimated_speed() -> None:
    """The start velocity of the next path: the followed path's direction where the follower
    is, at the estimated speed; the estimate itself when it points well away (off the path)."""
    planner = _planner()
    moored = (Obstacle(9, 30.0, 1.0, 0.3, 10.0, 4.0),)  # on the way: the path bends round it
    first = _now((0.0, 0.0), v=(1.0, 0.0), obstacles=moored)
    state, _, _ = _step(ReplanState(), first, requested=True)
    assert state.current is not None
    plan = state.current.plan
    gamma = 0.4 * plan.duration_s
    # the path's direction there, by finite differences of its points (not the planner's basis)
    t = planner.sample_s * plan.duration_s
    points = planner.B0 @ plan.control_points_world_m
    k = int(np.searchsorted(t, gamma))
    heading = np.arctan2(*(points[k + 1] - points[k - 1])[::-1])
    assert abs(heading) > np.radians(3.0)  # not the straight line's: the bend is measured
    for off_deg, followed in ((10.0, True), (-15.0, True), (35.0, False)):
        a = heading + np.radians(off_deg)
        v = 0.35 * np.array([np.cos(a), np.sin(a)])
        now = _now((0.0, 0.0), v=(v[0], v[1]), obstacles=moored, gamma=gamma)
        got = start_velocity(planner, state.current, now)
        assert np.hypot(*got) == pytest.approx(0.35)
        want = heading if followed else a
        assert abs(np.angle(np.exp(1j * (np.arctan2(got[1], got[0]) - want)))) < np.radians(1.0)
    assert np.array_equal(start_velocity(planner, None, now), now.v_world_mps)
