"""Feature tracking inside detection boxes: report III-B, Algorithm 1.

Every boat (a detection box b = [xmin, ymin, xmax, ymax, confidence, label], pixels from the
top-left corner) becomes a :class:`Track` holding up to ``max_features`` Shi-Tomasi features
(``cv2.goodFeaturesToTrack`` inside the box). Each new frame runs Algorithm 1:

1. Lucas-Kanade (``cv2.calcOpticalFlowPyrLK``) tracks every live feature s_i(t-1) of every track
   from frame t-1 to t, giving s_i(t), and back from t to t-1, giving s_i(t-1, t); both calls
   are batched over all tracks.
2. A feature is kept when both calls succeed, its forward-backward error
   ||s_i(t-1, t) - s_i(t-1)|| <= eps_d (``fb_threshold_px``) and s_i(t) lies inside the
   track's box at t (the associated detection, or the previous box moved by the median flow
   when the boat was not detected). An optional median-flow gate (not in the report, on by
   default, see :class:`TrackerParams`) also drops features whose flow disagrees with the
   rest of their track.
3. The summed optical flow Sigma_of = sum_i ||s_i(t) - s_i(t-1)|| of the kept features is
   accumulated per track; when the mean flow Sigma_of / n is below ``min_mean_flow_px`` the
   vessel is standing still and the pair is flagged as having no parallax (the report discards
   it: no depth from it).

Detections are associated to the (predicted) track boxes by intersection over union with the
Hungarian algorithm (``scipy.optimize.linear_sum_assignment``); unmatched detections start new
tracks, unmatched tracks count missed frames and are dropped after ``max_missed``; on a frame
the detector did not look at (``None`` instead of the detections) every track is carried by
its median flow without counting a miss. A track whose kept features fall below
``min_features`` is topped up with new features.

Each feature keeps its pixel history over the last ``max_history`` frames, stored densely per
track as ``features[i, j] = s_i(frames[j])`` (NaN before the feature was extracted), which is
the (n, k, 2) layout :func:`seahelm.perception.triangulation.triangulate_batch` takes for the
k views of eq. 2.

Everything is a pure function of a frozen :class:`TrackerState`, which :func:`track` returns
anew with the previous grayscale image and a frame counter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linear_sum_assignment

__all__ = [
    "Track",
    "TrackUpdate",
    "TrackerOutput",
    "TrackerParams",
    "TrackerState",
    "box_iou",
    "to_gray",
    "track",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]
GrayImage = NDArray[np.uint8]

_MIN_FOR_GATE = 5  # features needed before the median-flow gate is applied


@dataclass(frozen=True, slots=True)
class TrackerParams:
    """Parameters of Algorithm 1 and of the box association.

    ``fb_threshold_px`` is eps_d of Algorithm 1. ``min_mean_flow_px``: a frame pair whose mean
    optical flow over the kept features of a track is below it has no parallax (flagged; its
    observations are still recorded so that tracking goes on). ``max_missed``: a track that has
    gone this many consecutive frames without a detection survives, one more and it is dropped.
    ``max_history``: how many frames of pixel history each feature keeps (the k views eq. 2
    can use).

    ``flow_outlier_factor`` adds a gate the report does not have (None switches it off): a
    forward-backward-consistent feature is still rejected when its flow differs from the
    median flow of its track by more than max(``flow_outlier_min_px``, ``flow_outlier_factor``
    x the median of those differences), so that a spread of flows (a boat turning or coming
    closer) widens the gate. It removes the consistent-but-wrong matches
    the forward-backward check lets through (a feature that locks onto a different, similar
    spot both ways), as in the MedianFlow tracker.
    """

    max_features: int = 40
    min_features: int = 15
    quality_level: float = 0.01
    min_distance_px: float = 4.0
    block_size: int = 5
    lk_window_px: int = 21
    lk_max_level: int = 3
    lk_max_iterations: int = 30
    lk_epsilon_px: float = 0.01
    lk_min_eigen_threshold: float = 1e-4
    fb_threshold_px: float = 1.0
    flow_outlier_factor: float | None = 3.0
    flow_outlier_min_px: float = 2.0
    inside_margin_px: float = 0.0
    min_mean_flow_px: float = 0.3
    iou_match_threshold: float = 0.3
    min_confidence: float = 0.0
    max_missed: int = 3
    max_history: int = 8

    def __post_init__(self) -> None:
        if self.max_features < 1 or not 0 <= self.min_features <= self.max_features:
            raise ValueError("need 1 <= max_features and 0 <= min_features <= max_features")
        if self.max_history < 2:
            raise ValueError("max_history must be at least 2 (eq. 2 needs two views)")
        if self.fb_threshold_px <= 0.0 or self.lk_window_px < 3 or self.lk_max_level < 0:
            raise ValueError("invalid Lucas-Kanade parameters")
        if not 0.0 < self.iou_match_threshold <= 1.0 or self.max_missed < 0:
            raise ValueError("invalid association parameters")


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


@dataclass(frozen=True, slots=True, eq=False)
class TrackerState:
    """What the tracker carries from frame to frame; ``frame_index`` is that of ``gray``."""

    tracks: tuple[Track, ...] = ()
    gray: GrayImage | None = None
    next_id: int = 0
    frame_index: int = -1


@dataclass(frozen=True, slots=True, eq=False)
class TrackUpdate:
    """What happened to one track in this frame (for depth estimation and annotation).

    ``kept_px`` (green) are the features that passed Algorithm 1, ``rejected_px`` (red) those
    that failed (lost by LK, forward-backward error above eps_d, or out of the box; drawn at
    their forward-tracked position when LK gave one), ``extracted_px`` the features added in
    this frame. ``sum_flow_px`` is Sigma_of over the kept features, ``parallax`` whether the
    pair (t-1, t) may be used for depth. ``detection_index`` is the row of the associated
    detection in the input array, None when the track was not detected in this frame.
    """

    track_id: int
    kept_px: FloatArray
    rejected_px: FloatArray
    extracted_px: FloatArray
    sum_flow_px: float
    mean_flow_px: float
    parallax: bool
    detection_index: int | None
    new: bool


@dataclass(frozen=True, slots=True, eq=False)
class TrackerOutput:
    """The new state and one :class:`TrackUpdate` per live track, in ``state.tracks`` order."""

    state: TrackerState
    updates: tuple[TrackUpdate, ...]
    dropped_ids: tuple[int, ...]

    @property
    def frame_index(self) -> int:
        return self.state.frame_index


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


def _detections(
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


def _inside(points: FloatArray, box: FloatArray, margin: float) -> BoolArray:
    return np.asarray(
        (points[:, 0] >= box[0] - margin)
        & (points[:, 0] <= box[2] + margin)
        & (points[:, 1] >= box[1] - margin)
        & (points[:, 1] <= box[3] + margin)
    )


def _extract(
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
    return np.asarray(pts[_inside(pts, box, 0.0)])


def _lucas_kanade(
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


def _append(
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


def _with_extracted(
    frames: IntArray, feats: FloatArray, extracted: FloatArray
) -> tuple[IntArray, FloatArray]:
    if extracted.shape[0] == 0:
        return frames, feats
    rows = np.full((extracted.shape[0], frames.shape[0], 2), np.nan)
    rows[:, -1, :] = extracted
    return frames, np.concatenate([feats, rows], axis=0)


def track(
    state: TrackerState,
    image: NDArray[np.uint8],
    detections: ArrayLike | None,
    params: TrackerParams,
) -> TrackerOutput:
    """One step of Algorithm 1 on a new frame with its detection boxes (n, 6).

    ``detections`` None: the detector did not look at this frame; every track is carried (its
    box moved by the median flow) without counting a missed frame, and no track starts.
    The frame gets index ``state.frame_index + 1``. See the module docstring for the steps.
    """
    gray = to_gray(image)
    frame = state.frame_index + 1
    looked = detections is not None
    boxes = np.zeros((0, 6)) if detections is None else detections
    dets, det_rows = _detections(boxes, (gray.shape[0], gray.shape[1]), params.min_confidence)
    tracks = state.tracks
    prev = state.gray if state.gray is not None and state.gray.shape == gray.shape else None

    # 1-2. forward-backward Lucas-Kanade, batched over every feature of every track
    counts = [t.features.shape[0] for t in tracks]
    total = sum(counts)
    if prev is not None and total > 0:
        p0_all = np.concatenate([t.features[:, -1, :] for t in tracks]).astype(np.float32)
        fwd_all, tracked_all, ok_all = _lucas_kanade(prev, gray, p0_all, params)
    else:
        fwd_all = np.full((total, 2), np.nan)
        tracked_all = np.zeros(total, dtype=bool)
        ok_all = np.zeros(total, dtype=bool)
    splits = np.cumsum(counts)[:-1] if counts else np.empty(0, dtype=np.int64)
    fwd_per = np.split(fwd_all, splits)
    ok_per = np.split(ok_all, splits)
    tracked_per = np.split(tracked_all, splits)

    # predicted boxes: the previous box moved by the median flow of the consistent features
    predicted = np.empty((len(tracks), 4))
    for i, t in enumerate(tracks):
        shift = np.zeros(2)
        ok = ok_per[i]
        if ok.any():
            flow = fwd_per[i] - t.features[:, -1, :]
            shift = np.median(flow[ok], axis=0)
            if params.flow_outlier_factor is not None and int(ok.sum()) >= _MIN_FOR_GATE:
                dev = np.linalg.norm(flow - shift, axis=1)
                spread = params.flow_outlier_factor * float(np.median(dev[ok]))
                ok_per[i] = ok & (dev <= max(params.flow_outlier_min_px, spread))
        predicted[i] = t.box + np.tile(shift, 2)

    # association: Hungarian on IoU between predicted boxes and detections
    match: dict[int, int] = {}
    if len(tracks) and dets.shape[0]:
        iou = box_iou(predicted, dets[:, :4])
        rows, cols = linear_sum_assignment(-iou)
        for r, c in zip(rows, cols, strict=True):
            if iou[r, c] >= params.iou_match_threshold:
                match[int(r)] = int(c)

    new_tracks: list[Track] = []
    updates: list[TrackUpdate] = []
    dropped: list[int] = []
    for i, t in enumerate(tracks):
        det_i = match.get(i)
        missed = 0 if det_i is not None else t.missed + looked
        if missed > params.max_missed:
            dropped.append(t.id)
            continue
        if det_i is not None:
            box, conf, label = dets[det_i, :4].copy(), float(dets[det_i, 4]), int(dets[det_i, 5])
        else:
            box, conf, label = predicted[i].copy(), t.confidence, t.label
        fwd, ok = fwd_per[i], ok_per[i]
        kept = ok & _inside(fwd, box, params.inside_margin_px)
        kept_px = fwd[kept]
        shown = np.where(tracked_per[i][:, None], fwd, t.features[:, -1, :])
        flow = np.linalg.norm(kept_px - t.features[kept, -1, :], axis=1)
        sum_flow = float(flow.sum())
        mean_flow = sum_flow / kept_px.shape[0] if kept_px.shape[0] else 0.0
        frames, feats = _append(t, kept, kept_px, frame, params.max_history)
        extracted = np.empty((0, 2))
        if kept_px.shape[0] < params.min_features:
            wanted = params.max_features - kept_px.shape[0]
            extracted = _extract(gray, box, kept_px, wanted, params)
            frames, feats = _with_extracted(frames, feats, extracted)
        new_tracks.append(Track(t.id, box, frames, feats, t.age + 1, missed, conf, label))
        updates.append(
            TrackUpdate(
                track_id=t.id,
                kept_px=kept_px,
                rejected_px=np.asarray(shown[~kept]),
                extracted_px=extracted,
                sum_flow_px=sum_flow,
                mean_flow_px=mean_flow,
                parallax=bool(kept_px.shape[0] > 0 and mean_flow >= params.min_mean_flow_px),
                detection_index=None if det_i is None else int(det_rows[det_i]),
                new=False,
            )
        )

    # unmatched detections start new tracks
    next_id = state.next_id
    matched = set(match.values())
    for j in range(dets.shape[0]):
        if j in matched:
            continue
        box = dets[j, :4].copy()
        extracted = _extract(gray, box, np.empty((0, 2)), params.max_features, params)
        feats = extracted.reshape(-1, 1, 2).copy()
        frames = np.array([frame], dtype=np.int64)
        new_tracks.append(
            Track(next_id, box, frames, feats, 0, 0, float(dets[j, 4]), int(dets[j, 5]))
        )
        updates.append(
            TrackUpdate(
                track_id=next_id,
                kept_px=np.empty((0, 2)),
                rejected_px=np.empty((0, 2)),
                extracted_px=extracted,
                sum_flow_px=0.0,
                mean_flow_px=0.0,
                parallax=False,
                detection_index=int(det_rows[j]),
                new=True,
            )
        )
        next_id += 1

    new_state = TrackerState(tuple(new_tracks), gray, next_id, frame)
    return TrackerOutput(new_state, tuple(updates), tuple(dropped))
