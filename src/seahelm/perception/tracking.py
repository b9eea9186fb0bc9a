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

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linear_sum_assignment

from seahelm.perception.boxes import box_iou, clip_detections, inside_box
from seahelm.perception.features import extract_features, lucas_kanade
from seahelm.perception.grayscale import GrayImage, to_gray
from seahelm.perception.tracks import Track, append_observations, with_extracted

__all__ = [
    "TrackUpdate",
    "TrackerOutput",
    "TrackerParams",
    "TrackerState",
    "track",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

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


def _flow_per_track(
    prev: GrayImage | None, gray: GrayImage, tracks: tuple[Track, ...], params: TrackerParams
) -> tuple[list[FloatArray], list[BoolArray], list[BoolArray]]:
    """Steps 1-2: forward-backward Lucas-Kanade, batched over every feature of every track.

    Per track: s(t) (n, 2), whether it passed the forward-backward check (n,), whether the
    forward call tracked it (n,).
    """
    counts = [t.features.shape[0] for t in tracks]
    total = sum(counts)
    if prev is not None and total > 0:
        p0_all = np.concatenate([t.features[:, -1, :] for t in tracks]).astype(np.float32)
        fwd_all, tracked_all, ok_all = lucas_kanade(prev, gray, p0_all, params)
    else:
        fwd_all = np.full((total, 2), np.nan)
        tracked_all = np.zeros(total, dtype=bool)
        ok_all = np.zeros(total, dtype=bool)
    splits = np.cumsum(counts)[:-1] if counts else np.empty(0, dtype=np.int64)
    fwd_per = np.split(fwd_all, splits)
    ok_per = np.split(ok_all, splits)
    tracked_per = np.split(tracked_all, splits)
    return fwd_per, ok_per, tracked_per


def _predict_boxes(
    tracks: tuple[Track, ...],
    fwd_per: list[FloatArray],
    ok_per: list[BoolArray],
    params: TrackerParams,
) -> FloatArray:
    """The previous boxes moved by the median flow of the consistent features (n, 4).

    Applies the median-flow gate to ``ok_per`` in place.
    """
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
    return predicted


def _associate(predicted: FloatArray, dets: FloatArray, params: TrackerParams) -> dict[int, int]:
    """Track index -> detection index: Hungarian on IoU between predicted boxes and detections."""
    match: dict[int, int] = {}
    if len(predicted) and dets.shape[0]:
        iou = box_iou(predicted, dets[:, :4])
        rows, cols = linear_sum_assignment(-iou)
        for r, c in zip(rows, cols, strict=True):
            if iou[r, c] >= params.iou_match_threshold:
                match[int(r)] = int(c)
    return match


def _carry(
    t: Track,
    det: FloatArray | None,
    det_row: int | None,
    predicted_box: FloatArray,
    flows: tuple[FloatArray, BoolArray, BoolArray],
    missed: int,
    gray: GrayImage,
    frame: int,
    params: TrackerParams,
) -> tuple[Track, TrackUpdate]:
    """A live track into this frame: its box, the features Algorithm 1 keeps, new features."""
    if det is not None:
        box, conf, label = det[:4].copy(), float(det[4]), int(det[5])
    else:
        box, conf, label = predicted_box.copy(), t.confidence, t.label
    fwd, ok, tracked = flows
    kept = ok & inside_box(fwd, box, params.inside_margin_px)
    kept_px = fwd[kept]
    shown = np.where(tracked[:, None], fwd, t.features[:, -1, :])
    flow = np.linalg.norm(kept_px - t.features[kept, -1, :], axis=1)
    sum_flow = float(flow.sum())
    mean_flow = sum_flow / kept_px.shape[0] if kept_px.shape[0] else 0.0
    frames, feats = append_observations(t, kept, kept_px, frame, params.max_history)
    extracted = np.empty((0, 2))
    if kept_px.shape[0] < params.min_features:
        wanted = params.max_features - kept_px.shape[0]
        extracted = extract_features(gray, box, kept_px, wanted, params)
        frames, feats = with_extracted(frames, feats, extracted)
    update = TrackUpdate(
        track_id=t.id,
        kept_px=kept_px,
        rejected_px=np.asarray(shown[~kept]),
        extracted_px=extracted,
        sum_flow_px=sum_flow,
        mean_flow_px=mean_flow,
        parallax=bool(kept_px.shape[0] > 0 and mean_flow >= params.min_mean_flow_px),
        detection_index=det_row,
        new=False,
    )
    return Track(t.id, box, frames, feats, t.age + 1, missed, conf, label), update


def _start(
    track_id: int, det: FloatArray, det_row: int, gray: GrayImage, frame: int, p: TrackerParams
) -> tuple[Track, TrackUpdate]:
    """A new track from an unmatched detection, with its first features."""
    box = det[:4].copy()
    extracted = extract_features(gray, box, np.empty((0, 2)), p.max_features, p)
    feats = extracted.reshape(-1, 1, 2).copy()
    frames = np.array([frame], dtype=np.int64)
    update = TrackUpdate(
        track_id=track_id,
        kept_px=np.empty((0, 2)),
        rejected_px=np.empty((0, 2)),
        extracted_px=extracted,
        sum_flow_px=0.0,
        mean_flow_px=0.0,
        parallax=False,
        detection_index=det_row,
        new=True,
    )
    return Track(track_id, box, frames, feats, 0, 0, float(det[4]), int(det[5])), update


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
    dets, det_rows = clip_detections(boxes, (gray.shape[0], gray.shape[1]), params.min_confidence)
    tracks = state.tracks
    prev = state.gray if state.gray is not None and state.gray.shape == gray.shape else None
    fwd_per, ok_per, tracked_per = _flow_per_track(prev, gray, tracks, params)
    predicted = _predict_boxes(tracks, fwd_per, ok_per, params)
    match = _associate(predicted, dets, params)

    new_tracks: list[Track] = []
    updates: list[TrackUpdate] = []
    dropped: list[int] = []
    for i, t in enumerate(tracks):
        det_i = match.get(i)
        missed = 0 if det_i is not None else t.missed + looked
        if missed > params.max_missed:
            dropped.append(t.id)
            continue
        det = None if det_i is None else dets[det_i]
        det_row = None if det_i is None else int(det_rows[det_i])
        flows = (fwd_per[i], ok_per[i], tracked_per[i])
        carried, update = _carry(t, det, det_row, predicted[i], flows, missed, gray, frame, params)
        new_tracks.append(carried)
        updates.append(update)

    # unmatched detections start new tracks
    next_id = state.next_id
    matched = set(match.values())
    for j in range(dets.shape[0]):
        if j in matched:
            continue
        started, update = _start(next_id, dets[j], int(det_rows[j]), gray, frame, params)
        new_tracks.append(started)
        updates.append(update)
        next_id += 1

    new_state = TrackerState(tuple(new_tracks), gray, next_id, frame)
    return TrackerOutput(new_state, tuple(updates), tuple(dropped))
