"""Where every boat has been, in the log's 3D scene: ``/viz/tracks``.

At ``TRACK_RATE_HZ`` of simulated time (``seahelm.logs.mcap_log`` calls it so) the own
vessel's true position and each boat's are appended to their tracks, and one ``SceneUpdate``
holds each track whole as a line strip (entity ``own``, and ``boat/<id>`` for each boat that
has moved): the scene at any time, after a seek too, needs only the latest message. To keep
that cheap each track is a polyline of few vertices (:class:`TrackLine`: a point is left out
while the segment that skips it passes within ``TOLERANCE_M`` of every point it skips), so a
boat on a straight course costs two points per message however long the run.
"""

from __future__ import annotations

import math
from typing import Any

import foxglove
import numpy as np
from foxglove.channels import SceneUpdateChannel
from foxglove.messages import (
    Color,
    LinePrimitive,
    LinePrimitiveLineType,
    Point3,
    SceneEntity,
    SceneUpdate,
)

from seahelm.logs.foxglove_marks import TRUE_COLOUR, WORLD, log_ns, timestamp
from seahelm.messages import ObstacleArray, Odometry
from seahelm.nodes import GROUND_TRUTH

__all__ = ["TOLERANCE_M", "TRACKS_TOPIC", "TRACK_RATE_HZ", "TrackLine", "TrackView"]

TRACKS_TOPIC = "/viz/tracks"
TRACK_RATE_HZ = 1.0  # points appended and the scene logged, per simulated second
TOLERANCE_M = 0.2  # how far the drawn line may pass from a point it leaves out
MAX_SKIPPED = 600  # points one segment may stand for: each append checks them all
OWN_COLOUR = Color(r=0.12, g=0.47, b=0.71, a=1.0)


class TrackLine:
    """A track as a polyline of few vertices, built point by point: each point is first the
    line's end; it becomes a vertex when the next point could not be reached from the last
    vertex without passing farther than ``tolerance_m`` from a point in between."""

    def __init__(self, tolerance_m: float) -> None:
        self.tolerance_m = tolerance_m
        self.vertices: list[tuple[float, float]] = []
        self._skipped: list[tuple[float, float]] = []  # since the last vertex, the end last

    def append(self, x_m: float, y_m: float) -> None:
        if not self.vertices:
            self.vertices.append((x_m, y_m))
            return
        end = self._skipped[-1] if self._skipped else self.vertices[-1]
        if math.hypot(x_m - end[0], y_m - end[1]) < 1e-9:
            return  # not moved
        if self._skipped and (
            len(self._skipped) >= MAX_SKIPPED or self._off_line(x_m, y_m) > self.tolerance_m
        ):
            self.vertices.append(self._skipped[-1])
            self._skipped.clear()
        self._skipped.append((x_m, y_m))

    def _off_line(self, x_m: float, y_m: float) -> float:
        """How far the points skipped lie from the segment last vertex -> (x_m, y_m)."""
        a = np.array(self.vertices[-1])
        ab = np.array((x_m, y_m)) - a
        ap = np.array(self._skipped) - a
        t = np.clip(ap @ ab / max(float(ab @ ab), 1e-18), 0.0, 1.0)
        return float(np.linalg.norm(ap - t[:, None] * ab, axis=1).max())

    def points(self) -> list[tuple[float, float]]:
        """The line: its vertices, then the latest point."""
        return self.vertices + self._skipped[-1:]


class TrackView:
    """Appends the own vessel's and the boats' true positions and logs ``/viz/tracks``: call
    :meth:`on_traffic` at ``TRACK_RATE_HZ`` with the true boats (``/sim/obstacles``);
    ``latest`` holds the latest message of each topic logged (the own truth among them)."""

    def __init__(self, context: foxglove.Context, latest: dict[str, Any]) -> None:
        self._channel = SceneUpdateChannel(TRACKS_TOPIC, context=context)
        self._latest = latest
        self._own = TrackLine(TOLERANCE_M)
        self._boats: dict[int, TrackLine] = {}

    def on_traffic(self, t_s: float, boats: ObstacleArray) -> None:
        own: Odometry | None = self._latest.get(GROUND_TRUTH)
        if own is not None:
            self._own.append(own.x_world_m, own.y_world_m)
        for o in boats.obstacles:
            self._boats.setdefault(o.id, TrackLine(TOLERANCE_M)).append(o.x_world_m, o.y_world_m)
        stamp = timestamp(t_s)
        lines = [("own", self._own, OWN_COLOUR)]
        lines += [(f"boat/{i}", line, TRUE_COLOUR) for i, line in sorted(self._boats.items())]
        entities = [
            SceneEntity(timestamp=stamp, frame_id=WORLD, id=name, lines=[_strip(points, colour)])
            for name, line, colour in lines
            if len(points := line.points()) >= 2
        ]
        self._channel.log(SceneUpdate(entities=entities), log_time=log_ns(t_s))


def _strip(points: list[tuple[float, float]], colour: Color) -> LinePrimitive:
    return LinePrimitive(
        type=LinePrimitiveLineType.LineStrip,
        thickness=2.0,
        scale_invariant=True,
        points=[Point3(x=x, y=y, z=0.0) for x, y in points],
        color=colour,
    )
