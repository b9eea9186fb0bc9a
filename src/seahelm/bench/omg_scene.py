"""OMG-tools' README scene for seahelm's spline planner, replanned every 0.1 s.

The scene (the code example of OMG-tools' README, meco-group/omg-tools): a 5 x 5 m room about
the origin; a holonomic vehicle from (-1.5, -1.5) to (2, 2), at rest at both ends; two 3 x 0.2 m
walls centred at (-2.1, -0.5) and (1.7, -0.5), which leave a 0.8 m gap; a circle of radius
0.4 m at (1.5, 0.5) that starts moving at (-0.15, 0) m/s at 3 s and at (-0.15, 0.15) m/s at 4 s
(OMG-tools adds the values of its velocity trajectory at their times).

OMG-tools' vehicle (``Holonomic()``) onto seahelm's planner (:func:`scene_planner_params`):

* its shape, a circle of radius 0.1 m, and the README's ``safety_distance`` 0.1 m (in OMG-tools
  a margin on top of the radius, penalised where it is not kept): seahelm plans a point with a
  hard clearance, delta = 0.1 + 0.1 = 0.2 m (:data:`CLEARANCE_M`);
* its limits |v_x|, |v_y| <= 0.5 m/s and |a_x|, |a_y| <= 1 m/s^2 (per axis): seahelm bounds the
  norms, by 0.5 m/s and 1 m/s^2 (the circles inside OMG-tools' squares, so every seahelm path
  meets OMG-tools' limits); T from the route at :data:`CRUISE_MPS`, 80 % of the top speed;
* degree 3 and 10 knot intervals, as OMG-tools' default;
* the room, inside which OMG-tools keeps the vehicle: seahelm has no room constraint, so its
  walls are four more obstacles, 1 m thick, outside it;
* one vertex count for every obstacle (the NLP needs it): the walls as rectangles with their
  edge midpoints, the circle as the octagon circumscribing it (at most 8 % larger).

The loop (:func:`run_scene`), every 0.1 s: the planner sees every obstacle where it is and the
circle's present velocity, predicted constant (as seahelm's obstacle map does), and plans from
the vehicle's position, velocity and acceleration to the goal (T from the visibility-graph
route) through a cascade (:data:`CASCADES`). The vehicle follows its plan kinematically for
0.1 s (the plan's state there is the next start; with no plan it stops where it is). The start
acceleration matters: with the report's zero start acceleration every replan would restart the
vehicle at zero acceleration, and a 10 Hz loop creeps (goal at 25-34 s instead of 15 s). The
loop ends when the vehicle is within 1 cm of the goal at under 1 cm/s, or at ``until_s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from seahelm.planning import bspline
from seahelm.planning.escape import EscapeLimits, EscapeSearch
from seahelm.planning.fallbacks import Fallback, Followed, Outcome, with_fallbacks
from seahelm.planning.forced_failure import forced_failure
from seahelm.planning.problem import PlanningProblem, guess_route, nominal_duration
from seahelm.planning.spline_planner import PlannerParams, PlanResult, SplinePlanner
from seahelm.planning.verification import MovingPolygon

__all__ = [
    "CASCADES",
    "CIRCLE_RADIUS_M",
    "CLEARANCE_M",
    "CRUISE_MPS",
    "GOAL",
    "ROOM_HALF_M",
    "SEARCH",
    "START",
    "TIME_SCALES",
    "UPDATE_S",
    "VEHICLE_RADIUS_M",
    "WALLS",
    "SceneLoop",
    "SceneUpdate",
    "circle_at",
    "obstacles_at",
    "run_scene",
    "scene_planner_params",
    "scene_problem",
    "state_at",
    "update",
]

FloatArray = NDArray[np.float64]

START = (-1.5, -1.5)
GOAL = (2.0, 2.0)
ROOM_HALF_M = 2.5
WALLS = ((-2.1, -0.5, 3.0, 0.2), (1.7, -0.5, 3.0, 0.2))  # centre x, y, width, height [m]
CIRCLE_RADIUS_M = 0.4
VEHICLE_RADIUS_M = 0.1
CLEARANCE_M = VEHICLE_RADIUS_M + 0.1  # the vehicle's radius + the README's safety distance
CRUISE_MPS = 0.4
UPDATE_S = 0.1
#: the emergency manoeuvre of the vehicle's limits (holonomic: it turns at once), over 10 s
SEARCH = EscapeSearch(EscapeLimits(0.5, 1.0, 100.0), horizon_s=10.0, step_s=0.1)
CASCADES = ("hard", "hard-goal fallbacks", "soft goal", "time scaling")
"""The planning of each update: the hard-goal NLP alone (warm, then cold); the fallbacks of
`seahelm.planning.fallbacks` without their soft-goal step (the cascade before it); all of it;
and, an alternative to the soft goal, the hard-goal NLP alone, then with T scaled by each of
:data:`TIME_SCALES` in turn (what a free T, or time scaling, can find)."""
TIME_SCALES = (1.5, 2.0, 3.0)

_OCTAGON = np.array(
    [[math.cos(a), math.sin(a)] for a in np.arange(8) * math.pi / 4 + math.pi / 8]
) / math.cos(math.pi / 8)


def scene_planner_params() -> PlannerParams:
    """OMG-tools' holonomic vehicle as the planner's limits (the module docstring); the NLP's
    iterations, tolerance, samples and route clearance are the scenario schema's defaults."""
    return PlannerParams(3, 10, 0.5, 1.0, 100, 200, 1e-5, 1.5, None)


def _rectangle(cx: float, cy: float, width: float, height: float) -> FloatArray:
    """The rectangle's corners and edge midpoints (8, counter-clockwise)."""
    x0, x1, y0, y1 = cx - width / 2, cx + width / 2, cy - height / 2, cy + height / 2
    xs, ys = (x0, cx, x1, x1, x1, cx, x0, x0), (y0, y0, y0, cy, y1, y1, y1, cy)
    return np.column_stack([xs, ys]).astype(np.float64)


_ROOM = tuple(
    (sx * (ROOM_HALF_M + 0.5), sy * (ROOM_HALF_M + 0.5), w, h)
    for sx, sy, w, h in ((-1, 0, 1.0, 7.0), (1, 0, 1.0, 7.0), (0, -1, 7.0, 1.0), (0, 1, 7.0, 1.0))
)
_STATIC = tuple(MovingPolygon(_rectangle(*r)) for r in (*WALLS, *_ROOM))


def circle_at(t_s: float) -> tuple[FloatArray, FloatArray]:
    """The circle's centre and velocity at ``t_s``."""
    if t_s < 3.0:
        return np.array([1.5, 0.5]), np.zeros(2)
    if t_s < 4.0:
        return np.array([1.5 - 0.15 * (t_s - 3.0), 0.5]), np.array([-0.15, 0.0])
    d = t_s - 4.0
    return np.array([1.35 - 0.15 * d, 0.5 + 0.15 * d]), np.array([-0.15, 0.15])


def obstacles_at(t_s: float) -> tuple[MovingPolygon, ...]:
    """What the planner sees at ``t_s``: the walls, the room and the circle's octagon moving at
    the circle's present velocity."""
    centre, velocity = circle_at(t_s)
    return (*_STATIC, MovingPolygon(centre + CIRCLE_RADIUS_M * _OCTAGON, velocity))


def state_at(planner: SplinePlanner, plan: PlanResult, t_s: float) -> FloatArray:
    """Position, velocity and acceleration (3, 2) of ``plan`` at ``t_s`` (clamped to [0, T])."""
    k, T, c = planner.params.degree, plan.duration_s, plan.control_points_world_m
    s = np.array([min(max(t_s / T, 0.0), 1.0)])
    return np.vstack(
        [
            bspline.basis_matrix(planner.knots, k, s) @ c,
            bspline.basis_matrix(planner.knots[1:-1], k - 1, s) @ (planner.M1 @ c) / T,
            bspline.basis_matrix(planner.knots[2:-2], k - 2, s) @ (planner.M2 @ c) / T**2,
        ]
    )


@dataclass(frozen=True)
class SceneUpdate:
    """One update: when, the vehicle's state (3, 2) then, the cascade's outcome and the step
    that gave it, the plan the vehicle follows from there (None: it stops) and how far along
    it it starts, and the solve time of the update (every solve of the cascade) [ms]."""

    t_s: float
    state: FloatArray
    outcome: Outcome
    step: str
    plan: PlanResult | None
    problem: PlanningProblem | None
    gamma_s: float
    solve_ms: float


def scene_problem(state: FloatArray, t_s: float) -> PlanningProblem:
    """The problem of the update at ``t_s`` from ``state`` (position, velocity, acceleration)."""
    obstacles = obstacles_at(t_s)
    route = guess_route(state[0], np.array(GOAL), obstacles, CLEARANCE_M, 1.5)
    duration = nominal_duration(route, CRUISE_MPS, float(np.hypot(*state[1])), 0.0, 1.0)
    return PlanningProblem(
        state[0], state[1], np.array(GOAL), np.zeros(2), obstacles, CLEARANCE_M, duration, route,
        state[2],
    )  # fmt: skip


def update(
    planner: SplinePlanner, cascade: str, problem: PlanningProblem, followed: Followed | None
) -> tuple[Outcome, str, float]:
    """The outcome of one update's ``cascade`` (one of :data:`CASCADES`), the step that gave
    it (its fallback, or the scale of T) and the time of all its solves [ms]."""
    spent = [0.0]

    def solve(prob: PlanningProblem, warm_from: PlanResult | None) -> PlanResult:
        if prob.soft_goal and cascade == "hard-goal fallbacks":
            return forced_failure(planner, prob)
        result = planner.solve(prob, warm_from=warm_from)
        spent[0] += result.solve_ms
        return result

    if cascade in ("hard-goal fallbacks", "soft goal"):
        outcome = with_fallbacks(planner, problem, CRUISE_MPS, 0.5, followed, solve, SEARCH)
        return outcome, outcome.fallback, spent[0]
    result = solve(problem, followed.plan if followed is not None else None)
    if not result.usable and result.warm:
        result = solve(problem, None)
    step, nominal = "none", problem.duration_s
    for scale in TIME_SCALES if cascade == "time scaling" else ():
        if result.usable:
            break
        problem = replace(problem, duration_s=scale * nominal)
        result, step = solve(problem, None), f"T x{scale:g}"
    fallback: Fallback = "none" if result.usable else "hold"
    return Outcome(result, problem, fallback), step if result.usable else "hold", spent[0]


class SceneLoop:
    """The receding-horizon loop of the module docstring with one of :data:`CASCADES`, one
    update per :meth:`step` (so that loops can take turns under the same machine load)."""

    def __init__(self, planner: SplinePlanner, cascade: str) -> None:
        if cascade not in CASCADES:
            raise ValueError(f"cascade must be one of {CASCADES}, got {cascade!r}")
        self.planner, self.cascade = planner, cascade
        self.state = np.vstack([START, np.zeros(2), np.zeros(2)]).astype(np.float64)
        self.followed: Followed | None = None
        self.k = 0
        self.arrived = False

    def step(self) -> SceneUpdate:
        """Plan at the next update, then follow the plan for 0.1 s."""
        t, state = self.k * UPDATE_S, self.state
        problem = scene_problem(state, t)
        outcome, step, spent = update(self.planner, self.cascade, problem, self.followed)
        if outcome.result.usable:
            self.followed = Followed(outcome.result, outcome.problem, 0.0)
        elif outcome.fallback != "kept":
            self.followed = None
        f = self.followed
        if f is None:
            record = SceneUpdate(t, state, outcome, step, None, None, 0.0, spent)
        else:
            record = SceneUpdate(t, state, outcome, step, f.plan, f.problem, f.gamma, spent)
        if f is None:
            self.state = np.vstack([state[0], np.zeros(2), np.zeros(2)])
        else:
            self.followed = Followed(f.plan, f.problem, f.gamma + UPDATE_S)
            self.state = state_at(self.planner, f.plan, f.gamma + UPDATE_S)
        near = np.hypot(*(self.state[0] - np.array(GOAL))) < 0.01
        self.arrived = bool(near and np.hypot(*self.state[1]) < 0.01)
        self.k += 1
        return record


def run_scene(planner: SplinePlanner, cascade: str, until_s: float) -> list[SceneUpdate]:
    """Every update of a :class:`SceneLoop` until the vehicle arrives or ``until_s``."""
    loop = SceneLoop(planner, cascade)
    updates = [loop.step()]
    while not loop.arrived and loop.k * UPDATE_S <= until_s + 1e-9:
        updates.append(loop.step())
    return updates
