"""A camera's views in the log: its frames as JPEG with the true and detected boxes, and the
full-size frames as ROS 2 sensor_msgs/CompressedImage for ``ros2 bag play``.

Both at ``CAMERA_VIEW_HZ`` of simulated time: ``/viz/camera/image`` at ``CAMERA_VIEW_SCALE``
of the camera's resolution with ``/viz/camera/annotations`` on it (true boxes red, the
detector's orange), and ``/optical/Front/image_raw/compressed`` at full size, for the front
camera; ``/viz/camera/NAME/image``, ``/viz/camera/NAME/annotations`` and
``/optical/NAME/image_raw/compressed`` for each other camera (:func:`view_channels`).
"""

from __future__ import annotations

import math
from typing import Any, Protocol

import cv2
import foxglove
from foxglove.channels import CompressedImageChannel, ImageAnnotationsChannel
from foxglove.messages import CompressedImage, ImageAnnotations

from seahelm.logs.foxglove_marks import (
    ESTIMATE_COLOUR,
    TRUE_COLOUR,
    box_annotation,
    log_ns,
    timestamp,
)
from seahelm.logs.ros_channels import Ros2Channels
from seahelm.messages import CameraDetections, CameraTruth, Image
from seahelm.nodes import camera_detections_topic, camera_topic, camera_truth_topic

__all__ = ["CAMERA_VIEW_HZ", "CameraView", "view_channels"]

CAMERA_VIEW_HZ = 1.0  # camera frames and their annotations
CAMERA_VIEW_SCALE = 0.5  # of the camera's resolution
JPEG_QUALITY = 75
#: the full-size frames for ROS replay (sensor_msgs/CompressedImage): raw bgr8 frames made
#: run.mcap 16 times larger (open-water, camera: 11.3 -> 176.6 MB)
ROS_JPEG_QUALITY = 90


class _Taps(Protocol):
    def tap(self, topic: str, callback: Any) -> None: ...


def view_channels(name: str) -> tuple[str, str, str]:
    """The camera ``name``'s channels: its frames, their annotations, its ROS 2 frames."""
    view = "/viz/camera" if name == "Front" else f"/viz/camera/{name}"
    return f"{view}/image", f"{view}/annotations", camera_topic(name) + "/compressed"


class CameraView:
    """Taps the topics of the camera ``name`` of a run and logs its views on ``context``'s
    channels."""

    def __init__(
        self, context: foxglove.Context, ros: Ros2Channels, executor: _Taps, name: str = "Front"
    ) -> None:
        image, boxes, ros_image = view_channels(name)
        self._image = CompressedImageChannel(image, context=context)
        self._boxes = ImageAnnotationsChannel(boxes, context=context)
        self._ros_image = ros.compressed_image(ros_image)
        self._next_s = -math.inf
        self._frame_stamp_s: float | None = None
        self._truth: CameraTruth | None = None
        executor.tap(camera_topic(name), self._on_image)
        executor.tap(camera_truth_topic(name), self._on_truth)
        executor.tap(camera_detections_topic(name), self._on_detections)

    def _on_truth(self, t_s: float, msg: CameraTruth) -> None:
        self._truth = msg

    def _on_image(self, t_s: float, msg: Image) -> None:
        if t_s < self._next_s:
            return
        self._next_s = t_s + 1.0 / CAMERA_VIEW_HZ - 1e-6
        ok, full = cv2.imencode(".jpg", msg.data, [cv2.IMWRITE_JPEG_QUALITY, ROS_JPEG_QUALITY])
        if ok:
            self._ros_image(t_s, msg, full.tobytes())
        small = cv2.resize(
            msg.data, None, fx=CAMERA_VIEW_SCALE, fy=CAMERA_VIEW_SCALE, interpolation=cv2.INTER_AREA
        )
        ok, jpeg = cv2.imencode(".jpg", small, [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
        if not ok:
            return
        self._image.log(
            CompressedImage(
                timestamp=timestamp(msg.header.stamp_s),
                frame_id=msg.header.frame_id,
                data=jpeg.tobytes(),
                format="jpeg",
            ),
            log_time=log_ns(t_s),
        )
        self._frame_stamp_s = msg.header.stamp_s

    def _on_detections(self, t_s: float, msg: CameraDetections) -> None:
        """On the frame last logged: the true boxes (red) and the detector's (orange)."""
        if msg.stamp_s != self._frame_stamp_s:
            return
        truth = self._truth
        at = timestamp(msg.stamp_s)
        k = CAMERA_VIEW_SCALE
        true_boxes = truth.boxes_px if truth is not None and truth.stamp_s == msg.stamp_s else ()
        marks = [box_annotation(at, box * k, TRUE_COLOUR) for box in true_boxes]
        marks += [box_annotation(at, box[:4] * k, ESTIMATE_COLOUR) for box in msg.boxes_px]
        self._boxes.log(ImageAnnotations(timestamp=at, points=marks), log_time=log_ns(t_s))
