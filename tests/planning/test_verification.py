from __future__ import annotations

import re

import numpy as np
import pytest

from seahelm.geometry import rectangle_corners
from seahelm.planning.verification import (
    MovingPolygon,
    Verification,
    point_polygon_distance,
    verify_samples,
)


def _random_convex(rng: np.random.Generator) -> np.ndarray:
    """Random convex polygon, counter-clockwise (points on a circle at sorted angles)."""
    k = int(rng.integers(3, 10))
    angles = np.sort(rng.uniform(0.0, 2.0 * np.pi, k))
    radius = rng.uniform(0.5, 5.0)
    scale = rng.uniform(0.3, 1.0, 2)  # an ellipse keeps it convex
    return rng.uniform(-3, 3, 2) + radius * np.column_stack(
        [scale[0] * np.cos(angles), scale[1] * np.sin(angles)]
    )


def _inside(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Even-odd ray casting to +x, independent of orientation and convexity."""
    x, y = points[:, 0:1], points[:, 1:2]
    a, b = polygon, np.roll(polygon, -1, axis=0)
    straddles = (a[None, :, 1] > y) != (b[None, :, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = a[None, :, 0] + (y - a[None, :, 1]) * (b[None, :, 0] - a[None, :, 0]) / (
            b[None, :, 1] - a[None, :, 1]
        )
    return np.asarray((straddles & (x < x_cross)).sum(axis=1) % 2 == 1)


def _brute_force(points: np.ndarray, polygon: np.ndarray, per_edge: int = 1000) -> np.ndarray:
    s = np.linspace(0.0, 1.0, per_edge, endpoint=False)[:, None]
    a, b = polygon, np.roll(polygon, -1, axis=0)
    boundary = np.vstack([p + s * (q - p) for p, q in zip(a, b, strict=True)])
    d = np.linalg.norm(points[:, None, :] - boundary[None], axis=2).min(axis=1)
    return np.asarray(np.where(_inside(points, polygon), -d, d))


def _straight(
    t: np.ndarray, start: np.ndarray, velocity: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    pos = start + t[:, None] * velocity
    return pos, np.tile(velocity, (len(t), 1)), np.zeros((len(t), 2))


def test_point_polygon_distance_matches_brute_force() -> None:
    rng = np.random.default_rng(7)
    for _ in range(25):
        poly = _random_convex(rng)
        pts = rng.uniform(-9.0, 9.0, (150, 2))
        expected = _brute_force(pts, poly)
        got = point_polygon_distance(pts, poly)
        assert got.shape == (150,)
        # boundary sampling overestimates the distance by at most half a sampling step
        step = np.linalg.norm(np.roll(poly, -1, axis=0) - poly, axis=1).max() / 1000
        np.testing.assert_allclose(got, expected, atol=step)
        assert np.array_equal(got < 0, _inside(pts, poly))
        np.testing.assert_allclose(point_polygon_distance(pts, poly[::-1]), got, atol=1e-12)


def test_point_polygon_distance_simple_cases() -> None:
    square = rectangle_corners(0.0, 0.0, 0.0, 2.0, 2.0)
    pts = np.array([[0.0, 0.0], [0.5, 0.0], [3.0, 0.0], [4.0, 5.0], [1.0, 0.3]])
    np.testing.assert_allclose(point_polygon_distance(pts, square), [-1.0, -0.5, 2.0, 5.0, 0.0])
    assert point_polygon_distance(np.array([0.0, 3.0]), square) == pytest.approx([2.0])
    segment = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 0.0]])  # zero area: no inside
    np.testing.assert_allclose(point_polygon_distance(pts[:3], segment), [0.0, 0.0, 1.0])


def test_static_polygon_safe_but_moving_polygon_hits() -> None:
    t = np.linspace(0.0, 20.0, 2001)
    pos, vel, acc = _straight(t, np.array([0.0, 0.0]), np.array([5.0, 0.0]))
    # a 4 x 4 box 20 m north of x = 50; the path passes x = 50 at t = 10 s
    box = rectangle_corners(50.0, 20.0, 0.0, 4.0, 4.0)
    static = verify_samples(t, pos, vel, acc, [MovingPolygon(box)], 5.0, 6.0, 1.0)
    assert static.ok and static.reason == ""
    assert static.min_clearance_m == pytest.approx(18.0)
    assert static.max_speed_mps == pytest.approx(5.0)
    assert static.max_accel_mps2 == 0.0

    moving = MovingPolygon(box, np.array([0.0, -2.0]))  # reaches y = 0 at t = 9 .. 11 s
    hit = verify_samples(t, pos, vel, acc, [MovingPolygon(box), moving], 5.0, 6.0, 1.0)
    assert not hit.ok
    assert hit.min_clearance_m < 0.0
    match = re.search(
        r"clearance (-?\d+\.\d+) m < 5\.00 m at t=(\d+\.\d+) s \(polygon 1\)", hit.reason
    )
    assert match is not None, hit.reason
    assert 9.0 <= float(match.group(2)) <= 11.0
    assert moving.at(10.0) == pytest.approx(box + np.array([0.0, -20.0]))


def test_clearance_tolerance() -> None:
    t = np.linspace(0.0, 10.0, 101)
    pos, vel, acc = _straight(t, np.array([0.0, 0.0]), np.array([1.0, 0.0]))
    box = rectangle_corners(5.0, 3.0, 0.0, 2.0, 2.0)  # 2 m north of the path
    poly = [MovingPolygon(box)]
    assert verify_samples(t, pos, vel, acc, poly, 2.0 + 1e-7, 2.0, 1.0).ok
    assert not verify_samples(t, pos, vel, acc, poly, 2.0 + 1e-5, 2.0, 1.0).ok
    assert verify_samples(t, pos, vel, acc, poly, 2.1, 2.0, 1.0, tolerance=0.2).ok


def test_speed_and_acceleration_limits() -> None:
    rng = np.random.default_rng(0)
    t = np.linspace(0.0, 10.0, 1001)
    pos = rng.normal(size=(1001, 2))
    vel = np.column_stack([np.full(1001, 3.0), np.zeros(1001)])
    acc = np.column_stack([np.zeros(1001), np.full(1001, 0.5)])
    # exactly at the limits passes
    at_limit = verify_samples(t, pos, vel, acc, [], 1.0, 3.0, 0.5)
    assert at_limit.ok and at_limit.min_clearance_m == np.inf

    fast = vel.copy()
    fast[400] = [3.0, 1.0]
    result = verify_samples(t, pos, fast, acc, [], 1.0, 3.0, 0.5)
    assert not result.ok
    assert result.max_speed_mps == pytest.approx(np.sqrt(10.0))
    assert "speed 3.16 m/s > 3.00 m/s at t=4.00 s" in result.reason

    jerky = acc.copy()
    jerky[700] = [0.0, -0.6]
    result = verify_samples(t, pos, vel, jerky, [], 1.0, 3.0, 0.5)
    assert not result.ok and result.max_accel_mps2 == pytest.approx(0.6)
    assert "acceleration 0.60 m/s^2 > 0.50 m/s^2 at t=7.00 s" in result.reason
    assert "speed" not in result.reason

    both = verify_samples(t, pos, fast, jerky, [], 1.0, 3.0, 0.5)
    assert "speed" in both.reason and "acceleration" in both.reason
    assert verify_samples(t, pos, fast, jerky, [], 1.0, np.inf, np.inf).ok


def test_non_finite_samples_are_rejected() -> None:
    t = np.linspace(0.0, 10.0, 101)
    pos, vel, acc = _straight(t, np.array([0.0, 0.0]), np.array([1.0, 0.0]))
    polys = [MovingPolygon(rectangle_corners(5.0, 30.0, 0.0, 2.0, 2.0))]
    assert verify_samples(t, pos, vel, acc, polys, 2.0, 2.0, 1.0).ok
    for which in range(4):
        arrays = [t.copy(), pos.copy(), vel.copy(), acc.copy()]
        arrays[which][37] = np.nan
        tt, pp, vv, aa = arrays
        result = verify_samples(tt, pp, vv, aa, polys, 2.0, 2.0, 1.0)
        assert not result.ok
        assert "non-finite" in result.reason and "index 37" in result.reason
        assert np.isfinite(result.min_clearance_m)  # taken over the finite samples
    inf_pos = pos.copy()
    inf_pos[3, 1] = np.inf
    assert not verify_samples(t, inf_pos, vel, acc, polys, 2.0, 2.0, 1.0).ok
    nan_polygon = [MovingPolygon(np.full((3, 2), np.nan))]
    result = verify_samples(t, pos, vel, acc, nan_polygon, 2.0, 2.0, 1.0)
    assert not result.ok and "non-finite polygon 0" in result.reason


def test_bad_input() -> None:
    t = np.linspace(0.0, 1.0, 5)
    ok = np.zeros((5, 2))
    empty = verify_samples(
        np.zeros(0), np.zeros((0, 2)), np.zeros((0, 2)), np.zeros((0, 2)), [], 1.0, 1.0, 1.0
    )
    assert isinstance(empty, Verification) and not empty.ok and empty.reason == "no samples"
    with pytest.raises(ValueError):
        verify_samples(t, np.zeros((4, 2)), ok, ok, [], 1.0, 1.0, 1.0)
    with pytest.raises(ValueError):
        verify_samples(t, ok, ok, ok, [], float("nan"), 1.0, 1.0)
    with pytest.raises(ValueError):
        MovingPolygon(np.zeros((3, 3)))
    with pytest.raises(ValueError):
        MovingPolygon(np.zeros((3, 2)), np.zeros(3))
