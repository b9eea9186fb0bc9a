"""The obstacle map of report II: keeps what perception found and broadcasts it.

Each detection replaces the entry of its boat (by ``id``); between detections an obstacle
moves with its estimated constant velocity; one not seen for ``forget_after_s`` is dropped.
A camera track can lose its boat and find it again under a new id: with ``gate_fraction``
set, a detection of an unknown id is associated with the nearest entry not updated by the
same message within max(``gate_min_m``, ``gate_fraction`` x its range from the own vessel),
which keeps its id (the new id becomes an alias), so one boat stays one obstacle. A new
track with no free entry within the gate whose footprint intersects an entry's rectangle is
that boat too (a second track on it), or a boat hidden behind it (ranged onto it by a box whose
bottom is the nearer boat's deck), or a boat beside it: it replaces the entry (the new view,
under the entry's id) if the message has not updated that entry yet, and otherwise only
widens it, about its centre, to cover the new footprint. So two tracks never make two
obstacles that pull at each other (each footprint moving the other's centre reads as a
velocity), and what they cover stays covered. One message updates an entry's position once:
a further footprint of a known track on it widens it too, and one apart from it is dropped.
All known obstacles go to the safety filter and planner, sorted by distance (the first is the
closest, the one the report broadcasts).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

from seahelm.geometry import obstacle_corners, polygon_signed_distance
from seahelm.messages import Obstacle

__all__ = ["MapEntry", "MapParams", "predict_obstacles", "update_map"]


@dataclass(frozen=True, slots=True)
class MapParams:
    """How detections become obstacles, the names of :func:`update_map`'s description
    (scenario: ``perception.advanced.oracle_map`` or ``camera_map``)."""

    forget_after_s: float
    gain: float
    velocity_gain: float
    moving_min_mps: float
    moving_min_age_s: float
    gate_fraction: float | None
    gate_min_m: float
    shrink_gain: float | None
    velocity_min_range_m: float


@dataclass(frozen=True, slots=True)
class MapEntry:
    """``obstacle`` as last corrected, with its estimated velocity; ``moving``: whether that
    velocity is published; ``first_seen_s``: when the entry was made."""

    obstacle: Obstacle
    seen_s: float
    first_seen_s: float
    aliases: frozenset[int] = frozenset()
    moving: bool = True


def _known(entries: Mapping[int, MapEntry], ob: Obstacle) -> int | None:
    """The key of the entry made or joined by ``ob``'s track (its id or an alias), or None."""
    if ob.id in entries:
        return ob.id
    for key, e in entries.items():
        if ob.id in e.aliases:
            return key
    return None


def _predicted(e: MapEntry, t_s: float) -> Obstacle:
    """The entry's obstacle moved to ``t_s`` with its estimated velocity."""
    o, dt = e.obstacle, t_s - e.seen_s
    return replace(
        o, x_world_m=o.x_world_m + o.vx_world_mps * dt, y_world_m=o.y_world_m + o.vy_world_mps * dt
    )


def _associate(
    entries: Mapping[int, MapEntry],
    ob: Obstacle,
    t_s: float,
    taken: set[int],
    gate_fraction: float,
    gate_min_m: float,
    own_xy: tuple[float, float],
) -> tuple[int | None, bool]:
    """For a new track's ``ob``: the key of the entry it joins (None: a new entry) and whether
    it replaces that entry; a key in ``taken`` means: ``ob`` only widens that entry (see the
    module docstring)."""
    gate = max(gate_min_m, gate_fraction * math.dist((ob.x_world_m, ob.y_world_m), own_xy))
    best, best_d = None, gate
    for key, e in entries.items():
        if key in taken:
            continue
        o = _predicted(e, t_s)
        d = math.hypot(o.x_world_m - ob.x_world_m, o.y_world_m - ob.y_world_m)
        if d <= best_d:
            best, best_d = key, d
    if best is not None:
        return best, False
    corners = obstacle_corners(ob)
    over = [
        key
        for key, e in entries.items()
        if polygon_signed_distance(obstacle_corners(_predicted(e, t_s)), corners) < 0.0
    ]
    hit = next((key for key in over if key in taken), over[0] if over else None)
    return hit, hit is not None


def _widened(o: Obstacle, ob: Obstacle) -> Obstacle:
    """``o`` with its length and width grown, about its centre and axes, to cover ``ob``."""
    c, s = math.cos(o.yaw_rad), math.sin(o.yaw_rad)
    length, width = o.length_m, o.width_m
    for x, y in obstacle_corners(ob).tolist():
        dx, dy = x - o.x_world_m, y - o.y_world_m
        length = max(length, 2.0 * abs(dx * c + dy * s))
        width = max(width, 2.0 * abs(dy * c - dx * s))
    return replace(o, length_m=length, width_m=width)


def _toward(old: float, new: float, gain: float, shrink_gain: float | None) -> float:
    """``old`` moved towards ``new`` by ``gain``, or by ``shrink_gain`` (when set) if smaller."""
    return old + (gain if new >= old or shrink_gain is None else shrink_gain) * (new - old)


def _finite(ob: Obstacle) -> bool:
    fields = (ob.x_world_m, ob.y_world_m, ob.yaw_rad, ob.length_m, ob.width_m)
    return all(map(math.isfinite, (*fields, ob.vx_world_mps, ob.vy_world_mps)))


def _corrected(
    old: MapEntry,
    ob: Obstacle,
    key: int,
    aliases: frozenset[int],
    t_s: float,
    params: MapParams,
    own_xy: tuple[float, float],
) -> MapEntry:
    """The entry ``old`` predicted to ``t_s`` and corrected towards the detection ``ob`` (the
    alpha-beta filter of :func:`update_map`, with its rules for the published velocity)."""
    gain = params.gain
    o, dt, p = old.obstacle, t_s - old.seen_s, _predicted(old, t_s)
    px, py = p.x_world_m, p.y_world_m
    rx, ry = ob.x_world_m - px, ob.y_world_m - py
    x, y = px + gain * rx, py + gain * ry
    vx, vy = o.vx_world_mps, o.vy_world_mps
    if dt > 0.0 and math.dist((ob.x_world_m, ob.y_world_m), own_xy) >= params.velocity_min_range_m:
        vx += params.velocity_gain * rx / dt
        vy += params.velocity_gain * ry / dt
    speed = math.hypot(ob.vx_world_mps, ob.vy_world_mps)
    if speed > 0.0:  # measured along its direction: replaces the filter's component
        wx, wy = ob.vx_world_mps / speed, ob.vy_world_mps / speed
        along = vx * wx + vy * wy
        vx, vy = vx + ob.vx_world_mps - along * wx, vy + ob.vy_world_mps - along * wy
    los = math.atan2(y - own_xy[1], x - own_xy[0])
    moving = speed > 0.0 or (
        t_s - old.first_seen_s >= params.moving_min_age_s
        and abs(-vx * math.sin(los) + vy * math.cos(los)) >= params.moving_min_mps
    )
    return MapEntry(
        replace(
            ob,
            id=key,
            x_world_m=x,
            y_world_m=y,
            length_m=_toward(o.length_m, ob.length_m, gain, params.shrink_gain),
            width_m=_toward(o.width_m, ob.width_m, gain, params.shrink_gain),
            vx_world_mps=vx,
            vy_world_mps=vy,
        ),
        t_s,
        old.first_seen_s,
        aliases,
        moving,
    )


def update_map(
    entries: Mapping[int, MapEntry],
    detections: Sequence[Obstacle],
    t_s: float,
    params: MapParams,
    own_xy: tuple[float, float] = (0.0, 0.0),
) -> dict[int, MapEntry]:
    """Fuse the new detections and drop the obstacles not seen for ``forget_after_s``.

    A boat seen before is predicted to ``t_s`` with its velocity and corrected towards the
    detection by ``gain`` (an alpha-beta filter on the centre: 1 trusts each detection fully, as
    for exact oracle rectangles; below 1 averages noisy camera footprints over frames). A
    detection without a velocity of its own gets one estimated from the centre's motion with
    ``velocity_gain`` (beta): 0.005 gives about 0.02 m/s of velocity noise per metre of
    position noise at 3 Hz, and converges in about 5 s. With ``shrink_gain`` set, a length or
    width smaller than the entry's is approached with that gain instead: a boat does not change
    size, and a smaller camera footprint is mostly a partial view (a box cut by the image's
    edge, a few features).

    That velocity is published (:attr:`MapEntry.moving`) only once the entry is
    ``moving_min_age_s`` old and while its component across the line of sight from ``own_xy``
    is at least ``moving_min_mps``. A monocular camera measures bearings well and ranges
    poorly, and its range errors drift as a boat is approached (the waterline's error grows
    like range^2), which the filter reads as motion along the line of sight: static boats got
    0.4-0.6 m/s towards or away from the vessel in the camera campaigns, and the planner failed
    on their predicted motion. A new entry's first footprints of a boat coming into view, or
    half out of it, move with what the camera sees of it (a ghost made beside the vessel crept
    towards it at 0.35 m/s). A boat moving along the line of sight only is followed by its
    position alone. A detection nearer to ``own_xy`` than ``velocity_min_range_m`` corrects the
    position and leaves the velocity as it was: a camera footprint of a boat a few lengths off
    drifts with the view as the vessel passes (it sees another part of the boat), and in the
    camera campaigns static boats 12-18 m off got 0.25 m/s from it. The price: a boat first
    seen nearer than that (coming into the view from beside the vessel) is mapped static.

    A detection with a velocity of its own carries the camera's measured closing velocity
    along its line of sight (`seahelm.perception.closing_speed`, which needs no range): it
    replaces the filter's velocity component in its direction (the component across it stays
    the filter's), and the entry's velocity is published, whatever its age, range or
    direction (a boat coming head on crosses no line of sight). An entry not seen again keeps
    what it was, so a boat that passed out of the view is predicted on with its velocity.

    A detection with a field that is not finite (a perception fed a NaN pose) is ignored.
    """
    out = {k: e for k, e in entries.items() if t_s - e.seen_s <= params.forget_after_s}
    taken: set[int] = set()
    known = [(ob, _known(out, ob)) for ob in detections if _finite(ob)]
    # the tracks the map knows go first: a new track on a mapped boat is then the one dropped
    for ob, key in sorted(known, key=lambda pair: pair[1] is None):
        fresh = False
        if key is None and params.gate_fraction is not None:
            key, fresh = _associate(
                out, ob, t_s, taken, params.gate_fraction, params.gate_min_m, own_xy
            )
        if key in taken:  # the message updated this entry already
            e = out[key]
            if polygon_signed_distance(obstacle_corners(e.obstacle), obstacle_corners(ob)) < 0.0:
                out[key] = replace(e, obstacle=_widened(e.obstacle, ob))
            continue
        if key is None:
            key = ob.id
        taken.add(key)
        old = out.get(key)
        aliases = (old.aliases | {ob.id}) - {key} if old is not None else frozenset()
        if old is None or params.gain >= 1.0 or fresh:
            first = t_s if old is None or fresh else old.first_seen_s
            out[key] = MapEntry(replace(ob, id=key), t_s, first, aliases)
            continue
        out[key] = _corrected(old, ob, key, aliases, t_s, params, own_xy)
    return out


def predict_obstacles(
    entries: Mapping[int, MapEntry], t_s: float, x_world_m: float, y_world_m: float
) -> tuple[Obstacle, ...]:
    """Every obstacle moved to ``t_s`` with its published velocity (zero unless ``moving``),
    closest to (x, y) first."""
    moved = [
        _predicted(e, t_s) if e.moving else replace(e.obstacle, vx_world_mps=0.0, vy_world_mps=0.0)
        for e in entries.values()
    ]
    return tuple(
        sorted(
            moved,
            key=lambda o: (math.hypot(o.x_world_m - x_world_m, o.y_world_m - y_world_m), o.id),
        )
    )
