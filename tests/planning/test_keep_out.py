"""Keep-out geometry: obstacle -> inflated ellipse -> the planner's octagon."""

from __future__ import annotations

import math

import numpy as np

from seahelm.messages import Obstacle
from seahelm.planning.keep_out import (
    KeepOut,
    circumscribed_octagon,
    ellipse_for_obstacle,
    ellipses_for,
    polygons_for,
)
from seahelm.planning.verification import point_polygon_distance

BOATS = (Obstacle(0, 10.0, 5.0, 0.4, 8.0, 3.0, 1.0, -0.5), Obstacle(1, -4.0, 2.0, 2.0, 3.0, 5.0))


def test_ellipses_are_those_of_each_obstacle_with_the_keep_out_parameters() -> None:
    keep_out = KeepOut(0.6, 3.6)
    ellipses = ellipses_for(BOATS, keep_out)
    for boat, ellipse in zip(BOATS, ellipses, strict=True):
        expected = ellipse_for_obstacle(boat, 0.6, 3.6)
        assert np.array_equal(ellipse.H, expected.H)
        assert np.array_equal(ellipse.velocity_world_mps, [boat.vx_world_mps, boat.vy_world_mps])


def test_each_octagon_contains_its_ellipse_and_moves_with_it() -> None:
    keep_out = KeepOut(0.5, 2.0)
    for ellipse, octagon in zip(
        ellipses_for(BOATS, keep_out), polygons_for(BOATS, keep_out), strict=True
    ):
        angles = np.linspace(0.0, 2 * math.pi, 720)
        c, s = math.cos(ellipse.yaw_rad), math.sin(ellipse.yaw_rad)
        a, b = ellipse.semi_major_m * np.cos(angles), ellipse.semi_minor_m * np.sin(angles)
        rim = ellipse.center_world_m + np.column_stack([c * a - s * b, s * a + c * b])
        assert np.all(point_polygon_distance(rim, octagon.vertices_world_m) <= 1e-9)
        assert np.array_equal(octagon.velocity_world_mps, ellipse.velocity_world_mps)
        assert np.array_equal(
            octagon.vertices_world_m, circumscribed_octagon(ellipse).vertices_world_m
        )
