"""Encounter classification by COLREG rules 13-15, from two vessels' positions and courses.

The definitions are those of DNV's ship-traffic-generator (PyPI ``trafficgen``,
``encounter.determine_colreg``), the generator of the field's 55 baseline situations:

- ``beta``: the relative bearing of the target seen from the own vessel, clockwise from the
  own bow, in [0, 2 pi);
- ``alpha``: the relative bearing of the own vessel seen from the target, clockwise from the
  target's bow, in [-pi, pi);
- overtaking: the overtaking vessel comes up from more than 22.5 deg abaft the other's beam (a
  relative bearing in ``aft_sector_rad``, 112.5-247.5 deg) and the other lies within
  ``overtaking_rad`` (67.5 deg) of its own bow;
- head-on: each lies within ``head_on_rad`` (5 deg) of the other's bow (reciprocal or nearly
  reciprocal courses on one line);
- crossing: the give-way vessel has the other on its own starboard side (0 < beta < 112.5 deg)
  and is seen by it from its port side or within ``crossing_rad`` (5 deg) of its bow.

seahelm re-implements them rather than importing ``trafficgen`` (docs/decisions.md): that
package works in latitude/longitude with a land mask, draws from the global ``random`` module
and brings a web server (flask, folium) with it. Angles here are radians, yaw counter-clockwise
from east as everywhere inside seahelm; a course is the direction of motion over ground.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

__all__ = [
    "EncounterType",
    "EntryCriteria",
    "Role",
    "classify",
    "closest_approach",
    "relative_bearings",
    "role_of",
]


class EncounterType(StrEnum):
    """The own vessel's situation with respect to one target (trafficgen's names)."""

    HEAD_ON = "head-on"
    OVERTAKING_GIVE_WAY = "overtaking-give-way"  # the own vessel overtakes the target
    OVERTAKING_STAND_ON = "overtaking-stand-on"  # the target overtakes the own vessel
    CROSSING_GIVE_WAY = "crossing-give-way"  # the target is on the own starboard side
    CROSSING_STAND_ON = "crossing-stand-on"  # the target is on the own port side
    NO_RISK = "no-risk"


class Role(StrEnum):
    """What the rules ask of the own vessel: keep out of the way, keep course and speed, or
    (head-on) both alter to starboard."""

    GIVE_WAY = "give-way"
    STAND_ON = "stand-on"
    BOTH = "both-give-way"
    NONE = "none"


_ROLE = {
    EncounterType.HEAD_ON: Role.BOTH,
    EncounterType.OVERTAKING_GIVE_WAY: Role.GIVE_WAY,
    EncounterType.CROSSING_GIVE_WAY: Role.GIVE_WAY,
    EncounterType.OVERTAKING_STAND_ON: Role.STAND_ON,
    EncounterType.CROSSING_STAND_ON: Role.STAND_ON,
    EncounterType.NO_RISK: Role.NONE,
}


def role_of(kind: EncounterType) -> Role:
    """The own vessel's role in an encounter of type ``kind``."""
    return _ROLE[kind]


@dataclass(frozen=True, slots=True)
class EntryCriteria:
    """The classification angles [rad] (trafficgen's theta13, theta14, theta15 and the theta15
    sector): the defaults are trafficgen's."""

    overtaking_rad: float = math.radians(67.5)
    head_on_rad: float = math.radians(5.0)
    crossing_rad: float = math.radians(5.0)
    aft_sector_rad: tuple[float, float] = (math.radians(112.5), math.radians(247.5))


def closest_approach(
    p_rel_m: tuple[float, float], v_rel_mps: tuple[float, float]
) -> tuple[float, float]:
    """``(tcpa_s, dcpa_m)`` of a target at ``p_rel_m`` from the own vessel moving at ``v_rel_mps``
    relative to it, both on straight lines (no relative motion: the distance now, at time 0)."""
    (px, py), (wx, wy) = p_rel_m, v_rel_mps
    w2 = wx * wx + wy * wy
    if w2 == 0.0:
        return 0.0, math.hypot(px, py)
    t = -(px * wx + py * wy) / w2
    return t, math.hypot(px + wx * t, py + wy * t)


def relative_bearings(
    own_xy: tuple[float, float],
    own_course_rad: float,
    target_xy: tuple[float, float],
    target_course_rad: float,
) -> tuple[float, float]:
    """``(beta, alpha)``: the target's bearing from the own bow in [0, 2 pi) and the own
    vessel's bearing from the target's bow in [-pi, pi), both clockwise (positive to
    starboard)."""
    dx, dy = target_xy[0] - own_xy[0], target_xy[1] - own_xy[1]
    line_rad = math.atan2(dy, dx)  # own -> target, counter-clockwise from east
    beta = (own_course_rad - line_rad) % (2.0 * math.pi)
    alpha = (target_course_rad - (line_rad + math.pi) + math.pi) % (2.0 * math.pi) - math.pi
    return beta, alpha


def classify(
    own_xy: tuple[float, float],
    own_course_rad: float,
    target_xy: tuple[float, float],
    target_course_rad: float,
    criteria: EntryCriteria = EntryCriteria(),
) -> EncounterType:
    """The encounter type of the own vessel with the target, by trafficgen's criteria (the
    rules are tried in its order: overtaking stand-on, overtaking give-way, head-on, crossing
    give-way, crossing stand-on)."""
    beta, alpha = relative_bearings(own_xy, own_course_rad, target_xy, target_course_rad)
    alpha_2pi = alpha % (2.0 * math.pi)
    beta_pi = beta if beta <= math.pi else beta - 2.0 * math.pi
    aft_lo, aft_hi = criteria.aft_sector_rad
    tol = 1e-3  # trafficgen's limit: a boundary case belongs to the rule
    if aft_lo < beta < aft_hi and abs(alpha) - criteria.overtaking_rad <= tol:
        return EncounterType.OVERTAKING_STAND_ON
    if aft_lo < alpha_2pi < aft_hi and abs(beta_pi) - criteria.overtaking_rad <= tol:
        return EncounterType.OVERTAKING_GIVE_WAY
    if abs(beta_pi) - criteria.head_on_rad <= tol and abs(alpha) - criteria.head_on_rad <= tol:
        return EncounterType.HEAD_ON
    if 0.0 < beta < aft_lo and alpha > -aft_lo and alpha - criteria.crossing_rad <= tol:
        return EncounterType.CROSSING_GIVE_WAY
    if 0.0 < alpha_2pi < aft_lo and beta_pi > -aft_lo and beta_pi - criteria.crossing_rad <= tol:
        return EncounterType.CROSSING_STAND_ON
    return EncounterType.NO_RISK
