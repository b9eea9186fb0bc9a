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
) -> dict[int, MapEntry]:
    """Insert the new detections and drop the obstacles not seen for ``forget_after_s``."""
    out = {k: e for k, e in entries.items() if t_s - e.seen_s <= forget_after_s}
    for ob in detections:
        out[ob.id] = MapEntry(ob, t_s)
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
