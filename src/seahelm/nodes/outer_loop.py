"""Outer loop node (report IV-A/IV-B): the path through the mission and the nominal command.

A path is planned when the first state estimate arrives and again whenever a new mission arrives
on ``/seahelm/goal`` (optional: the scenario's waypoints are the first mission); a new path resets
gamma to 0. Waypoint i counts as reached when the estimated position comes within
``goal_radius_m`` of it; after the last one the command is zero (goal reached means stop).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from seahelm.control.path_following import FollowerCommand, PathFollowingParams, follow_path
from seahelm.messages import (
    BSplinePath,
    Header,
    MissionGoal,
    MissionStatus,
    Odometry,
    Twist,
    TwistStamped,
    Vector3,
)
from seahelm.nodes import CMD_NOMINAL, GOAL, MISSION, PATH, STATE
from seahelm.planning.path import PathEvaluator
from seahelm.planning.waypoint_path import waypoint_path
from seahelm.runtime.node import Inputs, Node, Step

__all__ = ["OuterLoopNode"]


@dataclass(slots=True)
class _OuterState:
    waypoints: tuple[tuple[float, float], ...]
    path: PathEvaluator | None = None
    path_id: int = -1
    gamma: float = 0.0
    waypoint_index: int = 0
    finished: bool = False


def _twist(t_s: float, surge: float, yaw_rate: float) -> TwistStamped:
    return TwistStamped(
        Header(t_s, "base_link"), Twist(Vector3(surge, 0.0, 0.0), Vector3(0.0, 0.0, yaw_rate))
    )


class OuterLoopNode(Node[_OuterState]):
    def __init__(
        self,
        waypoints_world_m: tuple[tuple[float, float], ...],
        cruise_speed_mps: float,
        goal_radius_m: float,
        params: PathFollowingParams,
        rate_hz: float = 10.0,
    ) -> None:
        self.name = "outer_loop"
        self.rate_hz = rate_hz
        self.inputs = {STATE: Odometry, GOAL: MissionGoal}
        self.optional_inputs = frozenset({GOAL})
        self.outputs = {PATH: BSplinePath, CMD_NOMINAL: TwistStamped, MISSION: MissionStatus}
        self.waypoints = waypoints_world_m
        self.cruise_speed_mps = cruise_speed_mps
        self.goal_radius_m = goal_radius_m
        self.params = params

    def initial_state(self, rng: np.random.Generator) -> _OuterState:
        return _OuterState(self.waypoints)

    def step(self, t_s: float, state: _OuterState, inputs: Inputs) -> Step[_OuterState]:
        est: Odometry | None = inputs.last(STATE)
        if est is None:
            return Step(state)
        out: dict[str, object] = {}
        for goal in inputs.new.get(GOAL, ()):
            state.waypoints, state.waypoint_index = goal.waypoints_world_m, 0
            state.finished = not goal.waypoints_world_m
            state.path = None
        while not state.finished:
            wx, wy = state.waypoints[state.waypoint_index]
            if math.hypot(est.x_world_m - wx, est.y_world_m - wy) > self.goal_radius_m:
                break
            state.waypoint_index += 1
            state.finished = state.waypoint_index == len(state.waypoints)
        if state.path is None and not state.finished:
            state.path_id += 1
            msg = waypoint_path(
                (est.x_world_m, est.y_world_m),
                list(state.waypoints[state.waypoint_index :]),
                self.cruise_speed_mps,
                state.path_id,
                t_s,
            )
            state.path = PathEvaluator.from_message(msg)
            state.gamma = 0.0  # a new path resets gamma
            out[PATH] = msg
        error = 0.0
        if state.finished or state.path is None:
            cmd = FollowerCommand(0.0, 0.0, 0.0, (0.0, 0.0))
        else:
            cmd = follow_path(
                est.x_world_m, est.y_world_m, est.yaw_rad, state.gamma, state.path, self.params
            )
            state.gamma += cmd.gamma_rate / self.rate_hz
            error = cmd.error_norm_m
        out[CMD_NOMINAL] = _twist(t_s, cmd.surge_mps, cmd.yaw_rate_rps)
        out[MISSION] = MissionStatus(t_s, state.waypoint_index, state.finished, error, state.gamma)
        return Step(state, out)
