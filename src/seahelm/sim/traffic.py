"""The other boats' motion: straight legs at constant velocity, changed by scheduled manoeuvres.

A :class:`Target` is a boat's start (an :class:`~seahelm.messages.Obstacle` at t = 0, its
velocity held until the first manoeuvre) and its manoeuvres: from a manoeuvre's time on, the
boat sails course ``yaw_rad`` at ``speed_mps``, its rectangle turned onto the course (the turn
and the speed change are instantaneous). A manoeuvre's time is given, or drawn uniformly in a
window ``[earliest_s, latest_s]`` from the run's generator (:func:`draw_times`): Njord's "a boat
that turns onto a collision course at a random time".

The motion is exact and piecewise linear: :func:`legs` computes where each leg starts once,
and :func:`obstacle_at` evaluates a leg in closed form, so a boat's position at t has no
integration drift and is the same whatever the simulator's step. Angles are radians, yaw
counter-clockwise from east; velocities world frame.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, replace

import numpy as np

from seahelm.messages import Obstacle

__all__ = ["Leg", "Manoeuvre", "Target", "draw_times", "is_static", "legs", "obstacle_at"]


@dataclass(frozen=True, slots=True)
class Manoeuvre:
    """From a time in ``[earliest_s, latest_s]`` (a given time: both equal) on, course
    ``yaw_rad`` at ``speed_mps`` >= 0."""

    earliest_s: float
    latest_s: float
    yaw_rad: float
    speed_mps: float


@dataclass(frozen=True, slots=True)
class Target:
    """A boat: where it is at t = 0 with its first velocity, and its manoeuvres in time order
    (each window after the one before)."""

    start: Obstacle
    manoeuvres: tuple[Manoeuvre, ...] = ()


@dataclass(frozen=True, slots=True)
class Leg:
    """A straight leg from ``start_s`` on: the boat at ``start_s`` and its velocity."""

    start_s: float
    boat: Obstacle


def is_static(target: Target) -> bool:
    """Whether the boat never moves: no velocity and no manoeuvre."""
    o = target.start
    return not (o.vx_world_mps or o.vy_world_mps or target.manoeuvres)


def draw_times(target: Target, rng: np.random.Generator) -> tuple[float, ...]:
    """The time of each manoeuvre: a given time as it is, a window's uniformly drawn from
    ``rng`` (one draw per window, in order; none for given times)."""
    return tuple(
        m.earliest_s if m.latest_s == m.earliest_s else float(rng.uniform(m.earliest_s, m.latest_s))
        for m in target.manoeuvres
    )


def legs(target: Target, times_s: tuple[float, ...]) -> tuple[Leg, ...]:
    """The boat's straight legs when its manoeuvres happen at ``times_s`` (non-decreasing, one
    per manoeuvre): the first from t = 0, one more from each manoeuvre."""
    if len(times_s) != len(target.manoeuvres):
        raise ValueError(f"expected {len(target.manoeuvres)} manoeuvre times, got {len(times_s)}")
    out = [Leg(0.0, target.start)]
    for m, t_s in zip(target.manoeuvres, times_s, strict=True):
        if t_s < out[-1].start_s:
            raise ValueError(
                f"expected manoeuvre times in order, got {t_s} after {out[-1].start_s}"
            )
        here = _along(out[-1], t_s)
        out.append(
            Leg(
                t_s,
                replace(
                    here,
                    yaw_rad=m.yaw_rad,
                    vx_world_mps=m.speed_mps * math.cos(m.yaw_rad),
                    vy_world_mps=m.speed_mps * math.sin(m.yaw_rad),
                ),
            )
        )
    return tuple(out)


def obstacle_at(boat_legs: tuple[Leg, ...], t_s: float) -> Obstacle:
    """The boat at ``t_s``: on the last leg started by then (before t = 0: the first leg, run
    backwards), with that leg's velocity and yaw."""
    starts = [leg.start_s for leg in boat_legs]
    k = max(bisect.bisect_right(starts, t_s) - 1, 0)
    return _along(boat_legs[k], t_s)


def _along(leg: Leg, t_s: float) -> Obstacle:
    o, dt = leg.boat, t_s - leg.start_s
    return replace(
        o, x_world_m=o.x_world_m + o.vx_world_mps * dt, y_world_m=o.y_world_m + o.vy_world_mps * dt
    )
