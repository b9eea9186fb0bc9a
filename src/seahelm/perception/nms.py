"""Non-maximum suppression of detection boxes [xmin, ymin, xmax, ymax] (report III-A)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["merge_windows", "nms"]

FloatArray = NDArray[np.float64]


def nms(boxes: FloatArray, scores: FloatArray, iou_threshold: float) -> NDArray[np.int64]:
    """Greedy non-maximum suppression (vectorised numpy): indices kept, by decreasing score."""
    order = np.argsort(-scores, kind="stable")
    boxes = np.asarray(boxes, dtype=np.float64)
    area = np.maximum(boxes[:, 2] - boxes[:, 0], 0) * np.maximum(boxes[:, 3] - boxes[:, 1], 0)
    keep: list[int] = []
    while order.size:
        i = int(order[0])
        keep.append(i)
        rest = order[1:]
        iw = np.minimum(boxes[i, 2], boxes[rest, 2]) - np.maximum(boxes[i, 0], boxes[rest, 0])
        ih = np.minimum(boxes[i, 3], boxes[rest, 3]) - np.maximum(boxes[i, 1], boxes[rest, 1])
        inter = np.maximum(iw, 0) * np.maximum(ih, 0)
        iou = inter / np.maximum(area[i] + area[rest] - inter, 1e-9)
        order = rest[iou <= iou_threshold]
    return np.asarray(keep, dtype=np.int64)


def merge_windows(
    boxes: FloatArray, scores: FloatArray, cut: NDArray[np.bool_], iou_threshold: float
) -> NDArray[np.int64]:
    """NMS over the boxes of all windows: the whole boxes (by decreasing score) before those
    cut by a window's inner edge, and a cut box is dropped when half of it lies inside a box
    kept before it (the same boat, whole in the next window)."""
    if not cut.any():
        return nms(boxes, scores, iou_threshold)
    whole, parts = np.where(~cut)[0], np.where(cut)[0]
    keep = list(whole[nms(boxes[whole], scores[whole], iou_threshold)]) if len(whole) else []
    for i in parts[nms(boxes[parts], scores[parts], iou_threshold)]:
        if keep:
            k = boxes[keep]
            iw = np.minimum(boxes[i, 2], k[:, 2]) - np.maximum(boxes[i, 0], k[:, 0])
            ih = np.minimum(boxes[i, 3], k[:, 3]) - np.maximum(boxes[i, 1], k[:, 1])
            inter = np.maximum(iw, 0) * np.maximum(ih, 0)
            area = max((boxes[i, 2] - boxes[i, 0]) * (boxes[i, 3] - boxes[i, 1]), 1e-9)
            if np.any(inter >= 0.5 * area):
                continue
        keep.append(int(i))
    order = np.argsort(-scores[keep], kind="stable")
    return np.asarray(keep, dtype=np.int64)[order]
