"""Perception: the front camera and the oracle or camera pipeline."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from seahelm.schema.base import Section

__all__ = [
    "Camera",
    "Perception",
]


class Camera(Section):
    """Njord's front camera (100 deg, 3 frames/s); a lower resolution than its 1920x1080."""

    width_px: Annotated[int, Field(ge=64, le=4096)] = 640
    height_px: Annotated[int, Field(ge=48, le=4096)] = 360
    hfov_deg: Annotated[float, Field(gt=10.0, lt=170.0)] = 100.0
    rate_hz: Annotated[float, Field(ge=0.01, le=100.0)] = 3.0
    mount_m: tuple[
        Annotated[float, Field(ge=-100.0, le=100.0)],
        Annotated[float, Field(ge=-100.0, le=100.0)],
        Annotated[float, Field(gt=0.0, le=100.0)],
    ] = (1.0, 0.0, 1.5)
    pitch_deg: Annotated[float, Field(ge=-60.0, le=60.0)] = 0.0


class Perception(Section):
    """``camera`` (the default): the camera pipeline of report III on the simulated front camera,
    with ``detector`` "model" (the committed ONNX model), "oracle-boxes" (ground-truth boxes)
    or a path (relative to the scenario file) to an .onnx file with the same outputs or an
    Ultralytics export (YOLOv8/YOLO11, or the end-to-end YOLOv10/YOLO26).
    ``search_every``: while no boat is ranged (no track's estimate published, or none left in
    view), the detector looks at one camera frame in that many; the tracker carries the boxes
    through the frames between (their features' flow), which give no estimate. Once a boat is
    ranged, it looks at every frame.
    ``oracle``: ground-truth rectangles within range and field of view (``range_m``,
    ``fov_deg``, optional noise)."""

    kind: Literal["oracle", "camera"] = "camera"
    range_m: Annotated[float, Field(gt=0.0, le=1e5)] = 150.0
    fov_deg: Annotated[float, Field(gt=0.0, le=360.0)] = 100.0
    rate_hz: Annotated[float, Field(ge=0.01, le=100.0)] = 3.0
    noise_std_m: Annotated[float, Field(ge=0.0, le=1000.0)] = 0.0
    detector: str = "model"
    search_every: Annotated[int, Field(ge=1, le=30)] = 2
    camera: Camera = Camera()
