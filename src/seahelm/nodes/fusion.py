"""Sensor fusion node (report II): Njord's ``/nav/pose`` and ``/nav/twist`` in, state out.

The Njord conventions end here: latitude/longitude become ENU metres about the scenario origin
(pymap3d), the heading in degrees clockwise from north becomes yaw counter-clockwise from east,
and the twist's sway and yaw rate take seahelm's signs (:mod:`seahelm.interface`).
Messages are fused in the order of their stamps; a NaN or gated measurement is skipped by the
filter (see seahelm.estimation.ekf), a dropout leaves the filter predicting on what remains.
The filter's counts of ignored measurements and re-initialisations, and the node's of repeats,
go out on ``/seahelm/fusion`` when one of them changes (``summary.json`` reports the last).

A hung receiver or driver sends its last message again under new stamps. A fix whose latitude,
longitude and heading are all exactly the previous fix's, or a twist whose three components
are the previous twist's, is such a repeat (a noisy sensor does not repeat three floats): it is
skipped and counted (``stale``), so the filter dead-reckons through a frozen sensor as through
a dropout. Without the check, a frozen GNSS fix on a vessel under way pulled the estimate back
until the gate rejected it, and after ``max_consecutive_rejections`` the filter re-initialised
on the stale fix: 50 m off after 30 s at 2.5 m/s (paper-single-obstacle, fix frozen 60-120 s).
A source without noise (a simulator's) repeats itself rightly while what it measures holds
still; its repeats are skipped too, which costs only the shrinking of the covariance they
would have brought.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from seahelm.estimation import ekf
from seahelm.geometry import GeodeticOrigin, yaw_from_heading_deg
from seahelm.interface import NJORD, BoundarySigns, body_velocity
from seahelm.messages import FusionStatus, Odometry, PoseStamped, TwistStamped
from seahelm.nodes import FUSION, POSE, STATE, TWIST
from seahelm.runtime.node import Inputs, Node, Step

__all__ = ["FusionNode", "FusionNodeState"]


@dataclass(frozen=True, slots=True)
class FusionNodeState:
    """The filter and the last values received per topic (to tell a repeat)."""

    filter: ekf.FusionState
    last_pose: tuple[float, float, float] | None = None
    last_twist: tuple[float, float, float] | None = None
    stale: int = 0


def _repeats(values: tuple[float, ...], last: tuple[float, ...] | None) -> bool:
    """Whether ``values`` are ``last`` to the bit: a frozen sensor's repeat (a NaN is no
    repeat, however often it comes: the filter refuses and counts each)."""
    return values == last and all(math.isfinite(v) for v in values)


class FusionNode(Node[FusionNodeState]):
    def __init__(
        self,
        origin: GeodeticOrigin,
        params: ekf.FusionParams,
        rate_hz: float = 10.0,
        signs: BoundarySigns = NJORD,
    ) -> None:
        self.name = "sensor_fusion"
        self.rate_hz = rate_hz
        self.inputs = {POSE: PoseStamped, TWIST: TwistStamped}
        self.outputs = {STATE: Odometry, FUSION: FusionStatus}
        self.origin = origin
        self.params = params
        self.signs = signs

    def initial_state(self, rng: np.random.Generator) -> FusionNodeState:
        return FusionNodeState(ekf.initial_state(self.params))

    def step(self, t_s: float, state: FusionNodeState, inputs: Inputs) -> Step[FusionNodeState]:
        p = self.params
        f = state.filter
        last_pose, last_twist, stale = state.last_pose, state.last_twist, state.stale
        messages: list[PoseStamped | TwistStamped] = [*inputs.new[POSE], *inputs.new[TWIST]]
        messages.sort(key=lambda m: m.header.stamp_s)
        for msg in messages:
            if isinstance(msg, PoseStamped):
                values = (msg.position.x, msg.position.y, msg.position.z)
                repeat, last_pose = _repeats(values, last_pose), values
            else:
                values = body_velocity(msg, self.signs)
                repeat, last_twist = _repeats(values, last_twist), values
            if repeat:
                stale += 1
                continue
            f = ekf.predict(f, msg.header.stamp_s, p)
            if isinstance(msg, PoseStamped):
                lat, lon, heading = values
                x, y = (
                    self.origin.to_enu(lat, lon)
                    if math.isfinite(lat) and math.isfinite(lon)
                    else (math.nan, math.nan)  # the filter refuses and counts it
                )
                f = ekf.update_position(f, x, y, p)
                f = ekf.update_heading(
                    f, yaw_from_heading_deg(heading) if math.isfinite(heading) else math.nan, p
                )
            else:
                f = ekf.update_body_velocity(f, *values, p)
        if f.initialised:
            f = ekf.predict(f, t_s, p)
        out: dict[str, object] = {STATE: ekf.to_odometry(f)} if f.initialised else {}
        counts = (f.rejected, f.resets, stale)
        if counts != (state.filter.rejected, state.filter.resets, state.stale):
            out[FUSION] = FusionStatus(t_s, *counts)
        return Step(FusionNodeState(f, last_pose, last_twist, stale), out)
