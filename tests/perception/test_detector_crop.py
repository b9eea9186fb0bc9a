"""The detector's search as the graph configures it for a camera: the rows down to the sea 6 m
ahead in each frame's own size, tiled into model-sized windows when a camera mounted higher or
pitched down needs more rows than the input holds at full width."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest

from seahelm.graph import build_graph
from seahelm.nodes.camera_perception import CameraPerceptionNode
from seahelm.perception.boxes import box_iou
from seahelm.perception.camera_model import CameraParams, camera_pose, intrinsics, project
from seahelm.perception.detector import (
    SEARCH_FORWARD_M,
    OnnxDetector,
    make_detector,
    search_rows,
)
from seahelm.scenario import Scenario, load_scenario
from seahelm.training.detector_data import Sample, heldout_seeds, make_sample, make_samples
from seahelm.training.detector_eval import _matches, precision_recall

pytest.importorskip("onnxruntime")

HIGH = CameraParams(x_body_m=(1.0, 0.0, 3.0))
CAMERAS = [
    CameraParams(),
    HIGH,
    CameraParams(x_body_m=(1.0, 0.0, 6.0)),
    CameraParams(pitch_deg=-8.0),
    CameraParams(1920, 1080),
    CameraParams(1920, 1080, x_body_m=(1.0, 0.0, 3.0)),
]


@pytest.mark.parametrize("camera", CAMERAS)
def test_search_rows_reach_the_sea_6m_ahead_in_the_frames_own_size(camera: CameraParams) -> None:
    """The sea point 6 m ahead of the camera, projected with the K of a frame of another size
    than the configured one, lies in the last searched row of that frame."""
    for w, h in ((640, 360), (1920, 1080), (1280, 720)):
        sized = replace(camera, width_px=w, height_px=h)
        R, x = camera_pose(0.0, 0.0, 0.0, sized)
        point = np.array([[x[0] + SEARCH_FORWARD_M, 0.0, 0.0]])
        (px,), _ = project(point, R, x, intrinsics(sized))
        rows = search_rows(camera, w, h)
        assert rows - 1.5 <= px[1] < rows - 0.5


@pytest.mark.parametrize("camera", CAMERAS)
def test_windows_tile_the_searched_rows_at_the_scale_that_fits_the_width(
    camera: CameraParams,
) -> None:
    det = OnnxDetector(camera=camera)
    w, h = camera.width_px, camera.height_px
    windows = det.windows(w, h)
    rows = det.rows_for(w, h)
    assert rows >= min(h, search_rows(camera, w, h))
    assert windows[0][0] == 0 and windows[-1][1] == rows  # the whole band, nothing more
    s = det.input_w / w
    for (a0, a1), (b0, _) in itertools.pairwise(windows):
        assert a1 - b0 >= (a1 - a0) / 2  # overlapping by half a window at least
    if len(windows) > 1:  # every window at full width holds as many rows as the input does
        for r0, r1 in windows:
            assert (r1 - r0) * s <= det.input_h < (r1 - r0 + 1) * s + 1


def test_the_default_cameras_search_is_the_one_window_it_was() -> None:
    """The 1.5 m camera's crop is the top rows the input holds at full width, as without a
    camera: the same detections, one network run."""
    plain, configured = OnnxDetector(), make_detector("model", camera=CameraParams())
    assert isinstance(configured, OnnxDetector)
    assert len(configured.windows(640, 360)) == 1
    for seed in heldout_seeds(5):
        img = make_sample(seed).image
        assert np.array_equal(plain.detect(img), configured.detect(img))


def _camera_scenario(camera: CameraParams) -> Scenario:
    data = load_scenario("paper-single-obstacle").model_dump()
    data["perception"].update(kind="camera", detector="model")
    data["perception"]["camera"].update(mount_m=camera.x_body_m, pitch_deg=camera.pitch_deg)
    return Scenario.model_validate(data)


@pytest.mark.parametrize("camera", [HIGH, CameraParams(pitch_deg=-8.0)])
def test_the_graph_searches_the_rows_detector_eval_does(camera: CameraParams) -> None:
    graph = build_graph(_camera_scenario(camera), "camera")
    (node,) = [n for n in graph.nodes if isinstance(n, CameraPerceptionNode)]
    evaluated = make_detector("model", camera=camera)  # as `seahelm detector eval` builds it
    assert isinstance(node.detector, OnnxDetector) and isinstance(evaluated, OnnxDetector)
    for w, h in ((640, 360), (1920, 1080)):
        assert node.detector.windows(w, h) == evaluated.windows(w, h)
        assert node.detector.rows_for(w, h) > (node.detector.input_h * w) // node.detector.input_w


def _run(camera: CameraParams, n: int) -> tuple[OnnxDetector, list[Sample], list[np.ndarray]]:
    det = make_detector("model", camera=camera)
    assert isinstance(det, OnnxDetector)
    samples = make_samples(heldout_seeds(n), camera)
    return det, samples, [det.detect(s.image) for s in samples]


def test_a_camera_3m_high_is_searched_as_precisely_as_the_default_one() -> None:
    """The first 64 held-out frames from each camera, each detector as the graph configures
    it: the 3 m camera's band is tiled (more rows than the input holds at full width), its
    precision is within 0.02 of the 1.5 m camera's (one-sided: a letterbox padded with grey
    made the model see a boat at the padding's edge, precision 0.61 on the held-out frames),
    its recall within 0.03 (tiling does not buy precision with misses), and no false
    detection lies along a window's inner edge."""
    n = 64
    _, low_s, low_d = _run(CameraParams(), n)
    det, high_s, high_d = _run(HIGH, n)
    windows = det.windows(640, 360)
    assert len(windows) > 1
    p_low, r_low, *_ = precision_recall(low_d, [s.boxes for s in low_s], [s.ignore for s in low_s])
    p_high, r_high, *_ = precision_recall(
        high_d, [s.boxes for s in high_s], [s.ignore for s in high_s]
    )
    assert p_high >= p_low - 0.02
    assert r_high >= r_low - 0.03
    edge_px = 1.0 / (det.input_w / 640)  # one input pixel
    inner = [r1 - 1 for _, r1 in windows[:-1]] + [r0 for r0, _ in windows[1:]]
    for smp, d in zip(high_s, high_d, strict=True):
        d, match = _matches(d, smp.boxes, 0.5)
        false = d[match < 0]
        if len(smp.ignore):
            false = false[box_iou(false[:, :4], smp.ignore).max(axis=1, initial=0.0) < 0.5]
        for e in inner:
            assert not np.any(np.abs(false[:, [1, 3]] - e) <= edge_px), (smp.seed, false)
