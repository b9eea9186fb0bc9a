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
from dataclasses import dataclass
from typing import Any

import daqp
import numpy as np
from numpy.typing import NDArray

from seahelm.planning.keep_out import SafetyEllipse

__all__ = [
    "SafetyFilterParams",
    "SafetyResult",
    "barrier",
    "barrier_gradient",
    "filter_command",
]

FloatArray = NDArray[np.float64]
_INF = 1e30  # daqp treats |bounds| >= 1e30 as infinite
_EYE2 = np.eye(2)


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


def _constraints(
    ellipses: Sequence[SafetyEllipse],
    px: float,
    py: float,
    c: float,
    s: float,
    e1: float,
    e2: float,
    p: SafetyFilterParams,
) -> tuple[list[tuple[float, float]], list[float], list[float]] | None:
    """The rows a_i, the bounds b_i and the barrier values h_i of eq. 15, one per ellipse;
    None when one of them is not finite."""
    # M = R_B(psi) Delta; a_i = M^T g_i
    m12, m22 = -c * e2 - s * e1, c * e1 - s * e2
    alpha, dist = p.alpha_per_s, p.disturbance_bound_mps
    rows: list[tuple[float, float]] = []
    lows: list[float] = []
    hs: list[float] = []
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
            return None
        rows.append((a1, a2))
        lows.append(b)
        hs.append(h)
    return rows, lows, hs


def _solve(
    rows: list[tuple[float, float]], lows: list[float], vn: float, wn: float, p: SafetyFilterParams
) -> tuple[Any, int, str]:
    """The QP of eq. 15 by daqp, or when infeasible its least-violation relaxation: the solution
    x = [v, w, ...], daqp's exit flag and the status ("optimal" or "relaxed")."""
    n = len(lows)
    vmin, vmax, wmax = p.surge_min_mps, p.surge_max_mps, p.yaw_rate_max_rps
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
    return x, int(flag), status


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
    constraints = _constraints(ellipses, px, py, c, s, e1, e2, p)
    if constraints is None:
        return _stop(n, clipped)
    rows, lows, hs = constraints
    hs_t = tuple(hs)
    if not any(a1 * vc + a2 * wc < b for (a1, a2), b in zip(rows, lows, strict=True)):
        return SafetyResult(vc, wc, False, clipped, hs_t, "bypass")
    vmin, vmax, wmax = p.surge_min_mps, p.surge_max_mps, p.yaw_rate_max_rps
    try:
        x, flag, status = _solve(rows, lows, vn, wn, p)
        v, w = float(x[0]), float(x[1])
    except Exception:  # solver failure of any kind -> stop, never raise
        return _stop(n, clipped, hs_t)
    if flag != 1 or not math.isfinite(v + w):
        return _stop(n, clipped, hs_t)
    v, w = min(max(v, vmin), vmax), min(max(w, -wmax), wmax)
    active = abs(v - vc) > p.active_tolerance or abs(w - wc) > p.active_tolerance
    return SafetyResult(v, w, active, clipped, hs_t, status)
