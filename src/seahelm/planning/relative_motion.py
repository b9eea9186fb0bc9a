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
    "time_to_pass",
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


def _turn_velocities(held: FloatArray, v: FloatArray) -> list[FloatArray]:
    """The velocities from ``held`` to ``v``: the courses (and speeds, linearly) between them at
    :data:`TURN_SAMPLES` steps, both ends included."""
    a, speed_a = course_of(held), float(np.hypot(*held))
    turn, dspeed = wrap_angle(course_of(v) - a), float(np.hypot(*v)) - speed_a
    return [
        velocity_of(a + turn * k / TURN_SAMPLES, speed_a + dspeed * k / TURN_SAMPLES)
        for k in range(TURN_SAMPLES + 1)
    ]


def passed_turning(x: FloatArray, held: FloatArray, v: FloatArray, o: Obstacle) -> bool:
    """The boat is past its closest approach on the course ``held``, on ``v``'s and on every
    course (and speed, linearly) the own vessel turns through between them: a boat on a bearing
    between the two is neared while turning, though past on both ends."""
    return all(passed(x, u, o) for u in _turn_velocities(held, v))


def time_to_pass(x: FloatArray, held: FloatArray, v: FloatArray, o: Obstacle) -> float:
    """How long the own vessel holds ``held`` until :func:`passed_turning` holds (``inf``: never,
    as when it runs beside a boat going its way at its speed), both on straight lines.

    The boat is past on a velocity u when its position relative to the own vessel, ``p``, has
    ``p . (v_boat - u) >= 0`` (:func:`passed`). Holding ``held`` for t seconds,
    p(t) = p + (v_boat - held) t, so each course of the turn back asks a + b t >= 0: the
    answer is the least t >= 0 that meets all of them."""
    vo = np.array([o.vx_world_mps, o.vy_world_mps])
    p = np.array([o.x_world_m - float(x[0]), o.y_world_m - float(x[1])])
    lo, hi = 0.0, math.inf
    for u in _turn_velocities(held, v):
        w = vo - u
        a, b = float(p @ w), float((vo - held) @ w)
        if b > 0.0:
            lo = max(lo, -a / b)
        elif b < 0.0:
            hi = min(hi, -a / b)
        elif a < 0.0:
            return math.inf
    return lo if lo <= hi else math.inf
