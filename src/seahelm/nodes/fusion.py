"""Sensor fusion node (report II): Njord's ``/nav/pose`` and ``/nav/twist`` in, state out.

The Njord conventions end here: latitude/longitude become ENU metres about the scenario origin
(pymap3d), the heading in degrees clockwise from north becomes yaw counter-clockwise from east.
Messages are fused in the order of their stamps; a NaN or gated measurement is skipped by the
filter (see seahelm.estimation.ekf), a dropout leaves the filter predicting on what remains.
"""

from __future__ import annotations

import math

import numpy as np

from seahelm.estimation import ekf
from seahelm.geometry import GeodeticOrigin, yaw_from_heading_deg
from seahelm.messages import Odometry, PoseStamped, TwistStamped
from seahelm.nodes import POSE, STATE, TWIST
from seahelm.runtime.node import Inputs, Node, Step

__all__ = ["FusionNode"]


class FusionNode(Node[ekf.FusionState]):
    def __init__(
        self, origin: GeodeticOrigin, params: ekf.FusionParams, rate_hz: float = 10.0
    ) -> None:
        self.name = "sensor_fusion"
        self.rate_hz = rate_hz
        self.inputs = {POSE: PoseStamped, TWIST: TwistStamped}
        self.outputs = {STATE: Odometry}
        self.origin = origin
        self.params = params

    def initial_state(self, rng: np.random.Generator) -> ekf.FusionState:
        return ekf.initial_state()

    def step(self, t_s: float, state: ekf.FusionState, inputs: Inputs) -> Step[ekf.FusionState]:
        p = self.params
        messages: list[PoseStamped | TwistStamped] = [*inputs.new[POSE], *inputs.new[TWIST]]
        messages.sort(key=lambda m: m.header.stamp_s)
        for msg in messages:
            state = ekf.predict(state, msg.header.stamp_s, p)
            if isinstance(msg, PoseStamped):
                lat, lon, heading = msg.position.x, msg.position.y, msg.position.z
                if math.isfinite(lat) and math.isfinite(lon):
                    x, y = self.origin.to_enu(lat, lon)
                    state = ekf.update_position(state, x, y, p)
                state = ekf.update_heading(
                    state, yaw_from_heading_deg(heading) if math.isfinite(heading) else math.nan, p
                )
            else:
                lin, ang = msg.twist.linear, msg.twist.angular
                state = ekf.update_body_velocity(state, lin.x, lin.y, ang.z, p)
        if not state.initialised:
            return Step(state)
        state = ekf.predict(state, t_s, p)
        return Step(state, {STATE: ekf.to_odometry(state)})
