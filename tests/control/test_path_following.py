from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from seahelm.control.path_following import (
    PathFollowingParams,
    control_point,
    control_point_velocity,
    follow_path,
)
from seahelm.parameters import path_following_params
from seahelm.planning.path import PathEvaluator
from seahelm.planning.waypoint_path import waypoint_path
from seahelm.scenario import PathFollowing

DEFAULTS = path_following_params(PathFollowing())  # the scenario schema's defaults


def _simulate(
    x: float,
    y: float,
    yaw: float,
    path: PathEvaluator,
    params: PathFollowingParams,
    seconds: float,
    dt: float = 0.01,
) -> list[float]:
    """Ideal unicycle (eq. 7) under the control law (eq. 12): the error norm over time."""
    gamma, errors = 0.0, []
    for _ in range(int(seconds / dt)):
        cmd = follow_path(x, y, yaw, gamma, path, params)
        errors.append(cmd.error_norm_m)
        x += cmd.surge_mps * math.cos(yaw) * dt
        y += cmd.surge_mps * math.sin(yaw) * dt
        yaw += cmd.yaw_rate_rps * dt
        gamma += cmd.gamma_rate * dt
    return errors


@pytest.mark.parametrize("eps2", [0.0, 0.5])
def test_error_decays_exponentially_with_rate_kp(eps2: float) -> None:
    params = PathFollowingParams(eps1_m=1.0, eps2_m=eps2, kp=0.3, k_e=0.5)
    path = PathEvaluator.from_message(waypoint_path((0, 0), [(200, 0), (200, 100)], 1.0, 0, 0.0))
    errors = _simulate(-5.0, 8.0, 2.0, path, params, 150.0)
    e0 = errors[0]
    # d/dt ||e||^2/2 = -Kp ||e||^2 on the ideal kinematics: ||e(t)|| = ||e0|| exp(-Kp t)
    # (up to the 0.5% error of Euler integration at dt = 0.01 s)
    t = 10.0
    assert errors[int(t / 0.01)] == pytest.approx(e0 * math.exp(-0.3 * t), rel=0.02)
    assert max(errors[int(60 / 0.01) :]) < 1e-3


def test_gamma_slows_when_behind_and_target_stops_at_end() -> None:
    params = DEFAULTS
    path = PathEvaluator.from_message(waypoint_path((0, 0), [(50, 0)], 1.0, 0, 0.0))
    ahead = follow_path(-20.0, 0.0, 0.0, 5.0, path, params)
    assert ahead.gamma_rate < 1.0  # the vessel is behind its target: gamma waits
    end = follow_path(49.0, 0.0, 0.0, path.gamma_end + 1.0, path, params)
    assert end.gamma_rate == 0.0
    assert np.allclose(path.tangent(path.gamma_end + 1.0), 0.0)


def test_control_point() -> None:
    p = replace(DEFAULTS, eps1_m=2.0, eps2_m=1.0)
    assert control_point(1.0, 1.0, math.pi / 2, p) == pytest.approx((0.0, 3.0))


def test_control_point_velocity_is_the_rate_of_the_control_point() -> None:
    """x_eps' (eq. 8, with sway) against a central difference of x_eps along a body motion."""
    p = replace(DEFAULTS, eps1_m=2.0, eps2_m=-0.5)
    surge, sway, r, yaw = 1.2, -0.3, 0.4, 0.7
    h = 1e-6

    def at(dt: float) -> np.ndarray:
        c, s = math.cos(yaw + r * dt / 2), math.sin(yaw + r * dt / 2)
        # the body frame turns at r: integrate the body velocity exactly to first order
        x = (c * surge - s * sway) * dt
        y = (s * surge + c * sway) * dt
        return np.array(control_point(x, y, yaw + r * dt, p))

    numeric = (at(h) - at(-h)) / (2 * h)
    assert np.allclose(control_point_velocity(surge, sway, r, yaw, p), numeric, atol=1e-6)
