"""When to plan a new path, and the fallbacks when the spline planner (report IV-A) fails.

The planner plans from the control point's current state to a receding-horizon goal along the
mission (seahelm.planning.local_goal), around the keep-out octagons of the closest
``max_obstacles`` obstacles within ``obstacle_reach_factor`` horizons (:func:`near_obstacles`).
A new path is due (:func:`replan_due`)

* when there is none, and when a waypoint is reached or a new mission arrives (a new goal, as
  in the report);
* when the obstacle set changes: an obstacle appears or disappears, or one is more than
  ``moved_m`` away from where the current path assumed it (a new obstacle message, as in the
  report; a "static" path (`seahelm.planning.fallbacks`) assumed the boats stay put);
* when the local path is nearly used up (``renew_fraction`` of its duration; a path of a
  fallback, to a halfway goal or short of the goal, is never the last one).

An attempt (:func:`attempt`): a keep-out zone that contains the start (a noisy camera
footprint next to the vessel, a boat closer than planned) is shrunk until the start is
``safety_distance_m + start_margin_m`` clear of it (``clear_of_start``): the planner plans with
the clearance it has rather than stopping where it is. Every returned path is verified by dense
sampling. When the solve fails, the fallbacks of `seahelm.planning.fallbacks` follow: a goal
``shorter_fraction`` of the way along the route, the current path kept while it is still
verified safe, a soft goal (a path that clears the boats' predicted motion and ends at rest
short of the goal), the boats taken where they are now when holding would not clear them
either, and last hold: a zero velocity command (the inner loop brakes, the safety filter still
acts) and a new attempt every ``retry_s`` (:func:`after`).

A forced failure (the scenario's ``control.planner.faults``, fault injection) makes every solve
of an attempt fail as if the solver had found no usable path (:func:`forced_failure`), so the
fallbacks above run; its status says ``solver_status`` :data:`FORCED_FAILURE`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from seahelm.messages import BSplinePath, Obstacle, PlannerStatus
from seahelm.planning import bspline, colreg_zones
from seahelm.planning import colreg_manoeuvres as colreg
from seahelm.planning.colreg_manoeuvres import ColregPlanning, ColregState
from seahelm.planning.escape import EscapeSearch
from seahelm.planning.fallbacks import Fallback, Followed, with_fallbacks
from seahelm.planning.forced_failure import forced_failure
from seahelm.planning.keep_out import KeepOut, polygons_for
from seahelm.planning.local_goal import Leg, clear_of_start, local_goal
from seahelm.planning.mission import MissionPlan
from seahelm.planning.problem import PlanningProblem, guess_route, nominal_duration
from seahelm.planning.spline_planner import PlanResult, SplinePlanner
from seahelm.planning.verification import MovingPolygon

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
]

FloatArray = NDArray[np.float64]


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
    escape: EscapeSearch  # the emergency manoeuvre's candidates (seahelm.planning.escape)
    colreg: ColregPlanning | None = None  # planning by the rules (None: every boat alike)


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
    path published; ``colreg``: the boats' roles and the manoeuvre held
    (seahelm.planning.colreg_manoeuvres)."""

    current: Current | None = None
    holding: bool = False
    next_attempt_s: float = 0.0
    path_id: int = -1
    colreg: ColregState = field(default_factory=ColregState)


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


#: the most the estimated velocity may point away from the followed path's for the path's
#: direction to be taken (beyond, the vessel is off its path: the estimate's direction is)
FOLLOWED_DIRECTION_RAD = math.radians(20.0)


def start_velocity(planner: SplinePlanner, current: Current | None, now: Situation) -> FloatArray:
    """The new path's start velocity: the estimated speed in the direction of the path being
    followed where the follower is on it, or the estimated velocity (no path, or one the
    vessel's motion points more than :data:`FOLLOWED_DIRECTION_RAD` away from).

    The start velocity is a boundary condition of the new spline (eq. 3), which holds its
    direction for its first metres. The estimate's direction wanders with the estimated yaw
    rate at the control point ahead of the hull: at 0.35 m/s, standing on at reduced speed,
    by up to 10 deg, and the next path then turned the vessel 10 deg towards a boat on its
    port side (rule 17 c). The followed path's direction is the plan's, smooth."""
    v = np.asarray(now.v_world_mps, dtype=float)
    speed = float(np.hypot(*v))
    if current is None or speed < 1e-6:
        return v
    plan, k = current.plan, planner.params.degree
    tau = min(max(now.gamma / max(plan.duration_s, 1e-9), 0.0), 1.0)
    basis = bspline.basis_matrix(planner.knots[1:-1], k - 1, tau)
    along = (basis @ (planner.M1 @ plan.control_points_world_m)).reshape(-1)
    norm = float(np.hypot(*along))
    if norm < 1e-9:
        return v
    cos = float(along @ v) / (norm * speed)
    if cos < math.cos(FOLLOWED_DIRECTION_RAD):
        return v
    return np.asarray(along / norm * speed, dtype=float)


def attempt(
    planner: SplinePlanner,
    params: ReplanningParams,
    keep_out: KeepOut,
    now: Situation,
    near: tuple[Obstacle, ...],
    current: Current | None,
    forced: bool = False,
    rules: ColregState | None = None,
) -> Attempt:
    """One planning attempt from the control point's position and velocity, with the fallbacks
    of the module docstring; ``forced``: every solve fails (:func:`forced_failure`);
    ``rules``: the boats' roles, whose keep-out zones grow on the side the rules forbid, and
    the manoeuvre whose course the horizon goal then lies on
    (seahelm.planning.colreg_manoeuvres)."""

    def solve(problem: PlanningProblem, warm_from: PlanResult | None) -> PlanResult:
        if forced:
            return forced_failure(planner, problem)
        return planner.solve(problem, warm_from=warm_from)

    x, mission = now.x_world_m, now.mission
    v = start_velocity(planner, current, now)
    clearance = params.safety_distance_m + params.start_margin_m
    zones = polygons_for(near, keep_out)
    if rules is not None and params.colreg is not None:
        zones = colreg_zones.grown(rules, x, near, zones, params.colreg)
    shrunk = (clear_of_start(q, x, clearance) for q in zones)
    polygons = tuple(p for p in shrunk if p is not None)
    cruise = mission.speeds_mps[now.index]
    manoeuvre = None if rules is None else colreg.manoeuvre_leg(rules, x, params.horizon_m, cruise)
    leg = manoeuvre or local_goal(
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
    followed = None if current is None else Followed(current.plan, current.problem, now.gamma)
    outcome = with_fallbacks(
        planner, problem, leg.speed_mps, params.shorter_fraction, followed, solve, params.escape
    )
    return Attempt(outcome.result, outcome.problem, leg, outcome.fallback, near)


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
    seen, rules = tuple(now.obstacles), state.colreg
    if params.colreg is not None:
        rules = colreg.update(
            rules, now.t_s, now.x_world_m, _mission_velocity(now), seen, params.colreg
        )
        seen = colreg_zones.planner_view(rules, now.x_world_m, seen, params.colreg)
        requested = requested or rules.manoeuvre != state.colreg.manoeuvre
    state = replace(state, colreg=rules)
    near = near_obstacles(seen, now.x_world_m, params)
    if not replan_due(state, near, now.t_s, now.gamma, params, requested):
        return state, None, None
    outcome = attempt(planner, params, keep_out, now, near, state.current, forced, rules)
    return after(state, outcome, now.t_s, planner.params.degree, params)


def _mission_velocity(now: Situation) -> FloatArray:
    """The mission's course and speed from where the vessel is: towards the next waypoint."""
    to = np.asarray(now.targets_world_m[now.index], dtype=float) - now.x_world_m
    distance = float(np.hypot(*to))
    if distance < 1e-9:
        return np.zeros(2)
    return np.asarray(to / distance * now.mission.speeds_mps[now.index], dtype=float)


def after(
    state: ReplanState, outcome: Attempt, t_s: float, degree: int, params: ReplanningParams
) -> tuple[ReplanState, BSplinePath | None, PlannerStatus]:
    """The state after an attempt at ``t_s``, the new path to publish (None: none) and the
    attempt's status. After a failure the next attempt waits ``retry_s``; after a success it
    may come at once."""
    result = outcome.result
    path: BSplinePath | None = None
    escaping = outcome.fallback == "emergency"  # the escape is followed until the next attempt
    if result.usable or escaping:
        path_id = state.path_id + 1
        path = result.to_message(path_id, t_s, degree)
        leg = outcome.leg if outcome.fallback == "none" else replace(outcome.leg, final=False)
        moving = outcome.fallback != "static"
        assumed = {o.id: (o.x_world_m, o.y_world_m, moving) for o in outcome.near}
        current = Current(result, outcome.problem, leg, t_s, assumed)
        next_s = t_s + params.retry_s if escaping else t_s
        state = ReplanState(current, escaping, next_s, path_id, state.colreg)
    elif outcome.fallback == "kept":
        state = replace(state, next_attempt_s=t_s + params.retry_s)
    else:
        state = ReplanState(None, True, t_s + params.retry_s, state.path_id, state.colreg)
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
