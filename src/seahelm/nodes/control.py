"""Safety control and inner-loop nodes (report IV-C and IV-D)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from seahelm.control.inner_loop import InnerLoopController
from seahelm.control.path_following import PathFollowingParams, control_point
from seahelm.control.safe_speed import SafeSpeedParams, blind_yaw_rate_rps, safe_speed_mps
from seahelm.control.safety_filter import SafetyFilterParams, filter_command
from seahelm.interface import NJORD, BoundarySigns, force_message
from seahelm.messages import (
    GeneralizedForce,
    Header,
    ObstacleArray,
    Odometry,
    SafetyStatus,
    Twist,
    TwistStamped,
    Vector3,
)
from seahelm.nodes import CMD_NOMINAL, CMD_SAFE, FORCE, OBSTACLES, SAFETY, STATE
from seahelm.planning.keep_out import KeepOut, SafetyEllipse, ellipses_for
from seahelm.runtime.node import Inputs, Node, Step

__all__ = ["InnerLoopNode", "SafetyNode"]


@dataclass(slots=True)
class _SafetyState:
    obstacles: ObstacleArray | None = None
    ellipses: tuple[SafetyEllipse, ...] = ()
    blind_yaw_rad: float | None = None  # the heading held while blind (None: seeing)


class SafetyNode(Node[_SafetyState]):
    """Filters the nominal command through the CBF-QP (eq. 15) against the keep-out ellipse
    of every known obstacle (seahelm.planning.keep_out); blind, at the safe speed on a
    starboard alteration (seahelm.control.safe_speed)."""

    def __init__(
        self,
        params: SafetyFilterParams,
        follower: PathFollowingParams,
        keep_out: KeepOut,
        rate_hz: float = 10.0,
        *,
        safe_speed: SafeSpeedParams,
    ) -> None:
        self.name = "safety_control"
        self.safe_speed = safe_speed
        self.rate_hz = rate_hz
        self.inputs = {STATE: Odometry, OBSTACLES: ObstacleArray, CMD_NOMINAL: TwistStamped}
        self.outputs = {CMD_SAFE: TwistStamped, SAFETY: SafetyStatus}
        self.params = params
        self.follower = follower
        self.eps_body_m = np.array([follower.eps1_m, follower.eps2_m])
        self.keep_out = keep_out

    def initial_state(self, rng: np.random.Generator) -> _SafetyState:
        return _SafetyState()

    def step(self, t_s: float, state: _SafetyState, inputs: Inputs) -> Step[_SafetyState]:
        est: Odometry | None = inputs.last(STATE)
        nominal: TwistStamped | None = inputs.last(CMD_NOMINAL)
        if est is None or nominal is None:
            return Step(state)
        obstacles: ObstacleArray | None = inputs.last(OBSTACLES)
        if obstacles is not None and obstacles is not state.obstacles:
            state.obstacles = obstacles
            state.ellipses = ellipses_for(obstacles.obstacles, self.keep_out)
        x_eps = np.array(control_point(est.x_world_m, est.y_world_m, est.yaw_rad, self.follower))
        vn, wn = nominal.twist.linear.x, nominal.twist.angular.z
        params = self.params
        sensed_s = obstacles.sensed_s if obstacles is not None else None
        cap = safe_speed_mps(
            t_s - (sensed_s if sensed_s is not None else 0.0), params.surge_max_mps, self.safe_speed
        )
        if cap < params.surge_max_mps:
            params = replace(params, surge_max_mps=cap)
        if math.isinf(cap) or self.safe_speed.blind_alteration_deg == 0.0:
            state.blind_yaw_rad = None
        else:  # blind: a starboard alteration held (seahelm.control.safe_speed)
            if state.blind_yaw_rad is None:
                turn = math.radians(self.safe_speed.blind_alteration_deg)
                state.blind_yaw_rad = est.yaw_rad - turn
            wn = blind_yaw_rate_rps(
                est.yaw_rad, state.blind_yaw_rad, params.yaw_rate_max_rps, self.safe_speed
            )
        result = filter_command(vn, wn, x_eps, est.yaw_rad, self.eps_body_m, state.ellipses, params)
        cmd = TwistStamped(
            Header(t_s, "base_link"),
            Twist(Vector3(result.surge_mps, 0.0, 0.0), Vector3(0.0, 0.0, result.yaw_rate_rps)),
        )
        status = SafetyStatus(
            t_s,
            result.active,
            result.barrier_values,
            result.status,
            vn,
            wn,
            cap if cap < self.params.surge_max_mps else None,
        )
        return Step(state, {CMD_SAFE: cmd, SAFETY: status})


class InnerLoopNode(Node[Any]):
    """Velocity command -> generalized force on ``/force_control`` (MRAC or PI, eq. 16-17)."""

    def __init__(
        self,
        controller: InnerLoopController[Any],
        rate_hz: float = 20.0,
        signs: BoundarySigns = NJORD,
    ) -> None:
        self.name = "inner_loop"
        self.signs = signs
        self.rate_hz = rate_hz
        self.inputs = {CMD_SAFE: TwistStamped, STATE: Odometry}
        self.outputs = {FORCE: GeneralizedForce}
        self.controller = controller

    def initial_state(self, rng: np.random.Generator) -> Any:
        return None  # the controller's, from the first estimate (the vessel may be under way)

    def step(self, t_s: float, state: Any, inputs: Inputs) -> Step[Any]:
        cmd: TwistStamped | None = inputs.last(CMD_SAFE)
        est: Odometry | None = inputs.last(STATE)
        if cmd is None or est is None:
            return Step(state, {FORCE: GeneralizedForce()})
        if state is None:  # a reference model started at rest would brake a moving vessel
            state = self.controller.initial_state(est.surge_mps, est.yaw_rate_rps)
        out = self.controller.step(
            state,
            cmd.twist.linear.x,
            cmd.twist.angular.z,
            est.surge_mps,
            est.yaw_rate_rps,
            1.0 / self.rate_hz,
        )
        force = force_message(out.surge_force_n, 0.0, out.yaw_moment_nm, self.signs)
        return Step(out.state, {FORCE: force})
