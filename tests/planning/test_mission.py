"""Mission progress: waypoints reached, the berth's arrival, a new goal."""

from __future__ import annotations

import math

from seahelm.messages import Odometry
from seahelm.planning.mission import ArrivalParams, MissionPlan, advance, mission_from_goal

ARRIVAL = ArrivalParams(0.05, math.radians(1.0))
TWO = MissionPlan(((10.0, 0.0), (20.0, 0.0)), (False, True), (1.0, 0.5), (2.0, 2.0))


def _at(x: float, surge: float = 0.0, yaw: float = 0.0) -> Odometry:
    return Odometry(0.0, x, 0.0, yaw, surge, 0.0, 0.0)


def test_waypoints_count_as_reached_within_their_radius() -> None:
    assert advance(TWO, 0, False, _at(7.0), ARRIVAL) == advance(TWO, 0, False, _at(7.9), ARRIVAL)
    progress = advance(TWO, 0, False, _at(8.5), ARRIVAL)
    assert (progress.waypoint_index, progress.finished, progress.advanced) == (1, False, True)
    progress = advance(TWO, 1, False, _at(19.0, 1.0), ARRIVAL)
    assert (progress.waypoint_index, progress.finished, progress.advanced) == (2, True, True)


def test_a_berth_needs_rest_and_its_heading() -> None:
    berth = MissionPlan(((0.0, 0.0),), (True,), (0.3,), (0.5,), berth_yaw_rad=math.pi / 2)
    assert advance(berth, 0, False, _at(0.1, surge=0.2), ARRIVAL).turn_to_yaw_rad is None
    turning = advance(berth, 0, False, _at(0.1), ARRIVAL)
    assert turning.turn_to_yaw_rad == math.pi / 2 and not turning.finished
    done = advance(berth, 0, False, _at(0.1, yaw=math.pi / 2 + math.radians(0.9)), ARRIVAL)
    assert done.finished and done.turn_to_yaw_rad is None


def test_a_goal_becomes_a_mission_at_the_last_legs_speed() -> None:
    new = mission_from_goal(TWO, ((0.0, 5.0), (5.0, 5.0), (9.0, 9.0)))
    assert new.stop_at == (False, False, True)
    assert new.speeds_mps == (0.5,) * 3 and new.radii_m == (2.0,) * 3
    assert new.berth_yaw_rad is None
