"""Camera situational awareness (report III): detections -> tracks -> 3-D points -> footprints.

One call per camera frame: the detector's boxes (III-A) go to the Lucas-Kanade tracker with its
forward-backward check (III-B, Algorithm 1); every feature tracked over several frames is
triangulated from the fused camera poses (III-C, eq. 2: A theta = 0 by SVD, points behind the
camera, without parallax or with a large reprojection error rejected); the median and
known-boat-size outlier removal and the convex hull on the water plane give each boat's
footprint with its n0 vertices.

Beyond the report: on a flat sea the bottom of a box is the boat's nearest waterline, and the
ray through it meets the water at a range known from the camera's height (`waterline`, with a
standard deviation that grows like range^2 from the box's pixel error). It bounds the
triangulated points from below (nearer ones are sea texture or had too little parallax), and it
is fused with the range of the triangulated hull's near edge by inverse variance: the
triangulated range's deviation is the pose's angular error over the parallax of its points, so
triangulation wins at short range or with a wide baseline, the waterline at long range or
head-on, where monocular triangulation has next to no parallax. The footprint is the near face
between the box's edges (the box bounds the boat's bearings), joined with the triangulated hull
where there is one, swept away from the camera until it is ``hidden_depth_ratio`` times as deep
as it is wide (the far side is not seen). Frame pairs without
parallax (the vessel standing still) add no triangulated depth. A published boat's box heights
over the last seconds give its speed along the line of sight when it is closing
(`seahelm.perception.closing_speed`: the range's drift cannot); a track measured closing is
outlined by its waterline alone, as eq. 2 holds for static points only (a boat closing as fast
as the vessel goes triangulates at half its range). The state is passed in and returned, so
the pipeline knows nothing of topics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from seahelm.geometry import convex_hull
from seahelm.perception.closing_speed import Closing, ClosingParams, ScaleSample, update_closing
from seahelm.perception.tracking import (
    TrackerOutput,
    TrackerParams,
    TrackerState,
    TrackUpdate,
    track,
)
from seahelm.perception.tracks import Track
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
    "Waterline",
    "perceive",
    "waterline",
    "waterline_range",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class CameraPipelineParams:
    """``box_bottom_std_px``: the detector's error on a box's bottom edge (pixels);
    ``pose_angle_std_rad``: the angular error of the fused camera poses (heading), which bounds
    triangulation; ``hidden_depth_ratio``: the depth of a footprint along the line of sight
    over its width across it, where the seen points are shallower: 1 is the median over
    headings of any rectangle's (headings phi and 90 deg - phi swap depth and width);
    ``max_range_std_fraction``: an estimate whose range deviation exceeds this fraction of its
    range is not published (a far boat on its waterline alone: 1 px is tens of metres there),
    unless its track has been published before and it is within
    ``confirmed_range_std_fraction``. The deviation grows with the estimated range, so a gate
    on it alone passes a boat near its limit only when its range is underestimated (seen:
    boats 80-100 m off published 4 % short on average, one 18 % short for 13 s).
    ``confirm_frames``: a track is first published once its estimates have passed the gate in
    that many of its detected frames in a row (a frame the detector looked at and did not find
    it in breaks the row): one box whose bottom is 3 px low puts a boat 230 m off at 80 m,
    within the gate, and the map kept such a ghost for a minute (docs/perception.md, Known
    errors).
    ``working_width_px``: the width of the frames all the pixel figures here (and those of
    the tracker, triangulation and closing-speed parameters) are pixels of; the perception
    node averages a wider frame down to it (`seahelm.perception.working_frame`), None tracks
    every frame at its own size."""

    tracker: TrackerParams = field(default_factory=lambda: TrackerParams(max_history=24))
    triangulation: TriangulationParams = field(default_factory=TriangulationParams)
    footprint: FootprintParams = field(default_factory=FootprintParams)
    max_boat_length_m: float = 30.0  # the known boat size of the outlier removal
    min_points: int = 4
    waterline_margin_px: float = 2.0
    box_bottom_std_px: float = 1.0
    pose_angle_std_rad: float = 0.005
    hidden_depth_ratio: float = 1.0
    min_depth_m: float = 6.0  # the shortest of the known boat sizes: a boat seen end on
    max_range_m: float = 400.0
    max_range_std_fraction: float = 0.2
    confirmed_range_std_fraction: float = 0.3
    confirm_frames: int = 2
    closing: ClosingParams = field(default_factory=ClosingParams)
    working_width_px: int | None = 640

    def __post_init__(self) -> None:
        if self.working_width_px is not None and self.working_width_px < 16:
            raise ValueError(f"working_width_px: expected at least 16, got {self.working_width_px}")


@dataclass(frozen=True, slots=True)
class CameraPipelineState:
    tracker: TrackerState = field(default_factory=TrackerState)
    poses: dict[int, CameraPose] = field(default_factory=dict)
    published: frozenset[int] = frozenset()  # tracks with an estimate published
    passes: dict[int, int] = field(default_factory=dict)  # unpublished: frames passed in a row
    scales: dict[int, tuple[ScaleSample, ...]] = field(default_factory=dict)  # published tracks
    closing: dict[int, Closing] = field(default_factory=dict)  # tracks measured closing


@dataclass(frozen=True, slots=True)
class BoatEstimate:
    """One boat seen in this frame: its footprint on the water (world frame) and, when its
    image measures it closing (`seahelm.perception.closing_speed`), its world velocity along
    the line of sight (the component across it is the map's)."""

    track_id: int
    polygon_world_m: FloatArray
    centre_world_m: FloatArray
    points_world_m: FloatArray
    range_m: float
    range_std_m: float
    closing_world_mps: tuple[float, float] | None = None


@dataclass(frozen=True, slots=True)
class PerceptionOutput:
    state: CameraPipelineState
    estimates: tuple[BoatEstimate, ...]
    tracking: TrackerOutput


def _world_rays(pixels: FloatArray, pose: CameraPose, K: FloatArray) -> FloatArray:
    """The directions (m, 3), world frame, of the rays through ``pixels`` (m, 2)."""
    return np.asarray(
        np.column_stack([pixels, np.ones(len(pixels))]) @ np.linalg.inv(K).T @ pose[0].T
    )


def _ground(pixels: FloatArray, pose: CameraPose, K: FloatArray) -> FloatArray | None:
    """Where the rays through ``pixels`` (m, 2) meet the water (z = 0); None above the horizon."""
    x_wc = pose[1]
    rays = _world_rays(pixels, pose, K)
    if np.any(rays[:, 2] >= -1e-9):
        return None
    depth = -x_wc[2] / rays[:, 2]
    return np.asarray(x_wc[:2] + rays[:, :2] * depth[:, None])


def waterline_range(box: FloatArray, pose: CameraPose, K: FloatArray, margin_px: float) -> float:
    """A lower bound on the range of a boat from its box on a flat sea.

    The bottom of the box is the boat's nearest waterline: the ray through the pixel
    ``margin_px`` below it meets the water nearer than any point of the boat. Triangulated
    points nearer than that are wrong (sea texture, too little parallax) and are dropped.
    0 when that ray does not meet the water (the box reaches above the horizon only).
    """
    ground = _ground(np.array([[0.5 * (box[0] + box[2]), box[3] + margin_px]]), pose, K)
    return 0.0 if ground is None else float(np.hypot(*(ground[0] - pose[1][:2])))


@dataclass(frozen=True, slots=True)
class Waterline:
    """The near face of a boat on a flat sea, from its box: the range of the water point below
    the middle of the box's bottom edge, its standard deviation, and the points at that range
    in the directions of the box's bottom corners (across the line of sight: seen off the
    bow, the water points below the corners lie at different ranges)."""

    face_world_m: FloatArray  # (2, 2): left and right ends of the near face
    range_m: float
    range_std_m: float


def waterline(box: FloatArray, pose: CameraPose, K: FloatArray, std_px: float) -> Waterline | None:
    """The boat's near face from the bottom edge of its box (None when it does not meet the
    water). With the camera at height h and a range r, one pixel of error on the bottom edge
    moves the range by about (r^2 + h^2) / (h f) (f the focal length in pixels)."""
    corners = _ground(np.array([[box[0], box[3]], [box[2], box[3]]]), pose, K)
    mid = _ground(np.array([[0.5 * (box[0] + box[2]), box[3]]]), pose, K)
    if corners is None or mid is None:
        return None
    camera = pose[1][:2]
    r = float(np.hypot(*(mid[0] - camera)))
    bearings = (corners - camera) / np.hypot(*(corners - camera).T)[:, None]
    h = float(pose[1][2])
    return Waterline(camera + r * bearings, r, (r * r + h * h) / (h * float(K[1, 1])) * std_px)


def _scale_sample(
    stamp_s: float, box: FloatArray, pose: CameraPose, K: FloatArray, range_m: float
) -> ScaleSample:
    """The box's height times the cosine of its centre's horizontal bearing off the optical
    axis (inversely proportional to the range), with that bearing in the world frame."""
    r_wc, x_wc = pose
    (ray,) = _world_rays(np.array([[0.5 * (box[0] + box[2]), 0.5 * (box[1] + box[3])]]), pose, K)
    axis = r_wc[:, 2]
    bearing = math.atan2(ray[1], ray[0])
    off_axis = bearing - math.atan2(axis[1], axis[0])
    scale = float(box[3] - box[1]) * math.cos(off_axis)
    return ScaleSample(stamp_s, scale, range_m, bearing, (float(x_wc[0]), float(x_wc[1])))


def _extrude(
    polygon: FloatArray, camera_xy: FloatArray, depth_ratio: float, min_depth_m: float
) -> FloatArray:
    """The footprint swept away from the camera until its depth along the line of sight is
    ``depth_ratio`` of its width across it, and at least ``min_depth_m``: the far side is not
    seen. A near face (two points) becomes a parallelogram; a polygon already that deep is
    returned as is."""
    away = polygon.mean(axis=0) - camera_xy
    away /= max(float(np.hypot(*away)), 1e-9)
    along, across = polygon @ away, polygon @ np.array([-away[1], away[0]])
    extra = max(depth_ratio * float(np.ptp(across)), min_depth_m) - float(np.ptp(along))
    if extra <= 0.0:
        return polygon
    return convex_hull(np.vstack([polygon, polygon + extra * away]))


def _outline(
    t: Track,
    update: TrackUpdate,
    static: bool,
    poses: dict[int, CameraPose],
    pose: CameraPose,
    K: FloatArray,
    params: CameraPipelineParams,
) -> tuple[FloatArray | None, FloatArray, float]:
    """A detected boat's footprint (None when neither eq. 2 nor the waterline gives one), its
    triangulated points and the standard deviation of its near edge's range."""
    camera = pose[1][:2]
    wl = waterline(t.box, pose, K, params.box_bottom_std_px)
    polygon, points, std = None, np.zeros((0, 3)), math.inf
    if static and len(t.frames) >= 2 and len(t.features) >= params.min_points and update.parallax:
        views = [poses[f] for f in t.frames]
        tri = triangulate_batch(t.features, views, K, params.triangulation, observed=t.observed)
        near = waterline_range(t.box, pose, K, params.waterline_margin_px)
        ranges = np.hypot(*(tri.points_world_m[:, :2] - camera).T)
        keep = tri.valid & (ranges >= near)
        fp = None
        if int(keep.sum()) >= params.min_points:
            fp = footprint(tri.points_world_m[keep], params.max_boat_length_m, params.footprint)
        if fp is not None:
            points = tri.points_world_m[keep][fp.inliers]
            polygon = fp.polygon_world_m
            parallax = float(np.median(tri.parallax_rad[keep][fp.inliers]))
            los = fp.centre_world_m - camera
            los /= max(float(np.hypot(*los)), 1e-9)
            near_tri = float(np.min((polygon - camera) @ los))
            std = near_tri * params.pose_angle_std_rad / max(parallax, 1e-6)
            if wl is not None:  # inverse-variance fusion of the near edge's range
                w = wl.range_std_m**2 / (wl.range_std_m**2 + std**2)
                near = near_tri + (1.0 - w) * (wl.range_m - near_tri)
                polygon = polygon + (near - near_tri) * los
                std = 1.0 / math.sqrt(1.0 / wl.range_std_m**2 + 1.0 / std**2)
                # the box's edges bound the boat's bearings: its near face spans them
                face = camera + (wl.face_world_m - camera) * (near / wl.range_m)
                polygon = convex_hull(np.vstack([polygon, face]))
    if polygon is None and wl is not None:
        polygon, std = wl.face_world_m, wl.range_std_m
    return polygon, points, std


def _closing(
    track_id: int,
    sample: ScaleSample,
    stamp_s: float,
    state: CameraPipelineState,
    params: CameraPipelineParams,
) -> tuple[tuple[ScaleSample, ...], Closing | None, tuple[float, float] | None]:
    """The track's scale samples in the window with this one, its closing speed (or None) and
    the velocity along the line of sight it gives in the world frame."""
    samples = (*state.scales.get(track_id, ()), sample)
    kept = tuple(s for s in samples if stamp_s - s.stamp_s <= params.closing.window_s)
    closing = update_closing(kept, state.closing.get(track_id), params.closing)
    velocity = None
    if closing is not None:
        bearing = sample.bearing_rad
        velocity = (
            closing.v_los_mps * math.cos(bearing),
            closing.v_los_mps * math.sin(bearing),
        )
    return kept, closing, velocity


def perceive(
    state: CameraPipelineState,
    image: NDArray[np.uint8],
    pose: CameraPose,
    detections: NDArray[np.float64] | None,
    K: FloatArray,
    params: CameraPipelineParams,
    stamp_s: float,
) -> PerceptionOutput:
    """Track, triangulate and outline the boats of one frame (see the module docstring), taken
    at ``stamp_s``.

    ``detections`` None: the detector did not look at this frame; the tracks are carried by
    their features' flow and give no estimate (their boxes are the last detection's, moved),
    and a track's row of frames towards ``confirm_frames`` goes on at the next detection."""
    tracked = track(state.tracker, image, detections, params.tracker)
    poses = dict(state.poses)
    poses[tracked.frame_index] = pose
    live = [f for t in tracked.state.tracks for f in t.frames]
    oldest = min(live, default=tracked.frame_index)
    poses = {f: p for f, p in poses.items() if f >= oldest}
    estimates: list[BoatEstimate] = []
    passes: dict[int, int] = {}  # this frame's: a track that fails the gate starts again
    scales = dict(state.scales)  # a live track's samples, kept while it is missed
    closings = dict(state.closing)
    camera = pose[1][:2]
    for t, update in zip(tracked.state.tracks, tracked.updates, strict=True):
        if update.detection_index is None:
            if detections is None and t.id in state.passes:
                passes[t.id] = state.passes[t.id]
            continue
        static = t.id not in state.closing  # eq. 2 holds for static points only
        polygon, points, std = _outline(t, update, static, poses, pose, K, params)
        if polygon is None:
            continue
        polygon = _extrude(polygon, camera, params.hidden_depth_ratio, params.min_depth_m)
        centre = np.asarray(polygon.mean(axis=0))
        r = float(np.hypot(*(centre - camera)))
        r_near = float(np.min((polygon - camera) @ (centre - camera))) / max(r, 1e-9)
        gate = params.max_range_std_fraction
        if t.id in state.published:
            gate = params.confirmed_range_std_fraction
        if r > params.max_range_m or std > gate * r_near:
            continue  # std is that of the near edge's range
        if t.id not in state.published:
            passes[t.id] = state.passes.get(t.id, 0) + 1
            if passes[t.id] < params.confirm_frames:
                continue
        sample = _scale_sample(stamp_s, t.box, pose, K, r)
        scales[t.id], closing, velocity = _closing(t.id, sample, stamp_s, state, params)
        closings.pop(t.id, None)
        if closing is not None:
            closings[t.id] = closing
        estimates.append(BoatEstimate(t.id, polygon, centre, points, r, std, velocity))
    new_state = _next_state(state, tracked, poses, estimates, passes, scales, closings)
    return PerceptionOutput(new_state, tuple(estimates), tracked)


def _next_state(
    state: CameraPipelineState,
    tracked: TrackerOutput,
    poses: dict[int, CameraPose],
    estimates: list[BoatEstimate],
    passes: dict[int, int],
    scales: dict[int, tuple[ScaleSample, ...]],
    closings: dict[int, Closing],
) -> CameraPipelineState:
    """The pipeline's state after this frame: what it keeps of the live tracks only."""
    live_ids = {t.id for t in tracked.state.tracks}
    published = frozenset(state.published & live_ids | {e.track_id for e in estimates})
    passes = {k: n for k, n in passes.items() if k not in published}
    scales = {k: v for k, v in scales.items() if k in live_ids}
    closings = {k: c for k, c in closings.items() if k in live_ids}
    return CameraPipelineState(tracked.state, poses, published, passes, scales, closings)
