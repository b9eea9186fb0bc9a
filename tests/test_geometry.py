from __future__ import annotations

import numpy as np
import pytest

from seahelm.geometry import (
    convex_hull,
    polygon_signed_distance,
    rectangle_corners,
    wrap_angle,
)


def test_rectangle_corners_orientation() -> None:
    c = rectangle_corners(10.0, 5.0, np.pi / 2, 4.0, 2.0)
    # the length lies along the yaw direction (north here)
    assert np.ptp(c[:, 1]) == pytest.approx(4.0)
    assert np.ptp(c[:, 0]) == pytest.approx(2.0)
    assert c.mean(axis=0) == pytest.approx([10.0, 5.0])


def test_signed_distance_separated_touching_overlapping() -> None:
    a = rectangle_corners(0, 0, 0, 4, 2)
    assert polygon_signed_distance(a, rectangle_corners(7, 0, 0, 4, 2)) == pytest.approx(3.0)
    assert polygon_signed_distance(a, rectangle_corners(4, 0, 0, 4, 2)) == pytest.approx(0.0)
    assert polygon_signed_distance(a, rectangle_corners(3, 0, 0, 4, 2)) == pytest.approx(-1.0)
    # corner to corner along the diagonal
    d = polygon_signed_distance(a, rectangle_corners(7, 5, 0, 4, 2))
    assert d == pytest.approx(np.hypot(3.0, 3.0))


def test_signed_distance_matches_sampling() -> None:
    rng = np.random.default_rng(0)
    for _ in range(50):
        a = rectangle_corners(*rng.uniform(-5, 5, 2), rng.uniform(-3, 3), 4, 2)
        b = rectangle_corners(*rng.uniform(-15, 15, 2), rng.uniform(-3, 3), 6, 3)
        d = polygon_signed_distance(a, b)
        if d <= 0:
            continue
        t = np.linspace(0, 1, 200)[:, None]
        pa = np.vstack([a[i] + t * (a[(i + 1) % 4] - a[i]) for i in range(4)])
        pb = np.vstack([b[i] + t * (b[(i + 1) % 4] - b[i]) for i in range(4)])
        sampled = np.min(np.linalg.norm(pa[:, None] - pb[None], axis=2))
        assert d <= sampled + 1e-9
        assert d == pytest.approx(sampled, abs=0.05)


def test_wrap_angle() -> None:
    assert wrap_angle(3 * np.pi) == pytest.approx(-np.pi)
    assert wrap_angle(-0.5) == pytest.approx(-0.5)


def test_polygon_iou() -> None:
    from seahelm.geometry import polygon_iou

    a = rectangle_corners(0, 0, 0, 4, 2)
    assert polygon_iou(a, a) == pytest.approx(1.0)
    assert polygon_iou(a, rectangle_corners(2, 0, 0, 4, 2)) == pytest.approx(4.0 / 12.0)
    assert polygon_iou(a, rectangle_corners(10, 0, 0, 4, 2)) == 0.0


def test_convex_hull_counter_clockwise_and_degenerate_inputs() -> None:
    rng = np.random.default_rng(3)
    inside = rng.uniform(-0.9, 0.9, size=(40, 2))
    square = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
    hull = convex_hull(np.vstack([inside, square, [[0.0, 1.0]]]))  # (0, 1) lies on an edge
    assert sorted(map(tuple, hull)) == sorted(map(tuple, square))
    x, y = hull[:, 0], hull[:, 1]
    assert np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) / 2.0 == pytest.approx(4.0)  # ccw
    line = np.array([[0.0, 0.0], [2.0, 1.0], [1.0, 0.5], [-2.0, -1.0]])
    assert sorted(map(tuple, convex_hull(line))) == [(-2.0, -1.0), (2.0, 1.0)]
    assert convex_hull(np.array([[3.0, 4.0], [3.0, 4.0]])).tolist() == [[3.0, 4.0]]
    assert convex_hull(np.zeros((0, 2))).shape == (0, 2)
