from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

from seahelm.geometry import polygon_signed_distance, rectangle_corners
from seahelm.planning.visibility import (
    GROWTH_MARGIN,
    grow_polygon,
    resample_polyline,
    visibility_path,
)


def _point_distance(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Brute force: distance from points (m, 2) to a CCW polygon (zero inside), or to a
    degenerate one (a segment or a point)."""
    a = polygon
    b = np.roll(polygon, -1, axis=0)
    ab = b - a
    ap = points[:, None, :] - a[None]
    ab2 = np.maximum(np.einsum("kx,kx->k", ab, ab), 1e-300)
    t = np.clip(np.einsum("mkx,kx->mk", ap, ab) / ab2, 0.0, 1.0)
    d = np.linalg.norm(ap - t[..., None] * ab, axis=2).min(axis=1)
    cross = ab[None, :, 0] * ap[:, :, 1] - ab[None, :, 1] * ap[:, :, 0]
    area = np.sum(a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1])
    inside = (cross >= 0.0).all(axis=1) & (area > 0.0)
    return np.where(inside, 0.0, d)


def _sample(path: np.ndarray, per_segment: int = 200) -> np.ndarray:
    s = np.linspace(0.0, 1.0, per_segment)[:, None]
    return np.vstack([a + s * (b - a) for a, b in itertools.pairwise(path)])


def _length(path: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


def _assert_clearance(path: np.ndarray, polygons: list[np.ndarray], clearance: float) -> None:
    pts = _sample(path)
    for poly in polygons:
        assert _point_distance(pts, poly).min() >= clearance
        for a, b in itertools.pairwise(path):
            if np.linalg.norm(b - a) > 0:
                assert polygon_signed_distance(np.vstack([a, b]), poly) >= clearance - 1e-9


def _random_convex(rng: np.random.Generator, centre: np.ndarray, radius: float) -> np.ndarray:
    """Convex, counter-clockwise: points at sorted angles on a rotated ellipse."""
    k = int(rng.integers(3, 9))
    angles = np.sort(rng.uniform(0.0, 2.0 * np.pi, k))
    axes = radius * np.array([1.0, rng.uniform(0.3, 1.0)])
    turn = rng.uniform(0.0, np.pi)
    c, s = np.cos(turn), np.sin(turn)
    ellipse = np.column_stack([axes[0] * np.cos(angles), axes[1] * np.sin(angles)])
    return np.asarray(centre + ellipse @ np.array([[c, s], [-s, c]]))


def _reference_length(
    start: np.ndarray, goal: np.ndarray, polygons: list[np.ndarray], clearance: float
) -> float:
    """Shortest path length in the full visibility graph (no pruning), inf when none.

    Every pair of nodes is tested against every grown polygon; segments from an endpoint
    inside a grown polygon see it shrunk until the endpoint lies on its boundary.
    """
    growth = clearance * (1.0 + GROWTH_MARGIN)
    nodes = np.vstack([start, goal, *(grow_polygon(p, clearance) for p in polygons)])
    eps = 1e-9 * (np.abs(nodes).max() + 1.0)
    hulls = [grow_polygon(p, 0.0) for p in polygons]  # the convex hulls, as the module uses
    n = len(nodes)
    weights = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1, n):
            p0, d = nodes[i], nodes[j] - nodes[i]
            free = True
            for poly in hulls:
                e = np.roll(poly, -1, axis=0) - poly
                normal = np.column_stack([e[:, 1], -e[:, 0]]) / np.linalg.norm(e, axis=1)[:, None]
                c = np.einsum("kx,kx->k", normal, poly)
                g = growth
                if i == 0:
                    g = min(g, float((normal @ start - c).max()))
                if i == 1 or j == 1:
                    g = min(g, float((normal @ goal - c).max()))
                a, b = normal @ d, c + g - eps - normal @ p0
                lo, hi = 0.0, 1.0
                if np.any((a == 0.0) & (b <= 0.0)):
                    continue
                if np.any(a > 0):
                    hi = min(hi, float((b[a > 0] / a[a > 0]).min()))
                if np.any(a < 0):
                    lo = max(lo, float((b[a < 0] / a[a < 0]).max()))
                if lo < hi:
                    free = False
                    break
            if free:
                weights[i, j] = max(float(np.linalg.norm(d)), 1e-300)
    return float(dijkstra(weights, directed=False, indices=0)[1])


def test_no_obstacles_is_straight() -> None:
    start, goal = np.array([1.0, 2.0]), np.array([30.0, -4.0])
    path = visibility_path(start, goal, [], 3.0)
    np.testing.assert_array_equal(path, np.vstack([start, goal]))


def test_obstacle_off_the_line_is_ignored() -> None:
    poly = rectangle_corners(50.0, 20.0, 0.3, 10.0, 6.0)
    path = visibility_path(np.zeros(2), np.array([100.0, 0.0]), [poly], 3.0)
    np.testing.assert_array_equal(path, [[0.0, 0.0], [100.0, 0.0]])


def test_one_obstacle_goes_round_the_shorter_side() -> None:
    clearance = 2.0
    # a 10 x 10 square centred 2 m north of the straight line: south is shorter
    poly = rectangle_corners(50.0, 2.0, 0.0, 10.0, 10.0)
    start, goal = np.array([0.0, 0.0]), np.array([100.0, 0.0])
    path = visibility_path(start, goal, [poly], clearance)
    assert path[0] == pytest.approx(start, abs=0) and path[-1] == pytest.approx(goal, abs=0)
    _assert_clearance(path, [poly], clearance)
    assert np.all(path[1:-1, 1] < 0.0)

    g = clearance * (1.0 + GROWTH_MARGIN)
    south = np.array([start, [45.0 - g, -3.0 - g], [55.0 + g, -3.0 - g], goal])
    north = np.array([start, [45.0 - g, 7.0 + g], [55.0 + g, 7.0 + g], goal])
    _assert_clearance(north, [poly], clearance)  # the other side is a valid alternative
    assert _length(path) == pytest.approx(_length(south), rel=1e-12)
    assert _length(path) < _length(north)


def test_rotated_obstacle_and_clockwise_input() -> None:
    poly = rectangle_corners(40.0, -1.0, 0.7, 12.0, 5.0)
    start, goal = np.array([0.0, 0.0]), np.array([80.0, 0.0])
    ccw = visibility_path(start, goal, [poly], 1.5)
    cw = visibility_path(start, goal, [poly[::-1]], 1.5)
    np.testing.assert_allclose(ccw, cw)
    _assert_clearance(ccw, [poly], 1.5)
    assert len(ccw) > 2


def test_overlapping_obstacles() -> None:
    clearance = 1.0
    # a wall across the line made of two overlapping rectangles, and one overlapping square
    polys = [
        rectangle_corners(50.0, 8.0, np.pi / 2, 20.0, 4.0),
        rectangle_corners(50.0, -6.0, np.pi / 2, 20.0, 4.0),
        rectangle_corners(52.0, -18.0, 0.4, 8.0, 8.0),
    ]
    start, goal = np.array([0.0, 0.0]), np.array([100.0, 0.0])
    path = visibility_path(start, goal, polys, clearance)
    _assert_clearance(path, polys, clearance)
    # the wall spans y in [-16, 18], the square reaches below -23: going north is shorter
    assert path[1:-1, 1].max() > 18.0
    assert _length(path) > 100.0


def test_start_inside_grown_polygon_leaves_without_going_deeper() -> None:
    clearance = 3.0
    poly = rectangle_corners(20.0, 0.0, 0.0, 10.0, 10.0)
    start = np.array([20.0, 6.0])  # 1 m north of the obstacle, inside the grown polygon
    goal = np.array([20.0, -40.0])
    path = visibility_path(start, goal, [poly], clearance)
    assert path[0] == pytest.approx(start, abs=0) and path[-1] == pytest.approx(goal, abs=0)
    pts = _sample(path)
    assert _point_distance(pts, poly).min() >= 1.0 - 1e-9
    # after the first vertex the path keeps the full clearance
    _assert_clearance(path[1:], [poly], clearance)


def test_goal_inside_grown_polygon_and_start_inside_obstacle() -> None:
    poly = rectangle_corners(0.0, 0.0, 0.0, 10.0, 10.0)
    goal = np.array([6.0, 0.5])  # 1 m east of the obstacle
    path = visibility_path(np.array([-30.0, 0.0]), goal, [poly], 2.0)
    assert path[-1] == pytest.approx(goal, abs=0)
    assert _point_distance(_sample(path), poly).min() >= 1.0 - 1e-9
    start = np.array([1.0, 4.0])  # inside the obstacle: a path out, no exception
    path = visibility_path(start, np.array([0.0, 30.0]), [poly], 2.0)
    assert path[0] == pytest.approx(start, abs=0)
    assert np.isfinite(path).all()


def test_no_path_returns_the_straight_segment() -> None:
    # the goal is enclosed by a closed ring of overlapping walls
    walls = [
        rectangle_corners(0.0, 10.0, 0.0, 24.0, 4.0),
        rectangle_corners(0.0, -10.0, 0.0, 24.0, 4.0),
        rectangle_corners(10.0, 0.0, np.pi / 2, 24.0, 4.0),
        rectangle_corners(-10.0, 0.0, np.pi / 2, 24.0, 4.0),
    ]
    start, goal = np.array([-50.0, 3.0]), np.array([0.0, 0.0])
    path = visibility_path(start, goal, walls, 1.0)
    np.testing.assert_array_equal(path, np.vstack([start, goal]))


def test_degenerate_and_invalid_input_never_raises() -> None:
    start, goal = np.array([0.0, 0.0]), np.array([10.0, 0.0])
    segment = np.array([[5.0, -1.0], [5.0, 1.0]])
    point = np.array([[5.0, 0.0], [5.0, 0.0], [5.0, 0.0]])
    for poly in (segment, point):
        path = visibility_path(start, goal, [poly], 0.5)
        assert len(path) > 2
        assert _point_distance(_sample(path), poly).min() >= 0.5
    # a non-convex or clockwise polygon is replaced by its convex hull
    star = np.array([[4.0, -1.5], [5.0, 0.3], [6.0, -1.5], [6.0, 2.5], [5.0, 0.7], [4.0, 2.5]])
    hull_path = visibility_path(start, goal, [star[::-1]], 0.5)
    box = rectangle_corners(5.0, 0.5, 0.0, 2.0, 4.0)
    assert hull_path[1:-1, 1].max() < -1.5
    np.testing.assert_allclose(hull_path, visibility_path(start, goal, [box], 0.5))
    # a zero-area obstacle with zero clearance does not block
    np.testing.assert_array_equal(visibility_path(start, goal, [segment], 0.0), [start, goal])
    nan_poly = np.full((4, 2), np.nan)
    np.testing.assert_array_equal(visibility_path(start, goal, [nan_poly], 1.0), [start, goal])
    bad = visibility_path(np.array([np.nan, 0.0]), goal, [segment], 1.0)
    assert bad.shape == (2, 2)
    inf = visibility_path(start, goal, [segment], float("inf"))
    np.testing.assert_array_equal(inf, [start, goal])
    same = visibility_path(start, start, [segment], 1.0)
    np.testing.assert_array_equal(same, [start, start])
    nan_clearance = visibility_path(start, goal, [segment], float("nan"))
    assert nan_clearance.shape == (2, 2)
    with pytest.raises(ValueError):
        visibility_path(np.zeros(3), goal, [], 1.0)


def test_clearance_zero_touches_the_corners() -> None:
    poly = rectangle_corners(5.0, 1.0, 0.0, 2.0, 4.0)
    path = visibility_path(np.zeros(2), np.array([10.0, 0.0]), [poly], 0.0)
    np.testing.assert_allclose(path[1:-1], [[4.0, -1.0], [6.0, -1.0]])


def test_grown_polygon_contains_the_minkowski_sum() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        poly = _random_convex(rng, rng.uniform(-10, 10, 2), rng.uniform(1.0, 5.0))
        r = rng.uniform(0.1, 3.0)
        grown = grow_polygon(poly, r)
        # points within r of the polygon lie strictly inside the grown polygon
        angles = rng.uniform(0, 2 * np.pi, 500)
        probes = poly[rng.integers(0, len(poly), 500)] + r * np.column_stack(
            [np.cos(angles), np.sin(angles)]
        )
        # and the points r out from each edge's midpoint
        mid = 0.5 * (poly + np.roll(poly, -1, axis=0))
        e = np.roll(poly, -1, axis=0) - poly
        normal = np.column_stack([e[:, 1], -e[:, 0]]) / np.linalg.norm(e, axis=1)[:, None]
        probes = np.vstack([probes, mid + r * normal])
        edges = np.roll(grown, -1, axis=0) - grown
        rel = probes[:, None, :] - grown[None]
        cross = edges[None, :, 0] * rel[:, :, 1] - edges[None, :, 1] * rel[:, :, 0]
        assert (cross > 0.0).all()


def test_random_cases() -> None:
    rng = np.random.default_rng(42)
    checked = 0
    for _ in range(60):
        clearance = rng.uniform(0.5, 3.0)
        polys = [
            _random_convex(rng, rng.uniform(10.0, 90.0, 2), rng.uniform(3.0, 12.0))
            for _ in range(int(rng.integers(1, 7)))
        ]
        start, goal = rng.uniform(0.0, 100.0, 2), rng.uniform(0.0, 100.0, 2)
        ends = np.vstack([start, goal])
        if min(_point_distance(ends, p).min() for p in polys) < clearance * 1.1:
            continue  # endpoints near an obstacle are tested separately
        path = visibility_path(start, goal, polys, clearance)
        assert path[0] == pytest.approx(start, abs=0) and path[-1] == pytest.approx(goal, abs=0)
        assert _length(path) >= np.linalg.norm(goal - start) - 1e-12
        assert (np.linalg.norm(np.diff(path, axis=0), axis=1) > 0).all()
        if len(path) == 2 and any(
            _point_distance(_sample(path), p).min() < clearance for p in polys
        ):
            continue  # no path: the straight fallback (e.g. goal enclosed)
        _assert_clearance(path, polys, clearance)
        checked += 1
    assert checked >= 20


def test_matches_the_unpruned_visibility_graph() -> None:
    """The pruned search (tangent edges, hidden vertices, bounding boxes) loses no path."""
    rng = np.random.default_rng(11)
    for trial in range(40):
        polys = [
            _random_convex(rng, rng.uniform(0.0, 60.0, 2), rng.uniform(3.0, 15.0))
            for _ in range(int(rng.integers(1, 6)))
        ]
        start, goal = rng.uniform(0.0, 60.0, 2), rng.uniform(0.0, 60.0, 2)
        if trial % 3 == 0:
            start = polys[0].mean(axis=0) + rng.normal(size=2)  # inside an obstacle
        if trial % 4 == 0:
            goal = polys[-1].mean(axis=0) + rng.normal(size=2) * 4.0
        clearance = rng.uniform(0.0, 3.0)
        path = visibility_path(start, goal, polys, clearance)
        expected = _reference_length(start, goal, polys, clearance)
        if np.isfinite(expected):
            assert _length(path) == pytest.approx(expected, rel=1e-9)
        else:
            np.testing.assert_array_equal(path, [start, goal])


def test_resample_polyline() -> None:
    line = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 0.0], [3.0, 4.0]])
    out = resample_polyline(line, 8)
    assert out.shape == (8, 2)
    np.testing.assert_array_equal(out[0], line[0])
    np.testing.assert_array_equal(out[-1], line[-1])
    # equal arc length steps of 1 m: the corner (3, 0) is at arc length 3
    np.testing.assert_allclose(out[3], [3.0, 0.0])
    np.testing.assert_allclose(out[5], [3.0, 2.0])
    steps = np.linalg.norm(np.diff(out, axis=0), axis=1)
    np.testing.assert_allclose(steps, 1.0)
    np.testing.assert_array_equal(resample_polyline(line, 2), line[[0, -1]])
    np.testing.assert_array_equal(resample_polyline(line[:1], 3), np.repeat(line[:1], 3, axis=0))
    rng = np.random.default_rng(1)
    poly = np.cumsum(rng.normal(size=(10, 2)), axis=0)
    out = resample_polyline(poly, 101)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(poly, axis=0), axis=1))])
    assert np.linalg.norm(np.diff(out, axis=0), axis=1).max() <= arc[-1] / 100 + 1e-12
    for bad_count in (0, 1):
        with pytest.raises(ValueError):
            resample_polyline(line, bad_count)
    with pytest.raises(ValueError):
        resample_polyline(np.array([[0.0, np.nan], [1.0, 1.0]]), 3)
