"""Evaluation of a boat detector on held-out rendered frames (:mod:`detector_data`).

mAP@0.5 and mAP@0.5:0.95 come from pycocotools' COCOeval (the established implementation, all
areas, up to 100 detections per image). Labelled boxes are the COCO ground truth; the *ignore*
boxes of a sample (drawn boats below the labelling criteria) are COCO crowd regions, so a
detection on them is neither a true nor a false positive. For the mAP the detector runs with a
low score threshold (``map_conf_threshold``), as usual for COCO; precision and recall are counted
at the detector's own operating threshold (greedy matching by score, IoU >= 0.5, detections on
ignore boxes discarded). Latency: median wall time of ``detect`` per image (including pre- and
post-processing) at the operating threshold, with the detector's thread setting.

The frames are those of :func:`~seahelm.training.detector_data.make_sample` from a camera
(default: the 640x360 camera 1.5 m above the water); give the detector the same camera
(``make_detector(name, camera=camera)``) to evaluate it as the graph runs it, searching the
rows down to the sea 6 m ahead of that camera (``seahelm detector eval --camera-height 3``).

Box bottoms: on a flat sea the bottom of a box is the boat's waterline, and the camera pipeline
turns it into a range (a pixel is 25 m at 100 m with the default camera), so a detector whose
bottoms sit a fraction of a pixel high puts every boat too far. ``bottom_error_px`` is the median
signed error (detection minus truth, pixels, down positive) of the bottoms of the matched boxes at
least ``MIN_BOTTOM_BOX_PX`` tall.

Boats in front of each other: ``recall_overlapping`` is the recall (operating threshold, IoU 0.5)
of the labelled boxes that intersect another labelled box of their frame (a boat partly hidden
by a nearer one, or a nearer boat with another showing beside it), about a quarter of the
held-out labels; nearly all the misses of the committed model are there (docs/detector.md).
"""

from __future__ import annotations

import contextlib
import io
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from seahelm.perception.boxes import box_iou
from seahelm.perception.camera_model import CameraParams
from seahelm.perception.detector import Detector
from seahelm.training.detector_conditions import (
    CONDITIONS,
    Condition,
    condition_sample,
    condition_seeds,
)
from seahelm.training.detector_data import Sample, heldout_seeds, make_sample

__all__ = [
    "bootstrap_interval",
    "bottom_errors",
    "evaluate",
    "evaluate_conditions",
    "overlapping",
    "precision_recall",
]

FloatArray = NDArray[np.float64]
MIN_BOTTOM_BOX_PX = 8.0


def _matches(
    det: FloatArray, gt: FloatArray, iou_threshold: float
) -> tuple[FloatArray, NDArray[np.int64]]:
    """Greedy matching of one image: the detections (n, 6) by decreasing score, and for each
    the index of its truth (the unused one of highest IoU >= ``iou_threshold``) or -1."""
    det = np.asarray(det).reshape(-1, 6)
    det = det[np.argsort(-det[:, 4], kind="stable")]
    match = np.full(len(det), -1, np.int64)
    if len(det) and len(gt):
        iou = box_iou(det[:, :4], gt)
        used = np.zeros(len(gt), bool)
        for i in range(len(det)):
            cand = np.where(~used & (iou[i] >= iou_threshold))[0]
            if len(cand):
                match[i] = cand[np.argmax(iou[i, cand])]
                used[match[i]] = True
    return det, match


def overlapping(boxes: FloatArray) -> NDArray[np.bool_]:
    """For each box (n, 4) of one frame, whether it intersects another of them (area > 0)."""
    iou = box_iou(boxes, boxes)
    np.fill_diagonal(iou, 0.0)
    return np.asarray((iou > 0.0).any(axis=1), dtype=bool)


def _recall_overlapping(
    detections: Sequence[FloatArray], truths: Sequence[FloatArray]
) -> tuple[float, int]:
    """The recall of the truths that intersect another truth of their frame, and their number."""
    hits = total = 0
    for det, gt in zip(detections, truths, strict=True):
        _, match = _matches(det, gt, 0.5)
        found = np.zeros(len(gt), bool)
        found[match[match >= 0]] = True
        flags = overlapping(gt)
        hits += int((found & flags).sum())
        total += int(flags.sum())
    return (hits / total if total else float("nan")), total


def bottom_errors(
    detections: Sequence[FloatArray], truths: Sequence[FloatArray], iou_threshold: float = 0.5
) -> FloatArray:
    """Signed errors of the bottoms (detection minus truth) of the boxes matched greedily by
    score at IoU >= ``iou_threshold``, for truths at least ``MIN_BOTTOM_BOX_PX`` tall."""
    errors: list[float] = []
    for det, gt in zip(detections, truths, strict=True):
        det, match = _matches(det, gt, iou_threshold)
        for i, j in enumerate(match):
            if j >= 0 and gt[j, 3] - gt[j, 1] >= MIN_BOTTOM_BOX_PX:
                errors.append(float(det[i, 3] - gt[j, 3]))
    return np.asarray(errors)


def precision_recall(
    detections: Sequence[FloatArray],
    truths: Sequence[FloatArray],
    ignores: Sequence[FloatArray] | None = None,
    iou_threshold: float = 0.5,
) -> tuple[float, float, int, int, int]:
    """Greedy matching per image: (precision, recall, tp, fp, fn)."""
    tp = fp = fn = 0
    for k, (det, gt) in enumerate(zip(detections, truths, strict=True)):
        det, match = _matches(det, gt, iou_threshold)
        ign = ignores[k] if ignores is not None else np.zeros((0, 4))
        iou_ign = box_iou(det[:, :4], ign)
        matched = int((match >= 0).sum())
        on_ignore = (iou_ign.max(axis=1) >= iou_threshold) if len(ign) else np.zeros(len(det), bool)
        tp += matched
        fp += int(((match < 0) & ~on_ignore).sum())
        fn += len(gt) - matched
    precision = tp / (tp + fp) if tp + fp else 1.0
    recall = tp / (tp + fn) if tp + fn else 1.0
    return precision, recall, tp, fp, fn


def _coco(samples: Sequence[Sample], detections: Sequence[FloatArray]) -> tuple[float, float]:
    from pycocotools.coco import COCO
    from pycocotools.cocoeval import COCOeval

    images: list[dict[str, Any]] = []
    anns: list[dict[str, Any]] = []
    dets: list[dict[str, Any]] = []
    for k, (smp, det) in enumerate(zip(samples, detections, strict=True)):
        h, w = smp.image.shape[:2]
        images.append({"id": k + 1, "width": w, "height": h})
        for crowd, boxes in ((0, smp.boxes), (1, smp.ignore)):
            for b in boxes:
                bw, bh = float(b[2] - b[0]), float(b[3] - b[1])
                anns.append({
                    "id": len(anns) + 1, "image_id": k + 1, "category_id": 1, "iscrowd": crowd,
                    "bbox": [float(b[0]), float(b[1]), bw, bh], "area": bw * bh,
                })  # fmt: skip
        for d in det:
            dets.append({
                "image_id": k + 1, "category_id": 1, "score": float(d[4]),
                "bbox": [float(d[0]), float(d[1]), float(d[2] - d[0]), float(d[3] - d[1])],
            })  # fmt: skip
    if not any(a["iscrowd"] == 0 for a in anns):
        return float("nan"), float("nan")
    if not dets:
        return 0.0, 0.0
    with contextlib.redirect_stdout(io.StringIO()):
        gt = COCO()
        gt.dataset = {
            "images": images,
            "annotations": anns,
            "categories": [{"id": 1, "name": "boat"}],
        }
        gt.createIndex()
        dt = gt.loadRes(dets)
        ev = COCOeval(gt, dt, "bbox")
        ev.evaluate()
        ev.accumulate()
        ev.summarize()
    return float(ev.stats[1]), float(ev.stats[0])


def _latencies_s(
    detector: Detector, samples: list[Sample], warmup: int, latency_images: int
) -> list[float]:
    """Seconds per ``detect`` on each of the first ``latency_images`` samples, after ``warmup``."""
    for smp in samples[:warmup]:
        detector.detect(smp.image)
    times = []
    for smp in samples[: max(latency_images, 1)]:
        t0 = time.perf_counter()
        detector.detect(smp.image)
        times.append(time.perf_counter() - t0)
    return times


def evaluate(
    detector: Detector,
    seeds: Iterable[int] | None = None,
    n_images: int = 500,
    map_conf_threshold: float = 0.01,
    latency_images: int = 200,
    warmup: int = 5,
    camera: CameraParams | None = None,
) -> dict[str, Any]:
    """Figures of ``detector`` on held-out seeds (default: the first ``n_images`` ones) rendered
    by ``camera`` (default ``CameraParams()``).

    Returns map50, map50_95 (COCOeval), precision, recall (at the operating threshold, IoU 0.5),
    tp, fp, fn, recall_overlapping and overlapping (its number of labels, see the module
    docstring), bottom_error_px (median), detector_ms (median ms per image of ``detect``),
    images, boxes, and the camera (size, mount height, pitch).
    """
    camera = camera or CameraParams()
    seeds = list(heldout_seeds(n_images) if seeds is None else seeds)
    samples = [make_sample(s, camera) for s in seeds]
    thr = float(getattr(detector, "conf_threshold", 0.0))
    low = [_detect_low(detector, smp.image, map_conf_threshold) for smp in samples]
    op = [d[d[:, 4] >= thr] for d in low]
    bottoms = bottom_errors(op, [s.boxes for s in samples])
    recall_overlapping, n_overlapping = _recall_overlapping(op, [s.boxes for s in samples])
    times = _latencies_s(detector, samples, warmup, latency_images)
    return {
        "detector": detector.name,
        **_figures(samples, low, thr),
        "recall_overlapping": recall_overlapping,
        "overlapping": n_overlapping,
        "conf_threshold": thr,
        "bottom_error_px": float(np.median(bottoms)) if len(bottoms) else float("nan"),
        "detector_ms": float(np.median(times) * 1000.0),
        "camera": {
            "width_px": camera.width_px,
            "height_px": camera.height_px,
            "mount_height_m": camera.x_body_m[2],
            "pitch_deg": camera.pitch_deg,
        },
    }


def _detect_low(detector: Detector, image: NDArray[np.uint8], low: float) -> FloatArray:
    if hasattr(detector, "conf_threshold"):
        return detector.detect(image, conf_threshold=low)  # type: ignore[call-arg]
    return detector.detect(image)


def _figures(
    samples: Sequence[Sample], low: Sequence[FloatArray], threshold: float
) -> dict[str, Any]:
    """images, boxes, map50, map50_95 (COCOeval on the detections ``low``), and precision,
    recall, tp, fp, fn at the operating ``threshold``."""
    op = [d[d[:, 4] >= threshold] for d in low]
    map50, map50_95 = _coco(samples, low)
    precision, recall, tp, fp, fn = precision_recall(
        op, [s.boxes for s in samples], [s.ignore for s in samples]
    )
    return {
        "images": len(samples),
        "boxes": int(sum(len(s.boxes) for s in samples)),
        "map50": map50,
        "map50_95": map50_95,
        "precision": precision,
        "recall": recall,
        "tp": tp,
        "fp": fp,
        "fn": fn,
    }


def bootstrap_interval(
    samples: Sequence[Sample],
    low: Sequence[FloatArray],
    threshold: float,
    resamples: int,
    rng: np.random.Generator,
    level: float = 0.95,
) -> dict[str, list[float]]:
    """Percentile bootstrap intervals (``level``) of map50, map50_95, precision and recall:
    the frames drawn again with replacement ``resamples`` times, every figure computed anew
    on each draw (COCOeval for the mAPs)."""
    n = len(samples)
    draws: dict[str, list[float]] = {"map50": [], "map50_95": [], "precision": [], "recall": []}
    for _ in range(resamples):
        idx = rng.integers(0, n, n)
        figures = _figures([samples[i] for i in idx], [low[i] for i in idx], threshold)
        for key, values in draws.items():
            values.append(figures[key])
    tail = 50.0 * (1.0 - level)
    return {
        k: [float(np.nanpercentile(v, tail)), float(np.nanpercentile(v, 100.0 - tail))]
        for k, v in draws.items()
    }


def evaluate_conditions(
    detector_for: Callable[[CameraParams], Detector],
    n_images: int = 200,
    conditions: Sequence[Condition] = CONDITIONS,
    resamples: int = 100,
    seed: int = 0,
    map_conf_threshold: float = 0.01,
) -> dict[str, Any]:
    """Figures of the detector on the test split (seahelm.training.detector_conditions): per
    condition its first ``n_images`` frames, mAP@0.5, mAP@0.5:0.95 (COCOeval), precision and
    recall at the operating threshold, each with its 95 % bootstrap interval (``resamples``
    draws of the frames, seeded by ``seed``). ``detector_for(camera)``: the detector as the
    graph runs it for that camera (the ``camera`` condition changes the camera per frame)."""
    detectors: dict[CameraParams, Detector] = {}
    rng = np.random.default_rng(seed)
    out: dict[str, Any] = {}
    for condition in conditions:
        samples, low = [], []
        for s in condition_seeds(condition.name, n_images):
            smp = condition_sample(s, condition)
            camera = smp.camera
            if camera not in detectors:
                detectors[camera] = detector_for(camera)
            samples.append(smp)
            low.append(_detect_low(detectors[camera], smp.image, map_conf_threshold))
        threshold = float(getattr(next(iter(detectors.values())), "conf_threshold", 0.0))
        out[condition.name] = {
            "description": condition.description,
            **_figures(samples, low, threshold),
            "interval_95": bootstrap_interval(samples, low, threshold, resamples, rng),
        }
    return {"split": "test", "resamples": resamples, "conditions": out}
