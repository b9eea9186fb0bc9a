"""The onboard camera's model: pinhole intrinsics, the mount of report eq. 1 and projection.

Frames: world ENU (x east, y north, z up, water plane z = 0); body (x forward, y port, z up,
origin at the hull centre on the water plane); camera (z forward, x right, y down). Eq. 1:
R_C = R_B(psi) R^B_C and x_C = R_B(psi) x^B_C + x_B. Pixels follow OpenCV: x right, y down, the
centre of pixel (column i, row j) at (i, j), so the image spans [-0.5, W - 0.5] and the principal
point ((W - 1) / 2, (H - 1) / 2) is its exact centre; features from cv2 match ``K`` directly.

The vessel side (detector, camera pipeline) and the simulator's renderer (seahelm.sim.camera)
share this one model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from seahelm.perception.triangulation import R_BC_FORWARD, project_with_depth
from seahelm.perception.triangulation import camera_pose as eq1_camera_pose

__all__ = [
    "R_BC",
    "CameraParams",
    "PlanarPose",
    "back_project",
    "camera_pose",
    "horizon_row",
    "intrinsics",
    "project",
    "sea_row",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class CameraParams:
    """Pinhole camera and its mount (x^B_C: forward, port, up from the hull centre; eq. 1):
    pitched down by ``pitch_deg``, its optical axis turned off the bow by ``yaw_deg``
    (counter-clockwise seen from above, to port: -90 looks to starboard, 180 astern)."""

    width_px: int = 640
    height_px: int = 360
    hfov_deg: float = 100.0
    rate_hz: float = 3.0
    x_body_m: tuple[float, float, float] = (1.0, 0.0, 1.5)
    pitch_deg: float = 0.0  # positive: pitched down
    yaw_deg: float = 0.0  # positive: to port


class PlanarPose(Protocol):
    """Anything with a planar pose, e.g. :class:`seahelm.sim.vessel.VesselState`."""

    @property
    def x_world_m(self) -> float: ...
    @property
    def y_world_m(self) -> float: ...
    @property
    def yaw_rad(self) -> float: ...


def intrinsics(params: CameraParams) -> FloatArray:
    """Calibration matrix K: square pixels, hfov over the full width, centred principal point."""
    f = params.width_px / 2.0 / math.tan(math.radians(params.hfov_deg) / 2.0)
    cx, cy = (params.width_px - 1) / 2.0, (params.height_px - 1) / 2.0
    return np.array([[f, 0.0, cx], [0.0, f, cy], [0.0, 0.0, 1.0]])


def R_BC(params: CameraParams) -> FloatArray:  # noqa: N802 (the report's name)
    """R^B_C of eq. 1: the forward camera's axes (z = body x, x = body -y, y = body -z),
    pitched down by ``pitch_deg``, then turned about the body's z axis by ``yaw_deg``."""
    c, s = math.cos(math.radians(params.pitch_deg)), math.sin(math.radians(params.pitch_deg))
    pitch = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])  # about body y, nose down
    r_bc = pitch @ R_BC_FORWARD
    if params.yaw_deg != 0.0:
        cy, sy = math.cos(math.radians(params.yaw_deg)), math.sin(math.radians(params.yaw_deg))
        r_bc = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]]) @ r_bc
    return np.asarray(r_bc, dtype=np.float64)


def camera_pose(
    x_world_m: float, y_world_m: float, yaw_rad: float, params: CameraParams
) -> tuple[FloatArray, FloatArray]:
    """Eq. 1 for this camera (seahelm.perception.triangulation.camera_pose, the one
    implementation that the vessel side uses too)."""
    return eq1_camera_pose((x_world_m, y_world_m), yaw_rad, params.x_body_m, R_BC(params))


def project(
    points_world: FloatArray, R_WC: FloatArray, x_WC: FloatArray, K: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """World points (m, 3) -> pixels (m, 2) and depths z_cam (m,); NaN pixels where depth <= 0
    (seahelm.perception.triangulation.project_with_depth, the one implementation)."""
    return project_with_depth(points_world, (R_WC, x_WC), K)


def back_project(
    pixels: FloatArray, depth: FloatArray, R_WC: FloatArray, x_WC: FloatArray, K: FloatArray
) -> FloatArray:
    """Inverse of :func:`project`: p = z R_WC K^-1 [u, v, 1] + x_WC (report III-C)."""
    s = np.column_stack([np.asarray(pixels, dtype=np.float64).reshape(-1, 2), np.ones(len(depth))])
    return np.asarray((s @ np.linalg.inv(K).T) * np.asarray(depth)[:, None] @ R_WC.T + x_WC)


def horizon_row(params: CameraParams) -> float:
    """Image row of the horizon of a flat sea (no roll): c_y - f tan(pitch) (height: no effect)."""
    return sea_row(params, math.inf)


def sea_row(params: CameraParams, forward_m: float) -> float:
    """Image row of the flat sea ``forward_m`` ahead of the camera, on its axis (no roll):
    c_y + f tan(atan2(height, forward_m) - pitch)."""
    k = intrinsics(params)
    below_rad = math.atan2(params.x_body_m[2], forward_m) - math.radians(params.pitch_deg)
    return float(k[1, 2] + k[0, 0] * math.tan(below_rad))
