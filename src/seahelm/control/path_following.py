"""Path-following controller of the report (IV-B, eq. 8-12).

Unicycle kinematics (eq. 7) with a control point x_eps = x_B + R_B(psi) eps ahead of the centre:
x_eps' = R_B(psi) Delta v, Delta = [[1, -eps2], [0, eps1]] (eq. 8). With the path error
e = R_B^T (x_eps - x_d(gamma)) (eq. 9), the path parameter law
gamma' = 1 - k_e tanh(eta_e) (eq. 10), eta_e = -e^T R_B^T dx_d/dgamma (eq. 11), and the
control law v = Delta^-1 (-Kp e + R_B^T dx_d/dgamma gamma') (eq. 12), e = 0 is globally
asymptotically stable (d/dt ||e||^2 / 2 = -Kp ||e||^2). With 0 <= k_e < 1, gamma never runs
backwards; past the end of the path the target stands still at its last point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from seahelm.planning.path import PathEvaluator

__all__ = [
    "FollowerCommand",
    "PathFollowingParams",
    "control_point",
    "control_point_velocity",
    "follow_path",
]


@dataclass(frozen=True, slots=True)
class PathFollowingParams:
    """The control point eps = (eps1, eps2) [m, body frame] of eq. 8 and the gains Kp (eq. 12)
    and k_e (eq. 10); built from the scenario's ``control.path_following``."""

    eps1_m: float
    eps2_m: float
    kp: float
    k_e: float


@dataclass(frozen=True, slots=True)
class FollowerCommand:
    """Nominal command v = [surge, yaw rate] (eq. 12), gamma' (eq. 10) and the error (eq. 9)."""

    surge_mps: float
    yaw_rate_rps: float
    gamma_rate: float
    error_body_m: tuple[float, float]

    @property
    def error_norm_m(self) -> float:
        return math.hypot(*self.error_body_m)


def control_point(
    x_world_m: float, y_world_m: float, yaw_rad: float, params: PathFollowingParams
) -> tuple[float, float]:
    """x_eps = x_B + R_B(psi) eps (report eq. 8)."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return (
        x_world_m + c * params.eps1_m - s * params.eps2_m,
        y_world_m + s * params.eps1_m + c * params.eps2_m,
    )


def control_point_velocity(
    surge_mps: float,
    sway_mps: float,
    yaw_rate_rps: float,
    yaw_rad: float,
    params: PathFollowingParams,
) -> tuple[float, float]:
    """x_eps' = R_B(psi) (v_B + omega x eps) in the world frame: eq. 8's R_B Delta v with the
    body sway v_y added (zero for the unicycle of eq. 7)."""
    e1, e2 = params.eps1_m, params.eps2_m
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    u, w = surge_mps - e2 * yaw_rate_rps, sway_mps + e1 * yaw_rate_rps
    return c * u - s * w, s * u + c * w


def follow_path(
    x_world_m: float,
    y_world_m: float,
    yaw_rad: float,
    gamma: float,
    path: PathEvaluator,
    params: PathFollowingParams,
) -> FollowerCommand:
    """Eq. 9-12 at one instant; integrate ``gamma_rate`` outside."""
    xe, ye = control_point(x_world_m, y_world_m, yaw_rad, params)
    xd, yd = path.position(gamma)
    tx, ty = path.tangent(gamma)
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    # R_B^T applied to world vectors
    ex, ey = c * (xe - xd) + s * (ye - yd), -s * (xe - xd) + c * (ye - yd)
    tbx, tby = c * tx + s * ty, -s * tx + c * ty
    eta = -(ex * tbx + ey * tby)
    gamma_rate = 1.0 - params.k_e * math.tanh(eta) if gamma < path.gamma_end else 0.0
    wx = -params.kp * ex + tbx * gamma_rate
    wy = -params.kp * ey + tby * gamma_rate
    # Delta^-1 = [[1, eps2 / eps1], [0, 1 / eps1]]
    omega = wy / params.eps1_m
    v = wx + params.eps2_m * omega
    return FollowerCommand(v, omega, gamma_rate, (ex, ey))
