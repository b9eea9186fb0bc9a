"""Shi-Tomasi features in a box and forward-backward Lucas-Kanade flow (report III-B, Algorithm 1).

Steps 1 and 2 of Algorithm 1 on the pixels; :mod:`seahelm.perception.tracking` holds the tracks.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import cv2
import numpy as np
from numpy.typing import NDArray

from seahelm.perception.boxes import inside_box
from seahelm.perception.grayscale import GrayImage

if TYPE_CHECKING:
    from seahelm.perception.tracking import TrackerParams

__all__ = ["extract_features", "lucas_kanade"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


def extract_features(
    gray: GrayImage, box: FloatArray, existing: FloatArray, wanted: int, p: TrackerParams
) -> FloatArray:
    """Up to ``wanted`` new Shi-Tomasi features inside ``box``, away from ``existing``."""
    h, w = gray.shape
    x0, y0 = max(math.floor(box[0]), 0), max(math.floor(box[1]), 0)
    x1, y1 = min(math.ceil(box[2]), w), min(math.ceil(box[3]), h)
    if wanted <= 0 or x1 - x0 < p.block_size or y1 - y0 < p.block_size:
        return np.empty((0, 2))
    roi = gray[y0:y1, x0:x1]
    mask = np.full(roi.shape, 255, dtype=np.uint8)
    radius = max(round(p.min_distance_px), 1)
    for px, py in existing:
        cv2.circle(mask, (round(px) - x0, round(py) - y0), radius, 0, -1)
    corners = cv2.goodFeaturesToTrack(
        roi, wanted, p.quality_level, p.min_distance_px, mask=mask, blockSize=p.block_size
    )
    if corners is None:
        return np.empty((0, 2))
    pts = np.asarray(corners, dtype=np.float64).reshape(-1, 2) + np.array([x0, y0], dtype=float)
    return np.asarray(pts[inside_box(pts, box, 0.0)])


def lucas_kanade(
    prev: GrayImage, gray: GrayImage, p0: NDArray[np.float32], p: TrackerParams
) -> tuple[FloatArray, BoolArray, BoolArray]:
    """Forward t-1 -> t and backward t -> t-1 LK for all points.

    Returns s(t) (N, 2), whether the forward call tracked the point (N,), and whether it
    passed the forward-backward check (N,).
    """
    crit = (
        cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT,
        p.lk_max_iterations,
        p.lk_epsilon_px,
    )

    def lk(a: GrayImage, b: GrayImage, pts: NDArray[np.float32]) -> tuple[Any, Any]:
        moved, status, _ = cv2.calcOpticalFlowPyrLK(
            a,
            b,
            pts,
            None,
            winSize=(p.lk_window_px, p.lk_window_px),
            maxLevel=p.lk_max_level,
            criteria=crit,
            minEigThreshold=p.lk_min_eigen_threshold,
        )
        return moved, status

    pts0 = p0.reshape(-1, 1, 2)
    p1, st1 = lk(prev, gray, pts0)
    p0b, st2 = lk(gray, prev, p1)
    fwd = np.asarray(p1, dtype=np.float64).reshape(-1, 2)
    back = np.asarray(p0b, dtype=np.float64).reshape(-1, 2)
    fb = np.linalg.norm(back - pts0.reshape(-1, 2), axis=1)
    tracked = (np.asarray(st1).reshape(-1) == 1) & np.all(np.isfinite(fwd), axis=1)
    ok = tracked & (np.asarray(st2).reshape(-1) == 1) & (fb <= p.fb_threshold_px)
    return fwd, np.asarray(tracked), np.asarray(ok)
