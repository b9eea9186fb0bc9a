"""The fallbacks of one planning attempt when the spline planner's problem fails (report IV-A).

:func:`with_fallbacks` takes the problem of the attempt (start, goal, the obstacles' polygons,
T) and tries, each step only when the ones before gave no usable (converged and verified) path:

1. the problem itself, warm-started from the path being followed, then cold from the
   visibility-graph guess;
2. "shorter": the goal ``shorter_fraction`` of the way along the same collision-free route
   (:func:`shorter_problem`): close to an obstacle, the horizon's long spline of fixed duration
   can be infeasible from the vessel's present velocity, which fixes its first control points
   several metres apart;
3. "kept": the path being followed, when it is still verified safe from where the vessel is on
   it (no new path: the vessel keeps to it);
4. "soft": the shorter problem with its goal soft (`seahelm.planning.soft_goal`): a path that
   clears the obstacles' predicted motion and ends at rest as near the goal as it can. With the
   goal and T fixed, a boat predicted to block the way (crossing the only gap, say) leaves no
   path for any T; this one exists wherever the vessel can keep clear of the boats at all;
5. when holding where it is would not clear the boats' predicted motion either, the
   emergency manoeuvre: a boat coming at the vessel can leave no path that clears its motion,
   and holding still in its way is the worst answer. Of

   * "static": the shorter problem's path with the boats where they are now
     (:func:`static_problem`), which the safety filter, knowing their velocity, guards, and
   * "emergency": the best escape (`seahelm.planning.escape`): one course and speed held,
     chosen among courses around the compass and speeds up to the top one for the geometry
     (a crash stop for a boat ahead, a turn away at full speed from one coming from astern
     or abeam), published as a straight path,

   the one that passes the boats' predicted motion further off (the escape when the static
   solve fails, or when both clear it by the safety distance and the static path does not);
6. "hold": no path (a zero velocity command, and a new attempt later), where holding clears
   the boats' predicted motion.

Where step 1 or 2 gives a path, steps 3-6 are not reached, so the soft goal changes nothing
where the hard-goal problem is feasible.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np

from seahelm.planning.escape import Escape, EscapeSearch, best_escape, greville_line
from seahelm.planning.problem import PlanningProblem, guess_route, nominal_duration
from seahelm.planning.soft_goal import soft_goal_problem
from seahelm.planning.spline_planner import PlanResult, SplinePlanner
from seahelm.planning.verification import MovingPolygon, Verification
from seahelm.planning.visibility import points_at_arc_length

__all__ = [
    "Fallback",
    "Followed",
    "Outcome",
    "Solve",
    "escape_plan",
    "shorter_problem",
    "static_problem",
    "with_fallbacks",
]

Fallback = Literal["none", "shorter", "kept", "soft", "static", "emergency", "hold"]
Solve = Callable[[PlanningProblem, PlanResult | None], PlanResult]
"""A solve of one problem, warm-started from a previous solve (None: cold)."""


@dataclass(frozen=True, slots=True)
class Followed:
    """The path being followed: its solve, the problem it solved and how far along it the
    vessel is (gamma [s])."""

    plan: PlanResult
    problem: PlanningProblem
    gamma: float


@dataclass(frozen=True, slots=True)
class Outcome:
    """The last solve of an attempt, its problem and the fallback taken ("kept" and "hold":
    the last failed solve)."""

    result: PlanResult
    problem: PlanningProblem
    fallback: Fallback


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


def _still_safe(
    planner: SplinePlanner, followed: Followed | None, problem: PlanningProblem
) -> bool:
    """The followed path, from where the vessel is on it, clears ``problem``'s obstacles, and
    so does standing at its end (where the vessel stops if no new path comes) for the rest of
    ``problem``'s duration: a path about to end is no refuge from a boat that arrives after."""
    if followed is None:
        return False
    path = replace(followed.problem, obstacles=problem.obstacles)
    points = followed.plan.control_points_world_m
    if not planner.verify(points, path, time_offset_s=followed.gamma).ok:
        return False
    left_s = path.duration_s - followed.gamma
    if left_s >= problem.duration_s:
        return True
    later = tuple(MovingPolygon(p.at(left_s), p.velocity_world_mps) for p in problem.obstacles)
    end = np.tile(points[-1], (planner.control_point_count, 1))
    after = replace(problem, obstacles=later, duration_s=problem.duration_s - left_s)
    return bool(planner.verify(end, after).ok)


def escape_plan(planner: SplinePlanner, problem: PlanningProblem, escape: Escape) -> PlanResult:
    """The escape as a path: a straight line from the start along its course at its speed for
    ``problem``'s duration (standing at the start for a crash stop), checked against
    ``problem``; its status names the escape. Not converged (no solver found it), and never a
    warm start (a shape no NLP has)."""
    points = greville_line(
        problem.start_world_m,
        escape.course_rad,
        escape.speed_mps,
        planner.params.degree,
        planner.params.intervals,
        problem.duration_s,
    )
    check = planner.verify(points, problem)
    status = (
        f"escape course {math.degrees(escape.course_rad):.0f} deg at {escape.speed_mps:.2f} m/s,"
        f" predicted miss {escape.miss_m:.2f} m"
    )
    verification = Verification(
        False, check.min_clearance_m, check.max_speed_mps, check.max_accel_mps2, status
    )
    empty = np.zeros(0)
    return PlanResult(
        points,
        problem.duration_s,
        status,
        False,
        verification,
        0.0,
        0,
        False,
        empty,
        empty,
        empty,
        shape=(-1, -1, -1, -1),
    )


def with_fallbacks(
    planner: SplinePlanner,
    problem: PlanningProblem,
    speed_mps: float,
    shorter_fraction: float,
    followed: Followed | None,
    solve: Solve,
    search: EscapeSearch,
) -> Outcome:
    """The first usable path of the steps of the module docstring (``speed_mps``: the cruise
    speed along the route, for the shorter problem's goal and the escape's preferred speed;
    ``search``: the emergency manoeuvre's candidates)."""
    result = solve(problem, followed.plan if followed is not None else None)
    if not result.usable and result.warm:
        result = solve(problem, None)  # a cold start from the visibility guess
    if result.usable:
        return Outcome(result, problem, "none")
    problem = shorter_problem(problem, speed_mps, planner, shorter_fraction)
    result = solve(problem, None)
    if result.usable:
        return Outcome(result, problem, "shorter")
    # what holding still must clear: the problem's duration, at least the escapes' horizon
    # (near the goal the problem is a few seconds long, a boat coming at the vessel is not)
    waiting = replace(problem, duration_s=max(problem.duration_s, search.horizon_s))
    if _still_safe(planner, followed, waiting):
        return Outcome(result, problem, "kept")
    soft = soft_goal_problem(problem)
    soft_result = solve(soft, None)
    if soft_result.usable:
        return Outcome(soft_result, soft, "soft")
    standing = np.tile(problem.start_world_m, (planner.control_point_count, 1))
    if planner.verify(standing, waiting).ok:
        return Outcome(soft_result, soft, "hold")
    # no path clears the boats' predicted motion, nor would holding: the emergency manoeuvre
    clear = problem.safety_distance_m
    escape = best_escape(
        problem.start_world_m,
        problem.start_velocity_world_mps,
        problem.goal_world_m,
        problem.obstacles,
        speed_mps,
        clear,
        search,
    )
    still = static_problem(problem)
    result = solve(still, None)
    if result.usable:
        miss = planner.verify(result.control_points_world_m, problem).min_clearance_m
        if miss >= min(escape.miss_m, clear):
            return Outcome(result, still, "static")
    flight = replace(problem, duration_s=search.horizon_s)
    return Outcome(escape_plan(planner, flight, escape), flight, "emergency")
