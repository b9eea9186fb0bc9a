"""Receding-horizon goals along a mission, and keep-out zones that contain the start.

The spline planner plans at most ``horizon_m`` ahead: to the next waypoint when it is that close
(arriving with a pass-through velocity along the bisector of the two legs, or at rest at the
last waypoint or the berth), otherwise to the point ``horizon_m`` along the line to it, passed
at cruise speed. A goal that falls within ``goal_clearance_m`` plus ``safety_distance_m`` of an
obstacle slides along that line until it is clear, so that the path has room to come round.

The obstacles reach the planner as keep-out octagons (seahelm.planning.keep_out).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from seahelm.planning.verification import MovingPolygon, point_polygon_distance

__all__ = ["Leg", "clear_of_start", "local_goal"]

FloatArray = NDArray[np.float64]


def clear_of_start(
    polygon: MovingPolygon, x_world_m: FloatArray, clearance_m: float, min_scale: float = 0.1
) -> MovingPolygon | None:
    """``polygon`` shrunk about its centre until ``x_world_m`` is ``clearance_m`` outside it.

    A keep-out zone that already contains the start (a footprint that grew or moved, a boat
    that came closer than planned) makes every path infeasible, and holding still is no way out
    of it. The planner then plans with the clearance it has: the zone shrinks (unchanged when
    the start is clear of it), the path leads away from what is left, and the safety filter
    still guards the true ellipse. None when even ``min_scale`` of it is too close: the
    obstacle is left to the safety filter alone.
    """
    centre = polygon.vertices_world_m.mean(axis=0)

    def gap(scale: float) -> float:
        v = centre + scale * (polygon.vertices_world_m - centre)
        return float(point_polygon_distance(x_world_m, v)[0])

    if gap(1.0) >= clearance_m:
        return polygon
    if gap(min_scale) < clearance_m:
        return None
    lo, hi = min_scale, 1.0  # gap(lo) >= clearance > gap(hi)
    for _ in range(20):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if gap(mid) >= clearance_m else (lo, mid)
    vertices = centre + lo * (polygon.vertices_world_m - centre)
    return MovingPolygon(vertices, polygon.velocity_world_mps)


@dataclass(frozen=True, slots=True)
class Leg:
    """Where to plan to next: position and velocity at the end of the local path."""

    goal_world_m: FloatArray
    goal_velocity_world_mps: FloatArray
    final: bool  # the goal is the mission waypoint itself (not a horizon point)
    speed_mps: float


def local_goal(
    position_world_m: FloatArray,
    waypoints_world_m: Sequence[tuple[float, float]],
    index: int,
    stop_at: Sequence[bool],
    speeds_mps: Sequence[float],
    horizon_m: float,
    obstacles: Sequence[MovingPolygon],
    safety_distance_m: float,
    goal_clearance_m: float,
) -> Leg:
    """The local goal towards waypoint ``index`` (see the module docstring).

    ``stop_at[i]`` says whether the vessel must arrive at rest at waypoint i, ``speeds_mps[i]``
    the speed of the leg that ends there.
    """
    target = np.asarray(waypoints_world_m[index], dtype=float)
    speed = speeds_mps[index]
    to_target = target - position_world_m
    distance = float(np.hypot(*to_target))
    direction = to_target / distance if distance > 1e-9 else np.array([1.0, 0.0])
    if distance <= horizon_m:
        if stop_at[index] or index + 1 >= len(waypoints_world_m):
            return Leg(target, np.zeros(2), True, speed)
        after = np.asarray(waypoints_world_m[index + 1], dtype=float) - target
        out = after / max(float(np.hypot(*after)), 1e-9)
        bisector = direction + out
        norm = float(np.hypot(*bisector))
        through = bisector / norm if norm > 1e-6 else out
        return Leg(target, through * min(speed, speeds_mps[index + 1]), True, speed)
    reach = horizon_m
    goal = position_world_m + direction * reach
    while reach < distance and _blocked(goal, obstacles, goal_clearance_m + safety_distance_m):
        reach += 5.0
        goal = position_world_m + direction * reach
    if reach >= distance:
        return local_goal(
            position_world_m,
            waypoints_world_m,
            index,
            stop_at,
            speeds_mps,
            math.inf,
            obstacles,
            safety_distance_m,
            goal_clearance_m,
        )
    return Leg(goal, direction * speed, False, speed)


def _blocked(point: FloatArray, obstacles: Sequence[MovingPolygon], within_m: float) -> bool:
    pts = point.reshape(1, 2)
    return any(
        float(point_polygon_distance(pts, o.vertices_world_m)[0]) < within_m for o in obstacles
    )
