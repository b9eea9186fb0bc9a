"""The tracks of /viz/tracks as polylines of few vertices (seahelm.logs.track_view)."""

from __future__ import annotations

import math

import numpy as np

from seahelm.logs.track_view import TOLERANCE_M, TrackLine


def _off_polyline(points: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Each point's distance to the polyline ``line`` (k, 2)."""
    a, b = line[:-1], line[1:]
    ab = b - a
    ap = points[:, None, :] - a[None, :, :]
    t = np.clip(np.einsum("mnk,nk->mn", ap, ab) / np.einsum("nk,nk->n", ab, ab), 0.0, 1.0)
    nearest = a[None] + t[..., None] * ab[None]
    return np.asarray(np.linalg.norm(points[:, None, :] - nearest, axis=2).min(axis=1))


def _line_of(points: np.ndarray) -> np.ndarray:
    line = TrackLine(TOLERANCE_M)
    for x, y in points:
        line.append(float(x), float(y))
    return np.array(line.points())


def test_a_circle_is_drawn_within_the_tolerance_with_few_vertices() -> None:
    radius_m = 30.0
    theta = np.arange(0.0, 2.0 * math.pi, 1.0 / radius_m)  # a point a metre
    circle = radius_m * np.column_stack([np.cos(theta), np.sin(theta)])
    line = _line_of(circle)
    assert np.allclose(line[0], circle[0]) and np.allclose(line[-1], circle[-1])
    assert _off_polyline(circle, line).max() <= TOLERANCE_M + 1e-9
    # a chord that passes within the tolerance of its arc spans 2 sqrt(2 R tol) at most
    chord_m = 2.0 * math.sqrt(2.0 * radius_m * TOLERANCE_M)
    assert len(line) <= 2 * (2.0 * math.pi * radius_m / chord_m) + 2
    assert len(line) < len(circle) / 3


def test_a_straight_course_is_two_points_a_still_boat_one_a_corner_is_kept() -> None:
    straight = np.column_stack([np.linspace(0.0, 300.0, 301), np.full(301, 5.0)])
    assert _line_of(straight).tolist() == [[0.0, 5.0], [300.0, 5.0]]
    assert _line_of(np.tile([[3.0, 4.0]], (50, 1))).tolist() == [[3.0, 4.0]]
    corner = np.vstack([straight[:101], np.column_stack([np.full(50, 100.0), np.arange(6, 56)])])
    line = _line_of(corner)
    assert line.tolist() == [[0.0, 5.0], [100.0, 5.0], [100.0, 55.0]]
