"""Keep-out zones: an obstacle -> its inflated ellipse (report eq. 14, Fig. 4) -> the planner's
octagon. One conversion serves the safety filter (the barrier of eq. 13-15 on the ellipses), the
planner (IV-A, the octagons), the run's scoring (the barrier on the true obstacles) and the logs.

Each ellipse is inflated by the own hull's radius about the control point plus the filter's
margin (``KeepOut.inflation_m``, :func:`hull_radius_about`), so that the whole hull, not only
x_eps, stays out of the obstacle's ellipse when x_eps does. The planner keeps its clearance from
the octagon circumscribing each ellipse, so a path it plans never wakes the safety filter: the
planner does the avoiding, the filter is the last line.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from seahelm.geometry import rot2
from seahelm.messages import Obstacle
from seahelm.planning.verification import MovingPolygon

__all__ = [
    "KeepOut",
    "SafetyEllipse",
    "circumscribed_octagon",
    "ellipse_for_obstacle",
    "ellipses_for",
    "hull_radius_about",
    "polygons_for",
]

FloatArray = NDArray[np.float64]
_OCTAGON = np.array(
    [[math.cos(a), math.sin(a)] for a in np.arange(8) * math.pi / 4 + math.pi / 8]
) / math.cos(math.pi / 8)


@dataclass(frozen=True, slots=True)
class KeepOut:
    """How an obstacle becomes its keep-out ellipse: the fixed axis ratio r in (0, 1] and the
    inflation d [m] (the own hull's radius about the control point plus the filter's margin)."""

    axis_ratio: float
    inflation_m: float


@dataclass(frozen=True, eq=False)
class SafetyEllipse:
    """The ellipse {x : (x - x_i)^T H (x - x_i) <= 1} of one obstacle (eq. 14).

    ``center_world_m`` is the centre now; it moves at the constant ``velocity_world_mps``
    (zero: a static obstacle). The semi-axes and yaw of the major axis are kept for plotting;
    the filter uses only the centre, ``H`` and the velocity, cached as plain floats for the hot
    path.
    """

    center_world_m: FloatArray
    H: FloatArray
    semi_major_m: float = math.nan
    semi_minor_m: float = math.nan
    yaw_rad: float = math.nan
    velocity_world_mps: FloatArray = field(default_factory=lambda: np.zeros(2))
    _k: tuple[float, float, float, float, float, float, float] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        c = np.array(self.center_world_m, dtype=np.float64).reshape(2)
        H = np.array(self.H, dtype=np.float64).reshape(2, 2)
        v = np.array(self.velocity_world_mps, dtype=np.float64).reshape(2)
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(H)) and np.all(np.isfinite(v))):
            raise ValueError("SafetyEllipse: centre, H and velocity must be finite")
        H = 0.5 * (H + H.T)
        if H[0, 0] <= 0.0 or H[0, 0] * H[1, 1] - H[0, 1] ** 2 <= 0.0:
            raise ValueError("SafetyEllipse: H must be positive definite")
        _store(self, c, H, v)


def _store(ellipse: SafetyEllipse, c: FloatArray, H: FloatArray, v: FloatArray) -> None:
    """Set the checked centre, H and velocity on ``ellipse``, read-only, and their floats."""
    for arr in (c, H, v):
        arr.setflags(write=False)
    object.__setattr__(ellipse, "center_world_m", c)
    object.__setattr__(ellipse, "H", H)
    object.__setattr__(ellipse, "velocity_world_mps", v)
    k = (float(c[0]), float(c[1]), float(H[0, 0]), float(H[0, 1]), float(H[1, 1]),
         float(v[0]), float(v[1]))  # fmt: skip
    object.__setattr__(ellipse, "_k", k)


def ellipse_for_obstacle(
    obstacle: Obstacle, axis_ratio: float, inflation_m: float
) -> SafetyEllipse:
    """The ellipse of fixed axis ratio r through the obstacle's corners, inflated (eq. 14, Fig. 4).

    With half-sizes a0 >= b0: A0 = sqrt(a0^2 + (b0/r)^2), B0 = r A0. Inflated by
    d = ``inflation_m`` (e.g. :func:`hull_radius_about` plus a margin): B = B0 + d and
    A = sqrt((A0 + d)^2 + d (A0 - B0)^2 / B0) >= A0 + d, the smallest major axis for which the
    ellipse contains every point within d of the un-inflated one. H = R diag(1/A^2, 1/B^2) R^T.
    The centre is the obstacle's position and the ellipse moves with the obstacle's velocity.
    """
    o = obstacle
    H, A, B, yaw = _shape(o.length_m, o.width_m, o.yaw_rad, math.copysign(1.0, o.yaw_rad),
                          axis_ratio, inflation_m)  # fmt: skip
    x, y, vx, vy = (float(v) for v in (o.x_world_m, o.y_world_m, o.vx_world_mps, o.vy_world_mps))
    if not all(math.isfinite(v) for v in (x, y, vx, vy)):
        raise ValueError("SafetyEllipse: centre, H and velocity must be finite")
    ellipse = object.__new__(SafetyEllipse)  # its parts checked here and by _shape
    for name, value in (("semi_major_m", A), ("semi_minor_m", B), ("yaw_rad", yaw)):
        object.__setattr__(ellipse, name, value)
    _store(ellipse, np.array([x, y]), H, np.array([vx, vy]))
    return ellipse


@functools.lru_cache(maxsize=1024)
def _shape(
    length_m: float, width_m: float, yaw_rad: float, yaw_sign: float, axis_ratio: float,
    inflation_m: float,
) -> tuple[FloatArray, float, float, float]:  # fmt: skip
    """H (symmetric, read-only), A, B and the major axis's yaw of an obstacle's ellipse: they
    depend on its size and heading only, the same for every step of a boat that keeps them
    (a third of a run's keep-out work was recomputing them). ``yaw_sign`` keeps -0.0 apart."""
    if not 0.0 < axis_ratio <= 1.0:
        raise ValueError("axis_ratio must lie in (0, 1]")
    if inflation_m < 0.0 or length_m < 0.0 or width_m < 0.0:
        raise ValueError("sizes and inflation must be non-negative")
    a0, b0, yaw = 0.5 * length_m, 0.5 * width_m, yaw_rad
    if b0 > a0:  # major axis along the longer side
        a0, b0, yaw = b0, a0, yaw + 0.5 * math.pi
    A0 = math.sqrt(a0**2 + (b0 / axis_ratio) ** 2)
    B0, d = axis_ratio * A0, inflation_m
    B = B0 + d
    # (A0 + d, B0 + d) would NOT contain the offset curve (it pokes out near 45 deg); the
    # smallest major axis that does, given B = B0 + d (support functions, tangent at the minor
    # vertex), is A^2 = (A0 + d)^2 + d (A0 - B0)^2 / B0.
    A = math.sqrt((A0 + d) ** 2 + (d * (A0 - B0) ** 2 / B0 if B0 > 0.0 else 0.0))
    if B <= 0.0:
        raise ValueError("degenerate obstacle: zero size and zero inflation")
    R = rot2(yaw)
    H = R @ np.diag([1.0 / A**2, 1.0 / B**2]) @ R.T
    if not np.all(np.isfinite(H)):
        raise ValueError("SafetyEllipse: centre, H and velocity must be finite")
    H = 0.5 * (H + H.T)
    if H[0, 0] <= 0.0 or H[0, 0] * H[1, 1] - H[0, 1] ** 2 <= 0.0:
        raise ValueError("SafetyEllipse: H must be positive definite")
    H.setflags(write=False)
    return H, A, B, math.atan2(math.sin(yaw), math.cos(yaw))


def hull_radius_about(eps_body_m: FloatArray, length_m: float, width_m: float) -> float:
    """Largest distance from the control point eps (body frame, from the hull centre) to a corner.

    If x_eps lies outside an ellipse inflated by this radius, the whole hull rectangle lies
    outside the original ellipse.
    """
    return math.hypot(
        0.5 * length_m + abs(float(eps_body_m[0])), 0.5 * width_m + abs(float(eps_body_m[1]))
    )


def ellipses_for(obstacles: Iterable[Obstacle], keep_out: KeepOut) -> tuple[SafetyEllipse, ...]:
    """The keep-out ellipse of each obstacle, in order."""
    return tuple(
        ellipse_for_obstacle(o, keep_out.axis_ratio, keep_out.inflation_m) for o in obstacles
    )


def circumscribed_octagon(ellipse: SafetyEllipse) -> MovingPolygon:
    """The octagon (counter-clockwise) that circumscribes ``ellipse``, moving with it."""
    c, s = math.cos(ellipse.yaw_rad), math.sin(ellipse.yaw_rad)
    scale = _OCTAGON * np.array([ellipse.semi_major_m, ellipse.semi_minor_m])
    vertices = scale @ np.array([[c, s], [-s, c]]) + ellipse.center_world_m
    return MovingPolygon(vertices, np.asarray(ellipse.velocity_world_mps, dtype=float))


def polygons_for(obstacles: Iterable[Obstacle], keep_out: KeepOut) -> tuple[MovingPolygon, ...]:
    """The planner's view of the obstacles: the octagon circumscribing each keep-out ellipse."""
    return tuple(circumscribed_octagon(e) for e in ellipses_for(obstacles, keep_out))
