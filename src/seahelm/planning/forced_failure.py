"""A planner that fails on purpose: fault injection (the scenario's ``control.planner.faults``).

Within a window of forced failures every solve of an attempt returns :func:`forced_failure`
instead of solving, so the fallbacks of `seahelm.planning.fallbacks` run as when IPOPT finds no
usable path; the status says so (:data:`~seahelm.messages.FORCED_FAILURE`).
"""

from __future__ import annotations

import math

import numpy as np

from seahelm.messages import FORCED_FAILURE
from seahelm.planning.problem import PlanningProblem
from seahelm.planning.spline_planner import PlanResult, SplinePlanner
from seahelm.planning.verification import Verification

__all__ = ["forced_failure"]


def forced_failure(planner: SplinePlanner, problem: PlanningProblem) -> PlanResult:
    """A solve of ``problem`` that found no usable path, without solving (fault injection):
    a path standing at the start, not converged, status :data:`FORCED_FAILURE`."""
    nan = math.nan
    return PlanResult(
        control_points_world_m=np.tile(problem.start_world_m, (planner.control_point_count, 1)),
        duration_s=problem.duration_s,
        solver_status=FORCED_FAILURE,
        converged=False,
        verification=Verification(False, nan, nan, nan, "forced failure"),
        solve_ms=0.0,
        iterations=0,
        warm=False,
        _primal=np.zeros(0),
        _dual_x=np.zeros(0),
        _dual_g=np.zeros(0),
    )
