"""Camera perception node (report III): Njord's front camera in, obstacle footprints out.

The camera pose of each frame comes from the fused state (eq. 1), extrapolated to the image's
stamp, and its calibration matrix from the image's own width and height with the configured
field of view (`camera_matrix`: a 1920x1080 frame from a camera configured at 640x360 is
ranged with its own focal length and principal point, not the configured ones). The detector
sees the frame as it comes; tracking and ranging work on it averaged down to the pipeline's
working width (`seahelm.perception.working_frame`: 640, whose pixels the pipeline's thresholds
are), with K and the boxes mapped with it, and the features go out in the frame's pixels. The
detector (a `seahelm.perception.detector.Detector`, or ground-truth boxes for tests) finds the
boats; `seahelm.perception.camera_pipeline` tracks, triangulates and outlines them. While it
searches (no boat's estimate published yet, or none left in view) the detector looks at one
frame in ``search_every`` and the tracker carries the boxes through the others; while a boat
is ranged, at every frame.
Each footprint goes out as the smallest rectangle around it, with the track's id (and, for a
boat measured closing, its velocity along the line of sight), on ``/seahelm/detections``; what
the node saw in the frame (the detector's boxes, the features Algorithm 1 kept and rejected)
goes out on ``/seahelm/camera_detections`` for the video, the log and the user. Both once per
frame: nothing while the camera is silent, nothing for a frame whose camera pose is not finite
(a NaN state) or whose pixels are the last frame's (a frozen driver: the vessel has moved, the
image has not, so its boats would seem to move with it); the tracks wait for the next frame.
In a detector-miss window (the scenario's ``perception.faults``) a frame the detector looks at
loses its boxes with the window's probability before tracking, as a frame where it found none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import cv2
import numpy as np

from seahelm.messages import (
    CameraDetections,
    CameraTruth,
    Image,
    Obstacle,
    ObstacleArray,
    Odometry,
)
from seahelm.nodes import CAMERA, CAMERA_DETECTIONS, CAMERA_TRUTH, DETECTIONS, STATE
from seahelm.nodes.perception import Miss, Misses
from seahelm.perception.camera_model import CameraParams, camera_pose, intrinsics
from seahelm.perception.camera_pipeline import (
    BoatEstimate,
    CameraPipelineParams,
    CameraPipelineState,
    perceive,
)
from seahelm.perception.detector import Detector, OracleDetector
from seahelm.perception.triangulation import CameraPose
from seahelm.perception.working_frame import working_frame
from seahelm.runtime.node import Inputs, Node, Step

__all__ = ["CameraPerceptionNode", "camera_matrix", "rectangle_of"]


def camera_matrix(camera: CameraParams, image: Image) -> np.ndarray:
    """K of eq. 1 for ``image``: the pixels' width and height, the camera's field of view."""
    height_px, width_px = image.data.shape[:2]
    return intrinsics(replace(camera, width_px=int(width_px), height_px=int(height_px)))


def rectangle_of(estimate: BoatEstimate, obstacle_id: int) -> Obstacle:
    """The minimum-area rectangle around a footprint polygon, as an obstacle; its velocity is
    the estimate's closing velocity along the line of sight (zero when none was measured)."""
    (cx, cy), (w, h), angle = cv2.minAreaRect(estimate.polygon_world_m.astype(np.float32))
    yaw = math.radians(angle) if w >= h else math.radians(angle + 90.0)
    vx, vy = estimate.closing_world_mps or (0.0, 0.0)
    return Obstacle(
        obstacle_id,
        float(cx),
        float(cy),
        yaw,
        float(max(w, h, 0.5)),
        float(max(min(w, h), 0.5)),
        vx,
        vy,
    )


def _same_pixels(a: np.ndarray, b: np.ndarray | None) -> bool:
    """Whether two frames are the same bytes: a live camera's noise never repeats, a frozen
    driver's does (a sparse sample first: two live frames differ there)."""
    if b is None or a.shape != b.shape:
        return False
    return bool(np.array_equal(a[::17, ::13], b[::17, ::13]) and np.array_equal(a, b))


def _stack(points: list[np.ndarray]) -> np.ndarray:
    return np.concatenate([np.zeros((0, 2)), *(p.reshape(-1, 2) for p in points)])


@dataclass(slots=True)
class _State:
    pipeline: CameraPipelineState = field(default_factory=CameraPipelineState)
    frames: int = 0  # frames processed, for ``search_every``
    last: np.ndarray | None = None  # the last frame's pixels
    misses: Misses | None = None  # detector misses (``perception.faults``)


class CameraPerceptionNode(Node[_State]):
    def __init__(
        self,
        detector: Detector,
        camera: CameraParams,
        params: CameraPipelineParams | None = None,
        search_every: int = 1,
        misses: tuple[Miss, ...] = (),
    ) -> None:
        if search_every < 1:
            raise ValueError("search_every must be at least 1")
        self.name = "perception"
        self.rate_hz = camera.rate_hz
        self.inputs = {CAMERA: Image, STATE: Odometry, CAMERA_TRUTH: CameraTruth}
        self.optional_inputs = frozenset({CAMERA_TRUTH})
        self.outputs = {DETECTIONS: ObstacleArray, CAMERA_DETECTIONS: CameraDetections}
        self.detector = detector
        self.camera = camera
        self.params = params or CameraPipelineParams()
        self.search_every = int(search_every)
        self.misses = misses

    def initial_state(self, rng: np.random.Generator) -> _State:
        return _State(misses=Misses.spawned(self.misses, rng))

    def camera_pose_for(self, stamp_s: float, est: Odometry) -> CameraPose:
        """Eq. 1 with the fused state moved to the image's stamp (constant velocity)."""
        dt = stamp_s - est.stamp_s
        c, s = math.cos(est.yaw_rad), math.sin(est.yaw_rad)
        x = est.x_world_m + (c * est.surge_mps - s * est.sway_mps) * dt
        y = est.y_world_m + (s * est.surge_mps + c * est.sway_mps) * dt
        return camera_pose(x, y, est.yaw_rad + est.yaw_rate_rps * dt, self.camera)

    def step(self, t_s: float, state: _State, inputs: Inputs) -> Step[_State]:
        est: Odometry | None = inputs.last(STATE)
        if est is None:
            return Step(state)
        outputs: dict[str, object] = {}
        for image in inputs.new[CAMERA]:
            pose = self.camera_pose_for(image.header.stamp_s, est)
            if not (np.isfinite(pose[0]).all() and np.isfinite(pose[1]).all()):
                continue  # no pose for this frame (a NaN state): skipped, the tracks wait
            if _same_pixels(image.data, state.last):
                continue  # a hung driver's frame again: no news, the tracks wait
            state.last = image.data
            ranging = bool(state.pipeline.published)  # a boat's estimates go to the map
            looks = ranging or state.frames % self.search_every == 0
            state.frames += 1
            detections: np.ndarray | None = None  # searching: a frame the detector skips
            if looks and isinstance(self.detector, OracleDetector):
                truth: CameraTruth | None = inputs.last(CAMERA_TRUTH)
                boxes = truth.boxes_px if truth is not None else np.zeros((0, 4))
                detections = self.detector.detect_truth(boxes)
            elif looks:
                detections = self.detector.detect(image.data)
            missed = state.misses is not None and state.misses.missed(image.header.stamp_s)
            if detections is not None and missed:
                detections = np.zeros((0, 6))  # a detector miss: this frame's boxes lost
            work = working_frame(
                image.data, camera_matrix(self.camera, image), self.params.working_width_px
            )
            out = perceive(
                state.pipeline,
                work.image,
                pose,
                work.boxes(detections),
                work.K,
                self.params,
                image.header.stamp_s,
            )
            state.pipeline = out.state
            updates = out.tracking.updates
            outputs[CAMERA_DETECTIONS] = CameraDetections(
                image.header.stamp_s,
                np.zeros((0, 6)) if detections is None else np.asarray(detections).reshape(-1, 6),
                work.frame_pixels(_stack([u.kept_px for u in updates])),
                work.frame_pixels(_stack([u.rejected_px for u in updates])),
            )
            obstacles = tuple(rectangle_of(e, e.track_id) for e in out.estimates)
            outputs[DETECTIONS] = ObstacleArray(t_s, obstacles)
        return Step(state, outputs)
