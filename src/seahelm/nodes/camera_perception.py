"""Camera perception node (report III): Njord's cameras in, obstacle footprints out.

Each chosen camera (``/optical/NAME/image_raw``, seahelm.interface.CAMERA_NAMES) has its own
tracker and pipeline state; the frames the cameras take together go to the detector in one
call (`seahelm.perception.detector.Detector.detect_many`), and the footprints of every camera
go out in one message, a camera's track ids made unique as ``track_id * n + i`` (camera i of
n: a single camera keeps its track ids). A boat in the overlap of two views goes out once, from
the camera whose axis is nearer its bearing (`nearest_camera`). What follows holds for each
camera.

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
from collections.abc import Mapping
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
from seahelm.nodes import (
    DETECTIONS,
    STATE,
    camera_detections_topic,
    camera_topic,
    camera_truth_topic,
)
from seahelm.nodes.perception import Miss, Misses
from seahelm.perception.camera_model import CameraParams, camera_pose, intrinsics
from seahelm.perception.camera_pipeline import (
    BoatEstimate,
    CameraPipelineParams,
    CameraPipelineState,
    PerceptionOutput,
    perceive,
)
from seahelm.perception.detector import Detector, OracleDetector
from seahelm.perception.triangulation import CameraPose
from seahelm.perception.working_frame import WorkingFrame, working_frame
from seahelm.runtime.node import Inputs, Node, Step

__all__ = ["CameraPerceptionNode", "camera_matrix", "nearest_camera", "rectangle_of"]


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


def nearest_camera(
    centre_world_m: np.ndarray, pose: CameraPose, name: str, cameras: Mapping[str, CameraParams]
) -> bool:
    """Whether a boat seen at ``centre_world_m`` by the camera ``name`` (at ``pose``) is its to
    publish: no other chosen camera that holds the boat's bearing in its view has its axis
    nearer to it. A boat in the overlap of two views (10 deg at each corner of Njord's
    four) is then one footprint a frame, not two that disagree by metres."""
    axis, rel = pose[0][:2, 2], np.asarray(centre_world_m)[:2] - pose[1][:2]
    off = math.atan2(axis[0] * rel[1] - axis[1] * rel[0], float(axis @ rel))
    own = cameras[name]
    for other, p in cameras.items():
        off_other = abs(math.remainder(off - math.radians(p.yaw_deg - own.yaw_deg), math.tau))
        sees = off_other <= math.radians(p.hfov_deg) / 2
        if other != name and sees and off_other < abs(off):
            return False
    return True


def _stack(points: list[np.ndarray]) -> np.ndarray:
    return np.concatenate([np.zeros((0, 2)), *(p.reshape(-1, 2) for p in points)])


@dataclass(slots=True)
class _View:
    """One camera's: its pipeline, the frames processed (for ``search_every``), the last
    frame's pixels."""

    pipeline: CameraPipelineState = field(default_factory=CameraPipelineState)
    frames: int = 0
    last: np.ndarray | None = None


@dataclass(slots=True)
class _State:
    views: dict[str, _View] = field(default_factory=dict)
    misses: Misses | None = None  # detector misses (``perception.faults``)


@dataclass(slots=True)
class _Frame:
    """A camera frame taken into this step: its camera pose and whether the detector looks."""

    name: str
    image: Image
    pose: CameraPose
    looks: bool


def _seen(
    image: Image, detections: np.ndarray | None, out: PerceptionOutput, work: WorkingFrame
) -> CameraDetections:
    """What the node saw in the frame: the detector's boxes, the features kept and rejected."""
    updates = out.tracking.updates
    return CameraDetections(
        image.header.stamp_s,
        np.zeros((0, 6)) if detections is None else np.asarray(detections).reshape(-1, 6),
        work.frame_pixels(_stack([u.kept_px for u in updates])),
        work.frame_pixels(_stack([u.rejected_px for u in updates])),
    )


class CameraPerceptionNode(Node[_State]):
    """``cameras``: name -> camera (one ``CameraParams``: the front camera alone)."""

    def __init__(
        self,
        detector: Detector,
        cameras: CameraParams | Mapping[str, CameraParams],
        params: CameraPipelineParams | None = None,
        search_every: int = 1,
        misses: tuple[Miss, ...] = (),
    ) -> None:
        if search_every < 1:
            raise ValueError("search_every must be at least 1")
        self.cameras = {"Front": cameras} if isinstance(cameras, CameraParams) else dict(cameras)
        self.camera = next(iter(self.cameras.values()))  # the first: its rate is the node's
        self.name = "perception"
        self.rate_hz = self.camera.rate_hz
        self.inputs: dict[str, type] = {STATE: Odometry}
        for name in self.cameras:
            self.inputs[camera_topic(name)] = Image
            self.inputs[camera_truth_topic(name)] = CameraTruth
        self.optional_inputs = frozenset(camera_truth_topic(name) for name in self.cameras)
        self.outputs: dict[str, type] = {DETECTIONS: ObstacleArray}
        for name in self.cameras:
            self.outputs[camera_detections_topic(name)] = CameraDetections
        self.detector = detector
        self.params = params or CameraPipelineParams()
        self.search_every = int(search_every)
        self.misses = misses

    def initial_state(self, rng: np.random.Generator) -> _State:
        views = {name: _View() for name in self.cameras}
        return _State(views, Misses.spawned(self.misses, rng))

    def camera_pose_for(self, stamp_s: float, est: Odometry, name: str = "Front") -> CameraPose:
        """Eq. 1 for the camera ``name`` with the fused state moved to the image's stamp
        (constant velocity)."""
        dt = stamp_s - est.stamp_s
        c, s = math.cos(est.yaw_rad), math.sin(est.yaw_rad)
        x = est.x_world_m + (c * est.surge_mps - s * est.sway_mps) * dt
        y = est.y_world_m + (s * est.surge_mps + c * est.sway_mps) * dt
        yaw = est.yaw_rad + est.yaw_rate_rps * dt
        return camera_pose(x, y, yaw, self.cameras[name])

    def step(self, t_s: float, state: _State, inputs: Inputs) -> Step[_State]:
        est: Odometry | None = inputs.last(STATE)
        if est is None:
            return Step(state)
        outputs: dict[str, object] = {}
        found: dict[str, tuple[Obstacle, ...]] = {}  # each camera's, from its latest frame
        images = {name: inputs.new.get(camera_topic(name), ()) for name in self.cameras}
        for k in range(max(map(len, images.values()), default=0)):  # the frames taken together
            taken = [self._take(name, i[k], est, state) for name, i in images.items() if len(i) > k]
            frames = [f for f in taken if f is not None]
            if not frames:
                continue
            boxes = self._detect([f for f in frames if f.looks], inputs)
            for f in frames:
                seen, obstacles = self._perceive(f, boxes.get(f.name), state)
                outputs[camera_detections_topic(f.name)] = seen
                found[f.name] = obstacles
        if found:
            obstacles = tuple(o for name in self.cameras for o in found.get(name, ()))
            outputs[DETECTIONS] = ObstacleArray(t_s, obstacles)
        return Step(state, outputs)

    def _take(self, name: str, image: Image, est: Odometry, state: _State) -> _Frame | None:
        """The frame, unless it has no pose (a NaN state) or is the last one's pixels again (a
        hung driver): then no news, the tracks wait."""
        pose = self.camera_pose_for(image.header.stamp_s, est, name)
        if not (np.isfinite(pose[0]).all() and np.isfinite(pose[1]).all()):
            return None
        view = state.views[name]
        if _same_pixels(image.data, view.last):
            return None
        view.last = image.data
        ranging = bool(view.pipeline.published)  # a boat's estimates go to the map
        looks = ranging or view.frames % self.search_every == 0
        view.frames += 1
        return _Frame(name, image, pose, looks)

    def _detect(self, frames: list[_Frame], inputs: Inputs) -> dict[str, np.ndarray]:
        """The detector's boxes of each frame it looks at, in one call over them."""
        if isinstance(self.detector, OracleDetector):
            truths: list[CameraTruth | None] = [
                inputs.last(camera_truth_topic(f.name)) for f in frames
            ]
            return {
                f.name: self.detector.detect_truth(
                    t.boxes_px if t is not None else np.zeros((0, 4))
                )
                for f, t in zip(frames, truths, strict=True)
            }
        found = self.detector.detect_many([f.image.data for f in frames]) if frames else []
        return {f.name: d for f, d in zip(frames, found, strict=True)}

    def _perceive(
        self, f: _Frame, detections: np.ndarray | None, state: _State
    ) -> tuple[CameraDetections, tuple[Obstacle, ...]]:
        """Track, triangulate and outline one camera's frame; a detector miss (``misses``)
        loses its boxes first."""
        view = state.views[f.name]
        stamp_s = f.image.header.stamp_s
        missed = state.misses is not None and state.misses.missed(stamp_s)
        if detections is not None and missed:
            detections = np.zeros((0, 6))  # a detector miss: this frame's boxes lost
        camera = self.cameras[f.name]
        work = working_frame(
            f.image.data, camera_matrix(camera, f.image), self.params.working_width_px
        )
        out = perceive(
            view.pipeline, work.image, f.pose, work.boxes(detections), work.K, self.params, stamp_s
        )
        view.pipeline = out.state
        n, i = len(self.cameras), list(self.cameras).index(f.name)
        obstacles = tuple(
            rectangle_of(e, e.track_id * n + i)
            for e in out.estimates
            if nearest_camera(e.centre_world_m, f.pose, f.name, self.cameras)
        )
        return _seen(f.image, detections, out, work), obstacles
