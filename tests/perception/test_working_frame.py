"""The working frame: a wide camera frame averaged down to the pipeline's width, with its K and
boxes mapped so that a boat lies at the working pixels a camera of that width sees it at; a
frame no wider is passed through untouched."""

from __future__ import annotations

import numpy as np
import pytest

from seahelm.messages import Obstacle
from seahelm.perception.camera_model import CameraParams, intrinsics
from seahelm.perception.camera_pipeline import CameraPipelineParams
from seahelm.perception.triangulation import project
from seahelm.perception.working_frame import working_frame, working_size
from seahelm.sim.boat_model import random_appearance
from seahelm.sim.camera import Frame, render
from seahelm.sim.sky_and_sea import random_scene
from seahelm.sim.vessel import VesselState

NJORD = CameraParams(width_px=1920, height_px=1080)


def _render(boat: Obstacle, camera: CameraParams) -> Frame:
    rng = np.random.default_rng(3)
    scene, looks = random_scene(rng), [(boat, random_appearance(rng))]
    return render(VesselState(0.0, 0.0, 0.0, 1.0, 0.0, 0.0), looks, camera, scene, 0)


def _boxes(frame: Frame) -> np.ndarray:
    n = len(frame.boxes)
    return np.column_stack([frame.boxes, np.ones(n), np.zeros(n)])


@pytest.mark.parametrize("boat", [Obstacle(1, 60.0, 8.0, 0.4, 12.0, 4.0),
                                  Obstacle(1, 25.0, -6.0, 2.0, 9.0, 3.0)])  # fmt: skip
def test_a_1920x1080_frames_boxes_land_where_the_640x360_camera_sees_the_boat(
    boat: Obstacle,
) -> None:
    full, small = _render(boat, NJORD), _render(boat, CameraParams())
    work = working_frame(full.image, intrinsics(NJORD), 640)
    assert work.image.shape == small.image.shape[:2]  # grey, 640x360
    boxes = work.boxes(_boxes(full))
    assert boxes is not None
    # the boat's edges from the big frame, in working pixels, are the small camera's: a third
    # of a pixel off (pixel centres scaled without their half-pixel offset) would put a boat
    # 100 m off about 8 m far by its box's bottom edge
    assert np.abs(boxes[:, :4] - small.boxes).max() < 0.1
    corners = full.vertices_world_m[0]
    assert np.allclose(project(corners, (full.R_WC, full.x_WC), work.K),
                       project(corners, (small.R_WC, small.x_WC), intrinsics(CameraParams())),
                       atol=1e-9)  # fmt: skip
    # the pixels of the averaged frame are the small camera's picture of the boat: the boat is
    # darker or brighter than the sea around it at the same pixels in both
    x0, y0, x1, y1 = np.round(small.boxes[0]).astype(int)
    grey = small.image[y0 : y1 + 1, x0 : x1 + 1].mean(axis=2)
    assert np.corrcoef(grey.ravel(), work.image[y0 : y1 + 1, x0 : x1 + 1].ravel())[0, 1] > 0.8


def test_working_pixels_go_back_to_the_frames_pixels() -> None:
    work = working_frame(np.zeros((1080, 1920, 3), np.uint8), intrinsics(NJORD), 640)
    dets = np.array([[100.0, 200.0, 400.0, 260.0, 0.9, 0.0], [0.0, 0.0, 1919.0, 1079.0, 0.5, 0.0]])
    boxes = work.boxes(dets)
    assert boxes is not None
    back = work.frame_pixels(boxes[:, :4].reshape(-1, 2)).reshape(-1, 4)
    assert np.allclose(back, dets[:, :4]) and np.array_equal(boxes[:, 4:], dets[:, 4:])
    assert boxes[1, 2] == pytest.approx(639.0 + 1.0 / 3.0)  # the last pixel's centre, 1/3 in
    assert work.boxes(None) is None


@pytest.mark.parametrize("width", [640, 320])
def test_a_frame_no_wider_than_the_working_width_takes_the_old_path(width: int) -> None:
    image = np.random.default_rng(0).integers(0, 255, (width * 9 // 16, width, 3), np.uint8)
    K = intrinsics(CameraParams(width_px=width, height_px=width * 9 // 16))
    work = working_frame(image, K, 640)
    assert work.image is image and work.K is K and not work.resized
    dets = np.array([[10.0, 20.0, 40.0, 26.0, 0.9, 0.0]])
    assert work.boxes(dets) is dets
    pts = np.array([[1.0, 2.0]])
    assert work.frame_pixels(pts) is pts


def test_working_size_keeps_the_aspect_and_none_keeps_the_frame() -> None:
    assert working_size(1920, 1080, 640) == (640, 360)
    assert working_size(1280, 1024, 640) == (640, 512)
    assert working_size(1920, 1080, None) == (1920, 1080)
    with pytest.raises(ValueError, match="working_width_px"):
        CameraPipelineParams(working_width_px=0)
