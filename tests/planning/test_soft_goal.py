"""The soft-goal problem (seahelm.planning.soft_goal): the hard one where that is feasible, the
nearest place it can reach at rest where it is not; and where the fallbacks try it."""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from seahelm.bench.planner import random_problem
from seahelm.parameters import escape_search, planner_params
from seahelm.planning import bspline
from seahelm.planning.fallbacks import Followed, Solve, with_fallbacks
from seahelm.planning.forced_failure import forced_failure
from seahelm.planning.problem import PlanningProblem
from seahelm.planning.soft_goal import SOFT_GOAL_SMOOTHING, soft_goal_problem
from seahelm.planning.spline_planner import PlanResult, SplinePlanner
from seahelm.planning.verification import MovingPolygon, Verification
from seahelm.schema.control import Safety
from seahelm.schema.planning import Planner
from seahelm.schema.world import Vessel

SEARCH = escape_search(Planner(), Safety(), Vessel())


@cache
def _planner() -> SplinePlanner:
    return SplinePlanner(planner_params(Planner()))


def _end_speed(planner: SplinePlanner, result: PlanResult) -> float:
    c = result.control_points_world_m
    v = bspline.evaluate(planner.knots[1:-1], planner.params.degree - 1, planner.M1 @ c, 1.0)
    return float(np.hypot(*v[0])) / result.duration_s


def test_where_the_goal_can_be_reached_the_soft_path_ends_there() -> None:
    """An exact penalty: on the benchmark's problems (which end at rest, as the soft problem
    does) the soft path ends within the penalty's smoothing radius of the goal."""
    planner = _planner()
    rng = np.random.default_rng(7)
    for _ in range(4):
        problem = random_problem(rng, 1, planner.params)
        hard, soft = planner.solve(problem), planner.solve(soft_goal_problem(problem))
        assert hard.usable and soft.usable
        reach = math.sqrt(float(np.sum((problem.goal_world_m - problem.start_world_m) ** 2)) + 1)
        offset = np.hypot(*(soft.control_points_world_m[-1] - problem.goal_world_m))
        assert offset <= SOFT_GOAL_SMOOTHING * reach


def test_a_goal_inside_an_obstacle_is_approached_to_the_clearance_and_reached_at_rest() -> None:
    """The goal (20, 0) lies inside a 6 m square centred at (22, 0): no path ends there; the
    soft one ends at rest where the clearance (2 m) from the square's near side allows, the
    point nearest to the goal: (17, 0)."""
    planner = _planner()
    square = np.array([[19.0, -3.0], [25.0, -3.0], [25.0, 3.0], [19.0, 3.0]])
    problem = PlanningProblem(
        np.zeros(2), np.zeros(2), np.array([20.0, 0.0]), np.zeros(2),
        (MovingPolygon(square),), 2.0, 30.0,
    )  # fmt: skip
    assert not planner.solve(problem).usable
    soft = planner.solve(soft_goal_problem(problem))
    assert soft.usable
    assert np.hypot(*(soft.control_points_world_m[-1] - (17.0, 0.0))) < 0.05
    assert _end_speed(planner, soft) < 1e-9


def _scripted(planner: SplinePlanner, usable: set[str], tried: list[str]) -> Solve:
    """A solve that names each problem it gets (the goal at 50 m: the problem itself, else the
    halfway one) and succeeds only for the names in ``usable``."""

    def solve(problem: PlanningProblem, warm_from: PlanResult | None) -> PlanResult:
        hard = problem.goal_world_m[0] == 50.0
        name = "soft" if problem.soft_goal else "hard" if hard else "shorter"
        name += " warm" if warm_from is not None else ""
        tried.append(name)
        failed = forced_failure(planner, problem)
        if name.split()[0] not in usable:
            return failed
        return PlanResult(
            failed.control_points_world_m, problem.duration_s, "scripted", True,
            Verification(True, math.inf, 0.0, 0.0, ""), 0.0, 1, warm_from is not None,
            failed._primal, failed._dual_x, failed._dual_g,
        )  # fmt: skip

    return solve


def test_the_soft_goal_is_tried_after_the_hard_goal_fails_and_no_safe_path_is_followed() -> None:
    """The order of the fallbacks: the problem (warm, then cold), the halfway goal, the path
    followed if still safe, then the soft goal; where a hard-goal step solves, nothing after."""
    planner = _planner()
    route = np.array([[0.0, 0.0], [50.0, 0.0]])
    problem = PlanningProblem(route[0], np.zeros(2), route[1], np.zeros(2), (), 2.0, 50.0, route)
    followed_plan = forced_failure(planner, problem)  # a path standing at the start
    followed = Followed(followed_plan, problem, 0.0)
    cases = (
        ({"hard"}, None, "none", ["hard"]),
        ({"shorter"}, None, "shorter", ["hard", "shorter"]),
        ({"soft"}, None, "soft", ["hard", "shorter", "soft"]),
        ({"soft"}, followed, "kept", ["hard warm", "shorter"]),
    )
    for usable, previous, fallback, order in cases:
        tried: list[str] = []
        outcome = with_fallbacks(
            planner, problem, 1.0, 0.5, previous, _scripted(planner, usable, tried), SEARCH
        )
        assert (outcome.fallback, tried) == (fallback, order)
