"""The committed boat detector and the detector helpers (fast, no torch)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from seahelm.errors import SeahelmError, UnknownNameError
from seahelm.perception.boxes import box_iou
from seahelm.perception.detector import (
    Detector,
    DetectorFileError,
    OnnxDetector,
    OracleDetector,
    _boat_class,
    default_model_path,
    letterbox,
    make_detector,
    searched_rows,
)
from seahelm.perception.nms import nms
from seahelm.training.detector_conditions import CONDITIONS, condition_sample, condition_seeds
from seahelm.training.detector_data import HELDOUT_SEED0, Sample, make_sample, train_seeds
from seahelm.training.detector_eval import bottom_errors, overlapping, precision_recall

pytest.importorskip("onnxruntime")

#: the detector's figures on the first frames of the test split, whatever seeds they are: on
#: the first 200 standard test frames the committed model has precision 0.924 and recall 0.929
#: at its operating threshold (no detection on the 39 frames without a boat); over 2,000 draws
#: of TEST_FRAMES of those frames (with replacement) the 1st percentiles are 0.810 and 0.859
#: (seahelm detector eval --split test; the draws: docs/detector.md, "Honest tests")
TEST_FRAMES = 40
PRECISION_MIN = 0.81
RECALL_MIN = 0.85
#: the same for the model trained under varied conditions ("model-varied") on the first 200
#: dusk frames of the test split: precision 0.937 and recall 0.884, the 1st percentiles of
#: TEST_FRAMES draws 0.843 and 0.789 (the committed daylight model there: 0.025 and 0.015)
VARIED_DUSK_PRECISION_MIN = 0.84
VARIED_DUSK_RECALL_MIN = 0.78


@pytest.fixture(scope="module")
def model() -> OnnxDetector:
    return OnnxDetector()


def _first_with_a_boat() -> Sample:
    """The first standard frame of the test split that shows a labelled boat."""
    return next(
        smp
        for smp in (condition_sample(s, CONDITIONS[0]) for s in condition_seeds("standard", 100))
        if len(smp.boxes)
    )


def test_committed_model_is_in_the_package() -> None:
    path = default_model_path()
    assert path.is_file() and path.suffix == ".onnx"
    assert path.stat().st_size <= 10_000_000
    assert isinstance(make_detector("model"), OnnxDetector)


def test_output_format(model: OnnxDetector) -> None:
    smp = _first_with_a_boat()
    det = model.detect(smp.image)
    assert det.ndim == 2 and det.shape[1] == 6 and det.dtype == np.float64
    assert np.all(np.diff(det[:, 4]) <= 0)  # by decreasing confidence
    assert np.all(det[:, 4] >= model.conf_threshold) and np.all(det[:, 4] <= 1)
    assert np.all(det[:, 5] == 0)
    assert np.all(det[:, 0] <= det[:, 2]) and np.all(det[:, 1] <= det[:, 3])
    assert (
        np.all(det[:, :4] >= 0) and np.all(det[:, [0, 2]] <= 639) and np.all(det[:, [1, 3]] <= 359)
    )
    assert model.detect(smp.image, conf_threshold=0.01).shape[0] >= det.shape[0]


def test_rows_of_a_model_that_are_not_finite_are_dropped(monkeypatch: pytest.MonkeyPatch) -> None:
    """A model whose arithmetic overflowed (a user's fp16 export, say) gives no NaN boxes."""
    detector = OnnxDetector()
    rows = np.array([[10, 20, 30, 40, 0.9], [np.nan, 20, 30, 40, 0.8], [10, 20, np.inf, 40, 0.7],
                     [12, 22, 32, 42, np.nan]], np.float32)  # fmt: skip
    monkeypatch.setattr(detector, "_infer", lambda crop: (rows, 1.0))
    (box,) = detector.detect(np.zeros((360, 640, 3), np.uint8))
    assert box.tolist() == [10, 20, 30, 40, pytest.approx(0.9), 0]


@pytest.fixture(scope="module")
def first_test_frames(model: OnnxDetector) -> tuple[list[Sample], list[np.ndarray]]:
    """The first TEST_FRAMES standard frames of the test split and the committed model's
    detections at its operating threshold."""
    samples = [condition_sample(s, CONDITIONS[0]) for s in condition_seeds("standard", TEST_FRAMES)]
    return samples, [model.detect(smp.image) for smp in samples]


def test_the_first_frames_of_the_test_split_are_found_as_measured(
    first_test_frames: tuple[list[Sample], list[np.ndarray]],
) -> None:
    samples, found = first_test_frames
    precision, recall, *_ = precision_recall(
        found, [s.boxes for s in samples], [s.ignore for s in samples]
    )
    assert precision >= PRECISION_MIN and recall >= RECALL_MIN, (precision, recall)


def test_nothing_is_found_on_the_empty_seas_of_the_first_test_frames(
    first_test_frames: tuple[list[Sample], list[np.ndarray]],
) -> None:
    samples, found = first_test_frames
    empty = [d for s, d in zip(samples, found, strict=True) if not len(s.boxes) + len(s.ignore)]
    assert empty  # about a fifth of the frames show no boat
    assert sum(len(d) for d in empty) == 0


def test_bottom_errors_are_signed_over_matched_boxes_tall_enough() -> None:
    truth = np.array([[100.0, 50.0, 140.0, 80.0], [300.0, 60.0, 310.0, 65.0]])  # 30 and 5 px tall
    det = np.array([
        [100.0, 50.0, 140.0, 79.5, 0.9, 0.0],  # bottom 0.5 px high
        [300.0, 60.0, 310.0, 66.0, 0.8, 0.0],  # matched, but its truth is under 8 px tall
        [500.0, 60.0, 520.0, 90.0, 0.7, 0.0],  # no truth there
    ])  # fmt: skip
    assert bottom_errors([det], [truth]).tolist() == [-0.5]
    assert bottom_errors([det[:0]], [truth]).size == 0


def test_overlapping_boxes_are_those_that_intersect_another() -> None:
    boxes = np.array([
        [0.0, 0.0, 10.0, 10.0],
        [9.0, 9.0, 20.0, 20.0],  # its corner is inside the first
        [20.0, 0.0, 30.0, 9.0],  # touches the second's edge only: area 0
        [5.0, 30.0, 6.0, 40.0],
    ])  # fmt: skip
    assert overlapping(boxes).tolist() == [True, True, False, False]
    assert overlapping(boxes[:1]).tolist() == [False] and overlapping(boxes[:0]).size == 0


def test_letterbox_geometry() -> None:
    img = np.zeros((360, 640, 3), np.uint8)
    out, s = letterbox(img, 320, 192)
    assert out.shape == (192, 320, 3) and s == 0.5
    assert np.all(out[180:] == 114) and np.all(out[:180] == 0)


def test_letterbox_keeps_pixel_centres() -> None:
    """At the committed model's scale (0.75, the top 256 rows of a frame) a block of the frame
    lands where the pixel map u -> (u + 0.5) s - 0.5 puts its edges, with nothing padded."""
    img = np.zeros((256, 640, 3), np.uint8)
    img[40:80, 100:200] = 255  # pixel edges 40, 80 and 100, 200: at scale 0.75, 30, 60 and 75, 150
    out, s = letterbox(img, 480, 192)
    expected = np.zeros((192, 480, 3), np.uint8)
    expected[30:60, 75:150] = 255  # every output pixel wholly inside or outside: no blur
    assert s == 0.75 and np.array_equal(out, expected)


def test_searched_rows() -> None:
    assert searched_rows(640, 360, 480, 192) == 256  # the committed model: scale 0.75
    assert searched_rows(640, 360, 480, 192, min_rows=300) == 300  # then scaled to fit
    assert searched_rows(640, 360, 480, 192, min_rows=1000) == 360
    assert searched_rows(640, 360, 640, 640) == 360  # a square input: the whole frame, padded


def test_the_sea_below_the_searched_rows_is_not_searched(model: OnnxDetector) -> None:
    smp = _first_with_a_boat()
    rows = searched_rows(640, 360, model.input_w, model.input_h)
    assert rows < 360
    noisy = smp.image.copy()
    noisy[rows:] = np.random.default_rng(0).integers(0, 256, noisy[rows:].shape, np.uint8)
    det = model.detect(smp.image)
    assert len(det) and np.array_equal(det, model.detect(noisy))
    assert np.all(det[:, [1, 3]] <= rows - 1)
    # asked to search the whole frame, the detector scales it down to fit and still finds them
    whole = OnnxDetector(min_rows=360).detect(smp.image)
    assert box_iou(det[:, :4], whole[:, :4]).max(axis=1).min() >= 0.5


def test_nms_merges_duplicates() -> None:
    boxes = np.array([[10, 10, 50, 30], [11, 10, 51, 31], [9, 11, 49, 29], [100, 10, 140, 30.0]])
    scores = np.array([0.8, 0.9, 0.7, 0.6])
    keep = nms(boxes, scores, 0.5)
    assert keep.tolist() == [1, 3]
    assert nms(np.zeros((0, 4)), np.zeros(0), 0.5).size == 0


def test_oracle_noise_statistics() -> None:
    rng = np.random.default_rng(3)
    truth = np.tile([100.0, 150.0, 180.0, 190.0], (4000, 1))
    det = OracleDetector(noise_px=2.0, miss_rate=0.25, rng=rng).detect_truth(truth)
    assert det.shape[1] == 6 and np.all(det[:, 4] == 1.0) and np.all(det[:, 5] == 0)
    assert abs(len(det) / len(truth) - 0.75) < 0.03
    err = det[:, :4] - truth[0]
    assert np.all(np.abs(err.mean(axis=0)) < 0.15)
    assert np.all(np.abs(err.std(axis=0) - 2.0) < 0.15)
    exact = OracleDetector(noise_px=0.0, rng=np.random.default_rng(0)).detect_truth(truth[:3])
    assert np.array_equal(exact[:, :4], truth[:3])
    with pytest.raises(TypeError):
        OracleDetector().detect(np.zeros((360, 640, 3), np.uint8))
    with pytest.raises(ValueError):
        OracleDetector(miss_rate=1.5)
    assert isinstance(OracleDetector(), Detector)


def test_make_detector_errors(tmp_path) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(UnknownNameError, match="unknown detector 'yolo-giant'"):
        make_detector("yolo-giant")
    with pytest.raises(FileNotFoundError, match="not found"):
        make_detector(tmp_path / "missing.onnx")
    with pytest.raises(DetectorFileError):
        OnnxDetector(tmp_path / "missing.onnx")
    (tmp_path / "weights.pt").write_bytes(b"x")
    with pytest.raises(SeahelmError, match="export them to ONNX"):
        make_detector(tmp_path / "weights.pt")
    (tmp_path / "weights.tflite").write_bytes(b"x")
    with pytest.raises(SeahelmError, match=r"expected a \.onnx file"):
        make_detector(tmp_path / "weights.tflite")
    det = make_detector(str(default_model_path()), conf_threshold=0.4)
    assert isinstance(det, OnnxDetector) and det.conf_threshold == 0.4


DATA = Path(__file__).parents[1] / "data"  # the models of make_ultralytics_fixtures.py


def test_an_ultralytics_export_gives_its_boat_class() -> None:
    """Ultralytics' output (1, 4 + C, N) [cx, cy, w, h, class scores] in input pixels: the
    boat class's score, boxes back in image pixels (the 640x360 frame at scale 0.5), NMS."""
    frame = np.zeros((360, 640, 3), np.uint8)
    one = make_detector(DATA / "ultralytics_one_class.onnx").detect(frame)
    # candidate 1 (score 0.9) at input (100, 50, 140, 70); its copy at IoU 0.86 is suppressed,
    # candidate 3 is under the 0.25 threshold
    np.testing.assert_allclose(one, [[200.5, 100.5, 280.5, 140.5, 0.9, 0.0]], rtol=1e-6)
    coco = make_detector(DATA / "ultralytics_coco_like.onnx").detect(frame)
    # classes person, boat: only candidate 3 is a boat (0.7)
    np.testing.assert_allclose(coco, [[390.5, 72.5, 410.5, 88.5, 0.7, 0.0]], rtol=1e-6)
    with pytest.raises(DetectorFileError, match=r"one class named 'boat'.*'car'"):
        make_detector(DATA / "ultralytics_no_boat.onnx")
    with pytest.raises(DetectorFileError, match=r"expected a fixed float32 input \(1, 3, H, W\)"):
        make_detector(DATA / "ultralytics_grey_input.onnx")


def test_an_end_to_end_ultralytics_export_gives_its_boats_without_nms() -> None:
    """YOLOv10/YOLO26's (1, 300, 6) [x1, y1, x2, y2, score, class]: the rows of the class
    named boat (8 here), in image pixels; two boats overlapping at IoU 0.6 both stay (the
    model's one-to-one head chose them), the person and the faint boat go."""
    frame = np.zeros((360, 640, 3), np.uint8)
    boats = make_detector(DATA / "ultralytics_end_to_end.onnx").detect(frame)
    np.testing.assert_allclose(
        boats,
        [[200.5, 100.5, 280.5, 140.5, 0.9, 0.0], [220.5, 100.5, 300.5, 140.5, 0.6, 0.0]],
        rtol=1e-6,
    )
    path = Path("yolo26n.onnx")
    assert _boat_class(path, None, {"names": "{0: 'ship'}"}) == 0  # a one-class model
    with pytest.raises(DetectorFileError, match=r"one class named 'boat' among the model's cl"):
        _boat_class(path, None, {"names": "{0: 'person', 2: 'car'}"})


def test_seed_ranges_are_disjoint() -> None:
    assert max(train_seeds(10_000)) < HELDOUT_SEED0
    with pytest.raises(ValueError):
        train_seeds(HELDOUT_SEED0 + 1)
    a, b = make_sample(HELDOUT_SEED0 + 5), make_sample(HELDOUT_SEED0 + 5)
    assert np.array_equal(a.image, b.image) and np.array_equal(a.boxes, b.boxes)
    assert np.all(a.boxes[:, 3] - a.boxes[:, 1] >= 4.0)


def test_the_varied_model_finds_the_boats_of_the_first_dusk_frames_of_the_test_split() -> None:
    detector = make_detector("model-varied")
    assert isinstance(detector, OnnxDetector) and detector.path != default_model_path()
    (dusk,) = [c for c in CONDITIONS if c.name == "dusk"]
    samples = [condition_sample(s, dusk) for s in condition_seeds("dusk", TEST_FRAMES)]
    found = [detector.detect(smp.image) for smp in samples]
    precision, recall, *_ = precision_recall(
        found, [s.boxes for s in samples], [s.ignore for s in samples]
    )
    assert precision >= VARIED_DUSK_PRECISION_MIN and recall >= VARIED_DUSK_RECALL_MIN, (
        precision,
        recall,
    )
