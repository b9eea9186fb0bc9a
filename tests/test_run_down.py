"""Boats coming from astern faster than the vessel can go: escaped when seen in time, and
reported unavoidable, with the reason, when not."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from seahelm.runner import run_scenario
from seahelm.scenario import Scenario, parse_scenario
from seahelm.summary import COLUMNS

FOUR = ["Front", "Starboard", "Back", "Port"]
TOP_SPEED_MPS = 2.0  # the default vessel's: 100 N of thrust against 50 N s/m of drag


def astern(name: str, heading_deg: float, speed: float, offset: float, dist: float) -> Scenario:
    """The vessel at 1 m/s to a goal 150 m ahead, for 160 s; a 12 x 4 m boat ``dist`` astern,
    ``offset`` to starboard of its track, overtaking at ``speed`` on the same course."""
    c = math.radians(90.0 - heading_deg)
    fx, fy = math.cos(c), math.sin(c)
    doc: dict[str, Any] = {
        "name": name,
        "duration_s": 160,
        "vessel": {"start": {"heading_deg": heading_deg, "surge_mps": 1.0}},
        "mission": {"waypoints": [{"east_m": 150.0 * fx, "north_m": 150.0 * fy}]},
        "perception": {"kind": "oracle", "cameras": FOUR},
        "obstacles": [
            {
                "east_m": -dist * fx + offset * fy,
                "north_m": -dist * fy - offset * fx,
                "heading_deg": heading_deg,
                "length_m": 12.0,
                "width_m": 4.0,
                "velocity": {"east_mps": speed * fx, "north_mps": speed * fy},
            }
        ],
    }
    return parse_scenario(doc, name)


DRAWN = np.random.default_rng(20261225)


@pytest.mark.parametrize(
    "case",
    [
        tuple(DRAWN.uniform(low, high) for low, high in ((0, 360), (2.2, 5), (-3, 3), (80, 145)))
        for _ in range(2)
    ],
    ids=lambda case: f"{case[1]:.1f}mps-{case[3]:.0f}m",
)
def test_a_boat_faster_than_the_vessel_seen_astern_in_time_is_escaped(
    case: tuple[float, float, float, float],
) -> None:
    # faster than the vessel's top speed, so no slowing down or running ahead gets it clear;
    # first seen 80-145 m off, it needs 28 s or more to arrive, in which turning away at 1 m/s
    # gets the hull well off its line: an escape exists, and the vessel must take one
    heading, speed, offset, dist = case
    assert speed > TOP_SPEED_MPS
    run = run_scenario(astern("fast-astern", heading, speed, offset, dist), seed=0)
    s = run.summary
    assert s["fault"] is None
    assert not s["collision"] and s["min_clearance_m"] > 2.0
    assert s["unavoidable"] == [] and s["collision_boats"] == []
    # not vacuous: the boat (at least 1.2 m/s faster, from at most 145 m) is past the vessel,
    # ahead of it along the course, when the run ends
    c = math.radians(90.0 - heading)
    boat = run.tracks[0][-1]
    own = run.table[-1, COLUMNS.index("x_true_m") : COLUMNS.index("y_true_m") + 1]
    assert (boat[1] - own[0]) * math.cos(c) + (boat[2] - own[1]) * math.sin(c) > 0.0


def test_a_boat_too_fast_and_too_close_astern_is_reported_unavoidable() -> None:
    # 25 m astern at 10 m/s: 25 - 6.75 = 18.25 m from its bow to where the own half-width
    # touches it, closed at 9 m/s in 2.0 s; turning away at once at 0.6 rad/s while speeding
    # up from 1 m/s at the thrust's 0.67 m/s^2 moves the vessel at most 1.1 + 1.0 = 2.1 m
    # sideways in that time, short of the 2 + 0.75 m that clears the boat's side, and it
    # cannot outrun 10 m/s: it is hit whatever it does, and the run says so
    s = run_scenario(astern("too-close", 90.0, 10.0, 0.0, 25.0), seed=0).summary
    assert s["collision"] and s["collision_boats"] == [0] and s["collision_unavoidable"]
    (u,) = s["unavoidable"]
    assert u["target"] == 0 and u["threat_s"] == 0.0 and u["best_miss_m"] <= 0.0
    assert "relative bearing of 180 deg" in u["reason"] and "10.0 m/s" in u["reason"]
