"""Camera situational awareness (report III): detections -> tracks -> 3-D points -> footprints.

One call per camera frame: the detector's boxes (III-A) go to the Lucas-Kanade tracker with its
forward-backward check (III-B, Algorithm 1); every feature tracked over several frames is
triangulated from the fused camera poses (III-C, eq. 2: A theta = 0 by SVD, points behind the
camera, without parallax or with a large reprojection error rejected); the median and
known-boat-size outlier removal and the convex hull on the water plane give each boat's
footprint with its n0 vertices. Frame pairs without parallax (the vessel standing still) add no
depth. The state is passed in and returned, so the pipeline knows nothing of topics.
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

__all__ = ["BoatEstimate", "CameraPipelineParams", "CameraPipelineState", "perceive"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class CameraPipelineParams:
    tracker: TrackerParams = field(default_factory=lambda: TrackerParams(max_history=12))
    triangulation: TriangulationParams = field(default_factory=TriangulationParams)
    footprint: FootprintParams = field(default_factory=FootprintParams)
    max_boat_length_m: float = 30.0  # the known boat size of the outlier removal
    min_points: int = 4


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
        points = tri.points_world_m[tri.valid]
        if len(points) < params.min_points:
            continue
        fp = footprint(points, params.max_boat_length_m, params.footprint)
        if fp is None:
            continue
        camera = pose[1][:2]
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
