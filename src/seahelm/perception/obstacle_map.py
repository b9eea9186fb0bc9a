"""The obstacle map of report II: keeps what perception found and broadcasts it.

Each detection replaces the entry of its boat (by ``id``); between detections an obstacle
moves with its estimated constant velocity; one not seen for ``forget_after_s`` is dropped.
All known obstacles go to the safety filter and planner, sorted by distance (the first is the
closest, the one the report broadcasts).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

from seahelm.messages import Obstacle

__all__ = ["MapEntry", "predict_obstacles", "update_map"]


@dataclass(frozen=True, slots=True)
class MapEntry:
    obstacle: Obstacle
    seen_s: float


def update_map(
    entries: Mapping[int, MapEntry],
    detections: Sequence[Obstacle],
    t_s: float,
    forget_after_s: float,
    gain: float = 1.0,
    velocity_gain: float = 0.005,
) -> dict[int, MapEntry]:
    """Fuse the new detections and drop the obstacles not seen for ``forget_after_s``.

    A boat seen before is predicted to ``t_s`` with its velocity and corrected towards the
    detection by ``gain`` (an alpha-beta filter on the centre: 1 trusts each detection fully, as
    for exact oracle rectangles; below 1 averages noisy camera footprints over frames). A
    detection without a velocity of its own gets one estimated from the centre's motion with
    ``velocity_gain`` (beta): 0.005 gives about 0.02 m/s of velocity noise per metre of
    position noise at 3 Hz, and converges in about 5 s.
    """
    out = {k: e for k, e in entries.items() if t_s - e.seen_s <= forget_after_s}
    for ob in detections:
        old = out.get(ob.id)
        if old is None or gain >= 1.0:
            out[ob.id] = MapEntry(ob, t_s)
            continue
        o, dt = old.obstacle, t_s - old.seen_s
        px, py = o.x_world_m + o.vx_world_mps * dt, o.y_world_m + o.vy_world_mps * dt
        rx, ry = ob.x_world_m - px, ob.y_world_m - py
        vx, vy = ob.vx_world_mps, ob.vy_world_mps
        if vx == 0.0 and vy == 0.0 and dt > 0.0:
            vx = o.vx_world_mps + velocity_gain * rx / dt
            vy = o.vy_world_mps + velocity_gain * ry / dt
        out[ob.id] = MapEntry(
            replace(
                ob,
                x_world_m=px + gain * rx,
                y_world_m=py + gain * ry,
                length_m=o.length_m + gain * (ob.length_m - o.length_m),
                width_m=o.width_m + gain * (ob.width_m - o.width_m),
                vx_world_mps=vx,
                vy_world_mps=vy,
            ),
            t_s,
        )
    return out


def predict_obstacles(
    entries: Mapping[int, MapEntry], t_s: float, x_world_m: float, y_world_m: float
) -> tuple[Obstacle, ...]:
    """Every obstacle moved to ``t_s`` with its velocity, closest to (x, y) first."""
    moved = [
        replace(
            e.obstacle,
            x_world_m=e.obstacle.x_world_m + e.obstacle.vx_world_mps * (t_s - e.seen_s),
            y_world_m=e.obstacle.y_world_m + e.obstacle.vy_world_mps * (t_s - e.seen_s),
        )
        for e in entries.values()
    ]
    return tuple(
        sorted(
            moved,
            key=lambda o: (math.hypot(o.x_world_m - x_world_m, o.y_world_m - y_world_m), o.id),
        )
    )
