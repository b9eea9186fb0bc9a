"""How encounters are drawn: DNV trafficgen's definitions, scaled from ships to this vessel.

trafficgen's ``encounter_settings.json`` and ``encounter.assign_beta`` define the field's baseline
families; seahelm keeps their angles and speed ratios and scales their times and sizes:

- the target's relative bearing ``beta`` (clockwise from the own bow) is drawn uniformly in the
  type's sector (``assign_beta``): overtaking stand-on 112.5-247.5 deg (abaft the beam),
  overtaking give-way -67.5-67.5, head-on -5-5, crossing give-way 0-112.5, crossing stand-on
  -247.5-5 (the classification angles of :class:`~seahelm.colreg.encounter.EntryCriteria`);
- the target's speed is a ratio of the own speed drawn uniformly in the type's range
  (``relativeSpeed``): overtaking stand-on 1.5-2, overtaking give-way 0.25-0.75, the others
  0.5-1.5;
- the time to the closest point of approach: trafficgen's 10-30 min for ships at 10-20 kn,
  here 200-300 s for a 3 x 1.5 m vessel at 1 m/s; the closest-approach distance 0 m (a
  collision course: trafficgen's ``maxMeetingDistance`` 0) unless a range is asked;
- targets 12 x 4 m; the own vessel at its cruise speed 1 m/s, from the origin, heading
  ``own_heading_deg`` (90: east, as the bundled scenarios; ``None``: drawn uniformly).

A draw whose geometry has no solution (a slow target cannot reach a collision course from
abeam), or whose target does not classify as its type, or that puts two targets within
``min_separation_m`` of each other (or a target within it of the own vessel at the start), is
drawn again: the accepted draws are the draws of those ranges that give the type, as in
trafficgen, which also re-draws.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from seahelm.colreg.encounter import EncounterType, EntryCriteria
from seahelm.errors import SeahelmError
from seahelm.schema.colreg import Colreg
from seahelm.schema.world import Vessel

__all__ = [
    "FAMILIES",
    "SPEED_RATIO",
    "EncounterSettings",
    "bearing_sector",
    "encounter_settings",
]

#: the five types the generator draws (every EncounterType but no-risk), in trafficgen's order
FAMILIES: tuple[EncounterType, ...] = (
    EncounterType.HEAD_ON,
    EncounterType.OVERTAKING_GIVE_WAY,
    EncounterType.OVERTAKING_STAND_ON,
    EncounterType.CROSSING_GIVE_WAY,
    EncounterType.CROSSING_STAND_ON,
)

#: trafficgen's ``relativeSpeed``: the target's speed over the own vessel's, per type
SPEED_RATIO: dict[EncounterType, tuple[float, float]] = {
    EncounterType.HEAD_ON: (0.5, 1.5),
    EncounterType.OVERTAKING_GIVE_WAY: (0.25, 0.75),
    EncounterType.OVERTAKING_STAND_ON: (1.5, 2.0),
    EncounterType.CROSSING_GIVE_WAY: (0.5, 1.5),
    EncounterType.CROSSING_STAND_ON: (0.5, 1.5),
}


@dataclass(frozen=True, slots=True)
class EncounterSettings:
    """What the generator draws from (the defaults: trafficgen's, scaled; module docstring).
    Ranges are ``(low, high)``, drawn uniformly; a range with ``low == high`` is that value."""

    own_speed_mps: float = 1.0
    own_heading_deg: float | None = 90.0
    target_length_m: float = 12.0
    target_width_m: float = 4.0
    tcpa_s: tuple[float, float] = (200.0, 300.0)
    dcpa_m: tuple[float, float] = (0.0, 0.0)
    speed_ratio: dict[EncounterType, tuple[float, float]] = field(
        default_factory=lambda: dict(SPEED_RATIO)
    )
    criteria: EntryCriteria = field(default_factory=EntryCriteria)
    #: the goal lies own_speed x (the latest closest approach + goal_after_cpa_s) ahead
    goal_after_cpa_s: float = 200.0
    #: the least distance [m] between two targets' centres, on their straight tracks until
    #: the own vessel is due at its goal, and between a target and the own vessel at the start:
    #: two 12 x 4 m hulls whose centres are 12.6 m (their diagonal) apart never touch
    min_separation_m: float = 15.0
    #: draws of one target before the generator gives up
    max_draws: int = 1000
    #: the share of targets that manoeuvre (drawn per target): such a target first sails a
    #: course ``turn_offset_rad`` to either side of its collision course, on which it is no risk
    #: to the own vessel, and turns onto the collision course at ``turn_fraction`` of its tcpa
    manoeuvring: float = 0.0
    turn_fraction: tuple[float, float] = (0.3, 0.7)
    turn_offset_rad: tuple[float, float] = (math.radians(30.0), math.radians(90.0))
    #: no risk on the first leg: its straight-line closest approach to the own vessel (of
    #: ``own_size_m``), between the hulls' circles, at least ``risk_passing_m`` or outside
    #: ``risk_horizon_s`` (the rules' risk of collision: the ``colreg`` section's defaults)
    risk_passing_m: float = field(default_factory=lambda: Colreg().preferred_passing_m)
    risk_horizon_s: float = field(default_factory=lambda: Colreg().horizon_s)
    own_size_m: tuple[float, float] = field(
        default_factory=lambda: (Vessel().length_m, Vessel().width_m)
    )

    def __post_init__(self) -> None:
        for name in ("tcpa_s", "dcpa_m"):
            lo, hi = getattr(self, name)
            if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo <= hi):
                raise ValueError(f"{name}: expected a range low-high with 0 <= low <= high")
        if self.tcpa_s[0] <= 0.0:
            raise ValueError(f"tcpa_s: expected a time after the start, got {self.tcpa_s}")
        if not self.own_speed_mps > 0.0:
            raise ValueError(f"own_speed_mps: expected > 0, got {self.own_speed_mps}")
        if not 0.0 <= self.manoeuvring <= 1.0:
            raise ValueError(f"manoeuvring: expected a share within 0-1, got {self.manoeuvring}")

    @property
    def first_leg_clear_m(self) -> float:
        """The least closest approach between the centres on a manoeuvring target's first leg."""
        own = 0.5 * math.hypot(*self.own_size_m)
        return (
            self.risk_passing_m + own + 0.5 * math.hypot(self.target_length_m, self.target_width_m)
        )


def bearing_sector(kind: EncounterType, criteria: EntryCriteria) -> tuple[float, float]:
    """The sector ``(low, high)`` [rad, clockwise from the own bow, low < high, possibly
    negative] in which ``assign_beta`` draws a target of type ``kind``."""
    aft_lo, aft_hi = criteria.aft_sector_rad
    sectors = {
        EncounterType.OVERTAKING_STAND_ON: (aft_lo, aft_hi),
        EncounterType.OVERTAKING_GIVE_WAY: (-criteria.overtaking_rad, criteria.overtaking_rad),
        EncounterType.HEAD_ON: (-criteria.head_on_rad, criteria.head_on_rad),
        EncounterType.CROSSING_GIVE_WAY: (0.0, aft_lo),
        EncounterType.CROSSING_STAND_ON: (-aft_hi, criteria.crossing_rad),
    }
    if kind not in sectors:
        raise ValueError(f"expected one of {', '.join(FAMILIES)}, got {kind}")
    return sectors[kind]


def encounter_settings(
    tcpa_s: tuple[float, float] = (200.0, 300.0),
    dcpa_m: tuple[float, float] = (0.0, 0.0),
    manoeuvring: float = 0.0,
) -> EncounterSettings:
    """The settings of the command line's options (the rest: the defaults); a share of
    manoeuvring targets outside 0-1 is a :class:`~seahelm.errors.SeahelmError` naming
    ``--manoeuvring``."""
    if not (math.isfinite(manoeuvring) and 0.0 <= manoeuvring <= 1.0):
        raise SeahelmError(f"--manoeuvring: expected a share within 0-1, got {manoeuvring}")
    return EncounterSettings(tcpa_s=tcpa_s, dcpa_m=dcpa_m, manoeuvring=manoeuvring)
