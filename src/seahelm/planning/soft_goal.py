"""The planner's problem with a soft goal: a path that need not reach the goal on time.

The NLP of report IV-A (eq. 3-6, `seahelm.planning.spline_planner`) fixes the duration T and
the goal position: when an obstacle is predicted to block the way for T (a boat crossing the
only gap, say), it is infeasible for every T, and the vessel has no path. The soft-goal problem
(:func:`soft_goal_problem`) keeps everything else, the separating hyperplanes of eq. 3 included,
and the dense-sampling check of every solution, but

* the last control point (the end of the path) is a free variable instead of the goal, and how
  far it ends from the goal is penalised (:func:`goal_penalty`), as OMG-tools does for its
  receding-horizon problems (there the distance to the goal over the horizon, here only at
  its end, so that the soft path is the hard one whenever the hard one is feasible, below);
* the path arrives at rest (zero velocity and acceleration at T): it ends where it can, short
  of the goal, and waits there, clear of the obstacles' predicted motion until T.

It is always feasible where the vessel can keep clear of the obstacles' predicted motion for T
(staying clear of them at all, not reaching the goal), so it serves as the last planning step
before holding (`seahelm.planning.fallbacks`).

The penalty is W sqrt(|e|^2 / R + eps^2) - W eps, with e the end's offset from the goal and R
the squared start-goal distance + 1 m^2 that also scales the smoothness cost: a norm, not its
square, so that it is an exact penalty. Its slope W exceeds the multiplier of the goal equality
of the hard problem (the price of one unit of the scaled goal offset in smoothness) on the
planner's problems, so where the hard problem is feasible the soft one ends at the goal too (up
to eps, a smoothing that keeps the NLP twice differentiable).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import casadi as ca
import numpy as np

from seahelm.planning.problem import PlanningProblem

__all__ = ["SOFT_GOAL_SMOOTHING", "SOFT_GOAL_WEIGHT", "goal_penalty", "soft_goal_problem"]

SOFT_GOAL_WEIGHT = 1e3
"""W: the slope of the penalty per unit of the goal offset scaled by the start-goal distance."""

SOFT_GOAL_SMOOTHING = 1e-3
"""eps: the scaled goal offset below which the penalty rounds off to a parabola."""


def goal_penalty(offset: Any, reach: Any) -> Any:
    """The penalty (a CasADi expression) on the end's ``offset`` from the goal (1 x 2), the
    squared start-goal distance + 1 being ``reach`` (see the module docstring)."""
    eps = SOFT_GOAL_SMOOTHING
    return SOFT_GOAL_WEIGHT * (ca.sqrt(ca.sumsqr(offset) / reach + eps**2) - eps)


def soft_goal_problem(problem: PlanningProblem) -> PlanningProblem:
    """``problem`` with its goal soft and the path arriving at rest (same T, obstacles and
    clearance)."""
    return replace(problem, goal_velocity_world_mps=np.zeros(2), soft_goal=True)
