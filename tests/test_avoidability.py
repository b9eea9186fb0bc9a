"""Unavoidable encounters: called so only where physics says no escape exists."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seahelm.avoidability import Avoidability, unavoidable_encounters
from seahelm.colreg.evaluator import Track
from seahelm.planning.escape import EscapeLimits

LIMITS = EscapeLimits(top_speed_mps=2.0, accel_mps2=0.67, yaw_rate_rps=0.6)
A = Avoidability(LIMITS, range_m=150.0)
OWN_L, OWN_W = 3.0, 1.5
BOAT_L, BOAT_W = 12.0, 4.0


def straight(
    t: np.ndarray, x0: float, y0: float, course: float, speed: float, l: float, w: float
) -> Track:
    """A hull l x w from (x0, y0) on a straight course at a constant speed."""
    vx, vy = speed * math.cos(course), speed * math.sin(course)
    return Track(
        t,
        x0 + vx * t,
        y0 + vy * t,
        np.full_like(t, course),
        np.full_like(t, vx),
        np.full_like(t, vy),
        l,
        w,
    )


def test_a_fast_boat_close_astern_of_a_vessel_at_rest_is_unavoidable() -> None:
    # the own vessel at rest heading east, a boat 20 m dead astern at 10 m/s on its course:
    # its bow is 20 - 6 - 1.5 = 12.5 m from the own stern, reached in 1.25 s, in which the own
    # vessel can move at most 0.5 * 0.67 * 1.25^2 = 0.52 m, while getting clear of its side
    # takes 2 + 0.75 = 2.75 m: no escape exists whatever the algorithm
    t = np.arange(0.0, 30.0, 0.1)
    own = straight(t, 0.0, 0.0, 0.0, 0.0, OWN_L, OWN_W)
    boat = straight(t, -20.0, 0.0, 0.0, 10.0, BOAT_L, BOAT_W)
    (found,) = unavoidable_encounters(own, {7: boat}, A)
    assert found.target == 7 and found.threat_s == 0.0 and found.best_miss_m <= 0.0
    assert "within perception range" in found.reason and "180 deg" in found.reason


@pytest.mark.parametrize("speed", [1.5, 3.0, 6.0])
def test_a_boat_from_astern_seen_at_range_can_be_escaped(speed: float) -> None:
    # the same boat first seen at 150 m, faster than the own vessel (1 m/s) or than its top
    # speed: turning 90 deg and holding 1 m/s moves the own vessel 2.75 m off the boat's line
    # in under 10 s, while the boat needs (150 - 7.5) / (speed - 1) >= 28 s to arrive
    t = np.arange(0.0, 400.0, 0.5)
    own = straight(t, 0.0, 0.0, 0.0, 1.0, OWN_L, OWN_W)
    boat = straight(t, -160.0, 0.0, 0.0, speed, BOAT_L, BOAT_W)
    assert unavoidable_encounters(own, {1: boat}, A) == []


def test_a_boat_turning_onto_the_vessel_late_is_unavoidable_from_its_turn() -> None:
    # a boat running parallel 15 m to port at 1 m/s that turns at t = 50 s straight at the
    # own vessel at 8 m/s: 15 - 2 - 0.75 = 12.25 m to cover, 1.5 s, in which the own vessel
    # (1 m/s, 2 m/s top) moves less than 2 m along its course and at most 0.1 m sideways,
    # while the boat's 12 m length spans its path: no escape from the turn; seen long before
    t = np.arange(0.0, 80.0, 0.1)
    own = straight(t, 0.0, 0.0, 0.0, 1.0, OWN_L, OWN_W)
    before = t < 50.0
    x = np.where(before, t, 50.0)
    y = np.where(before, 15.0, 15.0 - 8.0 * (t - 50.0))
    yaw = np.where(before, 0.0, -math.pi / 2)
    vx, vy = np.where(before, 1.0, 0.0), np.where(before, 0.0, -8.0)
    boat = Track(t, x, y, yaw, vx, vy, BOAT_L, BOAT_W)
    (found,) = unavoidable_encounters(own, {2: boat}, A)
    assert found.threat_s == pytest.approx(50.0, abs=0.6) and "turned" in found.reason
    # the same turn 60 m off is escaped (crash stop or a turn away: 7 s to act)
    far = Track(t, x, np.where(before, 60.0, 60.0 - 8.0 * (t - 50.0)), yaw, vx, vy, BOAT_L, BOAT_W)
    assert unavoidable_encounters(own, {2: far}, A) == []


def test_a_boat_never_within_range_is_not_scored() -> None:
    t = np.arange(0.0, 100.0, 0.5)
    own = straight(t, 0.0, 0.0, 0.0, 0.0, OWN_L, OWN_W)
    boat = straight(t, 0.0, 500.0, 0.0, 0.0, BOAT_L, BOAT_W)
    assert unavoidable_encounters(own, {3: boat}, A) == []
