"""``seahelm run --video``: the camera frames annotated like the report's Fig. 3.

Each frame shows the detector's boxes (yellow, with their confidence), the features that passed
Algorithm 1's forward-backward check (green) and those that failed (red), the true footprints of
the boats (white) and the estimated ones (magenta), both drawn on the water plane through the
true camera pose, so that the estimate's error is what one sees. Frames are written as they
come (MPEG-4, OpenCV's writer), at the camera's rate. One camera's frames: the front camera's,
or with ``perception.cameras`` leaving it out the first chosen one's.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from seahelm.geometry import obstacle_corners
from seahelm.messages import CameraDetections, CameraTruth, Image, ObstacleArray, Odometry
from seahelm.nodes import (
    DETECTIONS,
    GROUND_TRUTH,
    camera_detections_topic,
    camera_topic,
    camera_truth_topic,
)
from seahelm.perception.camera_model import CameraParams, camera_pose, intrinsics, project
from seahelm.runtime.executor import Executor

__all__ = ["VideoRecorder", "annotate"]

_BOX = (0, 220, 255)
_KEPT = (0, 200, 0)
_REJECTED = (0, 0, 230)
_TRUE = (255, 255, 255)
_ESTIMATE = (230, 0, 230)


def _polygon(
    image: NDArray[np.uint8],
    corners_world_m: NDArray[np.float64],
    pose: tuple[NDArray[np.float64], NDArray[np.float64]],
    K: NDArray[np.float64],
    colour: tuple[int, int, int],
) -> None:
    pts = np.column_stack([corners_world_m, np.zeros(len(corners_world_m))])
    uv, depth = project(pts, pose[0], pose[1], K)
    if np.all(depth > 0.5):
        cv2.polylines(image, [np.round(uv).astype(np.int32)], True, colour, 1)


def annotate(
    image: NDArray[np.uint8],
    seen: CameraDetections | None,
    truth: CameraTruth | None,
    estimates: ObstacleArray | None,
    own: Odometry,
    camera: CameraParams,
) -> NDArray[np.uint8]:
    """A copy of ``image`` with the annotations of the module docstring."""
    out = image.copy()
    K = intrinsics(camera)
    pose = camera_pose(own.x_world_m, own.y_world_m, own.yaw_rad, camera)
    if truth is not None:
        for fp in truth.footprints_world_m:
            _polygon(out, np.asarray(fp), pose, K, _TRUE)
    if estimates is not None:
        for o in estimates.obstacles:
            corners = obstacle_corners(o)
            _polygon(out, corners, pose, K, _ESTIMATE)
    if seen is not None:
        for u, v in seen.rejected_px:
            cv2.circle(out, (round(u), round(v)), 1, _REJECTED, -1)
        for u, v in seen.kept_px:
            cv2.circle(out, (round(u), round(v)), 1, _KEPT, -1)
        for x1, y1, x2, y2, conf, _ in seen.boxes_px:
            cv2.rectangle(out, (round(x1), round(y1)), (round(x2), round(y2)), _BOX, 1)
            cv2.putText(
                out, f"{conf:.2f}", (round(x1), max(round(y1) - 3, 8)),
                cv2.FONT_HERSHEY_SIMPLEX, 0.35, _BOX, 1, cv2.LINE_AA,
            )  # fmt: skip
    return out


class VideoRecorder:
    """Taps the topics of the camera ``name`` of an executor and writes annotated frames to
    ``path``."""

    def __init__(self, path: Path, camera: CameraParams, name: str = "Front") -> None:
        self.path = path
        self.camera = camera
        self._image_topic = camera_topic(name)
        self._truth_topic = camera_truth_topic(name)
        self._seen_topic = camera_detections_topic(name)
        self.frames = 0
        self._latest: dict[str, Any] = {}
        self._pending: Image | None = None
        self._writer: cv2.VideoWriter | None = None

    def attach(self, executor: Executor) -> None:
        for topic in (GROUND_TRUTH, self._truth_topic, self._seen_topic):
            executor.tap(topic, self._keep(topic))
        executor.tap(self._image_topic, self._on_image)
        executor.tap(DETECTIONS, self._on_estimates)

    def _keep(self, topic: str) -> Any:
        def callback(t_s: float, msg: Any) -> None:
            self._latest[topic] = msg

        return callback

    def _on_image(self, t_s: float, image: Image) -> None:
        self._flush(None)  # a frame that perception did not answer is drawn bare
        self._pending = image
        self._latest[self._truth_topic] = self._latest[self._seen_topic] = None

    def _on_estimates(self, t_s: float, estimates: ObstacleArray) -> None:
        seen: CameraDetections | None = self._latest.get(self._seen_topic)
        pending = self._pending
        if seen is not None and pending is not None and seen.stamp_s == pending.header.stamp_s:
            self._flush(estimates)

    def _flush(self, estimates: ObstacleArray | None) -> None:
        image, own = self._pending, self._latest.get(GROUND_TRUTH)
        if image is None or own is None:
            return
        self._pending = None
        seen = self._latest.get(self._seen_topic) if estimates is not None else None
        truth = self._latest.get(self._truth_topic)
        self._write(annotate(image.data, seen, truth, estimates, own, self.camera))

    def _write(self, frame: NDArray[np.uint8]) -> None:
        self.frames += 1
        if self._writer is None:
            h, w = frame.shape[:2]
            fourcc = cv2.VideoWriter.fourcc(*"mp4v")
            self._writer = cv2.VideoWriter(str(self.path), fourcc, self.camera.rate_hz, (w, h))
        self._writer.write(frame)

    def close(self) -> None:
        """Write what is pending and finish the file."""
        self._flush(None)
        if self._writer is not None:
            self._writer.release()
