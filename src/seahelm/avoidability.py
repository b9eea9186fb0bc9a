"""Unavoidable encounters: the boats no course and speed within the vessel's limits escapes.

A run scores its collisions against what the vessel could have done. For each boat the hull
touched (:func:`touched`; a boat the vessel got clear of was avoidable), from its true track
and the own vessel's:

* the *threat time* ``t0``: the latest of the first time the boat came within perception range
  (nothing could react before it was seen) and the boat's last change of course or speed
  before its closest approach (a boat that turns onto a collision course is a new threat when
  it turns: Njord's boat running parallel that turns at a random time);
* from the own vessel's true position, course and speed at ``t0``, every escape of
  `seahelm.planning.escape` (a course and a speed held, flown at the vessel's limits) over a
  fine grid, each against the boat's recorded track from ``t0`` until a while after its
  closest approach to the vessel;
* the escape's miss is the distance from the own vessel's centre to the boat's hull grown by
  the own half-width: the own hull as the disc of its half-width, which is optimistic (a real
  hull is longer), so that an encounter is called unavoidable only when it is.

The encounter is *unavoidable* when the best escape's miss is not positive: no course and speed
held from ``t0``, taken at once and at the vessel's top turn rate and acceleration, clears the
boat: one coming at the vessel faster than it can get out of the way (one faster than its top
speed from dead astern, seen too late to turn away, say). A sequence of commands can do better
than one held command, so "avoidable" here is a claim about held escapes; a collision with a
boat this calls avoidable is seahelm's failure. Sampled every ``step_s``, an escape may pass a
fast boat between two samples: the sampling too errs towards "avoidable".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from seahelm.colreg.evaluator import Track
from seahelm.geometry import polygon_signed_distance, rectangle_corners
from seahelm.planning.escape import EscapeLimits, box_miss, candidate_courses, escape_tracks

__all__ = ["Avoidability", "Unavoidable", "touched", "unavoidable_encounters"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Avoidability:
    """How hard the scoring tries: the vessel's limits (optimistic ones: the thrust's
    acceleration, not the planner's comfortable one), the perception range [m], ``courses``
    courses around the compass at each of ``speed_fractions`` of the top speed, sampled every
    ``step_s`` [s] until ``after_cpa_s`` after the boat's closest approach to the own vessel's
    true track, a change of course [rad] or speed [m/s] larger than ``turn_rad`` or
    ``speed_change_mps`` between samples counted as a manoeuvre."""

    limits: EscapeLimits
    range_m: float
    courses: int = 72
    speed_fractions: tuple[float, ...] = (0.0, 0.25, 0.5, 0.75, 1.0)
    step_s: float = 0.1
    turn_rad: float = math.radians(2.0)
    speed_change_mps: float = 0.1
    after_cpa_s: float = 60.0


@dataclass(frozen=True, slots=True)
class Unavoidable:
    """One unavoidable encounter: the boat, the threat time [s], the best escape's miss [m]
    (not positive) and why, in words."""

    target: int
    threat_s: float
    best_miss_m: float
    reason: str


def _resampled(track: Track, times_s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The track's centres (N, 2), yaws and velocities (N, 2) at ``times_s``."""
    x = np.interp(times_s, track.t_s, track.x_m)
    y = np.interp(times_s, track.t_s, track.y_m)
    yaw = np.interp(times_s, track.t_s, np.unwrap(track.yaw_rad))
    vx = np.interp(times_s, track.t_s, track.vx_mps)
    vy = np.interp(times_s, track.t_s, track.vy_mps)
    return np.stack([x, y], axis=1), yaw, np.stack([vx, vy], axis=1)


def _threat_index(
    own_xy: FloatArray, xy: FloatArray, v: FloatArray, half_diagonal_m: float, a: Avoidability
) -> tuple[int, int, str] | None:
    """The indices of the threat time and of the closest approach, and what made it a
    threat; None: never within range."""
    gap = np.hypot(*(xy - own_xy).T)
    near = np.flatnonzero(gap - half_diagonal_m <= a.range_m)
    if not near.size:
        return None
    seen = int(near[0])
    closest = int(np.argmin(gap))
    speed = np.hypot(v[:, 0], v[:, 1])
    course = np.unwrap(np.arctan2(v[:, 1], v[:, 0]))
    turned = (np.abs(np.diff(course)) > a.turn_rad) & (speed[1:] > a.speed_change_mps)
    changed = np.flatnonzero((turned | (np.abs(np.diff(speed)) > a.speed_change_mps))[:closest])
    if changed.size and int(changed[-1]) + 1 > seen:
        return int(changed[-1]) + 1, closest, "turned or changed speed"
    return seen, closest, "came within perception range"


def touched(own: Track, targets: dict[int, Track]) -> list[int]:
    """The boats whose hull touched the own hull at one of their samples (the own vessel's
    pose interpolated to the boat's sample times)."""
    reach = 0.5 * math.hypot(own.length_m, own.width_m)
    out = []
    for target, track in sorted(targets.items()):
        own_xy, own_yaw, _ = _resampled(own, track.t_s)
        gap = np.hypot(track.x_m - own_xy[:, 0], track.y_m - own_xy[:, 1])
        near = np.flatnonzero(gap <= reach + 0.5 * math.hypot(track.length_m, track.width_m))
        for i in near:
            hull = rectangle_corners(
                own_xy[i, 0], own_xy[i, 1], own_yaw[i], own.length_m, own.width_m
            )
            boat = rectangle_corners(
                track.x_m[i], track.y_m[i], track.yaw_rad[i], track.length_m, track.width_m
            )
            if polygon_signed_distance(hull, boat) <= 0.0:
                out.append(target)
                break
    return out


def unavoidable_encounters(
    own: Track, targets: dict[int, Track], a: Avoidability
) -> list[Unavoidable]:
    """The unavoidable encounters of the module docstring, by boat id."""
    times = np.arange(own.t_s[0], own.t_s[-1] + 1e-9, a.step_s)
    if len(times) < 2:
        return []
    own_xy, own_yaw, own_v = _resampled(own, times)
    out = []
    for target, track in sorted(targets.items()):
        inside = (times >= track.t_s[0]) & (times <= track.t_s[-1])
        if inside.sum() < 2:
            continue
        t = times[inside]
        xy, yaw, v = _resampled(track, t)
        half_diagonal = 0.5 * math.hypot(track.length_m, track.width_m)
        found = _threat_index(own_xy[inside], xy, v, half_diagonal, a)
        if found is None:
            continue
        i0, closest, why = found
        i1 = min(len(t), max(closest, i0) + int(a.after_cpa_s / a.step_s) + 1)
        j = int(np.flatnonzero(inside)[i0])  # the own sample at the threat time
        speed = float(np.hypot(*own_v[j]))
        heading = math.atan2(own_v[j, 1], own_v[j, 0]) if speed > 0.05 else float(own_yaw[j])
        grid = np.meshgrid(
            candidate_courses(a.courses, heading),
            np.asarray(a.speed_fractions) * a.limits.top_speed_mps,
        )
        courses, speeds = grid[0].ravel(), grid[1].ravel()
        ahead = t[i0:i1] - t[i0]
        flown = escape_tracks(own_xy[j], heading, speed, courses, speeds, a.limits, ahead)
        grow = 0.5 * own.width_m
        miss = box_miss(
            flown, xy[i0:i1], yaw[i0:i1], 0.5 * track.length_m + grow, 0.5 * track.width_m + grow
        )
        best = float(miss.max())
        if best > 0.0:
            continue
        rel = xy[i0] - own_xy[j]
        bearing = math.degrees((heading - math.atan2(rel[1], rel[0])) % (2.0 * math.pi))
        reason = (
            f"boat {target} {why} at t = {t[i0]:.1f} s, {np.hypot(*rel):.0f} m off at "
            f"a relative bearing of {bearing:.0f} deg, {np.hypot(*v[i0]):.1f} m/s: no course "
            f"and speed held within the vessel's limits ({a.limits.top_speed_mps:.1f} m/s, "
            f"{a.limits.accel_mps2:.2f} m/s^2, {math.degrees(a.limits.yaw_rate_rps):.0f} deg/s)"
            f" clears it (best miss {best:.2f} m)"
        )
        out.append(Unavoidable(target, float(t[i0]), best, reason))
    return out
