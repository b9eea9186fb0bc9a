"""A safe speed while the obstacle sensors are silent (COLREG rule 6 in spirit).

When no perception update has come for longer than ``blind_after_s`` (a silent or hung camera,
a perception node that stopped), the vessel no longer knows that the water ahead is free. What
it last knew: ``sight_m`` of free water ahead at its last update. Since then, that distance has
shrunk by what the vessel may have gone (at most ``surge_max_mps``) and by what a boat it did
not see may have come (at most ``unseen_speed_mps``):

    d_free(t_blind) = sight_m - (surge_max_mps + unseen_speed_mps) * t_blind,

and the vessel must be able to stop within it at its braking deceleration ``decel_mps2``:

    v_max = sqrt(2 * decel_mps2 * max(d_free, 0)).

The cap goes on the safety filter's upper surge bound (eq. 15's input box), so the command stays
as close to the nominal one as the barriers allow; the boats the map still holds are avoided as
ever. It lifts as soon as perception speaks again.

Blind, the vessel also alters course to starboard (COLREG rule 19 d in spirit: in restricted
visibility, no alteration to port for a vessel forward of the beam): it holds the heading it
had when it went blind less ``blind_alteration_deg`` (:func:`blind_yaw_rate_rps`) while it
slows, so that a boat it did not see coming head on, which passes port to port, finds it off
its own track rather than stopped on it (a head-on boat 5 m to port of the track, first seen
at 100 m as the camera fell silent: stopped on its track the vessel was run down). A course
held is no turning in place either: stopped, the path follower's yaw command had swung the bow
25 deg towards the boat.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, ClassVar

from pydantic import ConfigDict, Field

__all__ = ["SafeSpeedParams", "blind_yaw_rate_rps", "safe_speed_mps"]


@dataclass(frozen=True, slots=True)
class SafeSpeedParams:
    """The safe-speed rule (scenario ``control.safety.safe_speed``); ``blind_after_s`` 0
    switches it off."""

    __pydantic_config__: ClassVar[ConfigDict] = ConfigDict(extra="forbid", allow_inf_nan=False)

    blind_after_s: Annotated[float, Field(ge=0.0, le=3600.0)] = 2.0
    sight_m: Annotated[float, Field(gt=0.0, le=1e4)] = 100.0
    unseen_speed_mps: Annotated[float, Field(ge=0.0, le=50.0)] = 1.5
    decel_mps2: Annotated[float, Field(gt=0.0, le=50.0)] = 0.2
    blind_alteration_deg: Annotated[float, Field(ge=0.0, le=90.0)] = 30.0
    #: the heading hold's gain [1/s]: yaw rate per radian off the held heading
    blind_heading_gain_per_s: Annotated[float, Field(gt=0.0, le=10.0)] = 0.5


def safe_speed_mps(blind_s: float, surge_max_mps: float, params: SafeSpeedParams) -> float:
    """The highest surge speed [m/s] from which the vessel stops within the water it last knew
    to be free, ``blind_s`` seconds after its last perception update (``inf`` while it sees)."""
    if params.blind_after_s == 0.0 or blind_s <= params.blind_after_s:
        return math.inf
    free_m = params.sight_m - (surge_max_mps + params.unseen_speed_mps) * blind_s
    return math.sqrt(2.0 * params.decel_mps2 * max(free_m, 0.0))


def blind_yaw_rate_rps(
    yaw_rad: float, held_yaw_rad: float, yaw_rate_max_rps: float, params: SafeSpeedParams
) -> float:
    """The yaw rate [rad/s] that holds ``held_yaw_rad`` (the heading when the vessel went
    blind, less the alteration): proportional, within the filter's yaw-rate bound."""
    error = math.remainder(held_yaw_rad - yaw_rad, 2.0 * math.pi)
    rate = params.blind_heading_gain_per_s * error
    return max(-yaw_rate_max_rps, min(yaw_rate_max_rps, rate))
