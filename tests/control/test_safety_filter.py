"""Tests of the CBF safety filter (report IV-C, eq. 13-15)."""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import replace

import numpy as np
import pytest

from seahelm.control.safety_filter import (
    SafetyFilterParams,
    barrier,
    barrier_gradient,
    filter_command,
)
from seahelm.geometry import rectangle_corners, rot2
from seahelm.messages import Obstacle
from seahelm.parameters import safety_filter_params
from seahelm.planning.keep_out import SafetyEllipse, ellipse_for_obstacle, hull_radius_about
from seahelm.schema.control import Safety

EPS = np.array([1.0, 0.0])
#: the scenario's filter without its robust margin: the QP of eq. 15 as the report states it
BARE_FILTER = replace(safety_filter_params(Safety()), disturbance_bound_mps=0.0)


def _delta(eps: np.ndarray) -> np.ndarray:
    return np.array([[1.0, -eps[1]], [0.0, eps[0]]])


def _random_obstacle(
    rng: np.random.Generator, spread: float = 20.0, speed_max: float = 0.0
) -> Obstacle:
    ob = Obstacle(
        id=0,
        x_world_m=float(rng.uniform(-spread, spread)),
        y_world_m=float(rng.uniform(-spread, spread)),
        yaw_rad=float(rng.uniform(-math.pi, math.pi)),
        length_m=float(rng.uniform(0.5, 12.0)),
        width_m=float(rng.uniform(0.5, 12.0)),
    )
    if speed_max > 0.0:  # drawn only then, so that static callers see the same stream
        vx, vy = rng.uniform(-speed_max, speed_max, 2)
        ob = dataclasses.replace(ob, vx_world_mps=float(vx), vy_world_mps=float(vy))
    return ob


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


def test_ellipse_velocity_field() -> None:
    el = SafetyEllipse(np.array([1.0, 2.0]), np.diag([0.25, 1.0]))
    assert el.velocity_world_mps == pytest.approx([0.0, 0.0])  # static by default
    v_in = np.array([1, -2])  # an int array is converted, and copied
    moving = SafetyEllipse(np.array([1.0, 2.0]), np.diag([0.25, 1.0]), velocity_world_mps=v_in)
    v_in[0] = 7
    assert moving.velocity_world_mps.dtype == np.float64
    assert moving.velocity_world_mps == pytest.approx([1.0, -2.0])
    with pytest.raises(ValueError):  # read-only, like the centre and H
        moving.velocity_world_mps[0] = 5.0
    with pytest.raises(ValueError):
        SafetyEllipse(np.zeros(2), np.eye(2), velocity_world_mps=np.array([math.nan, 0.0]))
    ob = Obstacle(0, 3.0, 4.0, 0.3, 6.0, 2.0, vx_world_mps=1.5, vy_world_mps=-0.5)
    from_ob = ellipse_for_obstacle(ob, 0.5, 1.0)
    assert from_ob.velocity_world_mps == pytest.approx([1.5, -0.5])
    assert from_ob.center_world_m == pytest.approx([3.0, 4.0])
    still = ellipse_for_obstacle(
        dataclasses.replace(ob, vx_world_mps=0.0, vy_world_mps=0.0), 0.5, 1.0
    )
    np.testing.assert_allclose(from_ob.H, still.H)  # the shape does not depend on the velocity


def test_bypass_check_uses_obstacle_velocity() -> None:
    x, psi = np.zeros(2), 0.0

    def at(vx: float, vy: float) -> SafetyEllipse:  # 15 m dead ahead, moving at (vx, vy)
        return ellipse_for_obstacle(Obstacle(0, 15.0, 0.0, 0.0, 5.0, 2.0, vx, vy), 0.5, 2.0)

    p = BARE_FILTER
    static = filter_command(1.0, 0.0, x, psi, EPS, [at(0.0, 0.0)], p)
    assert static.status == "bypass" and (static.surge_mps, static.yaw_rate_rps) == (1.0, 0.0)
    # moving away or across (grad h^T v <= 0): still the nominal, untouched
    for v in ((2.0, 0.0), (0.0, 1.5)):
        res = filter_command(1.0, 0.0, x, psi, EPS, [at(*v)], p)
        assert res.status == "bypass" and (res.surge_mps, res.yaw_rate_rps) == (1.0, 0.0)
    # the same obstacle coming at us at 2 m/s: the static-safe nominal is now unsafe
    el = at(-2.0, 0.0)
    res = filter_command(1.0, 0.0, x, psi, EPS, [el], p)
    assert res.status == "optimal" and res.active and not res.clipped
    assert res.barrier_values == static.barrier_values  # h itself does not see the velocity
    grad, h = barrier_gradient(x, el), barrier(x, el)
    assert float(grad @ (np.array([1.0, 0.0]) - el.velocity_world_mps)) + p.alpha_per_s * h < 0.0
    x_dot = rot2(psi) @ _delta(EPS) @ np.array([res.surge_mps, res.yaw_rate_rps])
    assert float(grad @ (x_dot - el.velocity_world_mps)) + p.alpha_per_s * h >= -1e-9
    assert res.surge_mps < 1.0  # it backs off


def test_moving_obstacle_can_make_stopping_infeasible() -> None:
    # h > 0, but the boat closes at 3 m/s and the box allows only 0.3 m/s astern: even u = 0
    # violates the row, so QP 15 is infeasible and the least-violation fallback answers.
    p = BARE_FILTER
    el = ellipse_for_obstacle(Obstacle(0, 12.0, 0.0, 0.0, 5.0, 2.0, -3.0, 0.0), 0.5, 2.0)
    res = filter_command(0.0, 0.0, np.zeros(2), 0.0, EPS, [el], p)
    assert res.barrier_values[0] > 0.0
    assert res.status == "relaxed" and res.active
    assert res.surge_mps == pytest.approx(p.surge_min_mps)  # backs away as fast as it may
    assert abs(res.yaw_rate_rps) <= p.yaw_rate_max_rps


def test_bypass_returns_nominal_exactly_when_safe() -> None:
    el = ellipse_for_obstacle(Obstacle(0, 30.0, 30.0, 0.0, 5.0, 2.0), 0.5, 2.0)
    res = filter_command(1.2345, -0.123, np.array([0.0, 0.0]), 0.0, EPS, [el], BARE_FILTER)
    assert res.status == "bypass"
    assert (res.surge_mps, res.yaw_rate_rps) == (1.2345, -0.123)
    assert not res.active and not res.clipped
    assert res.barrier_values == pytest.approx((barrier(np.zeros(2), el),))
    res = filter_command(5.0, -3.0, np.zeros(2), 0.0, EPS, [el], BARE_FILTER)
    p = BARE_FILTER
    assert res.status == "bypass" and res.clipped and not res.active
    assert (res.surge_mps, res.yaw_rate_rps) == (p.surge_max_mps, -p.yaw_rate_max_rps)
    empty = filter_command(0.7, 0.1, np.zeros(2), 0.0, EPS, [], BARE_FILTER)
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
        closing = float(grad @ el.velocity_world_mps)  # the obstacle's motion adds -closing to h'
        g.append(margin - p.alpha_per_s * barrier(x, el) + closing)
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


def _brute_force_sweep(seed0: int, speed_max: float) -> dict[str, int]:
    """filter_command against the brute force on random scenes; obstacle speeds up to speed_max."""
    n_solver = n_relaxed = n_moved = 0
    for seed in range(400):
        rng = np.random.default_rng(seed0 + seed)
        n = int(rng.integers(1, 6))
        p = replace(
            BARE_FILTER,
            alpha_per_s=float(rng.uniform(0.1, 2.0)),
            disturbance_bound_mps=float(rng.choice([0.0, 0.0, rng.uniform(0.0, 1.0)])),
        )
        ellipses = [
            ellipse_for_obstacle(_random_obstacle(rng, 8.0, speed_max), 0.5, 1.0) for _ in range(n)
        ]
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
        if speed_max > 0.0:  # the answer for the same obstacles held still
            still = [dataclasses.replace(el, velocity_world_mps=np.zeros(2)) for el in ellipses]
            best_still = _brute_force(un, *_rows(x, psi, eps, still, p))
            n_moved += (best is None) != (best_still is None) or (
                best is not None
                and best_still is not None
                and float(np.max(np.abs(best - best_still))) > 1e-3
            )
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
        if p.disturbance_bound_mps == 0.0 and speed_max == 0.0:  # u = 0 feasible: never relaxed
            assert res.status != "relaxed"
    return {"solver": n_solver, "relaxed": n_relaxed, "moved": n_moved}


def test_qp_matches_brute_force_active_sets() -> None:
    counts = _brute_force_sweep(1000, speed_max=0.0)
    assert counts["solver"] > 80 and counts["relaxed"] > 0  # really exercises the solver


def test_qp_matches_brute_force_with_moving_obstacles() -> None:
    counts = _brute_force_sweep(5000, speed_max=3.0)
    assert counts["solver"] > 80 and counts["relaxed"] > 0
    assert counts["moved"] > 50  # the velocities really change the answer


def test_infeasible_gives_relaxed_bounded_command() -> None:
    p = replace(BARE_FILTER, alpha_per_s=5.0)
    el = ellipse_for_obstacle(Obstacle(0, 0.0, 0.0, 0.0, 10.0, 4.0), 0.5, 1.0)
    x = np.array([0.5, 0.2])  # deep inside: h ~ -1, the row asks for ~5 units of h rate
    res = filter_command(1.0, 0.0, x, 0.3, EPS, [el], p)
    assert res.status == "relaxed" and res.active
    assert p.surge_min_mps <= res.surge_mps <= p.surge_max_mps
    assert abs(res.yaw_rate_rps) <= p.yaw_rate_max_rps
    assert res.barrier_values[0] < 0.0
    # a huge robust margin is infeasible even outside the ellipse
    p2 = replace(BARE_FILTER, disturbance_bound_mps=50.0)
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
    res = filter_command(vn, wn, np.array(x), psi, np.array(eps), [el], BARE_FILTER)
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
    hs, x_end, statuses = _closed_loop(replace(BARE_FILTER, alpha_per_s=1.0), drift_mps=0.0)
    assert hs.min() >= 0.0
    assert hs.min() < 0.1  # the nominal really drove at the obstacle
    assert "optimal" in statuses and "stop" not in statuses
    assert x_end[0] > 20.0  # and it got past


def test_closed_loop_robust_margin_rejects_bounded_drift() -> None:
    p = replace(BARE_FILTER, alpha_per_s=1.0, disturbance_bound_mps=0.2)
    hs, _, _ = _closed_loop(p, drift_mps=0.2)
    assert hs.min() >= 0.0
    # without the margin the same drift pushes x_eps inside
    hs0, _, _ = _closed_loop(replace(BARE_FILTER, alpha_per_s=1.0), drift_mps=0.2)
    assert hs0.min() < 0.0


def _crossing(
    p: SafetyFilterParams,
    t_cross_s: float,
    use_velocity: bool,
    speed_mps: float = 1.0,
    dt: float = 0.02,
    duration_s: float = 45.0,
) -> tuple[np.ndarray, set[str]]:
    """x_eps runs along +x at 1.5 m/s (nominal) and reaches x = 30 m at t = 20 s; a boat heads
    +y at ``speed_mps`` through (30, 0) at ``t_cross_s`` (20 s: a collision course). The filter
    sees the boat's true position each step and, unless ``use_velocity`` is False (a tracker that
    reports no velocity), its velocity; h is that of the true, moving ellipse."""
    x_eps, psi = np.array([0.0, 0.0]), 0.0
    hs: list[float] = []
    statuses: set[str] = set()
    for k in range(round(duration_s / dt) + 1):
        y_boat = speed_mps * (k * dt - t_cross_s)
        boat = Obstacle(0, 30.0, y_boat, 0.5 * math.pi, 6.0, 2.5, 0.0, speed_mps)
        hs.append(barrier(x_eps, ellipse_for_obstacle(boat, 0.5, 1.5)))
        seen = boat if use_velocity else dataclasses.replace(boat, vy_world_mps=0.0)
        res = filter_command(1.5, 0.0, x_eps, psi, EPS, [ellipse_for_obstacle(seen, 0.5, 1.5)], p)
        statuses.add(res.status)
        u = np.array([res.surge_mps, res.yaw_rate_rps])
        x_eps = x_eps + dt * (rot2(psi) @ _delta(EPS) @ u)
        psi += dt * u[1]
    return np.array(hs), statuses


@pytest.mark.parametrize("alpha", [0.5, 1.0])
def test_closed_loop_crossing_boat_needs_velocity_term(alpha: float) -> None:
    p = replace(BARE_FILTER, alpha_per_s=alpha)
    timings = (16.0, 18.0, 20.0, 22.0, 24.0, 26.0)
    worst_ignored = math.inf
    for t_cross in timings:
        hs, statuses = _crossing(p, t_cross, use_velocity=True)
        assert hs.min() >= 0.0, t_cross
        assert statuses <= {"bypass", "optimal"}, t_cross  # QP 15 stayed feasible
        if t_cross == 20.0:
            assert hs.min() < 0.2  # a real encounter: the filter held x_eps near the boundary
        hs0, _ = _crossing(p, t_cross, use_velocity=False)
        worst_ignored = min(worst_ignored, float(hs0.min()))
    assert worst_ignored < 0.0  # treating the boat as static lets it into the ellipse
