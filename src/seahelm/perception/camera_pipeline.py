"""Camera situational awareness (report III): detections -> tracks -> 3-D points -> footprints.

One call per camera frame: the detector's boxes (III-A) go to the Lucas-Kanade tracker with its
forward-backward check (III-B, Algorithm 1); every feature tracked over several frames is
triangulated from the fused camera poses (III-C, eq. 2: A theta = 0 by SVD, points behind the
camera, without parallax or with a large reprojection error rejected); the median and
known-boat-size outlier removal and the convex hull on the water plane give each boat's
footprint with its n0 vertices. On a flat sea the bottom of a box also bounds the boat's range
from below (`waterline_range`): points triangulated nearer are dropped. Frame pairs without
parallax (the vessel standing still) add no depth. The state is passed in and returned, so
the pipeline knows nothing of topics.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from seahelm.perception.tracking import TrackerOutput, TrackerParams, TrackerState, track
from seahelm.perception.triangulation import (
    CameraPose,
    FootprintParams,
    TriangulationParams,
    footprint,
    triangulate_batch,
)

__all__ = [
    "BoatEstimate",
    "CameraPipelineParams",
    "CameraPipelineState",
    "perceive",
    "waterline_range",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class CameraPipelineParams:
    tracker: TrackerParams = field(default_factory=lambda: TrackerParams(max_history=12))
    triangulation: TriangulationParams = field(default_factory=TriangulationParams)
    footprint: FootprintParams = field(default_factory=FootprintParams)
    max_boat_length_m: float = 30.0  # the known boat size of the outlier removal
    min_points: int = 4
    waterline_margin_px: float = 2.0


@dataclass(frozen=True, slots=True)
class CameraPipelineState:
    tracker: TrackerState = field(default_factory=TrackerState)
    poses: dict[int, CameraPose] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class BoatEstimate:
    """One boat seen in this frame: its footprint on the water (world frame)."""

    track_id: int
    polygon_world_m: FloatArray
    centre_world_m: FloatArray
    points_world_m: FloatArray
    range_m: float


@dataclass(frozen=True, slots=True)
class PerceptionOutput:
    state: CameraPipelineState
    estimates: tuple[BoatEstimate, ...]
    tracking: TrackerOutput


def waterline_range(box: FloatArray, pose: CameraPose, K: FloatArray, margin_px: float) -> float:
    """A lower bound on the range of a boat from its box on a flat sea.

    The bottom of the box is the boat's nearest waterline: the ray through the pixel
    ``margin_px`` below it meets the water nearer than any point of the boat. Triangulated
    points nearer than that are wrong (sea texture, too little parallax) and are dropped.
    0 when that ray does not meet the water (the box reaches above the horizon only).
    """
    r_wc, x_wc = pose
    pixel = np.array([0.5 * (box[0] + box[2]), box[3] + margin_px, 1.0])
    ray = r_wc @ np.linalg.solve(K, pixel)
    if ray[2] >= -1e-9:
        return 0.0
    depth = -x_wc[2] / ray[2]
    return float(np.hypot(ray[0] * depth, ray[1] * depth))


def perceive(
    state: CameraPipelineState,
    image: NDArray[np.uint8],
    pose: CameraPose,
    detections: NDArray[np.float64],
    K: FloatArray,
    params: CameraPipelineParams,
) -> PerceptionOutput:
    """Track, triangulate and outline the boats of one frame (see the module docstring)."""
    tracked = track(state.tracker, image, detections, params.tracker)
    poses = dict(state.poses)
    poses[tracked.frame_index] = pose
    live = [f for t in tracked.state.tracks for f in t.frames]
    oldest = min(live, default=tracked.frame_index)
    poses = {f: p for f, p in poses.items() if f >= oldest}
    estimates = []
    for t, update in zip(tracked.state.tracks, tracked.updates, strict=True):
        if len(t.frames) < 2 or len(t.features) < params.min_points or not update.parallax:
            continue
        views = [poses[f] for f in t.frames]
        tri = triangulate_batch(t.features, views, K, params.triangulation, observed=t.observed)
        camera = pose[1][:2]
        near = waterline_range(t.box, pose, K, params.waterline_margin_px)
        ranges = np.hypot(*(tri.points_world_m[:, :2] - camera).T)
        points = tri.points_world_m[tri.valid & (ranges >= near)]
        if len(points) < params.min_points:
            continue
        fp = footprint(points, params.max_boat_length_m, params.footprint)
        if fp is None:
            continue
        estimates.append(
            BoatEstimate(
                t.id,
                fp.polygon_world_m,
                fp.centre_world_m,
                points[fp.inliers],
                float(np.hypot(*(fp.centre_world_m - camera))),
            )
        )
    return PerceptionOutput(CameraPipelineState(tracked.state, poses), tuple(estimates), tracked)
