"""When to plan a new path, and the fallbacks when the spline planner (report IV-A) fails.

The planner plans from the control point's current state to a receding-horizon goal along the
mission (seahelm.planning.local_goal), around the keep-out octagons of the closest
``max_obstacles`` obstacles within ``obstacle_reach_factor`` horizons (:func:`near_obstacles`).
A new path is due (:func:`replan_due`)

* when there is none, and when a waypoint is reached or a new mission arrives (a new goal, as
  in the report);
* when the obstacle set changes: an obstacle appears or disappears, or one is more than
  ``moved_m`` away from where the current path assumed it (a new obstacle message, as in the
  report; a "static" path, below, assumed the boats stay where they were);
* when the local path is nearly used up (``renew_fraction`` of its duration; a path to a
  halfway goal, below, is never the last one).

An attempt (:func:`attempt`): a keep-out zone that contains the start (a noisy camera
footprint next to the vessel, a boat closer than planned) is shrunk until the start is
``safety_distance_m + start_margin_m`` clear of it (``clear_of_start``): the planner plans with
the clearance it has rather than stopping where it is. Every returned path is verified by dense
sampling. When the solver fails or its path fails the check (warm-started, then from the
visibility-graph guess), it tries once more with a goal ``shorter_fraction`` of the way along
the same collision-free route (:func:`shorter_problem`): close to an obstacle, the horizon's
long spline of fixed duration can be infeasible from the vessel's present velocity, which fixes
its first control points several metres apart. If that fails too, the current path is kept if
it is still verified safe from where the vessel is on it; otherwise, when holding where it is
would not clear the boats' predicted motion either, the halfway problem is solved with the
boats where they are now (:func:`static_problem`): a boat coming at the vessel can leave no
path that clears its motion, and holding still in its way is the worst answer, while the
safety filter, which knows its velocity, guards the path that passes it. If no path is left,
or holding is safe, the fallback is to hold: a zero velocity command (the inner loop brakes,
the safety filter still acts) and a new attempt every ``retry_s`` (:func:`after`).

A forced failure (the scenario's ``control.planner.faults``, fault injection) makes every solve
of an attempt fail as if the solver had found no usable path (:func:`forced_failure`), so the
fallbacks above run; its status says ``solver_status`` :data:`FORCED_FAILURE`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from seahelm.messages import BSplinePath, Obstacle, PlannerStatus
from seahelm.planning.forced_failure import forced_failure
from seahelm.planning.keep_out import KeepOut, polygons_for
from seahelm.planning.local_goal import Leg, clear_of_start, local_goal
from seahelm.planning.mission import MissionPlan
from seahelm.planning.problem import PlanningProblem, guess_route, nominal_duration
from seahelm.planning.spline_planner import PlanResult, SplinePlanner
from seahelm.planning.verification import MovingPolygon
from seahelm.planning.visibility import points_at_arc_length

__all__ = [
    "Attempt",
    "Current",
    "ReplanState",
    "ReplanningParams",
    "Situation",
    "after",
    "attempt",
    "forced_failure",
    "near_obstacles",
    "obstacles_changed",
    "plan_step",
    "replan_due",
    "shorter_problem",
    "static_problem",
]

FloatArray = NDArray[np.float64]
Fallback = Literal["none", "shorter", "static", "kept", "hold"]


@dataclass(frozen=True, slots=True)
class ReplanningParams:
    """The replanning's parameters (see the module docstring); built from the scenario's
    ``control.planner``. ``safety_distance_m`` is the clearance delta of the NLP (eq. 3-6)."""

    horizon_m: float
    safety_distance_m: float
    max_obstacles: int
    obstacle_reach_factor: float
    moved_m: float
    renew_fraction: float
    retry_s: float
    start_margin_m: float
    goal_clearance_m: float
    shorter_fraction: float


@dataclass(frozen=True, slots=True)
class Current:
    """The path being followed and what it was planned from: the solve, its problem, its leg,
    when, and per obstacle id the position [m] it assumed then and whether it assumed the
    obstacle moves (with its estimated velocity) or stays there ("static")."""

    plan: PlanResult
    problem: PlanningProblem
    leg: Leg
    planned_at_s: float
    obstacles: Mapping[int, tuple[float, float, bool]]


@dataclass(frozen=True, slots=True)
class ReplanState:
    """``current`` None: no path to follow (none yet, or holding); ``path_id`` of the last
    path published."""

    current: Current | None = None
    holding: bool = False
    next_attempt_s: float = 0.0
    path_id: int = -1


@dataclass(frozen=True, slots=True)
class Situation:
    """What a planning step starts from: the time, the control point's position and velocity,
    the mission with the control point's target for each waypoint (at a berth, the control
    point of the hull on the berth's heading) and the next one's index, the known obstacles
    (closest first) and how far along the current path the follower is (gamma [s])."""

    t_s: float
    x_world_m: FloatArray
    v_world_mps: FloatArray
    mission: MissionPlan
    targets_world_m: Sequence[tuple[float, float]]
    index: int
    obstacles: Sequence[Obstacle]
    gamma: float


@dataclass(frozen=True, slots=True)
class Attempt:
    """The outcome of one planning attempt: the last solve, its problem and leg, the fallback
    taken, and the obstacles it considered."""

    result: PlanResult
    problem: PlanningProblem
    leg: Leg
    fallback: Fallback
    near: tuple[Obstacle, ...]


def near_obstacles(
    obstacles: Sequence[Obstacle], x_world_m: FloatArray, params: ReplanningParams
) -> tuple[Obstacle, ...]:
    """The obstacles the planner considers: the closest ``max_obstacles`` within reach (the
    map sorts them closest first)."""
    reach = params.horizon_m * params.obstacle_reach_factor
    near = [
        o
        for o in obstacles
        if math.hypot(o.x_world_m - x_world_m[0], o.y_world_m - x_world_m[1]) < reach
    ]
    return tuple(near[: params.max_obstacles])


def obstacles_changed(
    current: Current, near: Sequence[Obstacle], t_s: float, moved_m: float
) -> bool:
    """An obstacle appeared or disappeared, or one is more than ``moved_m`` from where the
    current path assumed it would be by now."""
    by_id = {o.id: o for o in near}
    if set(by_id) != set(current.obstacles):
        return True
    dt = t_s - current.planned_at_s
    for oid, (x0, y0, moving) in current.obstacles.items():
        o = by_id[oid]
        vx, vy = (o.vx_world_mps, o.vy_world_mps) if moving else (0.0, 0.0)
        if math.hypot(x0 + vx * dt - o.x_world_m, y0 + vy * dt - o.y_world_m) > moved_m:
            return True
    return False


def replan_due(
    state: ReplanState,
    near: Sequence[Obstacle],
    t_s: float,
    gamma: float,
    params: ReplanningParams,
    requested: bool,
) -> bool:
    """Whether to attempt a plan now; ``requested``: a waypoint was reached or a new mission
    came. ``gamma``: how far along the current path the follower is [s]."""
    replan, current = requested, state.current
    if current is not None:
        replan = replan or obstacles_changed(current, near, t_s, params.moved_m)
        used = gamma / max(current.problem.duration_s, 1e-9)
        replan = replan or (not current.leg.final and used > params.renew_fraction)
    if state.holding and t_s >= state.next_attempt_s:
        replan = True
    return replan and t_s >= state.next_attempt_s


def shorter_problem(
    problem: PlanningProblem,
    speed_mps: float,
    planner: SplinePlanner,
    fraction: float,
) -> PlanningProblem:
    """``problem`` with its goal ``fraction`` of the way along its route, passed at
    ``speed_mps`` in the route's direction there, and the duration of that part of the route.

    The spline's knot intervals shrink with its duration, so its first control points (fixed by
    the start's position and velocity) come closer together: with a 120 m horizon they lie 4 m
    apart at 1 m/s, and a boat 11 m ahead of a vessel heading for it can leave no feasible
    spline at all, where one to a goal halfway along the route exists.
    """
    route = np.asarray(
        problem.route_world_m
        if problem.route_world_m is not None
        else guess_route(
            problem.start_world_m,
            problem.goal_world_m,
            problem.obstacles,
            problem.safety_distance_m,
            planner.params.route_clearance_factor,
        ),
        dtype=np.float64,
    )
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(route, axis=0).T))])
    length = fraction * float(arc[-1])
    goal = points_at_arc_length(route, np.array([length]))[0]
    cut = np.vstack([route[arc < length], goal])
    i = min(max(int(np.searchsorted(arc, length)), 1), len(route) - 1)
    direction = route[i] - route[i - 1]
    velocity = direction / max(float(np.hypot(*direction)), 1e-9) * speed_mps
    duration = nominal_duration(
        cut,
        speed_mps,
        float(np.hypot(*problem.start_velocity_world_mps)),
        speed_mps,
        planner.params.max_accel_mps2,
    )
    return replace(
        problem,
        goal_world_m=goal,
        goal_velocity_world_mps=velocity,
        duration_s=duration,
        route_world_m=cut,
    )


def static_problem(problem: PlanningProblem) -> PlanningProblem:
    """``problem`` with every obstacle standing where it is now."""
    still = tuple(MovingPolygon(p.vertices_world_m, np.zeros(2)) for p in problem.obstacles)
    return replace(problem, obstacles=still)


def _horizon_problem(
    x: FloatArray,
    v: FloatArray,
    leg: Leg,
    polygons: tuple[MovingPolygon, ...],
    planner: SplinePlanner,
    params: ReplanningParams,
) -> PlanningProblem:
    """The problem to the leg's goal, T from the length of the collision-free route."""
    route = guess_route(
        x,
        leg.goal_world_m,
        polygons,
        params.safety_distance_m,
        planner.params.route_clearance_factor,
    )
    goal_velocity = leg.goal_velocity_world_mps
    if not leg.final and len(route) > 2:
        # a horizon goal behind an obstacle is passed in the direction the route arrives in
        last = route[-1] - route[-2]
        goal_velocity = last / max(float(np.hypot(*last)), 1e-9) * leg.speed_mps
    duration = nominal_duration(
        route,
        leg.speed_mps,
        float(np.hypot(*v)),
        float(np.hypot(*goal_velocity)),
        planner.params.max_accel_mps2,
    )
    return PlanningProblem(
        x, v, leg.goal_world_m, goal_velocity, polygons, params.safety_distance_m, duration, route
    )


def attempt(
    planner: SplinePlanner,
    params: ReplanningParams,
    keep_out: KeepOut,
    now: Situation,
    near: tuple[Obstacle, ...],
    current: Current | None,
    forced: bool = False,
) -> Attempt:
    """One planning attempt from the control point's position and velocity, with the fallbacks
    of the module docstring; ``forced``: every solve fails (:func:`forced_failure`)."""

    def solve(problem: PlanningProblem, warm_from: PlanResult | None = None) -> PlanResult:
        if forced:
            return forced_failure(planner, problem)
        return planner.solve(problem, warm_from=warm_from)

    x, v, mission = now.x_world_m, now.v_world_mps, now.mission
    clearance = params.safety_distance_m + params.start_margin_m
    shrunk = (clear_of_start(q, x, clearance) for q in polygons_for(near, keep_out))
    polygons = tuple(p for p in shrunk if p is not None)
    leg = local_goal(
        x,
        now.targets_world_m,
        now.index,
        mission.stop_at,
        mission.speeds_mps,
        params.horizon_m,
        polygons,
        params.safety_distance_m,
        params.goal_clearance_m,
    )
    problem = _horizon_problem(x, v, leg, polygons, planner, params)
    result = solve(problem, warm_from=current.plan if current is not None else None)
    if not result.usable and result.warm:
        result = solve(problem)  # a cold start from the visibility guess
    fallback: Fallback = "none"
    if not result.usable:
        problem = shorter_problem(problem, leg.speed_mps, planner, params.shorter_fraction)
        result = solve(problem)
        fallback = "shorter"
    kept = (
        not result.usable
        and current is not None
        and planner.verify(
            current.plan.control_points_world_m,
            replace(current.problem, obstacles=polygons),
            time_offset_s=now.gamma,
        ).ok
    )
    standing = np.tile(x, (planner.control_point_count, 1))  # a path that stays at x
    if not result.usable and not kept and not planner.verify(standing, problem).ok:
        # no path clears the boats' predicted motion, nor would holding: a path around where
        # they are now, guarded by the safety filter (it knows their velocity)
        problem = static_problem(problem)
        result = solve(problem)
        fallback = "static"
    if not result.usable:
        fallback = "kept" if kept else "hold"
    return Attempt(result, problem, leg, fallback, near)


def plan_step(
    planner: SplinePlanner,
    params: ReplanningParams,
    keep_out: KeepOut,
    state: ReplanState,
    now: Situation,
    requested: bool,
    forced: bool = False,
) -> tuple[ReplanState, BSplinePath | None, PlannerStatus | None]:
    """One planning step: an attempt when one is due (``requested``: a waypoint was reached or
    a new mission came), and the state after it, with the path and status to publish;
    ``forced``: the attempt's solves fail (:func:`forced_failure`)."""
    near = near_obstacles(now.obstacles, now.x_world_m, params)
    if not replan_due(state, near, now.t_s, now.gamma, params, requested):
        return state, None, None
    outcome = attempt(planner, params, keep_out, now, near, state.current, forced)
    return after(state, outcome, now.t_s, planner.params.degree, params)


def after(
    state: ReplanState, outcome: Attempt, t_s: float, degree: int, params: ReplanningParams
) -> tuple[ReplanState, BSplinePath | None, PlannerStatus]:
    """The state after an attempt at ``t_s``, the new path to publish (None: none) and the
    attempt's status. After a failure the next attempt waits ``retry_s``; after a success it
    may come at once."""
    result = outcome.result
    path: BSplinePath | None = None
    if result.usable:
        path_id = state.path_id + 1
        path = result.to_message(path_id, t_s, degree)
        leg = outcome.leg if outcome.fallback == "none" else replace(outcome.leg, final=False)
        moving = outcome.fallback != "static"
        assumed = {o.id: (o.x_world_m, o.y_world_m, moving) for o in outcome.near}
        state = ReplanState(
            Current(result, outcome.problem, leg, t_s, assumed), False, t_s, path_id
        )
    elif outcome.fallback == "kept":
        state = replace(state, next_attempt_s=t_s + params.retry_s)
    else:
        state = ReplanState(None, True, t_s + params.retry_s, state.path_id)
    status = PlannerStatus(
        t_s,
        state.path_id,
        result.solve_ms,
        result.solver_status,
        result.usable,
        outcome.fallback,
        result.warm,
    )
    return state, path, status
