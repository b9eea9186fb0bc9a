"""Receding-horizon goals and keep-out zones that contain the start."""

from __future__ import annotations

import numpy as np

from seahelm.planning.local_goal import clear_of_start, local_goal
from seahelm.planning.verification import MovingPolygon, point_polygon_distance

SQUARE = MovingPolygon(np.array([[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]]))


def test_clear_of_start_shrinks_only_as_much_as_needed() -> None:
    assert clear_of_start(SQUARE, np.array([10.0, 0.0]), 2.0) is SQUARE
    start = np.array([4.0, 0.0])  # inside, 1 m from the edge
    shrunk = clear_of_start(SQUARE, start, 2.0)
    assert shrunk is not None
    gap = float(point_polygon_distance(start, shrunk.vertices_world_m)[0])
    assert 2.0 <= gap < 2.01
    assert clear_of_start(SQUARE, np.array([0.0, 0.0]), 2.0) is None  # at its centre


def test_a_horizon_goal_slides_past_an_obstacle_by_the_goal_clearance() -> None:
    """The horizon point 50 m ahead lies on an obstacle: the goal moves on along the line until
    it is ``goal_clearance_m`` plus the clearance away from it."""
    boat = MovingPolygon(SQUARE.vertices_world_m + np.array([50.0, 0.0]))
    start = np.zeros(2)
    for goal_clearance_m in (0.0, 15.0):
        leg = local_goal(
            start, [(300.0, 0.0)], 0, [True], [1.0], 50.0, [boat], 2.0, goal_clearance_m
        )
        gap = float(point_polygon_distance(leg.goal_world_m, boat.vertices_world_m)[0])
        assert not leg.final and gap >= goal_clearance_m + 2.0
        assert gap < goal_clearance_m + 2.0 + 5.0  # in steps of 5 m
