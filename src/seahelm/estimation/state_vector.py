"""The filter's state vector, its layout and its reading as an :class:`Odometry` (report II).

The entries of :attr:`FusionState.x` are in the order of :data:`STATE_NAMES`; the indices
``X`` to ``R`` name them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from seahelm.messages import Odometry

__all__ = [
    "AU",
    "AV",
    "EYE",
    "STATE_NAMES",
    "TWO_PI",
    "YAW",
    "FusionState",
    "N",
    "R",
    "U",
    "V",
    "X",
    "Y",
    "replace_state",
    "to_odometry",
]

FloatArray = NDArray[np.float64]

STATE_NAMES = (
    "x_world_m",
    "y_world_m",
    "surge_mps",
    "sway_mps",
    "surge_rate_mps2",
    "sway_rate_mps2",
    "yaw_rad",
    "yaw_rate_rps",
)
"""Names (with frame and unit) of the entries of :attr:`FusionState.x`, in order."""

X, Y, U, V, AU, AV, YAW, R = range(8)
N = 8
TWO_PI = 2.0 * math.pi
EYE = np.eye(N)
EYE.flags.writeable = False


@dataclass(frozen=True, slots=True)
class FusionState:
    """The filter's state; every function returns a new one and leaves its input untouched.

    ``x`` (8,) and ``P`` (8, 8) are the estimate and its covariance in the order of
    :data:`STATE_NAMES`; ``stamp_s`` the time they refer to (``-inf`` before the first
    :func:`predict`). ``initialised`` is true once both position and heading have been
    measured (then :func:`to_odometry` is meaningful); ``position_initialised`` and
    ``heading_initialised`` tell them apart. ``rejected`` counts every ignored input
    (non-finite or gated measurement, non-finite time), ``resets`` the re-initialisations (after
    ``max_consecutive_rejections``, or a restart after ``max_gap_s``); the ``*_streak`` fields
    count the current run of gated rejections per sensor.
    """

    x: FloatArray
    P: FloatArray
    stamp_s: float
    initialised: bool
    rejected: int
    position_initialised: bool = False
    heading_initialised: bool = False
    position_streak: int = 0
    heading_streak: int = 0
    velocity_streak: int = 0
    resets: int = 0


def replace_state(s: FusionState, **changes: object) -> FusionState:
    """A copy of ``s`` with some fields changed (faster than ``dataclasses.replace``)."""
    kw: dict[str, object] = {
        "x": s.x,
        "P": s.P,
        "stamp_s": s.stamp_s,
        "initialised": s.initialised,
        "rejected": s.rejected,
        "position_initialised": s.position_initialised,
        "heading_initialised": s.heading_initialised,
        "position_streak": s.position_streak,
        "heading_streak": s.heading_streak,
        "velocity_streak": s.velocity_streak,
        "resets": s.resets,
    }
    kw.update(changes)
    return FusionState(**kw)  # type: ignore[arg-type]


def to_odometry(state: FusionState) -> Odometry:
    """The estimate as an :class:`Odometry` (body velocity over ground, world acceleration).

    The world acceleration is R(yaw) [a_u - r v, a_v + r u] (body-frame rates plus the turn of
    the body frame); ``position_std_m`` is sqrt of the mean of the east and north variances.
    Before ``state.initialised`` the numbers are placeholders: check the flag before publishing.
    """
    x, y, u, v, au, av, yaw, r = state.x.tolist()
    yaw = (yaw + math.pi) % TWO_PI - math.pi
    c, s = math.cos(yaw), math.sin(yaw)
    ab_x, ab_y = au - r * v, av + r * u
    variance = 0.5 * (float(state.P[X, X]) + float(state.P[Y, Y]))
    return Odometry(
        stamp_s=state.stamp_s,
        x_world_m=x,
        y_world_m=y,
        yaw_rad=yaw,
        surge_mps=u,
        sway_mps=v,
        yaw_rate_rps=r,
        ax_world_mps2=c * ab_x - s * ab_y,
        ay_world_mps2=s * ab_x + c * ab_y,
        position_std_m=math.sqrt(max(0.0, variance)),
    )
