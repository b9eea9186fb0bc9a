"""Dense-sampling check of a planned path against obstacles and kinodynamic limits.

The planner imposes its constraints on B-spline coefficients (report IV-A), which is
conservative for the kinodynamic limits but says nothing certain about what happens between
the separating-hyperplane checks of a numerical solution. After every solve the path is
therefore evaluated densely by the caller and checked here: the clearance from every sample to
every (possibly moving) convex obstacle at that sample's time, the speed and the acceleration.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = ["MovingPolygon", "Verification", "point_polygon_distance", "verify_samples"]

FloatArray = NDArray[np.float64]

LIMIT_RELATIVE_TOLERANCE = 1e-6
"""Speeds and accelerations may exceed their limits by this fraction."""


def _zero_velocity() -> FloatArray:
    return np.zeros(2)


@dataclass(frozen=True, slots=True, eq=False)
class MovingPolygon:
    """A convex obstacle translating at constant velocity.

    ``vertices_world_m`` (k, 2), convex and counter-clockwise, is the polygon at time t = 0 of
    the path being checked; at time t its vertices are ``vertices_world_m +
    velocity_world_mps * t``. Both are converted to float arrays; equality is identity.
    """

    vertices_world_m: FloatArray
    velocity_world_mps: FloatArray = field(default_factory=_zero_velocity)

    def __post_init__(self) -> None:
        vertices = np.asarray(self.vertices_world_m, dtype=np.float64)
        velocity = np.asarray(self.velocity_world_mps, dtype=np.float64)
        if vertices.ndim != 2 or vertices.shape[1] != 2 or vertices.shape[0] < 1:
            raise ValueError(f"vertices must be (k, 2), got {vertices.shape}")
        if velocity.shape != (2,):
            raise ValueError(f"velocity must be (2,), got {velocity.shape}")
        object.__setattr__(self, "vertices_world_m", vertices)
        object.__setattr__(self, "velocity_world_mps", velocity)

    def at(self, t_s: float) -> FloatArray:
        """The vertices (k, 2) at time ``t_s``."""
        return np.asarray(self.vertices_world_m + self.velocity_world_mps * t_s)


@dataclass(frozen=True, slots=True)
class Verification:
    """Outcome of :func:`verify_samples`.

    ``min_clearance_m``: least signed distance from a sample to any polygon at the sample's
    time (negative inside: minus the depth; inf without polygons). ``max_speed_mps`` and
    ``max_accel_mps2``: the largest norms over the samples. These three are taken over the
    finite samples (NaN when there are none). ``reason`` is "" when ``ok``, else every failed
    check, separated by "; ", e.g. "clearance 0.41 m < 1.00 m at t=3.20 s (polygon 0)".
    """

    ok: bool
    min_clearance_m: float
    max_speed_mps: float
    max_accel_mps2: float
    reason: str


def _polygon_edges(polygon: np.ndarray) -> tuple[FloatArray, bool]:
    """Distinct vertices (k, 2) counter-clockwise, and whether the polygon has an inside."""
    v = np.asarray(polygon, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 1:
        raise ValueError(f"polygon must be (k, 2), got {v.shape}")
    distinct = np.any(v != np.roll(v, -1, axis=0), axis=1)
    # drop repeated consecutive vertices (the polygon is unchanged)
    v = v[distinct] if distinct.any() else v[:1]
    nxt = np.roll(v, -1, axis=0)
    twice_area = float(np.sum(v[:, 0] * nxt[:, 1] - nxt[:, 0] * v[:, 1]))
    if twice_area < 0.0:
        v = v[::-1]
    return v, bool(abs(twice_area) > 0.0)


def _signed_distance(p: FloatArray, v: FloatArray, has_inside: bool) -> FloatArray:
    """Signed distance (m,) from points p (m, 2) to the polygon of distinct CCW vertices v."""
    if len(v) == 1:
        return np.asarray(np.hypot(p[:, 0] - v[0, 0], p[:, 1] - v[0, 1]), dtype=np.float64)
    edges = np.roll(v, -1, axis=0) - v
    length = np.hypot(edges[:, 0], edges[:, 1])
    unit = edges / length[:, None]
    normal = np.column_stack([unit[:, 1], -unit[:, 0]])  # outward for a CCW polygon
    # perpendicular (outward) and along-edge coordinates of every point in every edge's frame,
    # laid out (k, m) so that the reductions over the edges run along the first axis (faster)
    pt = np.ascontiguousarray(p.T)
    perp = normal @ pt - np.einsum("kx,kx->k", normal, v)[:, None]
    along = unit @ pt - np.einsum("kx,kx->k", unit, v)[:, None]
    beyond = along - np.minimum(np.maximum(along, 0.0), length[:, None])
    perp_sq = perp * perp
    beyond *= beyond
    perp_sq += beyond
    outside = np.sqrt(perp_sq.min(axis=0))
    if not has_inside:
        return np.asarray(outside, dtype=np.float64)
    deepest = perp.max(axis=0)  # for a convex polygon: minus the depth when negative
    return np.asarray(np.where(deepest < 0.0, deepest, outside), dtype=np.float64)


def point_polygon_distance(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Signed distance (m,) from points (m, 2) to a convex polygon (k, 2).

    Euclidean distance to the boundary outside, minus the depth (the distance to the boundary)
    inside. Vertices should be counter-clockwise; clockwise order is detected and reversed, and
    repeated vertices are dropped. A polygon of zero area (a segment or a point) has no inside:
    the distance to it is returned. A single point (2,) gives a (1,) array.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    v, has_inside = _polygon_edges(polygon)
    return _signed_distance(p, v, has_inside)


def _samples(name: str, value: np.ndarray, count: int) -> FloatArray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (count, 2):
        raise ValueError(f"{name} must be ({count}, 2), got {arr.shape}")
    return arr


def _norms(arr: FloatArray) -> FloatArray:
    return np.asarray(np.hypot(arr[:, 0], arr[:, 1]), dtype=np.float64)


def _check_clearance(
    tf: FloatArray,
    pf: FloatArray,
    polygons: Sequence[MovingPolygon],
    clearance_m: float,
    tolerance: float,
    reasons: list[str],
) -> float:
    """Least signed distance from the samples (times tf, positions pf; at least one) to the
    (at least one) polygons, each at the sample's time; inf when no polygon is finite.

    Appends to ``reasons`` each polygon that is not finite, then the least clearance when it is
    below ``clearance_m - tolerance``.
    """
    distances = np.full((len(polygons), len(tf)), np.inf)
    for j, poly in enumerate(polygons):
        if not (
            np.isfinite(poly.vertices_world_m).all() and np.isfinite(poly.velocity_world_mps).all()
        ):
            reasons.append(f"non-finite polygon {j}")
            continue
        v, has_inside = _polygon_edges(poly.vertices_world_m)
        # the polygon moves with velocity w: the distance at time t from x is that of x - w t
        relative = pf - tf[:, None] * poly.velocity_world_mps[None, :]
        distances[j] = _signed_distance(relative, v, has_inside)
    flat = int(np.argmin(distances))
    j_worst, i_worst = divmod(flat, len(tf))
    min_clearance = float(distances[j_worst, i_worst])
    if min_clearance < clearance_m - tolerance:
        reasons.append(
            f"clearance {min_clearance:.2f} m < {clearance_m:.2f} m "
            f"at t={tf[i_worst]:.2f} s (polygon {j_worst})"
        )
    return min_clearance


def _check_norm(
    name: str, unit: str, arr: FloatArray, limit: float, tf: FloatArray, reasons: list[str]
) -> float:
    """Largest norm of the samples (m, 2), m >= 1, at times tf; appends it to ``reasons`` as
    "<name> <norm> <unit> > <limit> <unit> at t=..." when it exceeds ``limit`` by more than
    LIMIT_RELATIVE_TOLERANCE (relative)."""
    norms = _norms(arr)
    i_max = int(np.argmax(norms))
    largest = float(norms[i_max])
    if largest > limit * (1.0 + LIMIT_RELATIVE_TOLERANCE):
        reasons.append(f"{name} {largest:.2f} {unit} > {limit:.2f} {unit} at t={tf[i_max]:.2f} s")
    return largest


def verify_samples(
    t_s: np.ndarray,
    position_world_m: np.ndarray,
    velocity_world_mps: np.ndarray,
    accel_world_mps2: np.ndarray,
    polygons: Sequence[MovingPolygon],
    clearance_m: float,
    max_speed_mps: float,
    max_accel_mps2: float,
    tolerance: float = 1e-6,
) -> Verification:
    """Check samples of a path: clearance, speed and acceleration limits, finiteness.

    ``t_s`` (n,): sample times on the same clock as the polygons' t = 0 (the path's start);
    ``position_world_m``, ``velocity_world_mps``, ``accel_world_mps2``: (n, 2) samples already
    evaluated by the caller. ok when there is at least one sample, every sample and polygon is
    finite, every clearance >= ``clearance_m - tolerance``, every speed <= ``max_speed_mps *
    (1 + 1e-6)`` and every acceleration norm <= ``max_accel_mps2 * (1 + 1e-6)``. An infinite
    limit disables its check. Raises ValueError on mismatched shapes or a NaN limit.
    """
    t = np.asarray(t_s, dtype=np.float64).reshape(-1)
    n = len(t)
    pos = _samples("position_world_m", position_world_m, n)
    vel = _samples("velocity_world_mps", velocity_world_mps, n)
    acc = _samples("accel_world_mps2", accel_world_mps2, n)
    limits = (clearance_m, max_speed_mps, max_accel_mps2, tolerance)
    if any(math.isnan(float(x)) for x in limits):
        raise ValueError("clearance, limits and tolerance must not be NaN")
    if n == 0:
        return Verification(False, math.nan, math.nan, math.nan, "no samples")

    reasons: list[str] = []
    finite = np.isfinite(t) & np.isfinite(pos).all(axis=1)
    finite &= np.isfinite(vel).all(axis=1) & np.isfinite(acc).all(axis=1)
    if not finite.all():
        bad = int(np.argmin(finite))
        reasons.append(
            f"{n - int(finite.sum())} non-finite samples of {n}, first index {bad} "
            f"at t={t[bad]:.2f} s"
        )
    tf, pf = t[finite], pos[finite]

    min_clearance = math.inf
    if len(tf) == 0:
        min_clearance = math.nan
    elif polygons:
        min_clearance = _check_clearance(tf, pf, polygons, clearance_m, tolerance, reasons)

    max_speed = max_accel = math.nan
    if len(tf):
        max_speed = _check_norm("speed", "m/s", vel[finite], max_speed_mps, tf, reasons)
        max_accel = _check_norm("acceleration", "m/s^2", acc[finite], max_accel_mps2, tf, reasons)

    return Verification(not reasons, min_clearance, max_speed, max_accel, "; ".join(reasons))
