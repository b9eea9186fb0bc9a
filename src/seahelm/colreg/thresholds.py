"""The thresholds of the COLREG evaluation and the safety score of a passing distance.

Built from the scenario's ``colreg`` section (seahelm.schema.colreg, where the defaults and
their sources are) by :func:`seahelm.parameters.colreg_thresholds`. Ranges are between the hull
centres, passing distances between the hulls (metres); angles in radians; speed changes are
fractions of the own vessel's speed at entry.
"""

from __future__ import annotations

from dataclasses import dataclass

from seahelm.colreg.encounter import EntryCriteria

__all__ = ["ColregThresholds", "safety_score"]


@dataclass(frozen=True, slots=True)
class ColregThresholds:
    entry_range_m: float  # stage 2: the encounter enters the evaluation
    stage3_range_m: float  # the give-way action is late; the stand-on vessel may act
    stage4_range_m: float  # the stand-on vessel must act if need be
    preferred_passing_m: float  # below it, predicted: a risk of collision
    min_passing_m: float  # kept clear
    near_miss_m: float
    collision_m: float
    horizon_s: float  # look-ahead of the risk of collision
    manoeuvre_rad: float  # a course change to one side that counts as a manoeuvre
    apparent_course_rad: float  # readily apparent course change
    detectable_course_rad: float  # least detectable course change
    apparent_speed_change: float  # readily apparent relative speed change
    detectable_speed_change: float  # least detectable relative speed change
    ahead_rad: float  # overtaking: within this of the overtaken's bow is ahead of it
    near_miss_score: float  # the safety score at near_miss_m
    underway_fraction: float  # of the cruise speed: the own vessel is under way
    target_min_speed_mps: float  # slower: not a vessel making way
    criteria: EntryCriteria  # the classification angles


def safety_score(distance_m: float, th: ColregThresholds) -> float:
    """1 at a passing distance of at least ``min_passing_m``, ``near_miss_score`` at
    ``near_miss_m``, 0 at ``collision_m`` and below, linear between (the shape of the
    AutoVerification evaluator's range score)."""
    if distance_m >= th.min_passing_m:
        return 1.0
    if distance_m >= th.near_miss_m:
        f = (distance_m - th.near_miss_m) / (th.min_passing_m - th.near_miss_m)
        return th.near_miss_score + (1.0 - th.near_miss_score) * f
    if distance_m > th.collision_m:
        return (
            th.near_miss_score * (distance_m - th.collision_m) / (th.near_miss_m - th.collision_m)
        )
    return 0.0
