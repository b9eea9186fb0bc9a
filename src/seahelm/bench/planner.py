"""`seahelm bench planner`: the spline planner on a seeded suite, cold and warm, vs SLSQP.

Each problem: the vessel at the origin moving at 0-1.5 m/s, a goal 60-120 m away, and 1, 3 or 5
boat rectangles (4-15 m by 2-5 m) scattered around the straight line between them, clearance
delta = 2 m, T from the visibility-graph length at 1 m/s. Every problem is solved cold (fresh
initial guess; the one-time construction of the solver is timed separately as ``build_ms``),
then warm in receding horizon: re-solved from the point 1 s along the previous solution with the
obstacles moved by up to 0.2 m, warm-started from the previous primal and dual solution.
``baseline_slsqp`` solves the same NLP (the same CasADi expressions, with exact gradients)
cold, from the same initial guess, for the first ``slsqp_problems`` problems with 3 obstacles
with ``scipy.optimize.minimize(method="SLSQP")`` (up to 1000 iterations; it needs about 450).

``--scene omg-readme`` (:func:`run_scene_bench`): OMG-tools' README scene instead, replanned
every 0.1 s (`seahelm.bench.omg_scene`), before and after the soft goal.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import replace
from typing import Any

import casadi as ca
import numpy as np
from scipy.optimize import minimize

from seahelm.bench import omg_scene
from seahelm.bench.omg_scene import SceneUpdate
from seahelm.geometry import polygon_signed_distance, rectangle_corners
from seahelm.parameters import planner_params
from seahelm.planning import bspline
from seahelm.planning.problem import PlanningProblem, guess_route, nominal_duration
from seahelm.planning.spline_nlp import build_nlp, nlp_for
from seahelm.planning.spline_planner import PlannerParams, PlanResult, SplinePlanner
from seahelm.planning.verification import MovingPolygon
from seahelm.schema.planning import Planner

__all__ = ["random_problem", "run", "run_scene_bench"]

CLEARANCE_M = 2.0


def random_problem(
    rng: np.random.Generator, obstacles: int, params: PlannerParams
) -> PlanningProblem:
    """A seeded random problem whose obstacles stand clear of the start and the goal."""
    start = np.zeros(2)
    heading = rng.uniform(-np.pi, np.pi)
    distance = rng.uniform(60.0, 120.0)
    goal = distance * np.array([np.cos(heading), np.sin(heading)])
    course = heading + rng.uniform(-0.5, 0.5)
    v0 = rng.uniform(0.0, 1.5) * np.array([np.cos(course), np.sin(course)])
    direction = goal / distance
    normal = np.array([-direction[1], direction[0]])
    start_hull = rectangle_corners(0.0, 0.0, heading, 3.0, 1.5)
    goal_hull = rectangle_corners(float(goal[0]), float(goal[1]), heading, 3.0, 1.5)
    polys: list[np.ndarray] = []
    while len(polys) < obstacles:
        along = rng.uniform(0.25, 0.75) * distance
        across = rng.normal(0.0, 8.0)
        centre = along * direction + across * normal
        corners = rectangle_corners(
            float(centre[0]),
            float(centre[1]),
            rng.uniform(-np.pi, np.pi),
            rng.uniform(4.0, 15.0),
            rng.uniform(2.0, 5.0),
        )
        if (
            min(
                polygon_signed_distance(corners, start_hull),
                polygon_signed_distance(corners, goal_hull),
            )
            < 3 * CLEARANCE_M
        ):
            continue
        if any(polygon_signed_distance(corners, p) < 1.0 for p in polys):
            continue
        polys.append(corners)
    obstacles_ = tuple(MovingPolygon(p) for p in polys)
    route = guess_route(start, goal, obstacles_, CLEARANCE_M, params.route_clearance_factor)
    duration = nominal_duration(route, 1.0, float(np.hypot(*v0)), 0.0, params.max_accel_mps2)
    return PlanningProblem(start, v0, goal, np.zeros(2), obstacles_, CLEARANCE_M, duration, route)


def shifted(
    prob: PlanningProblem,
    result: PlanResult,
    planner: SplinePlanner,
    rng: np.random.Generator,
    dt_s: float = 1.0,
) -> PlanningProblem:
    """The receding-horizon successor: start 1 s along the plan, obstacles nudged."""
    k = planner.params.degree
    T = result.duration_s
    s = np.array([dt_s / T])
    c = result.control_points_world_m
    p = bspline.basis_matrix(planner.knots, k, s) @ c
    v = bspline.basis_matrix(planner.knots[1:-1], k - 1, s) @ (planner.M1 @ c) / T
    moved = tuple(
        replace(o, vertices_world_m=o.vertices_world_m + rng.uniform(-0.2, 0.2, 2))
        for o in prob.obstacles
    )
    return replace(
        prob,
        start_world_m=p[0],
        start_velocity_world_mps=v[0],
        obstacles=moved,
        duration_s=T - dt_s,
    )


def _block(results: list[PlanResult]) -> dict[str, float]:
    ms = np.array([r.solve_ms for r in results])
    converged = [r for r in results if r.converged]
    return {
        "median_ms": round(float(np.median(ms)), 3),
        "p99_ms": round(float(np.percentile(ms, 99)), 3),
        "max_ms": round(float(ms.max()), 3),
        "success_rate": round(len(converged) / len(results), 4),
        "verified_rate": round(
            sum(r.verification.ok for r in converged) / max(1, len(converged)), 4
        ),
    }


def _constraints(g_fun: Any, par: np.ndarray, lbg: np.ndarray, ubg: np.ndarray) -> list[Any]:
    """SLSQP's equality and two inequality groups of ``lbg <= g(z) <= ubg`` with Jacobians."""
    eq = np.flatnonzero(lbg == ubg)
    lo = np.flatnonzero((lbg != ubg) & np.isfinite(lbg))
    hi = np.flatnonzero((lbg != ubg) & np.isfinite(ubg))
    memo: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}

    def cons(z: np.ndarray, par: np.ndarray = par, memo: dict[bytes, Any] = memo) -> Any:
        """g and its Jacobian, evaluated once per iterate for the three constraint groups."""
        key = z.tobytes()
        if key not in memo:
            memo.clear()
            gv, jv = g_fun(z, par)
            memo[key] = (np.asarray(gv, dtype=float).reshape(-1), np.asarray(jv, dtype=float))
        return memo[key]

    return [
        {
            "type": "eq",
            "fun": lambda z, i=eq: cons(z)[0][i] - lbg[i],
            "jac": lambda z, i=eq: cons(z)[1][i],
        },
        {
            "type": "ineq",
            "fun": lambda z, i=lo: cons(z)[0][i] - lbg[i],
            "jac": lambda z, i=lo: cons(z)[1][i],
        },
        {
            "type": "ineq",
            "fun": lambda z, i=hi: ubg[i] - cons(z)[0][i],
            "jac": lambda z, i=hi: -cons(z)[1][i],
        },
    ]


def _slsqp(planner: SplinePlanner, problems: list[PlanningProblem]) -> dict[str, float]:
    """The same NLP through SLSQP: CasADi evaluates f, g and their exact Jacobians."""
    built = nlp_for(planner.params, (3, 0, 4, 0))
    nlp_f = built.solver_cold
    x = ca.MX.sym("x", built.n_x)
    p = ca.MX.sym("p", nlp_f.size_in("p")[0])
    out = nlp_f.oracle()(x, p)
    f_fun = ca.Function("f", [x, p], [out[0], ca.gradient(out[0], x)])
    g_fun = ca.Function("g", [x, p], [out[1], ca.jacobian(out[1], x)])
    lbg, ubg = built.lbg, built.ubg
    times, ok, verified = [], 0, 0
    for prob in problems:
        par = planner._parameters(prob)
        x0 = planner.initial_guess(prob)

        def fg(z: np.ndarray, par: np.ndarray = par) -> tuple[float, np.ndarray]:
            fv, gv = f_fun(z, par)
            return float(fv), np.asarray(gv, dtype=float).reshape(-1)

        constraints = _constraints(g_fun, par, lbg, ubg)
        t0 = time.perf_counter()
        res = minimize(
            fg,
            x0,
            jac=True,
            method="SLSQP",
            constraints=constraints,
            options={"maxiter": 1000, "ftol": 1e-8},
        )
        times.append((time.perf_counter() - t0) * 1e3)
        if res.success:
            ok += 1
            c = res.x[: 2 * planner.n].reshape(planner.n, 2, order="F")
            verified += planner.verify(c, prob).ok
    ms = np.array(times)
    return {
        "problems": len(problems),
        "median_ms": round(float(np.median(ms)), 3),
        "p99_ms": round(float(np.percentile(ms, 99)), 3),
        "max_ms": round(float(ms.max()), 3),
        "success_rate": round(ok / len(problems), 4),
        "verified_rate": round(verified / max(1, ok), 4),
    }


def run(seed: int = 0, problems: int = 100, slsqp_problems: int = 10) -> dict[str, Any]:
    """The benchmark's JSON object (see the module docstring)."""
    params = planner_params(Planner())  # the scenario schema's defaults
    planner = SplinePlanner(params)
    out: dict[str, Any] = {
        "problems": problems,
        "degree": params.degree,
        "intervals": params.intervals,
    }
    build_ms = {}
    cold_all: list[float] = []
    suite3: list[PlanningProblem] = []
    for count in (1, 3, 5):
        # static rectangles, built afresh (another planner in this process may have built it)
        build_ms[str(count)] = round(build_nlp(params, (count, 0, 4, 0)).build_ms, 1)
        rng = np.random.default_rng([seed, count])
        suite = [random_problem(rng, count, params) for _ in range(problems)]
        if count == 3:
            suite3 = suite
        cold = [planner.solve(prob) for prob in suite]
        cold_all.extend(r.solve_ms for r in cold)
        warm = [
            planner.solve(shifted(prob, res, planner, rng), warm_from=res)
            for prob, res in zip(suite, cold, strict=True)
            if res.converged
        ]
        block = _block(warm)
        block["cold_median_ms"] = round(float(np.median([r.solve_ms for r in cold])), 3)
        block["cold_success_rate"] = _block(cold)["success_rate"]
        block["cold_verified_rate"] = _block(cold)["verified_rate"]
        out[f"obstacles_{count}"] = block
    out["build_ms"] = build_ms
    out["cold_start_ms_median"] = round(float(np.median(cold_all)), 3)
    out["baseline_slsqp"] = _slsqp(planner, suite3[:slsqp_problems])
    return out


def _cascade_figures(updates: list[SceneUpdate], arrived: bool) -> dict[str, Any]:
    """One cascade's figures on the scene (see :func:`run_scene_bench`)."""
    ms = np.array([u.solve_ms for u in updates])
    warm = [u.solve_ms for u in updates if u.step == "none" and u.outcome.result.warm]
    missing = [round(u.t_s, 1) for u in updates if u.plan is None]
    steps = Counter(u.step for u in updates)
    return {
        "updates": len(updates),
        "arrived_s": round(updates[-1].t_s + omg_scene.UPDATE_S, 1) if arrived else None,
        "without_plan": len(missing),
        "without_plan_at_s": missing,
        "steps": dict(sorted(steps.items())),
        "warm_median_ms": round(float(np.median(warm)), 1) if warm else None,
        "update_median_ms": round(float(np.median(ms)), 1),
        "update_max_ms": round(float(ms.max()), 1),
    }


def run_scene_bench(until_s: float = 30.0) -> dict[str, Any]:
    """OMG-tools' README scene (`seahelm.bench.omg_scene`) with each of its cascades: the
    hard-goal NLP alone, the fallbacks before the soft goal (the old formulation), with it, and
    time scaling instead. The loops take turns, one update each, so that they share the
    machine's load; an update's time is that of all its solves (NLP construction not counted);
    the warm median is over the updates solved by a warm start of the hard-goal NLP."""
    planner = SplinePlanner(omg_scene.scene_planner_params())
    loops = {name: omg_scene.SceneLoop(planner, name) for name in omg_scene.CASCADES}
    updates: dict[str, list[SceneUpdate]] = {name: [] for name in loops}
    limit = round(until_s / omg_scene.UPDATE_S)
    while any(not loop.arrived and loop.k <= limit for loop in loops.values()):
        for name, loop in loops.items():
            if not loop.arrived and loop.k <= limit:
                updates[name].append(loop.step())
    params = planner.params
    return {
        "scene": "omg-readme",
        "update_s": omg_scene.UPDATE_S,
        "limits": {"max_speed_mps": params.max_speed_mps, "max_accel_mps2": params.max_accel_mps2},
        "clearance_m": omg_scene.CLEARANCE_M,
        "cascades": {name: _cascade_figures(u, loops[name].arrived) for name, u in updates.items()},
    }
