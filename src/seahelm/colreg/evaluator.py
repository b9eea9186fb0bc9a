"""A run's encounters found, classified and scored by COLREG rules 8 and 13-17.

From the own vessel's trajectory and each target's (:class:`Track`: t, x, y, yaw and the
velocity over ground, world frame), :func:`evaluate` finds every encounter and scores it with
the thresholds of NTNU's colav-simulator evaluator scaled to this vessel
(:class:`~seahelm.colreg.thresholds.ColregThresholds`; figures and sources in docs/colreg.md).

- **Entry.** An encounter enters the evaluation at the first sample at which the target is
  within ``entry_range_m`` (between the hull centres) and a risk of collision exists: both
  keeping their course and speed, the straight-line closest approach comes within
  ``horizon_s`` and closer than ``preferred_passing_m`` between the hulls (the centres' distance
  less both circumradii). Not before the own vessel is under way (its speed has first reached
  ``underway_fraction`` of the cruise speed) nor with a target slower than
  ``target_min_speed_mps``. It is classified there, once, by
  :func:`seahelm.colreg.encounter.classify` on the courses over ground; it ends when the target
  leaves ``entry_range_m``, and the target may then enter a new one.
- **Closest approach.** The least hull-to-hull distance (the rectangles' signed distance, <= 0
  in contact) over the encounter; ``passing_side``: the side of the own hull the target is on
  there.
- **Measures** (:class:`seahelm.colreg.rules.Measures`): the own course and speed changes from
  entry to the closest approach, to stage 3 and from stage 4; whether it crossed ahead of the
  target (its bearing from the target's bow changed sign inside 90 deg of the bow); whether it
  was within ``ahead_rad`` of the target's bow at the closest approach.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from seahelm.colreg.encounter import EncounterType, Role, classify, role_of
from seahelm.colreg.rules import Manoeuvre, Measures, RuleScore, score_rules
from seahelm.colreg.thresholds import ColregThresholds
from seahelm.geometry import polygon_signed_distance, rectangle_corners

__all__ = ["Encounter", "Track", "evaluate"]

FloatArray = npt.NDArray[np.float64]

#: slower than this a vessel's course is its heading [m/s]
STILL_MPS = 1e-3


@dataclass(frozen=True, slots=True)
class Track:
    """A vessel's trajectory, one row per sample (world frame, yaw counter-clockwise from
    east), and its hull."""

    t_s: FloatArray
    x_m: FloatArray
    y_m: FloatArray
    yaw_rad: FloatArray
    vx_mps: FloatArray
    vy_mps: FloatArray
    length_m: float
    width_m: float


@dataclass(frozen=True, slots=True)
class Encounter:
    """One encounter with target ``target``; ``cpa_m`` between the hulls; ``complete``: the
    closest approach came before the trajectories ended."""

    target: int
    kind: EncounterType
    role: Role
    entered_s: float
    cpa_s: float
    cpa_m: float
    passing_side: str
    crossed_ahead: bool | None
    rules: dict[str, RuleScore]
    complete: bool

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.rules.values())


@dataclass(frozen=True, slots=True)
class _Pair:
    """The own vessel and one target on the own samples where both are known."""

    t: FloatArray
    own_x: FloatArray
    own_y: FloatArray
    own_yaw: FloatArray
    own_course: FloatArray
    own_speed: FloatArray
    tgt_x: FloatArray
    tgt_y: FloatArray
    tgt_yaw: FloatArray
    tgt_course: FloatArray
    tgt_speed: FloatArray
    range_m: FloatArray  # between the centres
    predicted_gap_m: FloatArray  # straight-line closest approach, less both circumradii
    t_cpa_s: FloatArray  # its time from now (inf: no relative motion)
    own: Track
    tgt: Track


def _wrap(a: FloatArray) -> FloatArray:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def _course(vx: FloatArray, vy: FloatArray, yaw: FloatArray) -> tuple[FloatArray, FloatArray]:
    speed = np.hypot(vx, vy)
    return np.where(speed > STILL_MPS, np.arctan2(vy, vx), yaw), speed


def _pair(own: Track, tgt: Track) -> _Pair | None:
    inside = (own.t_s >= tgt.t_s[0] - 1e-9) & (own.t_s <= tgt.t_s[-1] + 1e-9)
    if not inside.any():
        return None
    t = own.t_s[inside]
    ox, oy, oyaw = own.x_m[inside], own.y_m[inside], own.yaw_rad[inside]
    ovx, ovy = own.vx_mps[inside], own.vy_mps[inside]
    tx, ty = np.interp(t, tgt.t_s, tgt.x_m), np.interp(t, tgt.t_s, tgt.y_m)
    tvx, tvy = np.interp(t, tgt.t_s, tgt.vx_mps), np.interp(t, tgt.t_s, tgt.vy_mps)
    tyaw = np.interp(t, tgt.t_s, np.unwrap(tgt.yaw_rad))
    own_course, own_speed = _course(ovx, ovy, oyaw)
    tgt_course, tgt_speed = _course(tvx, tvy, tyaw)
    dx, dy, dvx, dvy = tx - ox, ty - oy, tvx - ovx, tvy - ovy
    v2 = dvx * dvx + dvy * dvy
    moving = v2 > 1e-12
    t_cpa = np.where(moving, -(dx * dvx + dy * dvy) / np.where(moving, v2, 1.0), np.inf)
    lead = np.where(moving, t_cpa, 0.0)
    radii = 0.5 * (math.hypot(own.length_m, own.width_m) + math.hypot(tgt.length_m, tgt.width_m))
    gap = np.hypot(dx + dvx * lead, dy + dvy * lead) - radii
    return _Pair(
        t, ox, oy, oyaw, own_course, own_speed, tx, ty, tyaw, tgt_course, tgt_speed,
        np.hypot(dx, dy), gap, t_cpa, own, tgt,
    )  # fmt: skip


def _hull_distance(p: _Pair, k: int) -> float:
    own, tgt = p.own, p.tgt
    a = rectangle_corners(p.own_x[k], p.own_y[k], p.own_yaw[k], own.length_m, own.width_m)
    b = rectangle_corners(p.tgt_x[k], p.tgt_y[k], p.tgt_yaw[k], tgt.length_m, tgt.width_m)
    return polygon_signed_distance(a, b)


def _closest(p: _Pair, i0: int, end: int) -> tuple[int, float]:
    """The sample and hull-to-hull distance of the closest approach in ``[i0, end)``: exact,
    the hulls compared only where the centres' distance less both circumradii (a lower bound
    of the hulls' distance) does not rule the sample out."""
    r = p.range_m[i0:end]
    best = _hull_distance(p, i0 + int(np.argmin(r)))
    radii = 0.5 * (
        math.hypot(p.own.length_m, p.own.width_m) + math.hypot(p.tgt.length_m, p.tgt.width_m)
    )
    candidates = i0 + np.flatnonzero(r - radii <= best)
    distances = [_hull_distance(p, int(k)) for k in candidates]
    j = int(np.argmin(distances))
    return int(candidates[j]), float(distances[j])


def _onset(change: FloatArray, detectable: float) -> int:
    """The last sample, up to the largest ``change``, at which it was not yet detectable."""
    peak = int(np.argmax(change))
    return int(np.flatnonzero(change[: peak + 1] <= detectable)[-1])


def _manoeuvre(p: _Pair, i: int, j: int, th: ColregThresholds) -> Manoeuvre:
    """The own vessel's changes over samples ``i..j`` against sample ``i``."""
    starboard = -_wrap(p.own_course[i : j + 1] - p.own_course[i])  # positive to starboard
    speed = np.abs(p.own_speed[i : j + 1] - p.own_speed[i]) / max(p.own_speed[i], STILL_MPS)
    to_starboard, to_port = max(float(starboard.max()), 0.0), max(float(-starboard.min()), 0.0)
    side = starboard if to_starboard >= to_port else -starboard
    kinds = [  # (against readily apparent, change, its detectable threshold)
        (max(to_starboard, to_port) / th.apparent_course_rad, side, th.detectable_course_rad),
        (float(speed.max()) / th.apparent_speed_change, speed, th.detectable_speed_change),
    ]
    seen = [k for k in kinds if float(k[1].max()) > k[2]]
    onset = None
    if seen:
        _, change, detectable = max(seen, key=lambda k: k[0])
        onset = float(p.range_m[i + _onset(change, detectable)])
    return Manoeuvre(to_starboard, to_port, float(speed.max()), onset)


def _crossed_ahead(p: _Pair, i0: int, end: int) -> tuple[bool, FloatArray]:
    """Whether the own vessel crossed the target's course line ahead of its bow in
    ``[i0, end)``, and the own vessel's bearing from the target's bow (alpha) there."""
    line = np.arctan2(p.own_y[i0:end] - p.tgt_y[i0:end], p.own_x[i0:end] - p.tgt_x[i0:end])
    alpha = _wrap(p.tgt_course[i0:end] - line)
    front = np.abs(alpha) < 0.5 * np.pi
    flips = (alpha[:-1] * alpha[1:] < 0.0) & front[:-1] & front[1:]
    return bool(flips.any()), alpha


def _first(mask: FloatArray | npt.NDArray[np.bool_], i0: int, k: int) -> int | None:
    hits = np.flatnonzero(mask[i0 : k + 1])
    return i0 + int(hits[0]) if hits.size else None


def _encounter(p: _Pair, target: int, i0: int, end: int, th: ColregThresholds) -> Encounter:
    kind = classify(
        (float(p.own_x[i0]), float(p.own_y[i0])),
        float(p.own_course[i0]),
        (float(p.tgt_x[i0]), float(p.tgt_y[i0])),
        float(p.tgt_course[i0]),
        th.criteria,
    )
    k, cpa_m = _closest(p, i0, end)
    dx, dy = p.tgt_x[k] - p.own_x[k], p.tgt_y[k] - p.own_y[k]
    port = math.cos(p.own_yaw[k]) * dy - math.sin(p.own_yaw[k]) * dx > 0.0
    crossed, alpha = _crossed_ahead(p, i0, end)
    i3 = _first(p.range_m <= th.stage3_range_m, i0, k)
    i4 = _first(p.range_m <= th.stage4_range_m, i0, k)
    must_act = i4 is not None and bool(
        p.t_cpa_s[i4] >= 0.0 and p.predicted_gap_m[i4] < th.min_passing_m
    )
    m = Measures(
        kind=kind,
        entry_range_m=float(p.range_m[i0]),
        cpa_m=cpa_m,
        passing_side="port" if port else "starboard",
        crossed_ahead=crossed,
        ahead_at_cpa=bool(abs(alpha[k - i0]) < th.ahead_rad),
        action=_manoeuvre(p, i0, k, th),
        keep=_manoeuvre(p, i0, k if i3 is None else i3, th),
        late=None if i4 is None else _manoeuvre(p, i4, k, th),
        must_act=must_act,
    )
    complete = k < len(p.t) - 1
    rules = score_rules(m, th)
    if not complete:
        note = " (the trajectories end before the closest approach)"
        rules = {n: replace(r, why=r.why + note) for n, r in rules.items()}
    crossing = kind in (EncounterType.CROSSING_GIVE_WAY, EncounterType.CROSSING_STAND_ON)
    return Encounter(
        target=target,
        kind=kind,
        role=role_of(kind),
        entered_s=float(p.t[i0]),
        cpa_s=float(p.t[k]),
        cpa_m=cpa_m,
        passing_side=m.passing_side,
        crossed_ahead=crossed if crossing else None,
        rules=rules,
        complete=complete,
    )


def _underway_s(own: Track, cruise_mps: float, th: ColregThresholds) -> float:
    """When the own vessel first reaches ``underway_fraction`` of its cruise speed (its top
    speed if it never does)."""
    speed = np.hypot(own.vx_mps, own.vy_mps)
    reached = np.flatnonzero(speed >= th.underway_fraction * cruise_mps)
    return float(own.t_s[reached[0] if reached.size else int(np.argmax(speed))])


def evaluate(
    own: Track, targets: Mapping[int, Track], th: ColregThresholds, cruise_mps: float
) -> list[Encounter]:
    """Every encounter of the own vessel with each target, in order of entry; ``cruise_mps``:
    the own vessel's cruise speed (when it is under way)."""
    if not len(own.t_s):
        return []
    underway_s = _underway_s(own, cruise_mps, th)
    found: list[Encounter] = []
    for target, tgt in sorted(targets.items()):
        p = _pair(own, tgt) if len(tgt.t_s) else None
        if p is None:
            continue
        risk = (p.t_cpa_s >= 0.0) & (p.t_cpa_s <= th.horizon_s)
        risk &= p.predicted_gap_m < th.preferred_passing_m
        enter = risk & (p.range_m <= th.entry_range_m) & (p.t >= underway_s)
        enter &= p.tgt_speed >= th.target_min_speed_mps
        i = 0
        while (hits := np.flatnonzero(enter[i:])).size:
            i0 = i + int(hits[0])
            left = np.flatnonzero(p.range_m[i0:] > th.entry_range_m)
            end = i0 + int(left[0]) if left.size else len(p.t)
            found.append(_encounter(p, target, i0, end, th))
            i = end
    return sorted(found, key=lambda e: (e.entered_s, e.target))
