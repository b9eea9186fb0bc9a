"""The own vessel and a boat on straight lines: the closest point of approach, whether the boat
is past it, and on a turn from one course to another (seahelm.planning.colreg_manoeuvres).

Positions and velocities in the world frame [m, m/s]; courses counter-clockwise from east [rad].
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from seahelm.colreg.encounter import closest_approach
from seahelm.geometry import wrap_angle
from seahelm.messages import Obstacle

__all__ = [
    "TURN_SAMPLES",
    "boat_radius",
    "course_of",
    "cpa",
    "passed",
    "passed_turning",
    "range_to",
    "velocity_of",
]

FloatArray = NDArray[np.float64]

#: courses between the one held and the one turned to that :func:`passed_turning` checks
TURN_SAMPLES = 8


def cpa(x: FloatArray, v: FloatArray, o: Obstacle) -> tuple[float, float]:
    """``(tcpa, dcpa)`` between the centres, the own vessel at ``x`` moving at ``v``."""
    p_rel = (o.x_world_m - float(x[0]), o.y_world_m - float(x[1]))
    return closest_approach(p_rel, (o.vx_world_mps - float(v[0]), o.vy_world_mps - float(v[1])))


def boat_radius(o: Obstacle) -> float:
    """The radius of the circle about the boat's rectangle: its half-diagonal."""
    return 0.5 * math.hypot(o.length_m, o.width_m)


def range_to(x: FloatArray, o: Obstacle) -> float:
    return math.hypot(o.x_world_m - x[0], o.y_world_m - x[1])


def course_of(v: FloatArray) -> float:
    return math.atan2(float(v[1]), float(v[0]))


def velocity_of(course_rad: float, speed_mps: float) -> FloatArray:
    return np.array([speed_mps * math.cos(course_rad), speed_mps * math.sin(course_rad)])


def passed(x: FloatArray, v: FloatArray, o: Obstacle) -> bool:
    """The boat is at or past its closest approach to the own vessel at velocity ``v``."""
    return cpa(x, v, o)[0] <= 0.0


def passed_turning(x: FloatArray, held: FloatArray, v: FloatArray, o: Obstacle) -> bool:
    """The boat is past its closest approach on the course ``held``, on ``v``'s and on every
    course (and speed, linearly) the own vessel turns through between them: a boat on a bearing
    between the two is neared while turning, though past on both ends."""
    a, speed_a = course_of(held), float(np.hypot(*held))
    turn, dspeed = wrap_angle(course_of(v) - a), float(np.hypot(*v)) - speed_a
    return all(
        passed(x, velocity_of(a + turn * k / TURN_SAMPLES, speed_a + dspeed * k / TURN_SAMPLES), o)
        for k in range(TURN_SAMPLES + 1)
    )
