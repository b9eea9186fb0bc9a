"""What the planner sees of the boats by their COLREG roles (seahelm.planning.colreg_manoeuvres
keeps the roles): a stand-on boat left out beyond stage 3, and the keep-out zone of a boat
the own vessel gives way to grown on the side the rules forbid (docs/colreg.md, "Planning by
the rules", items 3 and 4).

Positions in the world frame [m]; courses counter-clockwise from east [rad].
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from seahelm.colreg.encounter import EncounterType, Role
from seahelm.messages import Obstacle
from seahelm.planning.colreg_manoeuvres import ColregPlanning, ColregState
from seahelm.planning.relative_motion import range_to
from seahelm.planning.verification import MovingPolygon

__all__ = ["give_way_region", "grown", "planner_view"]

FloatArray = NDArray[np.float64]


def give_way_region(
    polygon: MovingPolygon, course_rad: float, ahead_m: float, starboard_m: float
) -> MovingPolygon:
    """``polygon`` (convex, counter-clockwise) grown ``ahead_m`` along ``course_rad`` and
    ``starboard_m`` to the right of it: the polygon with the same edge directions that holds it
    and its translates, so with as many vertices (the NLP is built per vertex count), moving
    with it."""
    v = polygon.vertices_world_m
    ahead = ahead_m * np.array([math.cos(course_rad), math.sin(course_rad)])
    right = starboard_m * np.array([math.sin(course_rad), -math.cos(course_rad)])
    points = np.vstack([v, v + ahead, v + right, v + ahead + right])
    edges = np.roll(v, -1, axis=0) - v
    normals = np.column_stack([edges[:, 1], -edges[:, 0]])  # outward, counter-clockwise
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    support = (points @ normals.T).max(axis=0)  # each edge's line moved out to the points
    vertices = np.empty_like(v)
    for i in range(len(v)):  # vertex i: where the lines of edges i - 1 and i meet
        m = np.array([normals[i - 1], normals[i]])
        vertices[i] = np.linalg.solve(m, np.array([support[i - 1], support[i]]))
    return MovingPolygon(vertices, polygon.velocity_world_mps)


def planner_view(
    state: ColregState,
    x_world_m: FloatArray,
    obstacles: Sequence[Obstacle],
    p: ColregPlanning,
) -> tuple[Obstacle, ...]:
    """The obstacles the planner considers: all but a stand-on boat beyond stage 3."""

    def left_out(o: Obstacle) -> bool:
        e = state.engaged.get(o.id)
        return (
            e is not None
            and e.role is Role.STAND_ON
            and range_to(x_world_m, o) > p.thresholds.stage3_range_m
        )

    return tuple(o for o in obstacles if not left_out(o))


def grown(
    state: ColregState,
    x_world_m: FloatArray,
    near: Sequence[Obstacle],
    zones: Sequence[MovingPolygon],
    p: ColregPlanning,
) -> tuple[MovingPolygon, ...]:
    """Each obstacle's keep-out zone (``zones``, in the order of ``near``), grown for a boat
    the own vessel gives way to (module docstring): ahead of its bow while the own vessel is
    ahead of its beam (or overtaking it), head-on also to its starboard side."""
    out = []
    for o, zone in zip(near, zones, strict=True):
        e = state.engaged.get(o.id)
        overtaking = e is not None and e.kind is EncounterType.OVERTAKING_GIVE_WAY
        if (
            e is not None
            and e.role is not Role.STAND_ON
            and (overtaking or _ahead_of(x_world_m, o))
        ):
            course = math.atan2(o.vy_world_mps, o.vx_world_mps)
            ahead = math.hypot(o.vx_world_mps, o.vy_world_mps) * p.bow_block_s
            side = ahead if e.kind is EncounterType.HEAD_ON else 0.0
            zone = give_way_region(zone, course, ahead, side)
        out.append(zone)
    return tuple(out)


def _ahead_of(x: FloatArray, o: Obstacle) -> bool:
    """The own vessel lies ahead of the boat's beam."""
    along = (float(x[0]) - o.x_world_m) * o.vx_world_mps
    return along + (float(x[1]) - o.y_world_m) * o.vy_world_mps > 0.0
