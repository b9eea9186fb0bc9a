"""A tracked boat: its box and the pixel histories of its features (report III-B).

The histories are the (n, k, 2) layout that
:func:`seahelm.perception.triangulation.triangulate_batch` takes for the k views of eq. 2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["Track", "append_observations", "with_extracted"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True, slots=True, eq=False)
class Track:
    """One boat: its box and the pixel histories of its live features.

    ``box`` is (4,) [xmin, ymin, xmax, ymax] at the tracker's current frame. ``frames`` (h,)
    are consecutive frame indices ending at the current frame; ``features`` (n, h, 2) holds
    feature i at frame ``frames[j]`` in ``features[i, j]``, NaN before it was extracted (a
    feature is dropped for good once rejected, so each row is a NaN prefix followed by
    observations). ``age`` counts the frames since the track started (0 at birth), ``missed``
    the consecutive frames without an associated detection.
    """

    id: int
    box: FloatArray
    frames: IntArray
    features: FloatArray
    age: int
    missed: int
    confidence: float
    label: int

    @property
    def points(self) -> FloatArray:
        """(n, 2) the features' pixels in the current frame."""
        return np.asarray(self.features[:, -1, :], dtype=np.float64)

    @property
    def observed(self) -> BoolArray:
        """(n, h) whether feature i was tracked in frame ``frames[j]``."""
        return np.asarray(~np.isnan(self.features[:, :, 0]))

    def history(self, i: int) -> tuple[IntArray, FloatArray]:
        """Feature i as (frame indices (m,), pixels (m, 2)) over the frames it was tracked."""
        seen = self.observed[i]
        return self.frames[seen], np.asarray(self.features[i, seen, :], dtype=np.float64)


def append_observations(
    track_: Track, kept: BoolArray, new_px: FloatArray, frame: int, max_history: int
) -> tuple[IntArray, FloatArray]:
    """The track's (frames, features) with this frame's kept observations appended."""
    n = int(kept.sum())
    old = track_.features[kept]
    feats = np.concatenate([old, new_px.reshape(n, 1, 2)], axis=1)
    frames = np.append(track_.frames, np.int64(frame))
    feats, frames = feats[:, -max_history:], frames[-max_history:]
    if n > 0:
        seen_any = np.any(~np.isnan(feats[:, :, 0]), axis=0)
        first = int(np.argmax(seen_any))
        feats, frames = feats[:, first:], frames[first:]
    else:
        feats, frames = feats[:, -1:], frames[-1:]
    return frames, feats


def with_extracted(
    frames: IntArray, feats: FloatArray, extracted: FloatArray
) -> tuple[IntArray, FloatArray]:
    """(frames, features) with rows for the ``extracted`` features, seen in the last frame only."""
    if extracted.shape[0] == 0:
        return frames, feats
    rows = np.full((extracted.shape[0], frames.shape[0], 2), np.nan)
    rows[:, -1, :] = extracted
    return frames, np.concatenate([feats, rows], axis=0)
