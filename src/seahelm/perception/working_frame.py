"""The frame the camera pipeline tracks and ranges in: the camera's frame at a working width.

The pipeline's pixel thresholds (`seahelm.perception.tracking.TrackerParams`: feature
spacing, Lucas-Kanade window, eps_d, the flow gates; `TriangulationParams.
max_reprojection_error_px`; `CameraPipelineParams.box_bottom_std_px` and
``waterline_margin_px``; `ClosingParams.box_drift_px`) are pixels of a frame
``CameraPipelineParams.working_width_px`` wide (640: f = 268 px over 100 deg). A wider frame
(Njord's 1920x1080) is averaged down to that width (``cv2.INTER_AREA``, in grey: the tracker
reads grey) and its calibration matrix and the detector's boxes are mapped with it, so every
threshold keeps the angle it had; the detector keeps its own input (the full frame). A frame
no wider than the working width is used as it is: the same arrays, the same path.

Resizing a W x H frame to w x h maps pixel centres by x' = s_x (x + 1/2) - 1/2 with
s_x = w / W (and y the same with s_y = h / H): cv2.resize's convention, in which K's
principal point (W - 1) / 2 is the frame's middle. So K' = A K with
A = [[s_x, 0, (s_x - 1) / 2], [0, s_y, (s_y - 1) / 2], [0, 0, 1]]; a box's corners map by A,
and pixels found in the working frame (the features, for the video) go back by A^-1. For
1920x1080 to 640x360, K' is the 640x360 camera's K.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from seahelm.perception.grayscale import to_gray

__all__ = ["WorkingFrame", "working_frame", "working_size"]

FloatArray = NDArray[np.float64]


def working_size(width_px: int, height_px: int, working_width_px: int | None) -> tuple[int, int]:
    """The working frame's (width, height) for a frame of ``width_px`` x ``height_px``: the
    frame's own when it is no wider than ``working_width_px`` (or that is None), else that
    width with the frame's aspect (the height rounded)."""
    if working_width_px is None or width_px <= working_width_px:
        return width_px, height_px
    return working_width_px, max(round(height_px * working_width_px / width_px), 1)


@dataclass(frozen=True, slots=True, eq=False)
class WorkingFrame:
    """``image`` the working frame (the input itself when not resized), ``K`` its calibration
    matrix, ``scale_xy`` (s_x, s_y): working pixels per frame pixel (1, 1 when not resized)."""

    image: NDArray[np.uint8]
    K: FloatArray
    scale_xy: tuple[float, float]

    @property
    def resized(self) -> bool:
        return self.scale_xy != (1.0, 1.0)

    def boxes(self, detections: NDArray[np.float64] | None) -> NDArray[np.float64] | None:
        """Detections (n, 6) [xmin, ymin, xmax, ymax, confidence, label] in frame pixels, in
        working pixels (None stays None: the detector did not look)."""
        if detections is None or not self.resized:
            return detections
        d = np.array(detections, dtype=np.float64).reshape(-1, 6)
        sx, sy = self.scale_xy
        d[:, [0, 2]] = sx * (d[:, [0, 2]] + 0.5) - 0.5
        d[:, [1, 3]] = sy * (d[:, [1, 3]] + 0.5) - 0.5
        return d

    def frame_pixels(self, points_px: FloatArray) -> FloatArray:
        """Working pixels (m, 2) in frame pixels."""
        if not self.resized:
            return points_px
        sx, sy = self.scale_xy
        p = np.asarray(points_px, dtype=np.float64).reshape(-1, 2)
        return np.column_stack([(p[:, 0] + 0.5) / sx - 0.5, (p[:, 1] + 0.5) / sy - 0.5])


def working_frame(
    image: NDArray[np.uint8], K: FloatArray, working_width_px: int | None
) -> WorkingFrame:
    """The working frame of ``image`` (H, W[, C]) whose calibration matrix is ``K`` (see the
    module docstring)."""
    height_px, width_px = image.shape[:2]
    w, h = working_size(int(width_px), int(height_px), working_width_px)
    if (w, h) == (width_px, height_px):
        return WorkingFrame(image, K, (1.0, 1.0))
    sx, sy = w / width_px, h / height_px
    small = cv2.resize(to_gray(image), (w, h), interpolation=cv2.INTER_AREA)
    A = np.array([[sx, 0.0, 0.5 * (sx - 1.0)], [0.0, sy, 0.5 * (sy - 1.0)], [0.0, 0.0, 1.0]])
    return WorkingFrame(np.asarray(small, dtype=np.uint8), A @ K, (sx, sy))
