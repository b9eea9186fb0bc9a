"""Planar geometry, the geodetic origin of the local ENU frame, and seahelm's angle conventions.

Internally yaw is counter-clockwise from east (the x axis of the local ENU frame) in radians.
Njord/Gemini and the scenario files use heading in degrees clockwise from north; convert only
with :func:`yaw_from_heading_deg` and :func:`heading_deg_from_yaw` at those boundaries.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pymap3d
from numpy.typing import NDArray

if TYPE_CHECKING:
    from seahelm.messages import Obstacle

__all__ = [
    "GeodeticOrigin",
    "closest_approach",
    "closest_points",
    "convex_hull",
    "heading_deg_from_yaw",
    "obstacle_corners",
    "polygon_iou",
    "polygon_signed_distance",
    "pose_corners",
    "rectangle_corners",
    "rot2",
    "wrap_angle",
    "yaw_from_heading_deg",
]

FloatArray = NDArray[np.float64]


def wrap_angle(angle_rad: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


def yaw_from_heading_deg(heading_deg: float) -> float:
    """Heading in degrees clockwise from north -> yaw in radians counter-clockwise from east."""
    return wrap_angle(math.pi / 2.0 - math.radians(heading_deg))


def heading_deg_from_yaw(yaw_rad: float) -> float:
    """Yaw in radians counter-clockwise from east -> heading in degrees [0, 360) from north."""
    return math.degrees(math.pi / 2.0 - yaw_rad) % 360.0


def rot2(yaw_rad: float) -> FloatArray:
    """The rotation R_B(psi) in SO(2): body to world."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[c, -s], [s, c]])


def rectangle_corners(
    x_m: float, y_m: float, yaw_rad: float, length_m: float, width_m: float
) -> FloatArray:
    """The four corners (4, 2) of an oriented rectangle, counter-clockwise.

    The rectangle's length lies along its yaw direction.
    """
    half = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]]) * np.array(
        [length_m / 2.0, width_m / 2.0]
    )
    return np.asarray(half @ rot2(yaw_rad).T + np.array([x_m, y_m]), dtype=np.float64)


def pose_corners(pose: FloatArray, size_m: tuple[float, float]) -> FloatArray:
    """The corners (4, 2) of a hull of ``size_m`` (length, width) at ``pose`` (x, y, yaw)."""
    return rectangle_corners(float(pose[0]), float(pose[1]), float(pose[2]), *size_m)


def obstacle_corners(ob: Obstacle) -> FloatArray:
    """The footprint (4, 2) of an obstacle message: its rectangle, counter-clockwise."""
    return rectangle_corners(ob.x_world_m, ob.y_world_m, ob.yaw_rad, ob.length_m, ob.width_m)


def _edge_normals(poly: FloatArray) -> FloatArray:
    edges = np.roll(poly, -1, axis=0) - poly
    normals = np.column_stack([edges[:, 1], -edges[:, 0]])
    return np.asarray(normals / np.linalg.norm(normals, axis=1, keepdims=True), dtype=np.float64)


def _closest_on_segments(a: FloatArray, b: FloatArray, p: FloatArray) -> FloatArray:
    """The points of the segments a->b (n, 2) nearest to the points p (m, 2): (n, m, 2)."""
    ab = b - a
    ap = p[None, :, :] - a[:, None, :]
    t = np.clip(np.einsum("nmk,nk->nm", ap, ab) / np.einsum("nk,nk->n", ab, ab)[:, None], 0, 1)
    return np.asarray(a[:, None, :] + t[..., None] * ab[:, None, :])


def _segment_point_distance(a: FloatArray, b: FloatArray, p: FloatArray) -> FloatArray:
    """Distances from points p (m, 2) to the segments a->b (n, 2): an (n, m) array."""
    closest = _closest_on_segments(a, b, p)
    return np.asarray(np.linalg.norm(p[None, :, :] - closest, axis=2))


def polygon_signed_distance(p: FloatArray, q: FloatArray) -> float:
    """Signed distance between two convex polygons given by their vertices (n, 2), (m, 2).

    Positive: the Euclidean distance between them. Zero or negative: they touch or overlap,
    and minus the value is the penetration depth along the best separating axis (SAT).
    """
    axes = np.vstack([_edge_normals(p), _edge_normals(q)])
    proj_p = p @ axes.T
    proj_q = q @ axes.T
    gaps = np.maximum(
        proj_q.min(axis=0) - proj_p.max(axis=0), proj_p.min(axis=0) - proj_q.max(axis=0)
    )
    if np.all(gaps <= 0.0):
        return float(gaps.max())
    d1 = _segment_point_distance(p, np.roll(p, -1, axis=0), q).min()
    d2 = _segment_point_distance(q, np.roll(q, -1, axis=0), p).min()
    return float(min(d1, d2))


def closest_points(p: FloatArray, q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The nearest points of two disjoint convex polygons (n, 2), (m, 2): one on the outline
    of each, as far apart as :func:`polygon_signed_distance` says (the nearest pair is a
    vertex of one and a point of an edge of the other)."""
    on_p = _closest_on_segments(p, np.roll(p, -1, axis=0), q)  # (n edges, m vertices, 2)
    on_q = _closest_on_segments(q, np.roll(q, -1, axis=0), p)
    d_p = np.linalg.norm(on_p - q[None, :, :], axis=2)
    d_q = np.linalg.norm(on_q - p[None, :, :], axis=2)
    if d_p.min() <= d_q.min():
        edge, vertex = np.unravel_index(int(d_p.argmin()), d_p.shape)
        return on_p[edge, vertex], q[vertex].copy()
    edge, vertex = np.unravel_index(int(d_q.argmin()), d_q.shape)
    return p[vertex].copy(), on_q[edge, vertex]


def closest_approach(
    own_poses: FloatArray,
    own_size_m: tuple[float, float],
    other_poses: FloatArray,
    other_size_m: tuple[float, float],
) -> tuple[int, float]:
    """Where two rectangles moving along their tracks come closest: the row of the least
    :func:`polygon_signed_distance` of their hulls (negative: they overlap) and that distance.

    ``*_poses``: (n, 3) rows of x, y, yaw at the same n times; ``*_size_m``: length, width.
    The hulls' distance is at most the centres' distance and at least that less both
    half-diagonals (``reach``) where the centres are ``reach`` or more apart; nearer, the hulls
    may overlap, by no more than half a hull's width and the other's half-diagonal (the depth
    on the axis across that hull). The rows are measured exactly in the order of their
    centres' distance, up to the first whose lower bound cannot beat the least distance found.
    """
    n = min(len(own_poses), len(other_poses))
    if n == 0:
        raise ValueError("closest_approach: no common row")
    gap = other_poses[:n, :2] - own_poses[:n, :2]
    centres = np.hypot(gap[:, 0], gap[:, 1])
    own_r, other_r = 0.5 * math.hypot(*own_size_m), 0.5 * math.hypot(*other_size_m)
    reach = own_r + other_r
    deepest = -min(0.5 * min(own_size_m) + other_r, 0.5 * min(other_size_m) + own_r)
    best_row, best = 0, math.inf
    for k in np.argsort(centres, kind="stable"):
        if (centres[k] - reach if centres[k] >= reach else deepest) >= best:
            break
        d = polygon_signed_distance(
            pose_corners(own_poses[k], own_size_m), pose_corners(other_poses[k], other_size_m)
        )
        if d < best:
            best_row, best = int(k), d
    return best_row, best


def convex_hull(points: FloatArray) -> FloatArray:
    """The convex hull's vertices (k, 2), counter-clockwise, no point on an edge: OpenCV's, on
    the points moved to their mean in float32, returning the input's own float64 vertices.
    Points on a line give its two ends; equal points, one."""
    import cv2

    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(pts) == 0:
        return pts
    centred = (pts - pts.mean(axis=0)).astype(np.float32)
    index = cv2.convexHull(centred, clockwise=False, returnPoints=False)
    return np.asarray(pts[index[:, 0]])


def polygon_iou(p: FloatArray, q: FloatArray) -> float:
    """Intersection over union of two convex polygons (n, 2), (m, 2) (OpenCV's clipping)."""
    import cv2

    a, b = p.astype(np.float32), q.astype(np.float32)
    inter, _ = cv2.intersectConvexConvex(a, b)
    union = float(cv2.contourArea(a)) + float(cv2.contourArea(b)) - float(inter)
    return float(inter) / union if union > 0.0 else 0.0


@dataclass(frozen=True, slots=True)
class GeodeticOrigin:
    """Origin of the local East-North-Up frame."""

    latitude_deg: float
    longitude_deg: float
    altitude_m: float = 0.0

    def to_geodetic(self, east_m: float, north_m: float) -> tuple[float, float]:
        """ENU metres -> (latitude, longitude) in degrees, WGS-84, at the origin's altitude.

        The point is on the ellipsoid surface (the exact inverse of :meth:`to_enu`, which the
        vessel side uses), found by a quasi-Newton iteration on pymap3d's geodetic2enu to
        1 micrometre: pymap3d's ecef2geodetic costs ten times more per call, which would
        dominate a simulator that publishes GNSS fixes at 5 Hz for hours.
        """
        lat, lon = self.latitude_deg, self.longitude_deg
        # metres per degree at the origin: the Jacobian of the transform, close enough
        m_lat = math.radians(6_378_137.0)
        m_lon = m_lat * math.cos(math.radians(lat))
        for _ in range(10):
            e, n = self.to_enu(lat, lon)
            lat += (north_m - n) / m_lat
            lon += (east_m - e) / m_lon
            if abs(north_m - n) + abs(east_m - e) < 1e-6:
                break
        return lat, lon

    def to_enu(self, latitude_deg: float, longitude_deg: float) -> tuple[float, float]:
        """(latitude, longitude) in degrees -> ENU metres (east, north), WGS-84."""
        e, n, _ = pymap3d.geodetic2enu(
            latitude_deg,
            longitude_deg,
            self.altitude_m,
            self.latitude_deg,
            self.longitude_deg,
            self.altitude_m,
        )
        return float(e), float(n)
