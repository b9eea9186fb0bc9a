"""One planning query of the spline planner (report IV-A) and its initial guess.

A :class:`PlanningProblem` fixes the start and goal (position and velocity), the obstacles as
moving convex polygons, the clearance delta and the duration T. T comes from the length of a
collision-free route (:func:`guess_route`, the shortest path in the visibility graph of the
obstacles grown by ``route_clearance_factor`` delta, so that the spline has room to round its
corners) flown at the cruise speed (:func:`nominal_duration`). The initial guess of the NLP
(:func:`initial_guess`) places the control points along that route by a feasible speed profile,
projected onto the boundary conditions of eq. 3, with each hyperplane facing its obstacle.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from seahelm.planning.verification import MovingPolygon
from seahelm.planning.visibility import points_at_arc_length, visibility_path

__all__ = ["PlanningProblem", "guess_route", "initial_guess", "nominal_duration", "start_accel"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class PlanningProblem:
    """One planning query in the world frame; ``duration_s`` is T of the path and
    ``safety_distance_m`` the clearance delta it keeps from every obstacle (eq. 3-6).

    ``route_world_m``: the collision-free polyline of `guess_route` from start to goal when the
    caller already has it (it chose T from it); the initial guess then reuses it.
    ``start_accel_world_mps2``: the acceleration the path starts with; None: zero, as in the
    report (eq. 3) and in every run. ``soft_goal``: the path need not end at the goal; how far
    it ends from it is penalised (`seahelm.planning.soft_goal`) instead of imposed.
    """

    start_world_m: FloatArray
    start_velocity_world_mps: FloatArray
    goal_world_m: FloatArray
    goal_velocity_world_mps: FloatArray
    obstacles: tuple[MovingPolygon, ...]
    safety_distance_m: float
    duration_s: float
    route_world_m: FloatArray | None = None
    start_accel_world_mps2: FloatArray | None = None
    soft_goal: bool = False


def start_accel(problem: PlanningProblem) -> FloatArray:
    """The acceleration ``problem``'s path starts with (zero when it gives none)."""
    a0 = problem.start_accel_world_mps2
    return np.zeros(2) if a0 is None else np.asarray(a0, dtype=np.float64)


def guess_route(
    start_world_m: FloatArray,
    goal_world_m: FloatArray,
    obstacles: Sequence[MovingPolygon],
    safety_distance_m: float,
    route_clearance_factor: float,
) -> FloatArray:
    """The shortest visibility-graph route around the obstacles (as at t = 0), keeping
    ``route_clearance_factor`` times ``safety_distance_m`` from them."""
    polygons = [o.vertices_world_m for o in obstacles]
    return visibility_path(
        start_world_m, goal_world_m, polygons, safety_distance_m * route_clearance_factor
    )


def nominal_duration(
    route_world_m: FloatArray,
    cruise_mps: float,
    start_speed_mps: float,
    end_speed_mps: float,
    accel_mps2: float,
) -> float:
    """T for the route flown at the cruise speed, plus the time lost speeding up from
    ``start_speed_mps`` and slowing down to ``end_speed_mps`` at half the acceleration limit.
    """
    length_m = float(np.sum(np.hypot(*np.diff(route_world_m, axis=0).T)))
    a = 0.5 * accel_mps2
    extra = (max(0.0, cruise_mps - start_speed_mps) + max(0.0, cruise_mps - end_speed_mps)) / (
        2 * a
    )
    return max(length_m / cruise_mps + extra, 1.0)


def _boundary_projection(
    c: FloatArray, prob: PlanningProblem, M1: FloatArray, M2: FloatArray
) -> FloatArray:
    """The control points nearest to ``c`` that meet the six boundary conditions."""
    T, n = prob.duration_s, len(c)
    first, last = np.eye(n)[0], np.eye(n)[-1]
    E = np.vstack([first, M1[0], M2[0], last, M1[-1], M2[-1]])
    f = np.vstack(
        [
            prob.start_world_m,
            prob.start_velocity_world_mps * T,
            start_accel(prob) * T**2,
            prob.goal_world_m,
            prob.goal_velocity_world_mps * T,
            np.zeros(2),
        ]
    )
    correction = E.T @ np.linalg.solve(E @ E.T, E @ c - f)
    return np.asarray(c - correction, dtype=np.float64)


def _guess_distances(
    route: FloatArray, prob: PlanningProblem, knots: FloatArray, degree: int, accel_mps2: float
) -> FloatArray:
    """Distance along the route at each control point's Greville abscissa, for a speed
    profile that ramps at half the acceleration limit from the start speed to the cruise
    speed and down to the goal speed (then scaled to the route's length): control points
    placed so are close to a feasible spline, which saves IPOPT most of its iterations."""
    k, T, n = degree, prob.duration_s, len(knots) - degree - 1
    greville = np.array([knots[i + 1 : i + k + 1].mean() for i in range(n)]) * T
    length = float(np.sum(np.hypot(*np.diff(route, axis=0).T)))
    a = 0.5 * accel_mps2
    v0 = float(np.hypot(*prob.start_velocity_world_mps))
    v1 = float(np.hypot(*prob.goal_velocity_world_mps))
    t = np.linspace(0.0, T, 400)
    cruise = max(length / T, 1e-3)
    speed = np.minimum.reduce([np.full_like(t, cruise * 1.2), v0 + a * t, v1 + a * (T - t)])
    speed = np.maximum(speed, 0.0)
    dist = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t))])
    dist *= length / max(float(dist[-1]), 1e-9)
    return np.asarray(np.interp(greville, t, dist), dtype=np.float64)


def initial_guess(
    prob: PlanningProblem,
    knots: FloatArray,
    degree: int,
    M1: FloatArray,
    M2: FloatArray,
    spans: Sequence[Sequence[int]],
    accel_mps2: float,
    route_clearance_factor: float,
) -> FloatArray:
    """The NLP's variables (control points, then hyperplanes a and offsets b, column-major):
    control points along the visibility-graph route, hyperplanes facing each obstacle.

    ``knots`` of the spline of ``degree`` (clamped, on [0, 1]), ``M1`` and ``M2`` its first and
    second derivative matrices, ``spans[j]`` the control points of knot interval j.
    """
    N = len(spans)
    route = prob.route_world_m
    if (
        route is None
        or not np.array_equal(route[0], prob.start_world_m)
        or not np.array_equal(route[-1], prob.goal_world_m)
    ):
        route = guess_route(
            prob.start_world_m,
            prob.goal_world_m,
            prob.obstacles,
            prob.safety_distance_m,
            route_clearance_factor,
        )
    T = prob.duration_s
    c = _boundary_projection(
        points_at_arc_length(route, _guess_distances(route, prob, knots, degree, accel_mps2)),
        prob,
        M1,
        M2,
    )
    a_rows, b_rows = [], []
    for o in prob.obstacles:
        verts = np.asarray(o.vertices_world_m, float)
        for j in range(N):
            span = c[list(spans[j])]
            t_mid = (j + 0.5) / N * T
            moved = verts + np.asarray(o.velocity_world_mps) * t_mid
            d = moved.mean(axis=0) - span.mean(axis=0)
            norm = float(np.hypot(*d))
            aj = d / norm if norm > 1e-9 else np.array([1.0, 0.0])
            # b halfway between the path's side (+ delta) and the obstacle's side
            a_rows.append(aj)
            b_rows.append(
                0.5
                * (float((moved @ aj).min()) + float((span @ aj).max()) + prob.safety_distance_m)
            )
    a = np.array(a_rows).reshape(-1, 2)
    b = np.array(b_rows)
    return np.concatenate([c.reshape(-1, order="F"), a.reshape(-1, order="F"), b])
