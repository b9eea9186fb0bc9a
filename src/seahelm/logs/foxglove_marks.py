"""Foxglove's marks shared by the log's views: timestamps, poses, outlines, boxes, colours."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from foxglove.messages import (
    Color,
    LinePrimitive,
    LinePrimitiveLineType,
    Point2,
    Point3,
    PointsAnnotation,
    PointsAnnotationType,
    Pose,
    Quaternion,
    Timestamp,
    Vector3,
)

__all__ = [
    "ESTIMATE_COLOUR",
    "TRUE_COLOUR",
    "WORLD",
    "box_annotation",
    "log_ns",
    "loop_line",
    "planar_pose",
    "timestamp",
]

WORLD = "world"  # the scenario's local East-North-Up frame
TRUE_COLOUR = Color(r=0.85, g=0.1, b=0.1, a=1.0)
ESTIMATE_COLOUR = Color(r=1.0, g=0.6, b=0.0, a=1.0)


def log_ns(t_s: float) -> int:
    """A log time: simulated seconds in nanoseconds."""
    return round(t_s * 1e9)


def timestamp(t_s: float) -> Timestamp:
    """A Foxglove timestamp of simulated seconds."""
    n = log_ns(t_s)
    return Timestamp(n // 1_000_000_000, n % 1_000_000_000)


def planar_pose(x_m: float, y_m: float, yaw_rad: float) -> Pose:
    """A pose on the water plane: position [m, world], yaw [rad] as a quaternion about z."""
    return Pose(
        position=Vector3(x=x_m, y=y_m, z=0.0),
        orientation=Quaternion(z=math.sin(0.5 * yaw_rad), w=math.cos(0.5 * yaw_rad)),
    )


def loop_line(points_xy: Any, colour: Color) -> LinePrimitive:
    """A closed outline on the water plane through ``points_xy`` (n, 2) [m, world]."""
    return LinePrimitive(
        type=LinePrimitiveLineType.LineLoop,
        thickness=2.0,
        scale_invariant=True,
        points=[Point3(x=x, y=y, z=0.0) for x, y in np.asarray(points_xy).tolist()],
        color=colour,
    )


def box_annotation(at: Timestamp, box: Any, colour: Color) -> PointsAnnotation:
    """The outline of an image box [xmin, ymin, xmax, ymax] (pixels)."""
    x0, y0, x1, y1 = (float(v) for v in box)
    return PointsAnnotation(
        timestamp=at,
        type=PointsAnnotationType.LineLoop,
        points=[Point2(x=x, y=y) for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))],
        outline_color=colour,
        thickness=2.0,
    )
