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
        corners = obstacle_corners(ob)
        rel = corners - np.array([x_world_m, y_world_m])
        dist = np.hypot(rel[:, 0], rel[:, 1])
        near = dist <= params.range_m
        if any(_in_sector(rel, near, yaw_rad + axis, params.fov_rad) for axis in params.axes_rad):
            if params.noise_std_m > 0.0:
                dx, dy = rng.normal(0.0, params.noise_std_m, 2)
                ob = replace(
                    ob, x_world_m=ob.x_world_m + float(dx), y_world_m=ob.y_world_m + float(dy)
                )
            seen.append(ob)
    return tuple(seen)


def _in_sector(rel: np.ndarray, near: np.ndarray, axis_rad: float, fov_rad: float) -> bool:
    """Whether a corner within range (``near``) lies within ``fov_rad`` about ``axis_rad``."""
    bearing = np.array([abs(wrap_angle(math.atan2(y, x) - axis_rad)) for x, y in rel])
    return bool(np.any(near & (bearing <= fov_rad / 2.0)))
