"""CBF safety filter on the velocity command (report IV-C, eq. 13-15).

Each obstacle i is an ellipse whose centre x_i(t) moves at a constant world velocity v_i (zero
for a static obstacle); its safe set is C_i(t) = {x_eps : h_i(x_eps, t) >= 0} (eq. 13) with
h_i = (x_eps - x_i(t))^T H_i (x_eps - x_i(t)) - 1 (eq. 14). The control point
x_eps = p + R_B(psi) eps of a unicycle moves as x_eps' = R_B(psi) Delta u with u = [v, omega],
Delta = [[1, -eps2], [0, eps1]] (eq. 8), so dh_i/dt = grad h_i^T (R_B Delta u - v_i): h_i is a
relative-degree-one barrier and the filter is the QP (eq. 15)

    min_u ||u - u_n||^2  s.t.  grad h_i^T (R_B Delta u - v_i) + alpha h_i >= margin_i,  u in box,

i.e. the obstacle's motion raises the lower bound of row i by grad h_i^T v_i (positive while the
obstacle closes on x_eps). margin_i = ||grad h_i|| * disturbance_bound (0 by default). With zero
margins, u = 0 satisfies the row of a static obstacle wherever h_i >= 0, so the QP is feasible;
with a moving obstacle u = 0 is no longer guaranteed feasible even when every h_i >= 0 (stopping
does not keep a crossing boat off you), and the least-violation fallback of
:func:`filter_command` then applies. Use eps1 > 0 (a point ahead of the centre): with eps1 = 0,
Delta is singular and the lateral motion of x_eps is uncontrollable.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import daqp
import numpy as np
from numpy.typing import NDArray

from seahelm.geometry import rot2
from seahelm.messages import Obstacle

__all__ = [
    "SafetyEllipse",
    "SafetyFilterParams",
    "SafetyResult",
    "barrier",
    "barrier_gradient",
    "ellipse_for_obstacle",
    "filter_command",
    "hull_radius_about",
]

FloatArray = NDArray[np.float64]
_INF = 1e30  # daqp treats |bounds| >= 1e30 as infinite
_EYE2 = np.eye(2)


@dataclass(frozen=True, eq=False)
class SafetyEllipse:
    """The ellipse {x : (x - x_i)^T H (x - x_i) <= 1} of one obstacle (eq. 14).

    ``center_world_m`` is the centre now; it moves at the constant ``velocity_world_mps``
    (zero: a static obstacle). The semi-axes and yaw of the major axis are kept for plotting;
    the filter uses only the centre, ``H`` and the velocity, cached as plain floats for the hot
    path.
    """

    center_world_m: FloatArray
    H: FloatArray
    semi_major_m: float = math.nan
    semi_minor_m: float = math.nan
    yaw_rad: float = math.nan
    velocity_world_mps: FloatArray = field(default_factory=lambda: np.zeros(2))
    _k: tuple[float, float, float, float, float, float, float] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        c = np.array(self.center_world_m, dtype=np.float64).reshape(2)
        H = np.array(self.H, dtype=np.float64).reshape(2, 2)
        v = np.array(self.velocity_world_mps, dtype=np.float64).reshape(2)
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(H)) and np.all(np.isfinite(v))):
            raise ValueError("SafetyEllipse: centre, H and velocity must be finite")
        H = 0.5 * (H + H.T)
        if H[0, 0] <= 0.0 or H[0, 0] * H[1, 1] - H[0, 1] ** 2 <= 0.0:
            raise ValueError("SafetyEllipse: H must be positive definite")
        for arr in (c, H, v):
            arr.setflags(write=False)
        object.__setattr__(self, "center_world_m", c)
        object.__setattr__(self, "H", H)
        object.__setattr__(self, "velocity_world_mps", v)
        k = (
            float(c[0]),
            float(c[1]),
            float(H[0, 0]),
            float(H[0, 1]),
            float(H[1, 1]),
            float(v[0]),
            float(v[1]),
        )
        object.__setattr__(self, "_k", k)


def ellipse_for_obstacle(
    obstacle: Obstacle, axis_ratio: float, inflation_m: float
) -> SafetyEllipse:
    """The ellipse of fixed axis ratio r through the obstacle's corners, inflated (eq. 14, Fig. 4).

    With half-sizes a0 >= b0: A0 = sqrt(a0^2 + (b0/r)^2), B0 = r A0. Inflated by
    d = ``inflation_m`` (e.g. :func:`hull_radius_about` plus a margin): B = B0 + d and
    A = sqrt((A0 + d)^2 + d (A0 - B0)^2 / B0) >= A0 + d, the smallest major axis for which the
    ellipse contains every point within d of the un-inflated one. H = R diag(1/A^2, 1/B^2) R^T.
    The centre is the obstacle's position and the ellipse moves with the obstacle's velocity.
    """
    if not 0.0 < axis_ratio <= 1.0:
        raise ValueError("axis_ratio must lie in (0, 1]")
    if inflation_m < 0.0 or obstacle.length_m < 0.0 or obstacle.width_m < 0.0:
        raise ValueError("sizes and inflation must be non-negative")
    a0, b0, yaw = 0.5 * obstacle.length_m, 0.5 * obstacle.width_m, obstacle.yaw_rad
    if b0 > a0:  # major axis along the longer side
        a0, b0, yaw = b0, a0, yaw + 0.5 * math.pi
    A0 = math.sqrt(a0**2 + (b0 / axis_ratio) ** 2)
    B0, d = axis_ratio * A0, inflation_m
    B = B0 + d
    # (A0 + d, B0 + d) would NOT contain the offset curve (it pokes out near 45 deg); the
    # smallest major axis that does, given B = B0 + d (support functions, tangent at the minor
    # vertex), is A^2 = (A0 + d)^2 + d (A0 - B0)^2 / B0.
    A = math.sqrt((A0 + d) ** 2 + (d * (A0 - B0) ** 2 / B0 if B0 > 0.0 else 0.0))
    if B <= 0.0:
        raise ValueError("degenerate obstacle: zero size and zero inflation")
    R = rot2(yaw)
    H = R @ np.diag([1.0 / A**2, 1.0 / B**2]) @ R.T
    center = np.array([obstacle.x_world_m, obstacle.y_world_m])
    velocity = np.array([obstacle.vx_world_mps, obstacle.vy_world_mps])
    yaw = math.atan2(math.sin(yaw), math.cos(yaw))
    return SafetyEllipse(center, H, A, B, yaw, velocity)


def hull_radius_about(eps_body_m: FloatArray, length_m: float, width_m: float) -> float:
    """Largest distance from the control point eps (body frame, from the hull centre) to a corner.

    If x_eps lies outside an ellipse inflated by this radius, the whole hull rectangle lies
    outside the original ellipse.
    """
    return math.hypot(
        0.5 * length_m + abs(float(eps_body_m[0])), 0.5 * width_m + abs(float(eps_body_m[1]))
    )


def barrier(x_eps_world: FloatArray, ellipse: SafetyEllipse) -> float:
    """h(x) = (x - x_i)^T H (x - x_i) - 1 (eq. 14); h >= 0 is safe (eq. 13)."""
    d = np.asarray(x_eps_world, dtype=np.float64) - ellipse.center_world_m
    return float(d @ ellipse.H @ d) - 1.0


def barrier_gradient(x_eps_world: FloatArray, ellipse: SafetyEllipse) -> FloatArray:
    """grad h(x) = 2 H (x - x_i) (eq. 14)."""
    d = np.asarray(x_eps_world, dtype=np.float64) - ellipse.center_world_m
    return np.asarray(2.0 * ellipse.H @ d, dtype=np.float64)


@dataclass(frozen=True)
class SafetyFilterParams:
    """Gains and bounds of the QP (eq. 15).

    ``alpha_per_s`` is the linear class-K gain: h may decay no faster than exp(-alpha t).
    ``disturbance_bound_mps`` adds the robust margin ||grad h|| * bound to each row, so that an
    unmodelled drift of that speed (current, error in an obstacle's velocity) cannot push x_eps
    into C_i^c. The obstacles' own (constant) velocities are modelled, not part of this bound.
    The box must contain u = 0 (the stop fallback). ``slack_weight`` weighs the least-violation
    slack of the infeasible case; ``active_tolerance`` is how far the command must move to
    count as active (scenario: ``control.safety``).
    """

    alpha_per_s: float
    surge_min_mps: float
    surge_max_mps: float
    yaw_rate_max_rps: float
    disturbance_bound_mps: float
    slack_weight: float
    active_tolerance: float

    def __post_init__(self) -> None:
        if not self.surge_min_mps <= 0.0 <= self.surge_max_mps or self.yaw_rate_max_rps < 0.0:
            raise ValueError("the input box must contain u = 0")
        if not (
            self.alpha_per_s > 0.0
            and self.disturbance_bound_mps >= 0.0
            and self.slack_weight > 0.0
            and self.active_tolerance >= 0.0
        ):
            raise ValueError("alpha, slack weight > 0; disturbance bound, tolerance >= 0")


@dataclass(frozen=True, slots=True)
class SafetyResult:
    """The filtered command of one step.

    ``status``: "bypass" (the box-clipped nominal is safe and returned, no solver call),
    "optimal" (QP 15 solved), "relaxed" (QP 15 infeasible, least-violation fallback), "stop"
    (non-finite input or solver failure: zero command). ``active``: an obstacle constraint moved
    the command away from the clipped nominal by more than the tolerance (True for "stop").
    ``clipped``: the nominal lay outside the input box.
    """

    surge_mps: float
    yaw_rate_rps: float
    active: bool
    clipped: bool
    barrier_values: tuple[float, ...]
    status: str


def _stop(n: int, clipped: bool, hs: tuple[float, ...] | None = None) -> SafetyResult:
    return SafetyResult(0.0, 0.0, True, clipped, hs if hs is not None else (math.nan,) * n, "stop")


def filter_command(
    surge_nominal_mps: float,
    yaw_rate_nominal_rps: float,
    x_eps_world: FloatArray,
    yaw_rad: float,
    eps_body_m: FloatArray,
    ellipses: Sequence[SafetyEllipse],
    params: SafetyFilterParams,
) -> SafetyResult:
    """Solve the safety QP (eq. 15) with daqp; never raises for numeric input.

    Row i: a_i^T u >= b_i with a_i = Delta^T R_B^T grad h_i and
    b_i = margin_i - alpha h_i + grad h_i^T v_i (v_i the obstacle's velocity). The box-clipped
    nominal is returned without a solver call ("bypass") when it satisfies every row, the
    moving-obstacle term included. When every h_i >= 0, the margins are 0 and every obstacle
    is static (more generally: grad h_i^T v_i <= alpha h_i - margin_i for all i), u = 0 is
    feasible, so the QP is feasible and the intersection of the C_i is forward invariant
    (eq. 13). With a moving obstacle u = 0 is NOT guaranteed feasible even when every h_i >= 0
    (a boat closing faster than the box lets x_eps get away); then, as when some h_i < 0 with no
    escape inside the box or the robust margin is too large, the fallback minimises
    ||u - u_n||^2 + w sum s_i^2 with a_i^T u + s_i >= b_i, s_i >= 0: always feasible ("relaxed").
    """
    p = params
    n = len(ellipses)
    try:
        vn, wn = float(surge_nominal_mps), float(yaw_rate_nominal_rps)
        px, py = float(x_eps_world[0]), float(x_eps_world[1])
        e1, e2 = float(eps_body_m[0]), float(eps_body_m[1])
        c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    except (TypeError, ValueError, IndexError, OverflowError):
        return _stop(n, False)
    vc = min(max(vn, p.surge_min_mps), p.surge_max_mps)
    wc = min(max(wn, -p.yaw_rate_max_rps), p.yaw_rate_max_rps)
    clipped = vc != vn or wc != wn
    if not math.isfinite(vn + wn + px + py + e1 + e2 + c + s):
        return _stop(n, False)
    # M = R_B(psi) Delta; a_i = M^T g_i
    m12, m22 = -c * e2 - s * e1, c * e1 - s * e2
    alpha, dist = p.alpha_per_s, p.disturbance_bound_mps
    rows: list[tuple[float, float]] = []
    lows: list[float] = []
    hs: list[float] = []
    safe = True
    for el in ellipses:
        cx, cy, h11, h12, h22, ovx, ovy = el._k
        dx, dy = px - cx, py - cy
        gx, gy = h11 * dx + h12 * dy, h12 * dx + h22 * dy  # H d
        h = dx * gx + dy * gy - 1.0
        gx, gy = 2.0 * gx, 2.0 * gy
        a1, a2 = c * gx + s * gy, m12 * gx + m22 * gy
        b = gx * ovx + gy * ovy - alpha * h  # the obstacle's motion: + grad h^T v_i
        if dist > 0.0:
            b += dist * math.hypot(gx, gy)
        if not math.isfinite(a1 + a2 + b):
            return _stop(n, clipped)
        rows.append((a1, a2))
        lows.append(b)
        hs.append(h)
        if a1 * vc + a2 * wc < b:
            safe = False
    hs_t = tuple(hs)
    if safe:
        return SafetyResult(vc, wc, False, clipped, hs_t, "bypass")
    vmin, vmax, wmax = p.surge_min_mps, p.surge_max_mps, p.yaw_rate_max_rps
    try:
        A = np.array(rows)
        bu = np.array([vmax, wmax] + [_INF] * n)
        bl = np.array([vmin, -wmax, *lows])
        x, _, flag, _ = daqp.solve(_EYE2, np.array([-vn, -wn]), A, bu, bl)
        status = "optimal"
        if flag != 1:  # infeasible: least-violation relaxation with one slack per row
            Hs = np.diag([1.0, 1.0] + [p.slack_weight] * n)
            As = np.hstack([A, np.eye(n)])
            f = np.zeros(n + 2)
            f[0], f[1] = -vn, -wn
            bu_s = np.array([vmax, wmax] + [_INF] * (2 * n))
            bl_s = np.array([vmin, -wmax] + [0.0] * n + lows)
            x, _, flag, _ = daqp.solve(Hs, f, As, bu_s, bl_s)
            status = "relaxed"
        v, w = float(x[0]), float(x[1])
    except Exception:  # solver failure of any kind -> stop, never raise
        return _stop(n, clipped, hs_t)
    if flag != 1 or not math.isfinite(v + w):
        return _stop(n, clipped, hs_t)
    v, w = min(max(v, vmin), vmax), min(max(w, -wmax), wmax)
    active = abs(v - vc) > p.active_tolerance or abs(w - wc) > p.active_tolerance
    return SafetyResult(v, w, active, clipped, hs_t, status)
