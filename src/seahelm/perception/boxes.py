"""Detection boxes [xmin, ymin, xmax, ymax, ...] in pixels: overlap, clipping, points inside."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["box_iou", "clip_detections", "inside_box"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]


def box_iou(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Intersection over union (n, m) of boxes a (n, 4) and b (m, 4) [xmin, ymin, xmax, ymax]."""
    a_ = np.asarray(a, dtype=np.float64).reshape(-1, 4)
    b_ = np.asarray(b, dtype=np.float64).reshape(-1, 4)
    ix = np.minimum(a_[:, None, 2], b_[None, :, 2]) - np.maximum(a_[:, None, 0], b_[None, :, 0])
    iy = np.minimum(a_[:, None, 3], b_[None, :, 3]) - np.maximum(a_[:, None, 1], b_[None, :, 1])
    inter = np.clip(ix, 0.0, None) * np.clip(iy, 0.0, None)
    area_a = (a_[:, 2] - a_[:, 0]) * (a_[:, 3] - a_[:, 1])
    area_b = (b_[:, 2] - b_[:, 0]) * (b_[:, 3] - b_[:, 1])
    union = area_a[:, None] + area_b[None, :] - inter
    return np.asarray(np.where(union > 0.0, inter / np.where(union > 0.0, union, 1.0), 0.0))


def clip_detections(
    detections: ArrayLike, shape: tuple[int, int], min_conf: float
) -> tuple[FloatArray, IntArray]:
    """(m, 6) detections clipped to the image, without empty or low-confidence boxes, and
    their rows (m,) in the input."""
    d = np.asarray(detections, dtype=np.float64)
    if d.size == 0:
        return np.empty((0, 6)), np.empty(0, dtype=np.int64)
    d = d.reshape(-1, 6).copy()
    h, w = shape
    d[:, [0, 2]] = np.clip(d[:, [0, 2]], 0.0, float(w))
    d[:, [1, 3]] = np.clip(d[:, [1, 3]], 0.0, float(h))
    ok = (d[:, 2] > d[:, 0]) & (d[:, 3] > d[:, 1]) & (d[:, 4] >= min_conf)
    return np.asarray(d[ok]), np.flatnonzero(ok).astype(np.int64)


def inside_box(points: FloatArray, box: FloatArray, margin: float) -> BoolArray:
    """Whether each point (n, 2) lies in ``box`` [xmin, ymin, xmax, ymax] grown by ``margin``."""
    return np.asarray(
        (points[:, 0] >= box[0] - margin)
        & (points[:, 0] <= box[2] + margin)
        & (points[:, 1] >= box[1] - margin)
        & (points[:, 1] <= box[3] + margin)
    )
