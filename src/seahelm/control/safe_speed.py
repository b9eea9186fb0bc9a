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
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, ClassVar

from pydantic import ConfigDict, Field

__all__ = ["SafeSpeedParams", "safe_speed_mps"]


@dataclass(frozen=True, slots=True)
class SafeSpeedParams:
    """The safe-speed rule (scenario ``control.safety.safe_speed``); ``blind_after_s`` 0
    switches it off."""

    __pydantic_config__: ClassVar[ConfigDict] = ConfigDict(extra="forbid", allow_inf_nan=False)

    blind_after_s: Annotated[float, Field(ge=0.0, le=3600.0)] = 2.0
    sight_m: Annotated[float, Field(gt=0.0, le=1e4)] = 100.0
    unseen_speed_mps: Annotated[float, Field(ge=0.0, le=50.0)] = 1.5
    decel_mps2: Annotated[float, Field(gt=0.0, le=50.0)] = 0.2


def safe_speed_mps(blind_s: float, surge_max_mps: float, params: SafeSpeedParams) -> float:
    """The highest surge speed [m/s] from which the vessel stops within the water it last knew
    to be free, ``blind_s`` seconds after its last perception update (``inf`` while it sees)."""
    if params.blind_after_s == 0.0 or blind_s <= params.blind_after_s:
        return math.inf
    free_m = params.sight_m - (surge_max_mps + params.unseen_speed_mps) * blind_s
    return math.sqrt(2.0 * params.decel_mps2 * max(free_m, 0.0))
