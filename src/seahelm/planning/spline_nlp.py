"""The NLP of the B-spline planner (report IV-A, eq. 3-6), built with CasADi for IPOPT.

Its variables are the control points c (n x 2) and, per obstacle and knot interval, a
separating hyperplane (a, b); its parameters the start, the goal, T, delta, every obstacle's
vertices and velocity and the start's acceleration; its constraints and cost are those of
`seahelm.planning.spline_planner`'s docstring. One NLP serves every problem of its shape
(static obstacles, moving obstacles, vertices per obstacle, soft goal), so it is built once per
process for each shape and planner parameters (:func:`nlp_for`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from seahelm.planning import bspline
from seahelm.planning.ipopt import StopOnSignal, ipopt_options
from seahelm.planning.soft_goal import goal_penalty

__all__ = [
    "HYPERPLANE_WEIGHT",
    "BuiltNlp",
    "PlannerParams",
    "Shape",
    "SplineBasis",
    "build_nlp",
    "is_built",
    "nlp_for",
    "spline_basis",
]

FloatArray = NDArray[np.float64]
#: (static obstacles, moving obstacles, vertices per obstacle, 1 for a soft goal else 0)
Shape = tuple[int, int, int, int]


@dataclass(frozen=True, slots=True)
class PlannerParams:
    """Shape of the NLP and the limits.

    One IPOPT solve is bounded by ``max_iterations`` (deterministic: the same problem gives the
    same answer on any machine). ``max_solve_s`` bounds it by wall time as well, for a planner
    that runs against the wall clock (the vessel-side nodes running free); ``None`` (a run in
    simulated time) leaves it out, so that a run's result never depends on the machine's speed
    or load. A run asked to stop (Ctrl-C, SIGTERM: `seahelm.interrupt`) ends a solve at its next
    iteration. ``samples_per_interval``: the dense check's samples per knot interval;
    ``route_clearance_factor``: the initial route keeps that many times the clearance
    (seahelm.planning.problem). Built from the scenario's ``control.planner``.
    """

    degree: int
    intervals: int
    max_speed_mps: float
    max_accel_mps2: float
    samples_per_interval: int
    max_iterations: int
    tolerance: float
    route_clearance_factor: float
    max_solve_s: float | None


# A small weight on ||a||^2 makes each hyperplane unique (the maximum-margin one, as in a hard-
# margin SVM) instead of a continuum of equally good ones, on which IPOPT stalls.
HYPERPLANE_WEIGHT = 1e-3


@dataclass
class BuiltNlp:
    """One shape's NLP: its solvers (cold, warm-started), the bounds of its constraints, its
    variables' count and how long it took to build [ms]."""

    solver_cold: Any
    solver_warm: Any
    lbg: FloatArray
    ubg: FloatArray
    n_x: int
    build_ms: float
    stop: StopOnSignal  # referenced by both solvers: kept alive with them


#: the NLPs built in this process, by planner parameters and shape: every planner (every run of
#: a campaign's worker) with the same parameters uses the same solvers. A solver keeps nothing
#: between solves (the warm start is passed in), so a run is the same whether it built them or
#: not; building took 40-110 ms of each generated encounter's 3-5 s.
_BUILT: dict[tuple[PlannerParams, Shape], BuiltNlp] = {}
_BUILT_MAX = 64


def nlp_for(params: PlannerParams, shape: Shape) -> BuiltNlp:
    """The NLP of ``shape`` for ``params``, built if this process has not built it yet."""
    built = _BUILT.get((params, shape))
    if built is None:
        if len(_BUILT) >= _BUILT_MAX:
            _BUILT.clear()
        _BUILT[params, shape] = built = build_nlp(params, shape)
    return built


def is_built(params: PlannerParams, shape: Shape) -> bool:
    """Whether :func:`nlp_for` has the NLP already."""
    return (params, shape) in _BUILT


@dataclass(frozen=True)
class SplineBasis:
    """The constant matrices of the B-spline of ``params``: the derivative matrices M1 (velocity
    coefficients) and M2 (acceleration), the Gram matrix Q of the second derivatives, the
    control points spanning each knot interval, and n."""

    M1: FloatArray
    M2: FloatArray
    Q: FloatArray
    spans: Any
    n: int


def spline_basis(params: PlannerParams) -> SplineBasis:
    """The constant matrices of the planner's B-spline (degree and knot intervals of ``params``)."""
    k, N = params.degree, params.intervals
    knots = bspline.clamped_uniform_knots(k, N)
    M1 = bspline.derivative_matrix(knots, k)  # (n-1, n)
    M2 = bspline.derivative_matrix(knots[1:-1], k - 1) @ M1  # (n-2, n)
    Q = bspline.gram_matrix(knots, k, derivative=2)
    return SplineBasis(M1, M2, Q, bspline.interval_control_points(k, N), N + k)


def build_nlp(params: PlannerParams, shape: Shape) -> BuiltNlp:
    """The NLP of ``shape`` (static obstacles, moving obstacles, vertices, 1 for a soft goal),
    built afresh (:func:`nlp_for` keeps what was built)."""
    n_static, n_moving, n_vert, soft = shape
    basis = spline_basis(params)
    t0 = time.perf_counter()
    p, n, N = params, basis.n, params.intervals
    n_obs = n_static + n_moving
    c = ca.SX.sym("c", n, 2)
    a = ca.SX.sym("a", n_obs * N, 2)
    b = ca.SX.sym("b", n_obs * N)
    x = ca.veccat(c, a, b)
    # parameters: p0, v0, pT, vT (8), T, delta, per obstacle vertices (2 n_vert) + velocity,
    # then the start's acceleration a0 (2)
    par = ca.SX.sym("p", 10 + n_obs * (2 * n_vert + 2) + 2)
    p0, pT = par[0:2].T, par[4:6].T
    g: list[Any] = []
    lb: list[float] = []
    ub: list[float] = []

    def add(expr: Any, lo: float, hi: float) -> None:
        m = expr.numel()
        g.append(ca.vec(expr))
        lb.extend([lo] * m)
        ub.extend([hi] * m)

    _boundary_and_limits(add, basis, p, c, par, bool(soft))
    _separating_hyperplanes(add, basis, N, c, a, b, par, n_static, n_obs, n_vert)
    Q = ca.DM(basis.Q)
    # J = T^-3 sum c^T Q c; T is fixed, so the solver minimises the same J scaled to O(1)
    # by the squared straight-line distance (IPOPT stalls on a 1e-6 objective)
    reach = ca.sumsqr(pT - p0) + 1.0
    cost = (
        ca.dot(c[:, 0], ca.mtimes(Q, c[:, 0])) + ca.dot(c[:, 1], ca.mtimes(Q, c[:, 1]))
    ) / reach + HYPERPLANE_WEIGHT * ca.sumsqr(a)
    if soft:
        cost = cost + goal_penalty(c[n - 1, :] - pT, reach)
    nlp = {"x": x, "p": par, "f": cost, "g": ca.vertcat(*g)}
    stop = StopOnSignal(int(x.numel()), len(lb))
    common, warm = ipopt_options(p.max_iterations, p.tolerance, p.max_solve_s, stop)
    solver_cold = ca.nlpsol("planner_cold", "ipopt", nlp, common)
    solver_warm = ca.nlpsol("planner_warm", "ipopt", nlp, warm)
    return BuiltNlp(
        solver_cold,
        solver_warm,
        np.array(lb),
        np.array(ub),
        int(x.numel()),
        (time.perf_counter() - t0) * 1e3,
        stop,
    )


def _boundary_and_limits(
    add: Callable[[Any, float, float], None],
    basis: SplineBasis,
    p: PlannerParams,
    c: Any,
    par: Any,
    soft: bool,
) -> None:
    """The boundary conditions of eq. 3 (without the goal's position when ``soft``) and the
    kinodynamic limits on the coefficients (convex-hull property)."""
    n = basis.n
    p0, v0, pT, vT = par[0:2].T, par[2:4].T, par[4:6].T, par[6:8].T
    a0, T = par[-2:].T, par[8]
    d1 = ca.mtimes(ca.DM(basis.M1), c)  # velocity coefficients * T
    d2 = ca.mtimes(ca.DM(basis.M2), c)  # acceleration coefficients * T^2
    add(c[0, :] - p0, 0.0, 0.0)
    add(d1[0, :] - v0 * T, 0.0, 0.0)
    add(d2[0, :] - a0 * T**2, 0.0, 0.0)
    if not soft:
        add(c[n - 1, :] - pT, 0.0, 0.0)
    add(d1[-1, :] - vT * T, 0.0, 0.0)
    add(d2[-1, :], 0.0, 0.0)
    add(ca.sum2(d1**2) - (p.max_speed_mps * T) ** 2, -ca.inf, 0.0)
    add(ca.sum2(d2**2) - (p.max_accel_mps2 * T**2) ** 2, -ca.inf, 0.0)


def _separating_hyperplanes(
    add: Callable[[Any, float, float], None],
    basis: SplineBasis,
    N: int,
    c: Any,
    a: Any,
    b: Any,
    par: Any,
    n_static: int,
    n_obs: int,
    n_vert: int,
) -> None:
    """The rows of the separating hyperplanes, one per obstacle and knot interval."""
    T, delta = par[8], par[9]
    for o in range(n_obs):
        base = 10 + o * (2 * n_vert + 2)
        verts = ca.reshape(par[base : base + 2 * n_vert], 2, n_vert).T  # (n_vert, 2)
        w = par[base + 2 * n_vert : base + 2 * n_vert + 2].T
        for j in range(N):
            row = o * N + j
            aj, bj = a[row, :], b[row]
            for s_edge in (j / N, (j + 1) / N) if o >= n_static else (0.0,):
                moved = verts + ca.repmat(w * (s_edge * T), n_vert, 1)
                add(ca.mtimes(moved, aj.T) - bj, 0.0, ca.inf)
            span = list(basis.spans[j])
            add(ca.mtimes(c[span, :], aj.T) - bj + delta, -ca.inf, 0.0)
            add(ca.dot(aj, aj), -ca.inf, 1.0)
