"""Berthing: at rest on the berth, turn on the spot onto the berth's heading.

At rest, the control-point law of eq. 12 sets the heading only through the last centimetres of
lateral error, which is not good enough alongside; once the hull centre is on the berth and
slow (seahelm.planning.mission), the yaw-rate command is instead the proportional turn

    omega = clip(k_psi wrap(psi_berth - psi), -omega_max, omega_max),  surge 0,

until the heading is within the mission's tolerance.
"""

from __future__ import annotations

from dataclasses import dataclass

from seahelm.geometry import wrap_angle

__all__ = ["BerthingParams", "turn_rate_rps"]


@dataclass(frozen=True, slots=True)
class BerthingParams:
    """k_psi [1/s] and omega_max [rad/s] of the turn on the spot; built from the scenario's
    ``control.path_following``."""

    heading_gain_per_s: float
    max_turn_rate_rps: float


def turn_rate_rps(berth_yaw_rad: float, yaw_rad: float, params: BerthingParams) -> float:
    """The yaw-rate command that turns the vessel on the spot onto ``berth_yaw_rad``."""
    heading_error = wrap_angle(berth_yaw_rad - yaw_rad)
    limit = params.max_turn_rate_rps
    return max(-limit, min(limit, params.heading_gain_per_s * heading_error))
