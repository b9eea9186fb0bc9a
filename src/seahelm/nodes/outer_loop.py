"""Outer loop node (report IV-A/IV-B): plans the path, follows it, says how the mission goes.

Planning (``planner="spline"``, the default): the spline planner of seahelm.planning plans
from the control point's current state to a receding-horizon goal along the mission
(seahelm.planning.local_goal). A new path is planned

* when there is none, and when a waypoint is reached or a new mission arrives on
  ``/seahelm/goal`` (a new goal, as in the report);
* when the obstacle set changes: an obstacle appears or disappears, or one is more than
  ``moved_m`` away from where the current path assumed it (a new obstacle message, as in the
  report; a "static" path, below, assumed the boats stay where they were);
* when the local path is nearly used up (``renew_fraction`` of its duration; a path to a
  halfway goal, below, is never the last one).

A keep-out zone that contains the start (a noisy camera footprint next to the vessel, a boat
closer than planned) is shrunk until the start is clear of it (``clear_of_start``): the planner
plans with the clearance it has rather than stopping where it is. Every returned path is
verified by dense sampling. When the solver fails or its path fails the check (warm-started,
then from the visibility-graph guess), it tries once more with a goal halfway along the same
collision-free route (`shorter_problem`): close to an obstacle, the horizon's long spline of
fixed duration can be infeasible from the vessel's present velocity, which fixes its first
control points several metres apart. If that fails too, the current
path is kept if it is still verified safe from where the vessel is on it; otherwise, when
holding where it is would not clear the boats' predicted motion either, the halfway problem is
solved with the boats where they are now ("static"): a boat coming at the vessel can leave no
path that clears its motion, and holding still in its way is the worst answer, while the
safety filter, which knows its velocity, guards the path that passes it. If no path is left,
or holding is safe, the fallback is to hold: a zero velocity command (the inner loop brakes,
the safety filter still acts) and a new attempt every ``retry_s``. A new path resets gamma
to 0.

``planner="waypoints"`` keeps the plain spline through the waypoints (no obstacle avoidance by
the planner: the safety filter alone keeps the hull clear).

Waypoint i counts as reached when the estimated hull centre comes within its radius; a berth
also needs the speed below ``berth_speed_mps``, and the vessel then turns on the spot onto the
berth's heading (within ``berth_heading_tolerance_rad``): at rest, the control-point law of
eq. 12 sets the heading by the last few centimetres of lateral error, which is not good enough
alongside. After the last waypoint the command is zero.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from seahelm.control.path_following import FollowerCommand, PathFollowingParams, follow_path
from seahelm.control.safety_filter import SafetyEllipse
from seahelm.geometry import wrap_angle
from seahelm.messages import (
    BSplinePath,
    Header,
    MissionGoal,
    MissionStatus,
    ObstacleArray,
    Odometry,
    PlannerStatus,
    Twist,
    TwistStamped,
    Vector3,
)
from seahelm.nodes import CMD_NOMINAL, GOAL, MISSION, OBSTACLES, PATH, PLANNER, STATE
from seahelm.planning.local_goal import Leg, circumscribed_octagon, clear_of_start, local_goal
from seahelm.planning.path import PathEvaluator
from seahelm.planning.spline_planner import (
    PlanningProblem,
    PlanResult,
    SplinePlanner,
    guess_route,
    nominal_duration,
)
from seahelm.planning.verification import MovingPolygon
from seahelm.planning.visibility import points_at_arc_length
from seahelm.planning.waypoint_path import waypoint_path
from seahelm.runtime.node import Inputs, Node, Step

__all__ = ["MissionPlan", "OuterLoopNode", "PlanningOptions", "shorter_problem"]


def shorter_problem(
    problem: PlanningProblem, speed_mps: float, max_accel_mps2: float, fraction: float = 0.5
) -> PlanningProblem:
    """``problem`` with its goal ``fraction`` of the way along its route, passed at
    ``speed_mps`` in the route's direction there, and the duration of that part of the route.

    The spline's knot intervals shrink with its duration, so its first control points (fixed by
    the start's position and velocity) come closer together: with a 120 m horizon they lie 4 m
    apart at 1 m/s, and a boat 11 m ahead of a vessel heading for it can leave no feasible
    spline at all (paper-single-obstacle, camera perception, seed 2 in session 6: every one of
    its seven failed problems solved with the goal 40, 60 or 80 m along the route).
    """
    route = np.asarray(
        problem.route_world_m
        if problem.route_world_m is not None
        else guess_route(
            problem.start_world_m, problem.goal_world_m, problem.obstacles, problem.clearance_m
        ),
        dtype=np.float64,
    )
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(route, axis=0).T))])
    length = fraction * float(arc[-1])
    goal = points_at_arc_length(route, np.array([length]))[0]
    cut = np.vstack([route[arc < length], goal])
    i = min(max(int(np.searchsorted(arc, length)), 1), len(route) - 1)
    direction = route[i] - route[i - 1]
    velocity = direction / max(float(np.hypot(*direction)), 1e-9) * speed_mps
    duration = nominal_duration(
        cut,
        speed_mps,
        float(np.hypot(*problem.start_velocity_world_mps)),
        speed_mps,
        max_accel_mps2,
    )
    return replace(
        problem,
        goal_world_m=goal,
        goal_velocity_world_mps=velocity,
        duration_s=duration,
        route_world_m=cut,
    )


START_MARGIN_M = 0.5  # a zone shrunk off the start keeps the clearance plus this (clear_of_start)


@dataclass(frozen=True, slots=True)
class MissionPlan:
    """Waypoints (for the hull centre) with, per waypoint, whether to stop there, the speed of
    the leg that ends there and the radius that counts as reached. ``berth_yaw_rad`` is set when
    the last waypoint is a berth."""

    waypoints_world_m: tuple[tuple[float, float], ...]
    stop_at: tuple[bool, ...]
    speeds_mps: tuple[float, ...]
    radii_m: tuple[float, ...]
    berth_yaw_rad: float | None = None


@dataclass(frozen=True, slots=True)
class PlanningOptions:
    planner: str = "spline"
    horizon_m: float = 120.0
    safety_distance_m: float = 2.0
    max_obstacles: int = 5
    moved_m: float = 1.0
    renew_fraction: float = 0.5
    retry_s: float = 1.0
    berth_speed_mps: float = 0.05
    berth_heading_tolerance_rad: float = math.radians(1.0)


@dataclass(slots=True)
class _OuterState:
    mission: MissionPlan
    waypoint_index: int = 0
    finished: bool = False
    path: PathEvaluator | None = None
    path_id: int = -1
    gamma: float = 0.0
    plan: PlanResult | None = None
    problem: PlanningProblem | None = None
    leg: Leg | None = None
    planned_at_s: float = 0.0
    # id -> position [m] of each obstacle when the current path was planned, and whether the
    # path assumed it moves (with its estimated velocity) or stays there ("static")
    planned_obstacles: dict[int, tuple[float, float, bool]] = field(default_factory=dict)
    holding: bool = False
    next_attempt_s: float = 0.0


def _twist(t_s: float, surge: float, yaw_rate: float) -> TwistStamped:
    return TwistStamped(
        Header(t_s, "base_link"), Twist(Vector3(surge, 0.0, 0.0), Vector3(0.0, 0.0, yaw_rate))
    )


class OuterLoopNode(Node[_OuterState]):
    def __init__(
        self,
        mission: MissionPlan,
        follower: PathFollowingParams,
        planner: SplinePlanner,
        options: PlanningOptions,
        ellipses_for: Callable[[ObstacleArray], tuple[SafetyEllipse, ...]],
        rate_hz: float = 10.0,
    ) -> None:
        self.name = "outer_loop"
        self.rate_hz = rate_hz
        self.inputs = {STATE: Odometry, OBSTACLES: ObstacleArray, GOAL: MissionGoal}
        self.optional_inputs = frozenset({GOAL, OBSTACLES})
        self.outputs = {
            PATH: BSplinePath,
            CMD_NOMINAL: TwistStamped,
            MISSION: MissionStatus,
            PLANNER: PlannerStatus,
        }
        self.mission = mission
        self.follower = follower
        self.planner = planner
        self.options = options
        self.ellipses_for = ellipses_for

    def initial_state(self, rng: np.random.Generator) -> _OuterState:
        return _OuterState(self.mission)

    # ------------------------------------------------------------------------------ helpers
    def _control_point_state(self, est: Odometry) -> tuple[np.ndarray, np.ndarray]:
        """x_eps and its velocity R_B Delta v (eq. 8) from the estimate."""
        e1, e2 = self.follower.eps1_m, self.follower.eps2_m
        c, s = math.cos(est.yaw_rad), math.sin(est.yaw_rad)
        x = np.array([est.x_world_m + c * e1 - s * e2, est.y_world_m + s * e1 + c * e2])
        vb = np.array([est.surge_mps - e2 * est.yaw_rate_rps, est.sway_mps + e1 * est.yaw_rate_rps])
        return x, np.array([c * vb[0] - s * vb[1], s * vb[0] + c * vb[1]])

    def _target(self, mission: MissionPlan, index: int) -> tuple[float, float]:
        """Where the control point must go for the hull centre to reach waypoint ``index``."""
        x, y = mission.waypoints_world_m[index]
        if mission.berth_yaw_rad is not None and index == len(mission.waypoints_world_m) - 1:
            yaw = mission.berth_yaw_rad
            e1, e2 = self.follower.eps1_m, self.follower.eps2_m
            return (
                x + math.cos(yaw) * e1 - math.sin(yaw) * e2,
                y + math.sin(yaw) * e1 + math.cos(yaw) * e2,
            )
        return x, y

    def _near(self, obstacles: ObstacleArray | None, x: np.ndarray) -> ObstacleArray:
        """The obstacles the planner considers: the closest ``max_obstacles`` within reach."""
        if obstacles is None:
            return ObstacleArray(0.0)
        reach = self.options.horizon_m * 1.5
        near = [
            o
            for o in obstacles.obstacles
            if math.hypot(o.x_world_m - x[0], o.y_world_m - x[1]) < reach
        ]
        # the map sorts them closest first
        return ObstacleArray(obstacles.stamp_s, tuple(near[: self.options.max_obstacles]))

    def _polygons(self, near: ObstacleArray) -> tuple[MovingPolygon, ...]:
        return tuple(circumscribed_octagon(e) for e in self.ellipses_for(near))

    def _obstacles_changed(
        self,
        state: _OuterState,
        near: ObstacleArray,
        t_s: float,
    ) -> bool:
        by_id = {o.id: o for o in near.obstacles}
        if set(by_id) != set(state.planned_obstacles):
            return True
        dt = t_s - state.planned_at_s
        for oid, (x0, y0, moving) in state.planned_obstacles.items():
            o = by_id[oid]
            vx, vy = (o.vx_world_mps, o.vy_world_mps) if moving else (0.0, 0.0)
            if math.hypot(x0 + vx * dt - o.x_world_m, y0 + vy * dt - o.y_world_m) > (
                self.options.moved_m
            ):
                return True
        return False

    def _plan(
        self,
        t_s: float,
        state: _OuterState,
        est: Odometry,
        obstacles: ObstacleArray | None,
        out: dict[str, object],
    ) -> None:
        """One planning attempt, with the fallbacks of the module docstring."""
        x, v = self._control_point_state(est)
        near = self._near(obstacles, x)
        clearance = self.options.safety_distance_m + START_MARGIN_M
        shrunk = (clear_of_start(p, x, clearance) for p in self._polygons(near))
        polygons = tuple(p for p in shrunk if p is not None)
        mission = state.mission
        targets = [self._target(mission, i) for i in range(len(mission.waypoints_world_m))]
        leg = local_goal(
            x,
            targets,
            state.waypoint_index,
            mission.stop_at,
            mission.speeds_mps,
            self.options.horizon_m,
            polygons,
            self.options.safety_distance_m,
        )
        # T from the length of the collision-free route at the leg's speed
        route = guess_route(x, leg.goal_world_m, polygons, self.options.safety_distance_m)
        goal_velocity = leg.goal_velocity_world_mps
        if not leg.final and len(route) > 2:
            # a horizon goal behind an obstacle is passed in the direction the route arrives in
            last = route[-1] - route[-2]
            goal_velocity = last / max(float(np.hypot(*last)), 1e-9) * leg.speed_mps
        duration = nominal_duration(
            route,
            leg.speed_mps,
            float(np.hypot(*v)),
            float(np.hypot(*goal_velocity)),
            self.planner.params.max_accel_mps2,
        )
        problem = PlanningProblem(
            x,
            v,
            leg.goal_world_m,
            goal_velocity,
            polygons,
            self.options.safety_distance_m,
            duration,
            route,
        )
        warm = state.plan if state.plan is not None and not state.holding else None
        result = self.planner.solve(problem, warm_from=warm)
        if not result.usable and result.warm:
            result = self.planner.solve(problem)  # a cold start from the visibility guess
        fallback = "none"
        if not result.usable:
            problem = shorter_problem(problem, leg.speed_mps, self.planner.params.max_accel_mps2)
            result = self.planner.solve(problem)
            fallback = "shorter"
        kept = (
            not result.usable
            and state.path is not None  # not holding
            and state.plan is not None
            and state.problem is not None
            and self.planner.verify(
                state.plan.control_points_world_m,
                replace(state.problem, obstacles=polygons),
                time_offset_s=state.gamma,
            ).ok
        )
        standing = np.tile(x, (self.planner.B0.shape[1], 1))  # a path that stays at x
        if not result.usable and not kept and not self.planner.verify(standing, problem).ok:
            # no path clears the boats' predicted motion, and one would come at the vessel
            # holding where it is: a path around where they are now, which the safety filter
            # (it knows their velocity) guards, rather than stopping in the way
            still = tuple(MovingPolygon(p.vertices_world_m, np.zeros(2)) for p in polygons)
            problem = replace(problem, obstacles=still)
            result = self.planner.solve(problem)
            fallback = "static"
        if result.usable:
            state.path_id += 1
            msg = result.to_message(state.path_id, t_s, self.planner.params.degree)
            state.path, state.plan, state.problem, state.leg = (
                PathEvaluator.from_message(msg),
                result,
                problem,
                leg if fallback == "none" else replace(leg, final=False),  # a halfway goal
            )
            state.gamma = 0.0  # a new path resets gamma
            state.planned_at_s = t_s
            moving = fallback != "static"
            state.planned_obstacles = {
                o.id: (o.x_world_m, o.y_world_m, moving) for o in near.obstacles
            }
            state.holding = False
            out[PATH] = msg
        elif kept:
            fallback = "kept"
        else:
            fallback = "hold"
            state.holding = True
            state.path = None
        # after a failure the next attempt waits retry_s; after a success it may come at once
        state.next_attempt_s = t_s if result.usable else t_s + self.options.retry_s
        out[PLANNER] = PlannerStatus(
            t_s,
            state.path_id,
            result.solve_ms,
            result.solver_status,
            result.usable,
            fallback,
            result.warm,
        )

    # --------------------------------------------------------------------------------- step
    def step(self, t_s: float, state: _OuterState, inputs: Inputs) -> Step[_OuterState]:
        est: Odometry | None = inputs.last(STATE)
        if est is None:
            return Step(state)
        out: dict[str, object] = {}
        obstacles: ObstacleArray | None = inputs.last(OBSTACLES)
        replan = state.path is None and not state.holding
        for goal in inputs.new.get(GOAL, ()):
            n = len(goal.waypoints_world_m)
            speed = state.mission.speeds_mps[-1] if state.mission.speeds_mps else 1.0
            radius = state.mission.radii_m[0] if state.mission.radii_m else 5.0
            state.mission = MissionPlan(
                goal.waypoints_world_m, (False,) * (n - 1) + (True,), (speed,) * n, (radius,) * n
            )
            state.waypoint_index, state.finished, replan = 0, n == 0, True
        mission = state.mission
        while not state.finished:
            wx, wy = mission.waypoints_world_m[state.waypoint_index]
            radius = mission.radii_m[state.waypoint_index]
            close = math.hypot(est.x_world_m - wx, est.y_world_m - wy) <= radius
            is_berth = (
                mission.berth_yaw_rad is not None
                and state.waypoint_index == len(mission.waypoints_world_m) - 1
            )
            if not close or (is_berth and abs(est.surge_mps) > self.options.berth_speed_mps):
                break
            if is_berth and mission.berth_yaw_rad is not None:
                heading_error = wrap_angle(mission.berth_yaw_rad - est.yaw_rad)
                if abs(heading_error) > self.options.berth_heading_tolerance_rad:
                    # at rest on the berth: turn on the spot onto its heading, then finish
                    turn = max(-0.2, min(0.2, 0.5 * heading_error))
                    out[CMD_NOMINAL] = _twist(t_s, 0.0, turn)
                    out[MISSION] = MissionStatus(t_s, state.waypoint_index, False, 0.0, state.gamma)
                    return Step(state, out)
            state.waypoint_index += 1
            state.finished = state.waypoint_index == len(mission.waypoints_world_m)
            replan = True
        if not state.finished:
            if self.options.planner == "waypoints":
                if state.path is None or replan:
                    self._waypoint_path(t_s, state, est, out)
            else:
                x, _ = self._control_point_state(est)
                near = self._near(obstacles, x)
                if state.path is not None and state.problem is not None and state.leg is not None:
                    replan = replan or self._obstacles_changed(state, near, t_s)
                    used = state.gamma / max(state.problem.duration_s, 1e-9)
                    replan = replan or (not state.leg.final and used > self.options.renew_fraction)
                if state.holding and t_s >= state.next_attempt_s:
                    replan = True
                if replan and t_s >= state.next_attempt_s:
                    self._plan(t_s, state, est, obstacles, out)
        error = 0.0
        if state.finished or state.path is None:
            cmd = FollowerCommand(0.0, 0.0, 0.0, (0.0, 0.0))
        else:
            cmd = follow_path(
                est.x_world_m, est.y_world_m, est.yaw_rad, state.gamma, state.path, self.follower
            )
            state.gamma += cmd.gamma_rate / self.rate_hz
            error = cmd.error_norm_m
        out[CMD_NOMINAL] = _twist(t_s, cmd.surge_mps, cmd.yaw_rate_rps)
        out[MISSION] = MissionStatus(t_s, state.waypoint_index, state.finished, error, state.gamma)
        return Step(state, out)

    def _waypoint_path(
        self, t_s: float, state: _OuterState, est: Odometry, out: dict[str, object]
    ) -> None:
        state.path_id += 1
        mission = state.mission
        msg = waypoint_path(
            (est.x_world_m, est.y_world_m),
            list(mission.waypoints_world_m[state.waypoint_index :]),
            mission.speeds_mps[state.waypoint_index],
            state.path_id,
            t_s,
        )
        state.path = PathEvaluator.from_message(msg)
        state.gamma = 0.0
        out[PATH] = msg
