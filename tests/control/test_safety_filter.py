"""Tests of the CBF safety filter (report IV-C, eq. 13-15)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from seahelm.control.safety_filter import (
    SafetyEllipse,
    SafetyFilterParams,
    barrier,
    barrier_gradient,
    ellipse_for_obstacle,
    filter_command,
    hull_radius_about,
)
from seahelm.geometry import rectangle_corners, rot2
from seahelm.messages import Obstacle

EPS = np.array([1.0, 0.0])


def _delta(eps: np.ndarray) -> np.ndarray:
    return np.array([[1.0, -eps[1]], [0.0, eps[0]]])


def _random_obstacle(rng: np.random.Generator, spread: float = 20.0) -> Obstacle:
    return Obstacle(
        id=0,
        x_world_m=float(rng.uniform(-spread, spread)),
        y_world_m=float(rng.uniform(-spread, spread)),
        yaw_rad=float(rng.uniform(-math.pi, math.pi)),
        length_m=float(rng.uniform(0.5, 12.0)),
        width_m=float(rng.uniform(0.5, 12.0)),
    )


@pytest.mark.parametrize("seed", range(20))
def test_corners_lie_on_uninflated_ellipse(seed: int) -> None:
    rng = np.random.default_rng(seed)
    ob = _random_obstacle(rng)
    r = float(rng.uniform(0.2, 1.0))
    el = ellipse_for_obstacle(ob, r, 0.0)
    corners = rectangle_corners(ob.x_world_m, ob.y_world_m, ob.yaw_rad, ob.length_m, ob.width_m)
    for corner in corners:
        assert barrier(corner, el) == pytest.approx(0.0, abs=1e-9)
    assert el.semi_minor_m == pytest.approx(r * el.semi_major_m)
    # the major axis lies along the longer side of the rectangle
    side_yaw = ob.yaw_rad if ob.length_m >= ob.width_m else ob.yaw_rad + math.pi / 2
    assert abs(math.sin(el.yaw_rad - side_yaw)) < 1e-9
    eig = np.linalg.eigvalsh(el.H)
    assert eig == pytest.approx(sorted([el.semi_major_m**-2, el.semi_minor_m**-2]))


def test_width_greater_than_length_is_swapped() -> None:
    ob = Obstacle(0, 0.0, 0.0, 0.0, length_m=2.0, width_m=8.0)
    el = ellipse_for_obstacle(ob, 0.5, 0.0)
    # major axis along world y: a point on +y at the semi-major distance is on the boundary
    assert barrier(np.array([0.0, el.semi_major_m]), el) == pytest.approx(0.0, abs=1e-12)
    assert barrier(np.array([el.semi_minor_m, 0.0]), el) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("seed", range(10))
def test_inflated_ellipse_contains_offset_of_original(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    ob = _random_obstacle(rng)
    r = float(rng.uniform(0.2, 1.0))
    d = float(rng.uniform(0.1, 5.0))
    base = ellipse_for_obstacle(ob, r, 0.0)
    infl = ellipse_for_obstacle(ob, r, d)
    assert infl.semi_minor_m == pytest.approx(base.semi_minor_m + d)
    assert infl.semi_major_m >= base.semi_major_m + d - 1e-12
    assert infl.yaw_rad == pytest.approx(base.yaw_rad)
    t = np.linspace(0.0, 2 * math.pi, 2000, endpoint=False)
    R = rot2(base.yaw_rad)
    q = (
        np.column_stack([base.semi_major_m * np.cos(t), base.semi_minor_m * np.sin(t)]) @ R.T
        + base.center_world_m
    )
    assert max(abs(barrier(x, base)) for x in q[::50]) < 1e-9
    normals = np.array([barrier_gradient(x, base) for x in q])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    offset = q + d * normals  # the offset curve at distance d
    h_off = np.array([barrier(x, infl) for x in offset])
    assert h_off.max() <= 1e-9
    # random points within distance d of the boundary are inside as well
    ang = rng.uniform(0, 2 * math.pi, q.shape[0])
    rad = d * np.sqrt(rng.uniform(0, 1, q.shape[0]))
    pts = q + rad[:, None] * np.column_stack([np.cos(ang), np.sin(ang)])
    assert max(barrier(x, infl) for x in pts) <= 1e-9
    # tight: the naive (A + d, B + d) and a 1 % shorter major axis both let the offset curve out
    for major in (base.semi_major_m + d, 0.99 * infl.semi_major_m):
        H = R @ np.diag([major**-2, infl.semi_minor_m**-2]) @ R.T
        smaller = SafetyEllipse(base.center_world_m, H)
        assert max(barrier(x, smaller) for x in offset) > 0.0


@pytest.mark.parametrize("seed", range(10))
def test_hull_radius_keeps_hull_outside(seed: int) -> None:
    rng = np.random.default_rng(200 + seed)
    L, W = float(rng.uniform(2, 10)), float(rng.uniform(1, 4))
    eps = rng.uniform(-3, 3, 2)
    rho = hull_radius_about(eps, L, W)
    corners = rectangle_corners(0.0, 0.0, 0.0, L, W)
    assert rho == pytest.approx(max(np.linalg.norm(corners - eps, axis=1)))
    ob = _random_obstacle(rng, spread=0.0)
    base = ellipse_for_obstacle(ob, 0.5, 0.0)
    infl = ellipse_for_obstacle(ob, 0.5, rho)
    edge = np.linspace(0, 1, 30)[:, None]
    nxt = np.roll(corners, -1, 0)
    hull_pts = np.vstack([c0 + edge * (c1 - c0) for c0, c1 in zip(corners, nxt, strict=True)])
    n_checked = 0
    for _ in range(300):
        x_eps = rng.uniform(-30, 30, 2)
        if barrier(x_eps, infl) < 0.0:
            continue
        psi = float(rng.uniform(-math.pi, math.pi))
        p = x_eps - rot2(psi) @ eps  # hull centre
        world = hull_pts @ rot2(psi).T + p
        assert min(barrier(x, base) for x in world) > 0.0
        n_checked += 1
    assert n_checked > 50


def test_barrier_and_gradient_values() -> None:
    el = SafetyEllipse(np.array([1.0, 2.0]), np.diag([0.25, 1.0]))
    x = np.array([3.0, 3.0])
    assert barrier(x, el) == pytest.approx(0.25 * 4 + 1 - 1)
    assert barrier_gradient(x, el) == pytest.approx([1.0, 2.0])
    with pytest.raises(ValueError):
        SafetyEllipse(np.zeros(2), np.diag([1.0, -1.0]))


def test_bypass_returns_nominal_exactly_when_safe() -> None:
    el = ellipse_for_obstacle(Obstacle(0, 30.0, 30.0, 0.0, 5.0, 2.0), 0.5, 2.0)
    res = filter_command(1.2345, -0.123, np.array([0.0, 0.0]), 0.0, EPS, [el])
    assert res.status == "bypass"
    assert (res.surge_mps, res.yaw_rate_rps) == (1.2345, -0.123)
    assert not res.active and not res.clipped
    assert res.barrier_values == pytest.approx((barrier(np.zeros(2), el),))
    res = filter_command(5.0, -3.0, np.zeros(2), 0.0, EPS, [el])
    p = SafetyFilterParams()
    assert res.status == "bypass" and res.clipped and not res.active
    assert (res.surge_mps, res.yaw_rate_rps) == (p.surge_max_mps, -p.yaw_rate_max_rps)
    empty = filter_command(0.7, 0.1, np.zeros(2), 0.0, EPS, [])
    assert empty.status == "bypass" and empty.barrier_values == ()


def _rows(
    x: np.ndarray,
    psi: float,
    eps: np.ndarray,
    ellipses: list[SafetyEllipse],
    p: SafetyFilterParams,
) -> tuple[np.ndarray, np.ndarray]:
    """Independent construction of G u >= g for the brute force."""
    M = rot2(psi) @ _delta(eps)
    G = [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]
    g = [p.surge_min_mps, -p.surge_max_mps, -p.yaw_rate_max_rps, -p.yaw_rate_max_rps]
    for el in ellipses:
        grad = barrier_gradient(x, el)
        G.append(list(M.T @ grad))
        margin = p.disturbance_bound_mps * float(np.linalg.norm(grad))
        g.append(margin - p.alpha_per_s * barrier(x, el))
    return np.array(G), np.array(g)


def _brute_force(un: np.ndarray, G: np.ndarray, g: np.ndarray) -> np.ndarray | None:
    """Enumerate active sets of size <= 2 of the 2-D projection problem."""
    best, best_cost = None, math.inf
    cands = [un]
    for i in range(len(g)):
        a = G[i]
        cands.append(un + a * (g[i] - a @ un) / (a @ a))
    for i, j in itertools.combinations(range(len(g)), 2):
        K = G[[i, j]]
        if abs(np.linalg.det(K)) < 1e-12:
            continue
        cands.append(np.linalg.solve(K, g[[i, j]]))  # two active rows fix u in 2-D
    for u in cands:
        if np.all(G @ u >= g - 1e-9 * (1 + np.abs(g))):
            cost = float((u - un) @ (u - un))
            if cost < best_cost:
                best, best_cost = u, cost
    return best


def test_qp_matches_brute_force_active_sets() -> None:
    n_solver = n_relaxed = 0
    for seed in range(400):
        rng = np.random.default_rng(1000 + seed)
        n = int(rng.integers(1, 6))
        p = SafetyFilterParams(
            alpha_per_s=float(rng.uniform(0.1, 2.0)),
            disturbance_bound_mps=float(rng.choice([0.0, 0.0, rng.uniform(0.0, 1.0)])),
        )
        ellipses = [ellipse_for_obstacle(_random_obstacle(rng, 8.0), 0.5, 1.0) for _ in range(n)]
        for _ in range(200):  # near the boundary of one ellipse, outside all of them
            el0 = ellipses[int(rng.integers(n))]
            th = rng.uniform(0, 2 * math.pi)
            q = np.array([el0.semi_major_m * math.cos(th), el0.semi_minor_m * math.sin(th)])
            x = el0.center_world_m + math.sqrt(1 + rng.uniform(0, 1)) * rot2(el0.yaw_rad) @ q
            if all(barrier(x, el) >= 0.0 for el in ellipses):
                break
        else:
            continue
        psi = float(rng.uniform(-math.pi, math.pi))
        eps = np.array([rng.uniform(0.3, 3.0), rng.uniform(-1.0, 1.0)])
        un = np.array([rng.uniform(-1.0, 3.0), rng.uniform(-1.0, 1.0)])
        res = filter_command(un[0], un[1], x, psi, eps, ellipses, p)
        G, g = _rows(x, psi, eps, ellipses, p)
        best = _brute_force(un, G, g)
        if best is None:
            assert res.status == "relaxed", seed
            n_relaxed += 1
            continue
        assert res.status in ("bypass", "optimal"), seed
        assert [res.surge_mps, res.yaw_rate_rps] == pytest.approx(best, abs=1e-6), seed
        if res.status == "optimal":
            n_solver += 1
            assert res.active == (
                np.max(np.abs(best - np.clip(un, [-0.3, -0.6], [2.0, 0.6]))) > p.active_tolerance
            )
        if p.disturbance_bound_mps == 0.0:  # u = 0 is feasible: never relaxed
            assert res.status != "relaxed"
    assert n_solver > 80 and n_relaxed > 0  # the comparison really exercises the solver


def test_infeasible_gives_relaxed_bounded_command() -> None:
    p = SafetyFilterParams(alpha_per_s=5.0)
    el = ellipse_for_obstacle(Obstacle(0, 0.0, 0.0, 0.0, 10.0, 4.0), 0.5, 1.0)
    x = np.array([0.5, 0.2])  # deep inside: h ~ -1, the row asks for ~5 units of h rate
    res = filter_command(1.0, 0.0, x, 0.3, EPS, [el], p)
    assert res.status == "relaxed" and res.active
    assert p.surge_min_mps <= res.surge_mps <= p.surge_max_mps
    assert abs(res.yaw_rate_rps) <= p.yaw_rate_max_rps
    assert res.barrier_values[0] < 0.0
    # a huge robust margin is infeasible even outside the ellipse
    p2 = SafetyFilterParams(disturbance_bound_mps=50.0)
    res2 = filter_command(1.0, 0.0, np.array([-8.0, 0.0]), 0.0, EPS, [el], p2)
    assert res2.status == "relaxed"
    assert p2.surge_min_mps <= res2.surge_mps <= p2.surge_max_mps
    assert res2.surge_mps < 0.0  # backs away as far as the box allows


@pytest.mark.parametrize(
    "args",
    [
        (math.nan, 0.0, [0.0, 0.0], 0.0, [1.0, 0.0]),
        (1.0, math.nan, [0.0, 0.0], 0.0, [1.0, 0.0]),
        (1.0, 0.0, [math.nan, 0.0], 0.0, [1.0, 0.0]),
        (1.0, 0.0, [0.0, 0.0], math.nan, [1.0, 0.0]),
        (1.0, 0.0, [0.0, 0.0], math.inf, [1.0, 0.0]),
        (1.0, 0.0, [0.0, 0.0], 0.0, [math.nan, 0.0]),
        (1.0, 0.0, [1e200, 0.0], 0.0, [1.0, 0.0]),
    ],
)
def test_non_finite_input_stops(
    args: tuple[float, float, list[float], float, list[float]],
) -> None:
    el = ellipse_for_obstacle(Obstacle(0, 10.0, 0.0, 0.0, 4.0, 2.0), 0.5, 1.0)
    vn, wn, x, psi, eps = args
    res = filter_command(vn, wn, np.array(x), psi, np.array(eps), [el])
    assert res.status == "stop"
    assert (res.surge_mps, res.yaw_rate_rps) == (0.0, 0.0)
    assert len(res.barrier_values) == 1


def _closed_loop(
    p: SafetyFilterParams, drift_mps: float, steps: int = 1500, dt: float = 0.02
) -> tuple[np.ndarray, np.ndarray, set[str]]:
    """Single integrator x_eps' = R_B Delta u (+ drift), unicycle yaw, explicit Euler."""
    el = ellipse_for_obstacle(Obstacle(0, 20.0, 0.3, 0.2, 6.0, 2.5), 0.5, 1.5)
    x_eps, psi = np.array([0.0, 0.0]), 0.0
    hs, statuses = [barrier(x_eps, el)], set()
    for _ in range(steps):
        res = filter_command(1.5, 0.0, x_eps, psi, EPS, [el], p)
        statuses.add(res.status)
        u = np.array([res.surge_mps, res.yaw_rate_rps])
        vel = rot2(psi) @ _delta(EPS) @ u
        if drift_mps > 0.0:  # worst-case current of that speed, straight into the obstacle
            grad = barrier_gradient(x_eps, el)
            vel = vel - drift_mps * grad / np.linalg.norm(grad)
        x_eps = x_eps + dt * vel
        psi += dt * u[1]
        hs.append(barrier(x_eps, el))
    return np.array(hs), x_eps, statuses


def test_closed_loop_keeps_barrier_nonnegative() -> None:
    hs, x_end, statuses = _closed_loop(SafetyFilterParams(alpha_per_s=1.0), drift_mps=0.0)
    assert hs.min() >= 0.0
    assert hs.min() < 0.1  # the nominal really drove at the obstacle
    assert "optimal" in statuses and "stop" not in statuses
    assert x_end[0] > 20.0  # and it got past


def test_closed_loop_robust_margin_rejects_bounded_drift() -> None:
    p = SafetyFilterParams(alpha_per_s=1.0, disturbance_bound_mps=0.2)
    hs, _, _ = _closed_loop(p, drift_mps=0.2)
    assert hs.min() >= 0.0
    # without the margin the same drift pushes x_eps inside
    hs0, _, _ = _closed_loop(SafetyFilterParams(alpha_per_s=1.0), drift_mps=0.2)
    assert hs0.min() < 0.0
