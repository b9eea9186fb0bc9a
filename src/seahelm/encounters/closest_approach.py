"""The closest point of approach of two boats on straight lines, and its inverse: where to put a
target so that it comes closest at a given time and distance.

With the own vessel at the origin moving at ``v_own`` and a target starting at ``p`` moving at
``v``, the relative position is ``d(t) = p + w t``, ``w = v - v_own``; the closest approach is
at ``tcpa = -p.w / |w|^2`` at distance ``dcpa = |p x w| / |w|``.

The inverse (:func:`place_target`) fixes the target's relative bearing (the world direction
``e`` of ``p``), its speed and the wanted ``tcpa > 0``, ``dcpa >= 0``. Writing ``w = m u`` with
``u`` at an angle ``delta`` from ``-e``, the two conditions give ``|p| = sqrt(dcpa^2 + (m
tcpa)^2)`` and ``tan |delta| = dcpa / (m tcpa)`` (the target passes ``dcpa`` to one side or the
other: the sign of ``delta``); the target's speed fixes ``m`` through ``|v_own + m u| = speed``,
one equation in ``m`` on ``(0, |v_own| + speed]`` solved by bracketing every sign change on a
grid and refining it with Brent's method. For ``dcpa = 0`` (the collision course of the field:
DNV's trafficgen, ``find_start_position_target_ship``) ``w`` lies along ``-e`` and the
equation is a quadratic in ``m``, solved in closed form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from seahelm.colreg.encounter import closest_approach
from seahelm.geometry import FloatArray

__all__ = ["Placement", "closest_approach", "place_target"]

#: grid points on (0, |v_own| + speed] that bracket the roots (a root closer to another than
#: the grid's step is missed, and the caller draws again)
GRID_POINTS = 400

#: what fixes w(m) besides m: the bearing's direction, the side, dcpa and tcpa
_Shape = tuple[FloatArray, FloatArray, float, float]


@dataclass(frozen=True, slots=True)
class Placement:
    """A target's start (relative to the own vessel's) and velocity, world frame."""

    x_m: float
    y_m: float
    vx_mps: float
    vy_mps: float


def place_target(
    v_own_mps: tuple[float, float],
    bearing_world_rad: float,
    speed_mps: float,
    tcpa_s: float,
    dcpa_m: float,
) -> tuple[Placement, ...]:
    """Every start and velocity of a target at the world direction ``bearing_world_rad`` from
    the own vessel (counter-clockwise from east), sailing at ``speed_mps``, whose straight-line
    closest approach to the own vessel is at ``tcpa_s`` and ``dcpa_m`` (none: no such course)."""
    if tcpa_s <= 0.0 or dcpa_m < 0.0 or speed_mps < 0.0:
        raise ValueError(
            f"expected tcpa > 0, dcpa >= 0, speed >= 0, got {tcpa_s}, {dcpa_m}, {speed_mps}"
        )
    vo = np.asarray(v_own_mps, dtype=float)
    e = np.array([math.cos(bearing_world_rad), math.sin(bearing_world_rad)])
    e_left = np.array([-e[1], e[0]])
    if dcpa_m == 0.0:
        return _collision_courses(vo, e, speed_mps, tcpa_s)
    m_max = (float(np.hypot(*vo)) + speed_mps) * (1.0 + 1e-6) + 1e-9
    grid = np.linspace(m_max / GRID_POINTS, m_max, GRID_POINTS)
    out = []
    for side in (1.0, -1.0):
        shape = (e, side * e_left, dcpa_m, tcpa_s)

        def excess(m: float, shape: _Shape = shape) -> float:
            return float(np.hypot(*(vo + _relative(np.array([m]), *shape)[0]))) - speed_mps

        values = np.hypot(*(vo + _relative(grid, *shape)).T) - speed_mps
        for k in np.flatnonzero((values[:-1] == 0.0) | (values[:-1] * values[1:] < 0.0)):
            m = grid[k] if values[k] == 0.0 else brentq(excess, grid[k], grid[k + 1], xtol=1e-13)
            w = _relative(np.array([m]), *shape)[0]
            p = math.hypot(dcpa_m, m * tcpa_s) * e
            out.append(Placement(float(p[0]), float(p[1]), *(float(c) for c in vo + w)))
    return tuple(out)


def _relative(
    m: FloatArray, e: FloatArray, side: FloatArray, dcpa_m: float, tcpa_s: float
) -> FloatArray:
    """The relative velocity ``w(m)``, one row per ``m``: ``|w| = m`` at ``delta(m)`` from
    ``-e``, towards ``side`` (``e`` turned a quarter either way)."""
    delta = np.arctan2(dcpa_m, m * tcpa_s)
    w: FloatArray = m[:, None] * (-np.cos(delta)[:, None] * e + np.sin(delta)[:, None] * side)
    return w


def _collision_courses(
    vo: FloatArray, e: FloatArray, speed_mps: float, tcpa_s: float
) -> tuple[Placement, ...]:
    """``dcpa = 0`` in closed form: ``w = -k e`` with ``|v_own - k e| = speed``, ``k > 0``."""
    b = float(vo @ e)
    disc = b * b - float(vo @ vo) + speed_mps * speed_mps
    if disc < 0.0:
        return ()
    roots = sorted({b + math.sqrt(disc), b - math.sqrt(disc)}, reverse=True)
    return tuple(
        Placement(*(float(c) for c in k * tcpa_s * e), *(float(c) for c in vo - k * e))
        for k in roots
        if k > 0.0
    )
