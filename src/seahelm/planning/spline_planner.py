"""B-spline motion planner with separating hyperplanes (report IV-A, eq. 3-6).

The optimal control problem (3) becomes a finite NLP over the control points c_i of
x_d(s) = sum_i c_i B_i(s) (eq. 4), s = t / T in [0, 1], with clamped uniform knots (N knot
intervals, degree k, n = N + k control points; basis by Cox-de Boor, eq. 5-6):

* boundary conditions: x_d(0) = p0, x_d'(0) = v0, x_d''(0) = a0 (zero in every run, as in the
  report); x_d(T) = pT, x_d'(T) = vT, x_d''(T) = 0, all linear in c through the constant
  derivative matrices M, dM. A soft goal (`seahelm.planning.soft_goal`) drops x_d(T) = pT
  for a penalty on the cost, in an NLP of its own;
* kinodynamic limits by the convex-hull property: every coefficient of the velocity spline
  M c / T has norm <= v_max and every coefficient of the acceleration spline dM M c / T^2 has norm
  <= a_max, so the limits hold for every t, not only at samples. The minimum speed of (3) is not
  imposed: the vessel must be able to stop (at the last waypoint, at a dock, or in front of an
  obstacle), and the fixed duration T (below) already keeps it moving at the cruise speed;
* obstacles by the separating hyperplane theorem: on every knot interval j and for every obstacle
  o, a hyperplane (a_oj, b_oj) (degree-0 splines a(t), b(t)) with a^T O_v(t) - b >= 0 for every
  vertex O_v of the obstacle, a^T c_i - b <= -delta for the k + 1 control points that span the
  interval, and a^T a <= 1. By the convex-hull property x_d(t) lies in the hull of those control
  points, so dist(x_d(t), obstacle) >= delta for every t of the interval. A moving obstacle
  translates with its velocity: O_v(t) = O_v + w t, linear in t, so imposing the vertex rows at
  both ends of the interval makes them hold over all of it.

Cost: J = integral over [0, T] of ||x_d''(t)||^2 dt = T^-3 sum_dim c_dim^T Q c_dim (Q the Gram
matrix of the second derivatives), the smoothest path for a fixed duration T. T is chosen by the
caller from the length of the initial guess and the cruise speed (see `nominal_duration`); it is
a parameter, not a variable, so one problem shape serves every start, goal and obstacle set.
The solver sees J scaled to order one (by T^3 over the squared start-goal distance, which does
not move the minimum) plus ``HYPERPLANE_WEIGHT`` sum ||a||^2, which picks the maximum-margin
hyperplane among the equally feasible ones and keeps IPOPT from stalling on that continuum.

The NLP (`seahelm.planning.spline_nlp`) is built with CasADi once per process for each shape
(static and moving obstacles, vertices per obstacle, soft goal) and planner parameters, and
solved by IPOPT (start, goal, T, delta and the obstacles are parameters), warm-started from
the previous solution when there is one. An initial guess comes from the shortest path in the
visibility graph of the grown obstacles (the solver starts on a sensible side of each), control
points placed along it by a feasible speed profile. Every solution is verified by dense sampling
(`seahelm.planning.verification`) before it is returned as usable.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from seahelm.messages import BSplinePath
from seahelm.planning import bspline
from seahelm.planning.problem import PlanningProblem, initial_guess, start_accel
from seahelm.planning.spline_nlp import PlannerParams, is_built, nlp_for, spline_basis
from seahelm.planning.verification import MovingPolygon, Verification, verify_samples

__all__ = ["PlanResult", "PlannerParams", "SplinePlanner"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class PlanResult:
    """A solve: ``usable`` means IPOPT converged and the dense-sampling check passed."""

    control_points_world_m: FloatArray
    duration_s: float
    solver_status: str
    converged: bool
    verification: Verification
    solve_ms: float
    iterations: int
    warm: bool
    _primal: FloatArray = field(repr=False)
    _dual_x: FloatArray = field(repr=False)
    _dual_g: FloatArray = field(repr=False)
    # (static obstacles, moving obstacles, vertices, 1 for a soft goal else 0)
    shape: tuple[int, int, int, int] = (0, 0, 0, 0)

    @property
    def usable(self) -> bool:
        return self.converged and self.verification.ok

    def to_message(self, path_id: int, stamp_s: float, degree: int) -> BSplinePath:
        """The path as a message, gamma (time) in [0, T]."""
        n = len(self.control_points_world_m)
        knots = bspline.clamped_uniform_knots(degree, n - degree, self.duration_s)
        return BSplinePath(
            stamp_s=stamp_s,
            id=path_id,
            degree=degree,
            knots=tuple(float(t) for t in knots),
            control_points_world_m=tuple(
                (float(x), float(y)) for x, y in self.control_points_world_m
            ),
        )


def _moving(obstacle: MovingPolygon) -> bool:
    return bool(np.any(np.asarray(obstacle.velocity_world_mps) != 0.0))


class SplinePlanner:
    """Builds and caches the NLP per obstacle shape; solves, warm-starts and verifies."""

    def __init__(self, params: PlannerParams) -> None:
        self.params = params
        k, N = params.degree, params.intervals
        self.knots = bspline.clamped_uniform_knots(k, N)
        basis = spline_basis(params)  # the NLP's own: M1 (n-1, n), M2 (n-2, n), spans, n
        self.n, self.M1, self.M2, self.spans = basis.n, basis.M1, basis.M2, basis.spans
        # dense sampling grid for verification, basis matrices precomputed once
        s = np.linspace(0.0, 1.0, N * params.samples_per_interval + 1)
        self.sample_s = s
        self.B0 = bspline.basis_matrix(self.knots, k, s)
        self.B1 = bspline.basis_matrix(self.knots[1:-1], k - 1, s) @ self.M1
        self.B2 = bspline.basis_matrix(self.knots[2:-2], k - 2, s) @ self.M2

    @property
    def control_point_count(self) -> int:
        """n = N + k, the number of control points of every path."""
        return self.n

    # ----------------------------------------------------------------------------------- build
    def build(self, static: int, vertices: int, moving: int = 0, soft_goal: bool = False) -> float:
        """Build (once per process: `seahelm.planning.spline_nlp`) the NLP for ``static`` +
        ``moving`` obstacles of ``vertices`` vertices, the goal's position an equality or,
        ``soft_goal``, penalised; returns the milliseconds it took (0 when already built).
        Static obstacles get one set of vertex rows per interval; a moving one gets a set at
        each end of the interval (for a static one the two sets would be identical, which makes
        the constraints linearly dependent and IPOPT slow)."""
        shape = (static, moving, vertices, int(soft_goal))
        return 0.0 if is_built(self.params, shape) else nlp_for(self.params, shape).build_ms

    # ----------------------------------------------------------------------------------- solve
    @staticmethod
    def _static_first(prob: PlanningProblem) -> PlanningProblem:
        """The static obstacles first, as the built NLP expects (a stable sort)."""
        ordered = tuple(sorted(prob.obstacles, key=_moving))
        return prob if ordered == prob.obstacles else replace(prob, obstacles=ordered)

    @staticmethod
    def _parameters(prob: PlanningProblem) -> FloatArray:
        """p0, v0, pT, vT, T, delta, per obstacle x0 y0 x1 y1 ... and its velocity, then a0."""
        head = np.concatenate(
            [
                prob.start_world_m,
                prob.start_velocity_world_mps,
                prob.goal_world_m,
                prob.goal_velocity_world_mps,
                [prob.duration_s, prob.safety_distance_m],
            ]
        )
        body = [
            np.concatenate(
                [
                    np.asarray(o.vertices_world_m, float).reshape(-1),
                    np.asarray(o.velocity_world_mps, float),
                ]
            )
            for o in prob.obstacles
        ]
        return np.concatenate([head, *body, start_accel(prob)])

    def initial_guess(self, prob: PlanningProblem) -> FloatArray:
        """The NLP's initial guess for ``prob`` (seahelm.planning.problem.initial_guess)."""
        p = self.params
        return initial_guess(
            prob,
            self.knots,
            p.degree,
            self.M1,
            self.M2,
            self.spans,
            p.max_accel_mps2,
            p.route_clearance_factor,
        )

    def solve(self, prob: PlanningProblem, warm_from: PlanResult | None = None) -> PlanResult:
        """Solve one problem; warm-started from ``warm_from`` when it has the same shape."""
        prob = self._static_first(prob)
        n_obs = len(prob.obstacles)
        n_vert = len(prob.obstacles[0].vertices_world_m) if n_obs else 0
        n_moving = sum(_moving(o) for o in prob.obstacles)
        key = (n_obs - n_moving, n_moving, n_vert, int(prob.soft_goal))
        built = nlp_for(self.params, key)
        par = self._parameters(prob)
        warm = bool(
            warm_from is not None
            and warm_from.shape == key
            and np.all(np.isfinite(warm_from._primal))
        )
        t0 = time.perf_counter()
        if warm:
            assert warm_from is not None
            sol = built.solver_warm(
                x0=warm_from._primal,
                p=par,
                lbg=built.lbg,
                ubg=built.ubg,
                lam_x0=warm_from._dual_x,
                lam_g0=warm_from._dual_g,
            )
            stats = built.solver_warm.stats()
        else:
            sol = built.solver_cold(
                x0=self.initial_guess(prob), p=par, lbg=built.lbg, ubg=built.ubg
            )
            stats = built.solver_cold.stats()
        solve_ms = (time.perf_counter() - t0) * 1e3
        primal = np.asarray(sol["x"], dtype=float).reshape(-1)
        c = primal[: 2 * self.n].reshape(self.n, 2, order="F")
        status = str(stats.get("return_status", "unknown"))
        converged = bool(stats.get("success", False)) or status == "Solved_To_Acceptable_Level"
        return PlanResult(
            control_points_world_m=c,
            duration_s=prob.duration_s,
            solver_status=status,
            converged=converged,
            verification=self.verify(c, prob),
            solve_ms=solve_ms,
            iterations=int(stats.get("iter_count", -1)),
            warm=warm,
            _primal=primal,
            _dual_x=np.asarray(sol["lam_x"], dtype=float).reshape(-1),
            _dual_g=np.asarray(sol["lam_g"], dtype=float).reshape(-1),
            shape=key,
        )

    def verify(
        self, control_points_world_m: FloatArray, prob: PlanningProblem, time_offset_s: float = 0.0
    ) -> Verification:
        """Dense-sampling check of a path against ``prob``'s obstacles and limits.

        ``time_offset_s`` shifts the path's clock: to re-check a path planned earlier against
        obstacles given at a later time, pass how long ago the path started.
        """
        T = prob.duration_s
        c = control_points_world_m
        t = self.sample_s * T
        keep = t >= time_offset_s
        return verify_samples(
            t[keep] - time_offset_s,
            (self.B0 @ c)[keep],
            (self.B1 @ c)[keep] / T,
            (self.B2 @ c)[keep] / T**2,
            prob.obstacles,
            prob.safety_distance_m,
            self.params.max_speed_mps,
            self.params.max_accel_mps2,
        )
