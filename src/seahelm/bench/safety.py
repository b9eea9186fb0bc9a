"""Timing of the CBF safety filter (report IV-C, QP 15) with 1, 5 and 20 obstacles.

Each sample puts the control point just outside one obstacle's ellipse (0 <= h <= 0.5) and
aims the nominal command at it, so that most calls reach the solver; ``solver_fraction`` is
the share that did. The obstacles move at up to ``obstacle_speed_max_mps`` in random directions
(the moving-obstacle term of QP 15; some calls then take the relaxed fallback, two solves); their
velocities come from a separate random stream, so the geometry of the samples does not depend on
it and ``obstacle_speed_max_mps=0`` gives static obstacles in the same places. Only
:func:`filter_command` is timed (``time.perf_counter_ns``).
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from seahelm.control.safety_filter import SafetyFilterParams, barrier, filter_command
from seahelm.geometry import rot2
from seahelm.messages import Obstacle
from seahelm.parameters import safety_filter_params
from seahelm.planning.keep_out import SafetyEllipse, ellipse_for_obstacle, hull_radius_about
from seahelm.schema.control import Safety

__all__ = ["run"]

_EPS_BODY_M = np.array([1.5, 0.0])
_Case = tuple[float, float, np.ndarray, float, list[SafetyEllipse]]


def _cases(
    rng: np.random.Generator,
    vel_rng: np.random.Generator,
    speed_max_mps: float,
    n_obstacles: int,
    samples: int,
) -> list[_Case]:
    inflation = hull_radius_about(_EPS_BODY_M, 4.0, 1.6) + 1.0
    cases: list[_Case] = []
    while len(cases) < samples:
        speed = vel_rng.uniform(0.0, speed_max_mps, n_obstacles)
        heading = vel_rng.uniform(-math.pi, math.pi, n_obstacles)
        ellipses = [
            ellipse_for_obstacle(
                Obstacle(
                    i,
                    float(rng.uniform(-60.0, 60.0)),
                    float(rng.uniform(-60.0, 60.0)),
                    float(rng.uniform(-math.pi, math.pi)),
                    float(rng.uniform(3.0, 15.0)),
                    float(rng.uniform(1.5, 5.0)),
                    float(speed[i] * math.cos(heading[i])),
                    float(speed[i] * math.sin(heading[i])),
                ),
                0.5,
                inflation,
            )
            for i in range(n_obstacles)
        ]
        el = ellipses[0]
        th = rng.uniform(0.0, 2.0 * math.pi)
        q = np.array([el.semi_major_m * math.cos(th), el.semi_minor_m * math.sin(th)])
        x = el.center_world_m + math.sqrt(1.0 + rng.uniform(0.0, 0.5)) * (rot2(el.yaw_rad) @ q)
        if any(barrier(x, e) < 0.0 for e in ellipses):
            continue
        to_obstacle = el.center_world_m - x
        yaw = math.atan2(to_obstacle[1], to_obstacle[0]) + float(rng.uniform(-0.8, 0.8))
        vn, wn = float(rng.uniform(0.8, 2.0)), float(rng.uniform(-0.2, 0.2))
        cases.append((vn, wn, x, yaw, ellipses))
    return cases


def _time_block(cases: list[_Case], params: SafetyFilterParams) -> dict[str, float]:
    for vn, wn, x, yaw, els in cases[: min(200, len(cases))]:  # warm-up
        filter_command(vn, wn, x, yaw, _EPS_BODY_M, els, params)
    times = np.empty(len(cases))
    solver = 0
    clock = time.perf_counter_ns
    for k, (vn, wn, x, yaw, els) in enumerate(cases):
        t0 = clock()
        res = filter_command(vn, wn, x, yaw, _EPS_BODY_M, els, params)
        times[k] = clock() - t0
        solver += res.status != "bypass"
    return {
        "median_us": float(np.median(times)) * 1e-3,
        "p99_us": float(np.percentile(times, 99.0)) * 1e-3,
        "solver_fraction": solver / len(cases),
    }


def run(
    seed: int = 0, samples: int = 2000, obstacle_speed_max_mps: float = 2.0
) -> dict[str, object]:
    """Median and 99th-percentile time per :func:`filter_command` call, in microseconds."""
    if not obstacle_speed_max_mps >= 0.0:
        raise ValueError("obstacle_speed_max_mps must be >= 0")
    rng = np.random.default_rng(seed)
    vel_rng = np.random.default_rng([seed, 1])
    # the scenario's filter without its robust margin: the QP of eq. 15 as the report states it
    params = replace(safety_filter_params(Safety()), disturbance_bound_mps=0.0)
    out: dict[str, object] = {"solver": "daqp", "samples": samples}
    for n in (1, 5, 20):
        cases = _cases(rng, vel_rng, obstacle_speed_max_mps, n, samples)
        out[f"obstacles_{n}"] = _time_block(cases, params)
    return out
