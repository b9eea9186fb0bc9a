"""Encounter classification against the rules' own words (COLREG 13-15), one geometry each.

The own vessel is at the origin heading north; each target's place and course are stated as
the rules describe the situation, not read from the classifier."""

from __future__ import annotations

import math

import pytest

from seahelm.colreg.encounter import (
    EncounterType,
    Role,
    classify,
    relative_bearings,
    role_of,
)
from seahelm.geometry import yaw_from_heading_deg

NORTH = yaw_from_heading_deg(0.0)


def _at(bearing_deg: float, range_m: float) -> tuple[float, float]:
    """A point at a true bearing (clockwise from north) and range from the origin."""
    b = math.radians(bearing_deg)
    return range_m * math.sin(b), range_m * math.cos(b)


@pytest.mark.parametrize(
    ("bearing_deg", "target_heading_deg", "expected"),
    [
        (0.0, 180.0, EncounterType.HEAD_ON),  # dead ahead on the reciprocal course
        (2.0, 182.0, EncounterType.HEAD_ON),  # nearly reciprocal, nearly ahead
        (60.0, 270.0, EncounterType.CROSSING_GIVE_WAY),  # on the own starboard bow, crossing
        (90.0, 270.0, EncounterType.CROSSING_GIVE_WAY),  # abeam to starboard, heading across
        (300.0, 90.0, EncounterType.CROSSING_STAND_ON),  # on the own port bow, crossing
        (180.0, 0.0, EncounterType.OVERTAKING_STAND_ON),  # astern on the same course
        (135.0, 350.0, EncounterType.OVERTAKING_STAND_ON),  # more than 22.5 deg abaft the beam
        (0.0, 0.0, EncounterType.OVERTAKING_GIVE_WAY),  # ahead on the same course
        (270.0, 270.0, EncounterType.NO_RISK),  # to port, heading away
        (90.0, 90.0, EncounterType.NO_RISK),  # to starboard, heading away
    ],
)
def test_each_situation_classifies_as_the_rules_describe_it(
    bearing_deg: float, target_heading_deg: float, expected: EncounterType
) -> None:
    target = _at(bearing_deg, 400.0)
    got = classify((0.0, 0.0), NORTH, target, yaw_from_heading_deg(target_heading_deg))
    assert got is expected


def test_relative_bearings_are_clockwise_from_each_bow() -> None:
    beta, alpha = relative_bearings((0.0, 0.0), NORTH, _at(90.0, 100.0), yaw_from_heading_deg(0.0))
    assert beta == pytest.approx(math.pi / 2.0)  # target abeam to starboard
    assert alpha == pytest.approx(-math.pi / 2.0)  # the own vessel abeam to the target's port


def test_abaft_the_beam_by_less_than_22_5_deg_is_not_overtaking() -> None:
    # 20 deg abaft the own starboard beam (bearing 110 deg), on the same course
    got = classify((0.0, 0.0), NORTH, _at(110.0, 200.0), NORTH)
    assert got is not EncounterType.OVERTAKING_STAND_ON


def test_roles() -> None:
    assert role_of(EncounterType.CROSSING_GIVE_WAY) is Role.GIVE_WAY
    assert role_of(EncounterType.OVERTAKING_GIVE_WAY) is Role.GIVE_WAY
    assert role_of(EncounterType.CROSSING_STAND_ON) is Role.STAND_ON
    assert role_of(EncounterType.OVERTAKING_STAND_ON) is Role.STAND_ON
    assert role_of(EncounterType.HEAD_ON) is Role.BOTH
