"""Depth of tracked features and the footprint of a boat: report III-C, eq. 2.

A static point p seen in k frames t_1..t_k at pixels s(t_j) = [sx, sy, 1]^T satisfies
p = lambda_j R_C(t_j) K^-1 s(t_j) + x_C(t_j), with the camera pose of eq. 1,
R_C(t) = R_B(psi) R^B_C and x_C(t) = R_B(psi) x^B_C + x_B(t). With d_j = R_C(t_j) K^-1 s(t_j)
every observation gives three rows of

    [-I3 | 0 .. d_j .. 0 | x_C(t_j)] theta = 0,   theta = [p, lambda_1 .. lambda_k, 1]^T,   (2)

so A is 3k x (4+k); theta is the right singular vector of A for its smallest singular value,
divided by its last element. Because the third component of K^-1 s is 1, lambda_j is the depth
of p along the optical axis of camera j. Before the SVD the world origin is moved to the mean
centre of the cameras that saw the point (a change of origin that leaves eq. 2 unchanged but
keeps A well conditioned far from the map origin); the result is moved back.

:func:`triangulate_batch` solves eq. 2 for many features at once (a stacked SVD); a view a
feature was not seen in is replaced by a row forcing lambda_j = 0, which leaves the solution
for the other views exactly as it would be without that view, so features with different
histories share one call. A solution is invalid when a depth is not
positive (behind the camera), when the largest angle between the viewing rays (the parallax)
is too small, or when the largest reprojection error is too big.

:func:`footprint` removes outliers as the report does (the median of the object's points, and
a horizontal radius set by the known boat size), projects the rest onto the water plane z = 0
and returns their convex polygon, whose n0 vertices go to the planner.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import ConvexHull, QhullError

from seahelm.perception.multiview import linear_system, ray_parallax, reprojection_error

__all__ = [
    "R_BC_FORWARD",
    "CameraPose",
    "Footprint",
    "FootprintParams",
    "Triangulation",
    "TriangulationBatch",
    "TriangulationParams",
    "camera_pose",
    "footprint",
    "project",
    "project_with_depth",
    "triangulate",
    "triangulate_batch",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
CameraPose = tuple[FloatArray, FloatArray]
"""(R_WC (3, 3), x_WC (3,)): camera-to-world rotation and camera centre in the world (eq. 1)."""

R_BC_FORWARD: FloatArray = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
"""R^B_C of a camera looking along the bow: camera z (forward) -> body x, camera x (right) ->
body -y, camera y (down) -> body -z (body frame x forward, y left, z up)."""

OK = "ok"
TOO_FEW_VIEWS = "too few views"
LOW_PARALLAX = "low parallax"
AT_INFINITY = "at infinity"
BEHIND_CAMERA = "behind camera"
REPROJECTION = "reprojection error"


@dataclass(frozen=True, slots=True)
class TriangulationParams:
    """Validity thresholds of an eq. 2 solution.

    ``min_parallax_rad``: the largest angle between two viewing rays must reach it (the depth
    error grows like pixel noise / parallax). ``max_reprojection_error_px``: bound on the
    largest reprojection error over the views. ``min_depth_m``: every lambda_j must exceed it.
    """

    min_parallax_rad: float = math.radians(0.5)
    max_reprojection_error_px: float = 2.0
    min_depth_m: float = 0.0
    max_depth_m: float = math.inf


@dataclass(frozen=True, slots=True, eq=False)
class Triangulation:
    """The eq. 2 estimate of one point.

    ``depths_m`` (k,) are lambda_j (NaN for views the feature was not seen in),
    ``reprojection_error_px`` the largest reprojection error over its views, ``parallax_rad``
    the largest angle between its viewing rays, ``reason`` "ok" or why it is invalid.
    """

    point_world_m: FloatArray
    depths_m: FloatArray
    reprojection_error_px: float
    parallax_rad: float
    valid: bool
    reason: str


@dataclass(frozen=True, slots=True, eq=False)
class TriangulationBatch:
    """The eq. 2 estimates of n points seen in (some of) the same k views, as arrays."""

    points_world_m: FloatArray  # (n, 3)
    depths_m: FloatArray  # (n, k), NaN where not observed
    reprojection_error_px: FloatArray  # (n,)
    parallax_rad: FloatArray  # (n,)
    valid: BoolArray  # (n,)
    reasons: tuple[str, ...]  # (n,)

    def __len__(self) -> int:
        return int(self.valid.shape[0])

    def item(self, i: int) -> Triangulation:
        return Triangulation(
            point_world_m=self.points_world_m[i].copy(),
            depths_m=self.depths_m[i].copy(),
            reprojection_error_px=float(self.reprojection_error_px[i]),
            parallax_rad=float(self.parallax_rad[i]),
            valid=bool(self.valid[i]),
            reason=self.reasons[i],
        )


@dataclass(frozen=True, slots=True)
class FootprintParams:
    """Outlier removal and polygon of :func:`footprint`.

    A point is an inlier when its horizontal distance to the median of the cloud is at most
    ``length_factor`` x the known maximal boat length, or ``default_radius_m`` when the length
    is unknown. When the inliers are (nearly) collinear their segment is widened to
    ``min_width_m``.
    """

    length_factor: float = 0.75
    default_radius_m: float = 15.0
    min_points: int = 3
    min_width_m: float = 0.5


@dataclass(frozen=True, slots=True, eq=False)
class Footprint:
    """A boat's convex footprint on the water plane.

    ``polygon_world_m`` (n0, 2) convex, counter-clockwise; ``centre_world_m`` (2,) its area
    centroid; ``inliers`` (m,) which of the input points were used.
    """

    polygon_world_m: FloatArray
    centre_world_m: FloatArray
    inliers: BoolArray


def _rot_z(yaw_rad: float) -> FloatArray:
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def camera_pose(
    position_world_m: ArrayLike,
    yaw_rad: float,
    x_bc_m: ArrayLike,
    r_bc: ArrayLike = R_BC_FORWARD,
) -> CameraPose:
    """Eq. 1: R_C = R_z(psi) R^B_C and x_C = R_z(psi) x^B_C + x_B.

    ``position_world_m`` is x_B, (2,) on the water plane (z = 0) or (3,); ``x_bc_m`` (3,) the
    camera centre in the body frame (x forward, y left, z up).
    """
    xb = np.zeros(3)
    pos = np.asarray(position_world_m, dtype=np.float64).reshape(-1)
    xb[: pos.shape[0]] = pos
    rz = _rot_z(yaw_rad)
    r_wc = rz @ np.asarray(r_bc, dtype=np.float64)
    x_wc = rz @ np.asarray(x_bc_m, dtype=np.float64).reshape(3) + xb
    return r_wc, x_wc


def project_with_depth(
    points_world_m: ArrayLike, pose: CameraPose, K: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Pixels (m, 2) of world points (m, 3) in a camera, NaN for points not in front of it, and
    their depths z_cam (m,)."""
    r_wc, x_wc = pose
    pts = np.asarray(points_world_m, dtype=np.float64).reshape(-1, 3)
    cam = (pts - np.asarray(x_wc).reshape(1, 3)) @ np.asarray(r_wc)  # R_WC^T (p - x_C)
    pix = cam @ np.asarray(K, dtype=np.float64).T
    z = pix[:, 2:3]
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(cam[:, 2:3] > 0.0, pix[:, :2] / z, np.nan)
    return np.asarray(out), np.asarray(cam[:, 2])


def project(points_world_m: ArrayLike, pose: CameraPose, K: ArrayLike) -> FloatArray:
    """Pixels (m, 2) of world points (m, 3) in a camera; NaN for points not in front of it."""
    return project_with_depth(points_world_m, pose, K)[0]


def _reasons(
    enough: BoolArray,
    parallax: FloatArray,
    finite: BoolArray,
    depth_ok: BoolArray,
    reproj: FloatArray,
    p: TriangulationParams,
) -> list[str]:
    """Why each feature's point is kept (``OK``) or not, the first failed check of each."""
    reasons: list[str] = []
    for i in range(len(enough)):
        if not enough[i]:
            reasons.append(TOO_FEW_VIEWS)
        elif parallax[i] < p.min_parallax_rad:
            reasons.append(LOW_PARALLAX)
        elif not finite[i]:
            reasons.append(AT_INFINITY)
        elif not depth_ok[i]:
            reasons.append(BEHIND_CAMERA)
        elif not reproj[i] <= p.max_reprojection_error_px:
            reasons.append(REPROJECTION)
        else:
            reasons.append(OK)
    return reasons


def triangulate_batch(
    pixels: ArrayLike,
    poses: Sequence[CameraPose],
    K: ArrayLike,
    params: TriangulationParams | None = None,
    observed: ArrayLike | None = None,
) -> TriangulationBatch:
    """Eq. 2 for n features over the same k camera poses, vectorised.

    ``pixels`` (n, k, 2): feature i at view j; ``observed`` (n, k) which views each feature has
    (default: the pixels that are finite). At least two views are needed.
    """
    p = params if params is not None else TriangulationParams()
    px = np.asarray(pixels, dtype=np.float64)
    if px.ndim == 2:
        px = px[None]
    n, k = px.shape[0], px.shape[1]
    if len(poses) != k:
        raise ValueError(f"{k} views in pixels but {len(poses)} poses")
    obs = np.all(np.isfinite(px), axis=2)
    if observed is not None:
        obs &= np.asarray(observed, dtype=bool).reshape(n, k)
    R = np.stack([np.asarray(r, dtype=np.float64).reshape(3, 3) for r, _ in poses])  # (k,3,3)
    C = np.stack([np.asarray(c, dtype=np.float64).reshape(3) for _, c in poses])  # (k, 3)
    Km = np.asarray(K, dtype=np.float64).reshape(3, 3)
    n_obs = obs.sum(axis=1)
    # per feature, the origin moves to the mean of the camera centres it was seen from
    origin = (obs.astype(np.float64) @ C) / np.maximum(n_obs, 1)[:, None]  # (n, 3)
    Cc = C[None, :, :] - origin[:, None, :]  # (n, k, 3)

    A, d = linear_system(px, obs, R, Cc, Km)
    enough = n_obs >= 2
    theta = np.full((n, 4 + k), np.nan)
    if np.any(enough):
        _, _, vt = np.linalg.svd(A[enough], full_matrices=False)  # k >= 2: vt is square
        theta[enough] = vt[:, -1, :]
    last = theta[:, -1]
    finite = enough & (np.abs(last) > 1e-12)
    theta = np.where(finite[:, None], theta / np.where(finite, last, 1.0)[:, None], np.nan)
    point = theta[:, 0:3] + origin
    depths = np.where(obs, theta[:, 3 : 3 + k], np.nan)

    parallax = ray_parallax(d, obs)
    reproj = reprojection_error(point, px, obs, finite, R, C, Km)
    dep = np.where(obs, depths, np.nan)
    depth_ok = np.all(
        ~obs | ((np.nan_to_num(dep, nan=-np.inf) > p.min_depth_m) & (dep <= p.max_depth_m)),
        axis=1,
    )

    reasons = _reasons(enough, parallax, finite, depth_ok, reproj, p)
    valid = np.array([reason == OK for reason in reasons], dtype=bool).reshape(n)
    return TriangulationBatch(
        points_world_m=np.asarray(point),
        depths_m=np.asarray(depths),
        reprojection_error_px=np.asarray(reproj, dtype=np.float64),
        parallax_rad=np.asarray(parallax, dtype=np.float64),
        valid=valid,
        reasons=tuple(reasons),
    )


def triangulate(
    pixels: ArrayLike,
    poses: Sequence[CameraPose],
    K: ArrayLike,
    params: TriangulationParams | None = None,
) -> Triangulation:
    """Eq. 2 for one feature seen at ``pixels`` (k, 2) from the k camera ``poses``."""
    px = np.asarray(pixels, dtype=np.float64).reshape(1, -1, 2)
    return triangulate_batch(px, poses, K, params).item(0)


def _polygon_centroid(poly: FloatArray) -> FloatArray:
    x, y = poly[:, 0], poly[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = cross.sum() / 2.0
    if abs(area) < 1e-12:
        return np.asarray(poly.mean(axis=0))
    cx = ((x + xn) * cross).sum() / (6.0 * area)
    cy = ((y + yn) * cross).sum() / (6.0 * area)
    return np.array([cx, cy])


def _segment_rectangle(xy: FloatArray, width_m: float) -> FloatArray:
    """A thin counter-clockwise rectangle around (nearly) collinear points."""
    c = xy.mean(axis=0)
    _, _, vt = np.linalg.svd(xy - c, full_matrices=False)
    axis = vt[0]
    normal = np.array([-axis[1], axis[0]])
    t = (xy - c) @ axis
    lo, hi = float(t.min()), float(t.max())
    half = width_m / 2.0
    return np.array(
        [
            c + lo * axis - half * normal,
            c + hi * axis - half * normal,
            c + hi * axis + half * normal,
            c + lo * axis + half * normal,
        ]
    )


def footprint(
    points_world: ArrayLike, known_length_m: float | None, params: FootprintParams | None = None
) -> Footprint | None:
    """The convex footprint on z = 0 of a boat's triangulated points (m, 3) (report III-C).

    Points farther (horizontally) from the median of the cloud than ``length_factor`` x
    ``known_length_m`` (``default_radius_m`` when None) are outliers. None when fewer than
    ``min_points`` inliers remain.
    """
    p = params if params is not None else FootprintParams()
    pts = np.asarray(points_world, dtype=np.float64).reshape(-1, 3)
    finite = np.all(np.isfinite(pts), axis=1)
    inliers = np.zeros(pts.shape[0], dtype=bool)
    if int(finite.sum()) < max(p.min_points, 1):
        return None
    xy = pts[:, :2]
    median = np.median(xy[finite], axis=0)
    radius = p.length_factor * known_length_m if known_length_m is not None else p.default_radius_m
    dist = np.linalg.norm(xy - median, axis=1)
    inliers = finite & (np.where(finite, dist, np.inf) <= radius)
    if int(inliers.sum()) < max(p.min_points, 3):
        return None
    flat = xy[inliers]
    try:
        hull = ConvexHull(flat)
        poly = flat[hull.vertices]  # counter-clockwise in 2-D
        degenerate = hull.volume < 1e-9
    except QhullError:
        poly, degenerate = flat, True
    if degenerate:
        poly = _segment_rectangle(flat, p.min_width_m)
    return Footprint(
        polygon_world_m=np.asarray(poly, dtype=np.float64),
        centre_world_m=_polygon_centroid(np.asarray(poly, dtype=np.float64)),
        inliers=np.asarray(inliers),
    )
