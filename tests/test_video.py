"""`seahelm run --video`: annotated camera frames in DIR/camera.mp4 (report Fig. 3)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np

from seahelm.geometry import rectangle_corners
from seahelm.messages import CameraDetections, CameraTruth, Obstacle, ObstacleArray, Odometry
from seahelm.perception.camera_model import CameraParams
from seahelm.video import annotate

SCENARIO = Path(__file__).parent / "data" / "boat-ahead.yaml"  # 8 s, a boat 40 m ahead


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "seahelm", *args], capture_output=True, text=True, timeout=120
    )


def test_video_has_one_annotated_frame_per_camera_frame(tmp_path: Path) -> None:
    done = _cli("run", str(SCENARIO), "--video", "--quiet", "--out", str(tmp_path / "out"))
    assert done.returncode == 0, done.stderr
    cap = cv2.VideoCapture(str(tmp_path / "out" / "camera.mp4"))
    frames = []
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        frames.append(frame)
    assert len(frames) == 24  # 8 s at 3 frames/s
    assert frames[0].shape == (360, 640, 3)


def test_annotate_draws_boxes_features_and_both_footprints() -> None:
    camera = CameraParams()
    image = np.full((camera.height_px, camera.width_px, 3), 100, np.uint8)
    own = Odometry(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    seen = CameraDetections(
        0.0,
        np.array([[300.0, 150.0, 340.0, 190.0, 0.9, 0.0]]),
        np.array([[310.0, 170.0]]),
        np.array([[330.0, 175.0]]),
    )
    truth = CameraTruth(
        0.0,
        (0,),
        np.zeros((1, 4)),
        rectangle_corners(30.0, 0.0, 0.0, 8.0, 3.0)[None],
        np.array([30.0]),
    )
    estimate = ObstacleArray(0.0, (Obstacle(0, 30.0, 2.0, 0.0, 8.0, 3.0),))
    out = annotate(image, seen, truth, estimate, own, camera)
    assert tuple(out[150, 320]) == (0, 220, 255)  # top edge of the box
    assert tuple(out[170, 310]) == (0, 200, 0)  # kept feature
    assert tuple(out[175, 330]) == (0, 0, 230)  # rejected feature
    white = np.all(out == 255, axis=-1)
    magenta = np.all(out == (230, 0, 230), axis=-1)
    assert white[camera.height_px // 2 :].sum() > 30  # true footprint, below the horizon
    assert magenta[camera.height_px // 2 :].sum() > 30  # estimated one
    bare = annotate(image, None, None, None, own, camera)
    assert np.array_equal(bare, image)


def test_video_without_a_camera_is_a_one_line_error(tmp_path: Path) -> None:
    done = _cli(
        "run", "open-water", "--perception", "oracle", "--video", "--quiet", "--out", str(tmp_path)
    )
    assert done.returncode == 2
    assert done.stderr.strip().count("\n") == 0
    assert "--video" in done.stderr
