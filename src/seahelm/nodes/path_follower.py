"""Path following node (report IV-B): the nominal velocity command along the planner's path.

The control-point law of eq. 8-12 (seahelm.control.path_following) follows the path that
``/seahelm/progress`` names; a new path on ``/seahelm/path`` resets gamma to 0. While the
planner names none (holding) and after the mission the command is zero; at rest on the berth,
the vessel turns on the spot onto the berth's heading (seahelm.control.berthing). Progress,
path error and gamma go on ``/seahelm/mission``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from seahelm.control.berthing import BerthingParams, turn_rate_rps
from seahelm.control.path_following import PathFollowingParams, follow_path
from seahelm.messages import (
    BSplinePath,
    Header,
    MissionProgress,
    MissionStatus,
    Odometry,
    Twist,
    TwistStamped,
    Vector3,
)
from seahelm.nodes import CMD_NOMINAL, MISSION, PATH, PROGRESS, STATE
from seahelm.planning.path import PathEvaluator
from seahelm.runtime.node import Inputs, Node, Step

__all__ = ["PathFollowerNode"]


@dataclass(slots=True)
class _FollowerState:
    path: PathEvaluator | None = None
    path_id: int = -1
    gamma: float = 0.0


def _twist(t_s: float, surge_mps: float, yaw_rate_rps: float) -> TwistStamped:
    return TwistStamped(
        Header(t_s, "base_link"),
        Twist(Vector3(surge_mps, 0.0, 0.0), Vector3(0.0, 0.0, yaw_rate_rps)),
    )


class PathFollowerNode(Node[_FollowerState]):
    def __init__(
        self, follower: PathFollowingParams, berthing: BerthingParams, rate_hz: float
    ) -> None:
        self.name = "path_follower"
        self.rate_hz = rate_hz
        self.inputs = {STATE: Odometry, PATH: BSplinePath, PROGRESS: MissionProgress}
        self.outputs = {CMD_NOMINAL: TwistStamped, MISSION: MissionStatus}
        self.follower = follower
        self.berthing = berthing

    def initial_state(self, rng: np.random.Generator) -> _FollowerState:
        return _FollowerState()

    def step(self, t_s: float, state: _FollowerState, inputs: Inputs) -> Step[_FollowerState]:
        est: Odometry | None = inputs.last(STATE)
        progress: MissionProgress | None = inputs.last(PROGRESS)
        if est is None or progress is None:
            return Step(state)
        for path in inputs.new.get(PATH, ()):
            state.path, state.path_id = PathEvaluator.from_message(path), path.id
            state.gamma = 0.0  # a new path resets gamma
        reached = progress.waypoints_reached
        if progress.turn_to_yaw_rad is not None:
            turn = turn_rate_rps(progress.turn_to_yaw_rad, est.yaw_rad, self.berthing)
            status = MissionStatus(t_s, reached, False, 0.0, state.gamma)
            return Step(state, {CMD_NOMINAL: _twist(t_s, 0.0, turn), MISSION: status})
        surge, yaw_rate, error = 0.0, 0.0, 0.0
        if not progress.finished and state.path is not None and state.path_id == progress.path_id:
            cmd = follow_path(
                est.x_world_m, est.y_world_m, est.yaw_rad, state.gamma, state.path, self.follower
            )
            state.gamma += cmd.gamma_rate / self.rate_hz
            surge, yaw_rate, error = cmd.surge_mps, cmd.yaw_rate_rps, cmd.error_norm_m
        status = MissionStatus(t_s, reached, progress.finished, error, state.gamma)
        return Step(state, {CMD_NOMINAL: _twist(t_s, surge, yaw_rate), MISSION: status})
