"""Grayscale images for the tracker and the detector's working frame."""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

__all__ = ["GrayImage", "to_gray"]

GrayImage = NDArray[np.uint8]


def to_gray(image: NDArray[np.uint8]) -> GrayImage:
    """A uint8 grayscale view of a grayscale, BGR or BGRA image."""
    img = np.asarray(image)
    if img.dtype != np.uint8:
        raise ValueError(f"images must be uint8, got {img.dtype}")
    if img.ndim == 2:
        return np.array(img, dtype=np.uint8, copy=True, order="C")  # the state keeps it
    if img.ndim == 3 and img.shape[2] == 1:
        return np.array(img[:, :, 0], dtype=np.uint8, copy=True, order="C")
    if img.ndim == 3 and img.shape[2] == 3:
        return np.asarray(cv2.cvtColor(img, cv2.COLOR_BGR2GRAY), dtype=np.uint8)
    if img.ndim == 3 and img.shape[2] == 4:
        return np.asarray(cv2.cvtColor(img, cv2.COLOR_BGRA2GRAY), dtype=np.uint8)
    raise ValueError(f"unsupported image shape {img.shape}")
