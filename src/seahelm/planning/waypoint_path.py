"""A smooth path through waypoints: polyline with rounded corners, interpolated by a B-spline.

This is the outer loop's path before the optimisation-based planner: legs joined by circular
arcs (radius at most ``corner_radius_m``, and small enough that the arc passes within
``max_corner_offset_m`` of the waypoint), resampled every ``spacing_m`` and interpolated by a
cubic B-spline parameterised by arc length divided by the cruise speed. gamma is therefore
time-like: |dx_d/dgamma| is close to the cruise speed everywhere (report eq. 10 with gamma' = 1
makes the target move at that speed).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import make_interp_spline

from seahelm.messages import BSplinePath

__all__ = ["waypoint_path"]


def _rounded_polyline(
    points: np.ndarray, corner_radius_m: float, max_corner_offset_m: float, spacing_m: float
) -> np.ndarray:
    """Dense points along the polyline, each interior corner replaced by a tangent arc."""
    out: list[np.ndarray] = [points[0]]
    start = points[0]
    for i in range(1, len(points) - 1):
        a, b, c = points[i - 1], points[i], points[i + 1]
        u1 = (b - a) / np.linalg.norm(b - a)
        u2 = (c - b) / np.linalg.norm(c - b)
        turn = math.acos(max(-1.0, min(1.0, float(u1 @ u2))))  # heading change at b
        if turn < 1e-6:
            continue
        half = (math.pi - turn) / 2.0  # half the interior angle
        # offset of the arc's midpoint from b is r (1/sin(half) - 1)
        r = min(corner_radius_m, max_corner_offset_m / (1.0 / math.sin(half) - 1.0))
        tangent_len = min(
            r / math.tan(half),
            0.45 * min(float(np.linalg.norm(b - a)), float(np.linalg.norm(c - b))),
        )
        r = tangent_len * math.tan(half)
        p1, p2 = b - u1 * tangent_len, b + u2 * tangent_len
        out.extend(_segment(start, p1, spacing_m)[1:])
        normal = np.array([-u1[1], u1[0]]) * (1.0 if u1[0] * u2[1] - u1[1] * u2[0] > 0 else -1.0)
        centre = p1 + normal * r
        n_arc = max(2, math.ceil(r * turn / spacing_m))
        angle0 = math.atan2(*(p1 - centre)[::-1])
        sign = 1.0 if u1[0] * u2[1] - u1[1] * u2[0] > 0 else -1.0
        for k in range(1, n_arc + 1):
            ang = angle0 + sign * turn * k / n_arc
            out.append(centre + r * np.array([math.cos(ang), math.sin(ang)]))
        start = p2
    out.extend(_segment(start, points[-1], spacing_m)[1:])
    return np.array(out)


def _segment(a: np.ndarray, b: np.ndarray, spacing_m: float) -> list[np.ndarray]:
    n = max(1, math.ceil(float(np.linalg.norm(b - a)) / spacing_m))
    return [a + (b - a) * k / n for k in range(n + 1)]


def waypoint_path(
    start_world_m: tuple[float, float],
    waypoints_world_m: list[tuple[float, float]],
    speed_mps: float,
    path_id: int,
    stamp_s: float,
    corner_radius_m: float = 20.0,
    max_corner_offset_m: float = 2.0,
    spacing_m: float = 5.0,
) -> BSplinePath:
    """The cubic B-spline path from ``start`` through every waypoint, gamma in seconds."""
    points = np.array([start_world_m, *waypoints_world_m], dtype=float)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(points, axis=0), axis=1) > 1e-6])
    points = points[keep]
    if len(points) < 2:  # already at the only waypoint: a path that stands still
        points = np.vstack([points[0], points[0] + 1e-3])
    dense = _rounded_polyline(points, corner_radius_m, max_corner_offset_m, spacing_m)
    steps = np.linalg.norm(np.diff(dense, axis=0), axis=1)
    dense = dense[np.concatenate([[True], steps > 1e-9])]
    gamma = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
    gamma = gamma / speed_mps
    degree = min(3, len(dense) - 1)
    spline = make_interp_spline(gamma, dense, k=degree)
    return BSplinePath(
        stamp_s=stamp_s,
        id=path_id,
        degree=degree,
        knots=tuple(float(t) for t in spline.t),
        control_points_world_m=tuple((float(x), float(y)) for x, y in spline.c),
    )
