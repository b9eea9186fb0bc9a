"""Escapes: the courses and speeds a vessel can hold from where it is, and how close each passes.

An escape is one command held: a course and a speed. From the vessel's present position,
course and speed, it is flown by a kinematic model of the vessel's limits
(:class:`EscapeLimits`): the course turns towards the escape's at the top yaw rate, the speed
changes towards the escape's at the top acceleration, sampled every ``step_s``. The
candidates are every course of :func:`candidate_courses` (evenly around the compass) with
every speed of a set of speeds; each one's *miss* is the least signed distance from its samples
to the obstacles at the same times (negative: inside).

The emergency manoeuvre (`seahelm.planning.fallbacks`) takes the best escape when no verified
path exists; the run's scoring (`seahelm.avoidability`) asks whether any escape, taken when a
boat became a threat, would have cleared it. Both use :func:`escape_tracks` and
:func:`choose`: one model of what the vessel can do.

Choice (:func:`choose`): the largest miss, capped at ``clear_m`` (every candidate that clears
by that much is as safe as the others); among the equally safe, the one closest to the goal's
course, a turn to port costing ``port_penalty_rad`` more than the same turn to starboard
(COLREG rules 14, 15, 17: a vessel that must act turns to starboard), then the speed closest
to the preferred one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from seahelm.planning import bspline
from seahelm.planning.verification import MovingPolygon, point_polygon_distance

__all__ = [
    "Escape",
    "EscapeLimits",
    "EscapeSearch",
    "best_escape",
    "box_miss",
    "candidate_courses",
    "choose",
    "escape_tracks",
    "greville_line",
    "polygon_miss",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class EscapeLimits:
    """What the vessel can do: its top speed [m/s], acceleration [m/s^2] and yaw rate
    [rad/s]."""

    top_speed_mps: float
    accel_mps2: float
    yaw_rate_rps: float


@dataclass(frozen=True, slots=True)
class Escape:
    """One escape: the course [rad, world frame] and speed [m/s] held, and its miss [m]."""

    course_rad: float
    speed_mps: float
    miss_m: float


def candidate_courses(count: int, heading_rad: float) -> FloatArray:
    """``count`` courses evenly around the compass, the first the present heading."""
    return np.asarray(heading_rad + 2.0 * math.pi * np.arange(count) / count, dtype=np.float64)


def escape_tracks(
    start_world_m: FloatArray,
    heading_rad: float,
    speed_mps: float,
    courses_rad: FloatArray,
    speeds_mps: FloatArray,
    limits: EscapeLimits,
    times_s: FloatArray,
) -> FloatArray:
    """The positions (K, N, 2) of each escape k (``courses_rad[k]``, ``speeds_mps[k]``) at the
    N ``times_s`` (from 0, evenly spaced), from the present position, heading and speed."""
    times = np.asarray(times_s, dtype=np.float64)
    dt = float(times[1] - times[0]) if len(times) > 1 else 0.0
    turn = (np.asarray(courses_rad) - heading_rad + math.pi) % (2.0 * math.pi) - math.pi
    # the heading and speed at the middle of each step (midpoint rule)
    tm = np.maximum(times - 0.5 * dt, 0.0)[None, :]
    heading = heading_rad + np.sign(turn)[:, None] * np.minimum(
        limits.yaw_rate_rps * tm, np.abs(turn)[:, None]
    )
    change = np.asarray(speeds_mps, dtype=np.float64)[:, None] - speed_mps
    speed = speed_mps + np.sign(change) * np.minimum(limits.accel_mps2 * tm, np.abs(change))
    step = np.stack([speed * np.cos(heading), speed * np.sin(heading)], axis=-1) * dt
    step[:, 0, :] = 0.0
    return np.asarray(np.asarray(start_world_m)[None, None, :] + np.cumsum(step, axis=1))


def polygon_miss(
    tracks: FloatArray, times_s: FloatArray, polygons: Sequence[MovingPolygon]
) -> FloatArray:
    """Each track's least signed distance (K,) to the polygons moving at their velocities
    (inf without polygons): the distance to a translating polygon is that of the point moved
    back by the polygon's displacement to the polygon at time 0."""
    k, n = tracks.shape[:2]
    miss = np.full(k, np.inf)
    times = np.asarray(times_s, dtype=np.float64)[None, :, None]
    for poly in polygons:
        relative = tracks - poly.velocity_world_mps[None, None, :] * times
        d = point_polygon_distance(relative.reshape(-1, 2), poly.vertices_world_m)
        miss = np.minimum(miss, d.reshape(k, n).min(axis=1))
    return miss


def box_miss(
    tracks: FloatArray,
    centres_world_m: FloatArray,
    yaws_rad: FloatArray,
    half_length_m: float,
    half_width_m: float,
) -> FloatArray:
    """Each track's least signed distance (K,) to a rectangle (a hull) whose centre and
    heading at each of the tracks' N sample times are ``centres_world_m`` (N, 2) and
    ``yaws_rad`` (N,)."""
    d = tracks - np.asarray(centres_world_m)[None, :, :]
    c, s = np.cos(yaws_rad)[None, :], np.sin(yaws_rad)[None, :]
    along = np.abs(c * d[..., 0] + s * d[..., 1]) - half_length_m
    across = np.abs(-s * d[..., 0] + c * d[..., 1]) - half_width_m
    outside = np.hypot(np.maximum(along, 0.0), np.maximum(across, 0.0))
    inside = np.minimum(np.maximum(along, across), 0.0)
    return np.asarray((outside + inside).min(axis=1))


def choose(
    courses_rad: FloatArray,
    speeds_mps: FloatArray,
    miss_m: FloatArray,
    heading_rad: float,
    goal_course_rad: float,
    preferred_speed_mps: float,
    clear_m: float,
    port_penalty_rad: float = math.radians(30.0),
) -> Escape:
    """The escape of the module docstring's choice among the candidates k."""
    safe = np.minimum(np.asarray(miss_m), clear_m)
    best = np.flatnonzero(safe >= safe.max() - 1e-9)
    turn = (courses_rad[best] - heading_rad + math.pi) % (2.0 * math.pi) - math.pi
    off_goal = np.abs((courses_rad[best] - goal_course_rad + math.pi) % (2.0 * math.pi) - math.pi)
    cost = off_goal + port_penalty_rad * (turn > 1e-9)
    cost = cost + 1e-3 * np.abs(speeds_mps[best] - preferred_speed_mps)
    k = int(best[int(np.argmin(cost))])
    course = float((courses_rad[k] + math.pi) % (2.0 * math.pi) - math.pi)
    return Escape(course, float(speeds_mps[k]), float(miss_m[k]))


def greville_line(
    start_world_m: FloatArray,
    course_rad: float,
    speed_mps: float,
    degree: int,
    intervals: int,
    duration_s: float,
) -> FloatArray:
    """The control points (intervals + degree, 2) of the clamped uniform B-spline on [0, T]
    that runs from ``start`` along ``course`` at exactly ``speed_mps``: a straight line's
    coefficients are its values at the Greville abscissae (the means of ``degree``
    consecutive knots)."""
    knots = bspline.clamped_uniform_knots(degree, intervals, duration_s)
    n = intervals + degree
    greville = np.array([knots[i + 1 : i + 1 + degree].mean() for i in range(n)])
    direction = np.array([math.cos(course_rad), math.sin(course_rad)])
    along = greville[:, None] * speed_mps * direction
    return np.asarray(np.asarray(start_world_m)[None, :] + along)


@dataclass(frozen=True, slots=True)
class EscapeSearch:
    """The candidates of an emergency manoeuvre: ``courses`` courses around the compass, each
    at every fraction of ``speed_fractions`` of the top speed (0: a crash stop), flown over
    ``horizon_s`` sampled every ``step_s``."""

    limits: EscapeLimits
    courses: int = 24
    speed_fractions: tuple[float, ...] = (0.0, 0.5, 1.0)
    horizon_s: float = 60.0
    step_s: float = 1.0


def best_escape(
    start_world_m: FloatArray,
    velocity_world_mps: FloatArray,
    goal_world_m: FloatArray,
    polygons: Sequence[MovingPolygon],
    preferred_speed_mps: float,
    clear_m: float,
    search: EscapeSearch,
) -> Escape:
    """The escape of :func:`choose` among ``search``'s candidates from the present position and
    velocity, against ``polygons`` moving at their velocities (heading: the velocity's, or the
    goal's when the vessel is nearly at rest)."""
    x = np.asarray(start_world_m, dtype=np.float64)
    speed = float(np.hypot(*velocity_world_mps))
    to_goal = np.asarray(goal_world_m, dtype=np.float64) - x
    goal_course = math.atan2(to_goal[1], to_goal[0])
    heading = (
        math.atan2(velocity_world_mps[1], velocity_world_mps[0]) if speed > 0.05 else goal_course
    )
    fractions = np.asarray(search.speed_fractions, dtype=np.float64)
    grid = np.meshgrid(
        candidate_courses(search.courses, heading), fractions * search.limits.top_speed_mps
    )
    courses, speeds = grid[0].ravel(), grid[1].ravel()
    times = np.arange(0.0, search.horizon_s + 0.5 * search.step_s, search.step_s)
    tracks = escape_tracks(x, heading, speed, courses, speeds, search.limits, times)
    miss = polygon_miss(tracks, times, polygons)
    return choose(courses, speeds, miss, heading, goal_course, preferred_speed_mps, clear_m)
