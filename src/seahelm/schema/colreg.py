"""The COLREG evaluator's thresholds (seahelm.colreg.evaluator): the ``colreg`` section.

The figures are those of NTNU's colav-simulator evaluator (Ocean Engineering 2023, doi
10.1016/j.oceaneng.2023.115991), stated there for ships of 100-200 m at 5-10 m/s, scaled to
this vessel by the ratio of speeds, :data:`SCALE` = 1 m/s / 7.5 m/s: every range is multiplied
by it and every time kept, so an encounter unfolds over the same minutes as the ships' (the
manoeuvres are judged at the same time to the closest approach). Angles and relative speed
changes are not scaled. docs/colreg.md gives each figure's use and the reasons for the rule.
"""

from __future__ import annotations

import itertools
from typing import Annotated

from pydantic import Field, model_validator

from seahelm.schema.base import Section

__all__ = ["SCALE", "SHIP_SPEED_MPS", "VESSEL_SPEED_MPS", "Colreg"]

#: the ships of the evaluator's figures (5-10 m/s) and this vessel's cruise speed
SHIP_SPEED_MPS = 7.5
VESSEL_SPEED_MPS = 1.0
SCALE = VESSEL_SPEED_MPS / SHIP_SPEED_MPS

Range = Annotated[float, Field(gt=0.0, le=1e5)]
Angle = Annotated[float, Field(gt=0.0, le=180.0)]
Fraction = Annotated[float, Field(gt=0.0, le=10.0)]


def _scaled(ship_m: float) -> float:
    return round(ship_m * SCALE, 1)


class Colreg(Section):
    """Ranges between the hull centres, passing distances between the hulls, angles in degrees,
    speed changes as fractions of the speed at entry."""

    # COLREG stages (ranges between the hull centres): an encounter enters the evaluation inside
    # entry_range_m (stage 2, 2500 m); inside stage3_range_m (1100 m) the give-way vessel's
    # action is late and the stand-on vessel may act; inside stage4_range_m (200 m) the
    # stand-on vessel must act if the give-way vessel's action alone will not do
    entry_range_m: Range = _scaled(2500.0)
    stage3_range_m: Range = _scaled(1100.0)
    stage4_range_m: Range = _scaled(200.0)
    # passing distances between the hulls: a straight-line closest approach below
    # preferred_passing_m (190 m) within horizon_s is a risk of collision; min_passing_m
    # (100 m) keeps clear; below near_miss_m (50 m) a near miss, collision_m (30 m) as good
    # as a collision
    preferred_passing_m: Range = _scaled(190.0)
    min_passing_m: Range = _scaled(100.0)
    near_miss_m: Range = _scaled(50.0)
    collision_m: Range = _scaled(30.0)
    #: the look-ahead of the risk of collision [s]: trafficgen's shortest vector time (10 min)
    horizon_s: Annotated[float, Field(gt=0.0, le=1e5)] = 600.0
    # course changes: a manoeuvre to one side is at least manoeuvre_deg (the evaluator's
    # starboard manoeuvre, 10 deg); readily apparent from apparent_course_deg (30 deg); the
    # least detectable detectable_course_deg (2 deg)
    manoeuvre_deg: Angle = 10.0
    apparent_course_deg: Angle = 30.0
    detectable_course_deg: Angle = 2.0
    # speed changes, as fractions of the speed at entry: readily apparent 0.5, detectable 0.2
    apparent_speed_change: Fraction = 0.5
    detectable_speed_change: Fraction = 0.2
    #: overtaking: the own vessel within this of the overtaken vessel's bow at the closest
    #: approach passes ahead of it (the evaluator's 45 deg)
    ahead_deg: Angle = 45.0
    #: the safety score at near_miss_m: 1 at min_passing_m, 0 at collision_m, linear between
    #: (the evaluator's near-miss penalty 0.4)
    near_miss_score: Annotated[float, Field(ge=0.0, le=1.0)] = 0.6
    #: the own vessel is judged from the first time its speed reaches this fraction of the
    #: mission's cruise speed (not while it gets under way from rest)
    underway_fraction: Annotated[float, Field(gt=0.0, le=2.0)] = 1.0
    #: a target slower than this is not a vessel making way: no encounter with it [m/s]
    target_min_speed_mps: Annotated[float, Field(ge=0.0, le=50.0)] = 0.1
    # the classification angles of seahelm.colreg.encounter (trafficgen's): head-on within
    # head_on_deg of each other's bow, crossing within crossing_deg, overtaking with the other
    # within overtaking_deg of the bow, coming up from more than abaft_beam_deg abaft the beam
    head_on_deg: Angle = 5.0
    crossing_deg: Angle = 5.0
    overtaking_deg: Angle = 67.5
    abaft_beam_deg: Annotated[float, Field(ge=0.0, lt=90.0)] = 22.5
    # planning by the rules (seahelm.planning.colreg_manoeuvres, docs/colreg.md): with
    # plan_by_rules false the planner treats every boat alike, as before it knew the rules.
    # The give-way vessel alters course once a boat with a risk of collision is within
    # give_way_range_m (1800 m: between stage 3 and entry), taking the first of
    # alterations_deg that clears (the first readily apparent with 5 deg to spare); a boat it
    # gives way to has its keep-out zone grown ahead of its bow by its speed times bow_block_s
    # (head-on, as far to its starboard side too); the manoeuvre ends when every boat is past
    # its closest approach
    plan_by_rules: bool = True
    give_way_range_m: Range = _scaled(1800.0)
    alterations_deg: Annotated[tuple[Angle, ...], Field(min_length=1, max_length=12)] = (
        35.0,
        50.0,
        65.0,
        80.0,
        95.0,
    )
    bow_block_s: Annotated[float, Field(ge=0.0, le=3600.0)] = 30.0
    #: a boat is planned for by the rules when its risk of collision is first seen beyond
    #: stage 3 or at least this long before the closest approach [s]; one seen later (a camera
    #: sees about 150 m, its velocity from a few frames) is avoided as any obstacle
    engage_tcpa_s: Annotated[float, Field(ge=0.0, le=1e5)] = 120.0
    #: the stand-on vessel, acting for a boat crossing from port, first tries its course at
    #: these fractions of its speed (the boat passes ahead), then the alterations to starboard;
    #: each above 0 (the manoeuvre is a course at a speed: a stop is the emergency's)
    stand_on_speed_fractions: Annotated[
        tuple[Annotated[float, Field(gt=0.0, lt=1.0)], ...], Field(max_length=12)
    ] = (0.5,)
    #: the own vessel overtaking (give-way) alters course at this many times its mission
    #: speed, up to the planner's top speed: at the mission speed, a 35 deg alteration gains
    #: 0.07 m/s on a boat at 0.75 m/s, and the passing outlasts the run
    overtaking_speed_factor: Annotated[float, Field(ge=1.0, le=3.0)] = 1.5
    #: of the manoeuvres that clear, the first whose boats are past on the way back to the
    #: mission course within this time [s] (both on straight lines), else the one that ends
    #: soonest: a starboard alteration beside a boat from port going the vessel's way at its
    #: speed never ends, and the run timed out hundreds of metres off its track
    ends_within_s: Annotated[float, Field(gt=0.0, le=1e5)] = 300.0

    @model_validator(mode="after")
    def _ordered(self) -> Colreg:
        ranges = (self.stage4_range_m, self.stage3_range_m, self.entry_range_m)
        acting = (self.stage3_range_m, self.give_way_range_m, self.entry_range_m)
        passing = (self.collision_m, self.near_miss_m, self.min_passing_m, self.preferred_passing_m)
        course = (self.detectable_course_deg, self.manoeuvre_deg, self.apparent_course_deg)
        speed = (self.detectable_speed_change, self.apparent_speed_change)
        for name, values in (
            ("stage4_range_m < stage3_range_m < entry_range_m", ranges),
            ("stage3_range_m <= give_way_range_m <= entry_range_m", acting),
            ("collision_m < near_miss_m < min_passing_m < preferred_passing_m", passing),
            ("detectable_course_deg <= manoeuvre_deg <= apparent_course_deg", course),
            ("detectable_speed_change < apparent_speed_change", speed),
        ):
            strict = "<=" not in name
            if any(a > b or (strict and a == b) for a, b in itertools.pairwise(values)):
                raise ValueError(f"expected {name}, got {', '.join(map(str, values))}")
        return self
