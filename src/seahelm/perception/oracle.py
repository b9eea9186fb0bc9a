"""Oracle perception: the ground-truth rectangles of the boats the cameras could see.

A boat is seen when one of its corners lies within ``range_m`` of the own vessel and within the
horizontal field of view of one of the cameras (each centred on its axis: the bow for the front
camera, abeam for the side ones, astern for the back one), so that the cameras together cover
the union of their sectors. Optional white noise
(``noise_std_m``) perturbs the reported centre. This stands in for the camera pipeline of
report III and publishes the same message.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from seahelm.geometry import obstacle_corners, wrap_angle
from seahelm.messages import Obstacle

__all__ = ["OracleParams", "visible_obstacles"]


@dataclass(frozen=True, slots=True)
class OracleParams:
    """Range [m] and full field of view [rad] of each camera, the standard deviation [m] of
    the noise on the rectangles' centres, and the axes of the cameras' sectors [rad off the
    bow, counter-clockwise] (scenario: ``perception``)."""

    range_m: float
    fov_rad: float
    noise_std_m: float
    axes_rad: tuple[float, ...]


def visible_obstacles(
    x_world_m: float,
    y_world_m: float,
    yaw_rad: float,
    obstacles: Sequence[Obstacle],
    params: OracleParams,
    rng: np.random.Generator,
) -> tuple[Obstacle, ...]:
    """The obstacles within range and a camera's field of view, with noise from ``rng``."""
    seen = []
    for ob in obstacles:
        rel = obstacle_corners(ob) - np.array([x_world_m, y_world_m])
        near = np.hypot(rel[:, 0], rel[:, 1]) <= params.range_m
        # the world bearing of each corner within range (one atan2 per corner, not per camera)
        rel_near = [xy for xy, n in zip(rel.tolist(), near, strict=True) if n]
        bearings = [math.atan2(y, x) for x, y in rel_near]
        if any(_in_sector(bearings, yaw_rad + a, params.fov_rad) for a in params.axes_rad):
            if params.noise_std_m > 0.0:
                dx, dy = rng.normal(0.0, params.noise_std_m, 2)
                ob = replace(
                    ob, x_world_m=ob.x_world_m + float(dx), y_world_m=ob.y_world_m + float(dy)
                )
            seen.append(ob)
    return tuple(seen)


def _in_sector(bearings_rad: list[float], axis_rad: float, fov_rad: float) -> bool:
    """Whether one of ``bearings_rad`` lies within ``fov_rad`` about ``axis_rad`` (world)."""
    return any(abs(wrap_angle(b - axis_rad)) <= fov_rad / 2.0 for b in bearings_rad)
