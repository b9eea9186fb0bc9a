"""Path planning node (report IV-A): the mission's progress, and a new B-spline path when one is
due (seahelm.planning.replanning), for the path follower.

With a spline planner, each attempt's status goes on ``/seahelm/planner``; without one (the
scenario's ``planner.kind: waypoints``) the path is the plain spline through the waypoints, and
only the safety filter avoids obstacles. Every step, ``/seahelm/progress`` tells the follower
which path to follow (none while holding), or to turn on the spot onto the berth's heading.
How far along its path the follower is (gamma) comes back on ``/seahelm/mission``.
Within a window of ``forced_failures`` (the scenario's ``control.planner.faults``) every
attempt's solves fail on purpose and its status says so (``FORCED_FAILURE``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from seahelm.control.path_following import (
    PathFollowingParams,
    control_point,
    control_point_velocity,
)
from seahelm.messages import (
    BSplinePath,
    MissionGoal,
    MissionProgress,
    MissionStatus,
    ObstacleArray,
    Odometry,
    PlannerStatus,
)
from seahelm.nodes import GOAL, MISSION, OBSTACLES, PATH, PLANNER, PROGRESS, STATE
from seahelm.planning import replanning
from seahelm.planning.keep_out import KeepOut
from seahelm.planning.mission import ArrivalParams, MissionPlan, advance, mission_from_goal
from seahelm.planning.replanning import ReplanningParams, ReplanState
from seahelm.planning.spline_planner import SplinePlanner
from seahelm.planning.waypoint_path import waypoint_path
from seahelm.runtime.node import Inputs, Node, Step

__all__ = ["PathPlannerNode"]


@dataclass(slots=True)
class _PlannerState:
    mission: MissionPlan
    waypoint_index: int = 0
    finished: bool = False
    replan: ReplanState = field(default_factory=ReplanState)
    waypoint_path: bool = False  # the plain waypoint spline is being followed


class PathPlannerNode(Node[_PlannerState]):
    """``planner`` None: the plain waypoint spline instead of the spline planner;
    ``forced_failures``: (start_s, end_s) windows, ``start_s <= t < end_s``, in which every
    planning attempt fails."""

    def __init__(
        self,
        mission: MissionPlan,
        follower: PathFollowingParams,
        planner: SplinePlanner | None,
        replanning: ReplanningParams,
        arrival: ArrivalParams,
        keep_out: KeepOut,
        rate_hz: float,
        forced_failures: tuple[tuple[float, float], ...] = (),
    ) -> None:
        self.name, self.rate_hz = "path_planner", rate_hz
        self.inputs = {
            STATE: Odometry,
            OBSTACLES: ObstacleArray,
            GOAL: MissionGoal,
            MISSION: MissionStatus,
        }
        self.optional_inputs = frozenset({GOAL, OBSTACLES, MISSION})
        self.outputs = {PATH: BSplinePath, PLANNER: PlannerStatus, PROGRESS: MissionProgress}
        self.mission, self.follower, self.planner = mission, follower, planner
        self.params, self.arrival, self.keep_out = replanning, arrival, keep_out
        self.forced_failures = forced_failures

    def initial_state(self, rng: np.random.Generator) -> _PlannerState:
        return _PlannerState(self.mission)

    def step(self, t_s: float, state: _PlannerState, inputs: Inputs) -> Step[_PlannerState]:
        est: Odometry | None = inputs.last(STATE)
        if est is None:
            return Step(state)
        following = state.waypoint_path or state.replan.current is not None
        requested = not following and not state.replan.holding
        for goal in inputs.new.get(GOAL, ()):
            state.mission = mission_from_goal(state.mission, goal.waypoints_world_m)
            state.waypoint_index, state.finished, requested = 0, not goal.waypoints_world_m, True
        progress = advance(state.mission, state.waypoint_index, state.finished, est, self.arrival)
        state.waypoint_index, state.finished = progress.waypoint_index, progress.finished
        requested = requested or progress.advanced
        out: dict[str, object] = {}
        if progress.turn_to_yaw_rad is None and not state.finished:
            if self.planner is None:
                if not state.waypoint_path or requested:
                    out[PATH] = self._waypoint_path(t_s, state, est)
            else:
                out = self._plan(t_s, state, est, inputs, requested)
        following = state.waypoint_path or state.replan.current is not None
        out[PROGRESS] = MissionProgress(
            t_s,
            state.waypoint_index,
            state.finished,
            state.replan.path_id if following else -1,
            progress.turn_to_yaw_rad,
        )
        return Step(state, out)

    def _plan(
        self, t_s: float, state: _PlannerState, est: Odometry, inputs: Inputs, requested: bool
    ) -> dict[str, object]:
        assert self.planner is not None
        f, mission = self.follower, state.mission
        x = control_point(est.x_world_m, est.y_world_m, est.yaw_rad, f)
        v = control_point_velocity(est.surge_mps, est.sway_mps, est.yaw_rate_rps, est.yaw_rad, f)
        targets = list(mission.waypoints_world_m)  # for the control point; at a berth, that
        if mission.berth_yaw_rad is not None:  # of the hull lying on the berth's heading
            targets[-1] = control_point(*targets[-1], mission.berth_yaw_rad, f)
        obstacles: ObstacleArray | None = inputs.last(OBSTACLES)
        current, status = state.replan.current, inputs.last(MISSION)
        gamma = 0.0  # the follower's gamma on the current path (none yet: it has just begun)
        if current is not None and status is not None and status.stamp_s >= current.planned_at_s:
            gamma = status.gamma
        seen = obstacles.obstacles if obstacles is not None else ()
        now = replanning.Situation(
            t_s, np.array(x), np.array(v), mission, targets, state.waypoint_index, seen, gamma
        )
        forced = any(t0 <= t_s < t1 for t0, t1 in self.forced_failures)
        state.replan, path, attempt = replanning.plan_step(
            self.planner, self.params, self.keep_out, state.replan, now, requested, forced
        )
        out: dict[str, object] = {PATH: path} if path is not None else {}
        return out | ({PLANNER: attempt} if attempt is not None else {})

    def _waypoint_path(self, t_s: float, state: _PlannerState, est: Odometry) -> BSplinePath:
        mission, i = state.mission, state.waypoint_index
        state.replan = replace(state.replan, path_id=state.replan.path_id + 1)
        state.waypoint_path = True
        start = (est.x_world_m, est.y_world_m)
        waypoints = list(mission.waypoints_world_m[i:])
        return waypoint_path(start, waypoints, mission.speeds_mps[i], state.replan.path_id, t_s)
