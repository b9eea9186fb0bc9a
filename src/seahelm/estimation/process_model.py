"""The filter's process model, discretised exactly (report II).

Process model (constant turn rate and acceleration in body axes)::

    p_world' = R(yaw) [u, v],   u' = a_u,   v' = a_v,   a' = -a / tau_a + w_jerk,
    yaw' = r,                   r' = -r / tau_r + w_yaw_accel

with white jerk of spectral density ``jerk_std_mps3**2`` per body axis and white yaw
acceleration of density ``yaw_accel_std_rps2**2``; ``accel_time_constant_s`` and
``yaw_rate_time_constant_s`` = ``math.inf`` give the pure constant-acceleration /
constant-turn-rate model, finite ones (a Singer model) keep dead reckoning bounded when every
sensor is silent. A steady turn is a constant state here, unlike a world-frame
constant-acceleration model. The linear part (u, v, a, yaw, r) is discretised exactly (closed
form, with a power series for small dt / tau; the same as Van Loan's method) and cached per dt;
the position integrates R(yaw) [u, v] at mid-step yaw with the exact mean velocity, the process
noise of the position is that of the linear model turned into the world frame. Steps longer
than 0.25 s are split.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from fractions import Fraction
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from seahelm.estimation.state_vector import AU, AV, EYE, TWO_PI, YAW, N, R, U, V, X, Y

__all__ = ["MAX_STEP_S", "PredictionStep", "discretise", "propagate"]

FloatArray = NDArray[np.float64]

_SERIES_BELOW = 0.5  # use the power series for x = dt / tau below this
_SERIES_TERMS = 20


def _scaled_function(
    poly: tuple[Fraction, ...], d1: Fraction, d2: Fraction, d3: Fraction, m: int, n: int
) -> Callable[[float], float]:
    """f(x) = (sum_k poly[k] x^k + d1 e^-x + d2 x e^-x + d3 e^-2x) / (m x^n), finite at x = 0.

    Closed form for x >= ``_SERIES_BELOW``; below, its Taylor series (exact rational
    coefficients, the x^0..x^(n-1) terms of the numerator vanish), free of cancellation.
    """
    coeffs: list[float] = []
    for j in range(n + _SERIES_TERMS):
        a = poly[j] if j < len(poly) else Fraction(0)
        a += d1 * Fraction((-1) ** j, math.factorial(j))
        if j >= 1:
            a += d2 * Fraction((-1) ** (j - 1), math.factorial(j - 1))
        a += d3 * Fraction((-2) ** j, math.factorial(j))
        if j < n:
            assert a == 0, "numerator must vanish to order n at x = 0"
        else:
            coeffs.append(float(a / m))
    coeffs.reverse()  # Horner order
    fpoly = [float(c) for c in poly]
    fd1, fd2, fd3 = float(d1), float(d2), float(d3)

    def f(x: float) -> float:
        if x < _SERIES_BELOW:
            acc = 0.0
            for c in coeffs:
                acc = acc * x + c
            return acc
        e1 = math.exp(-x)
        num = sum(c * x**k for k, c in enumerate(fpoly)) + fd1 * e1 + fd2 * x * e1
        return (num + fd3 * e1 * e1) / (m * x**n)

    return f


_F = Fraction
# transition (times T^2, T): (x - 1 + e^-x) / x^2 and (1 - e^-x) / x
_f13 = _scaled_function((_F(-1), _F(1)), _F(1), _F(0), _F(0), 1, 2)
_f23 = _scaled_function((_F(1),), _F(-1), _F(0), _F(0), 1, 1)
# process noise of the Singer model, divided by q T^5, q T^4, q T^3, q T^3, q T^2, q T
_q11 = _scaled_function((_F(1), _F(2), _F(-2), _F(2, 3)), _F(0), _F(-4), _F(-1), 2, 5)
_q12 = _scaled_function((_F(1), _F(-2), _F(1)), _F(-2), _F(2), _F(1), 2, 4)
_q13 = _scaled_function((_F(1),), _F(0), _F(-2), _F(-1), 2, 3)
_q22 = _scaled_function((_F(-3), _F(2)), _F(4), _F(0), _F(-1), 2, 3)
_q23 = _scaled_function((_F(1),), _F(-2), _F(0), _F(1), 2, 2)
_q33 = _scaled_function((_F(1),), _F(0), _F(0), _F(-1), 2, 1)


class PredictionStep(NamedTuple):
    """The constant part of one prediction step of length ``dt`` (read-only arrays).

    ``F``: transition of the linear states with identity position rows (the position rows of
    the Jacobian are filled in per step); ``Q``: process noise with the position axes along
    the body axes at mid-step; ``mean_time``: T f13 so that u + mean_time a_u is the exact
    mean surge over the step; ``half_yaw``: F(dt/2)[yaw, r], the yaw advance to mid-step.
    """

    dt: float
    F: FloatArray
    Q: FloatArray
    mean_time: float
    half_yaw: float


MAX_STEP_S = 0.25


def discretise(
    dt: float,
    *,
    accel_time_constant_s: float,
    yaw_rate_time_constant_s: float,
    jerk_std_mps3: float,
    yaw_accel_std_rps2: float,
    gnss_bias_walk_m_per_sqrt_s: float,
) -> PredictionStep:
    """Exact discretisation of the linear states: Singer model per body axis (with the
    position it would integrate to if the body frame did not turn), integrated
    Ornstein-Uhlenbeck yaw rate."""
    xa = dt / accel_time_constant_s
    xr = dt / yaw_rate_time_constant_s
    F = np.eye(N)
    Q = np.zeros((N, N))
    qa = jerk_std_mps3**2
    f23, f33 = dt * _f23(xa), math.exp(-xa)
    q = (
        qa * dt**5 * _q11(xa),
        qa * dt**4 * _q12(xa),
        qa * dt**3 * _q13(xa),
        qa * dt**3 * _q22(xa),
        qa * dt**2 * _q23(xa),
        qa * dt * _q33(xa),
    )
    walk = gnss_bias_walk_m_per_sqrt_s**2 * dt
    for ip, iv, ia in ((X, U, AU), (Y, V, AV)):
        F[iv, ia] = f23
        F[ia, ia] = f33
        Q[ip, ip] = q[0] + walk
        Q[ip, iv] = Q[iv, ip] = q[1]
        Q[ip, ia] = Q[ia, ip] = q[2]
        Q[iv, iv] = q[3]
        Q[iv, ia] = Q[ia, iv] = q[4]
        Q[ia, ia] = q[5]
    qr = yaw_accel_std_rps2**2
    F[YAW, R] = dt * _f23(xr)
    F[R, R] = math.exp(-xr)
    Q[YAW, YAW] = qr * dt**3 * _q22(xr)
    Q[YAW, R] = Q[R, YAW] = qr * dt**2 * _q23(xr)
    Q[R, R] = qr * dt * _q33(xr)
    F.flags.writeable = False
    Q.flags.writeable = False
    return PredictionStep(dt, F, Q, dt * _f13(xa), 0.5 * dt * _f23(0.5 * xr))


def propagate(x: FloatArray, P: FloatArray, step: PredictionStep) -> tuple[FloatArray, FloatArray]:
    """One EKF prediction step: exact for the linear states, mid-step yaw for the position."""
    dt, F, mean_time = step.dt, step.F, step.mean_time
    _, _, u, v, au, av, yaw, r = x.tolist()
    um, vm = u + mean_time * au, v + mean_time * av
    c, s = math.cos(yaw + step.half_yaw * r), math.sin(yaw + step.half_yaw * r)
    x_new = F @ x
    x_new[X] += dt * (c * um - s * vm)
    x_new[Y] += dt * (s * um + c * vm)
    x_new[YAW] = (x_new[YAW] + math.pi) % TWO_PI - math.pi
    J = F.copy()
    cd, sd = c * dt, s * dt
    J[X, U], J[X, V], J[Y, U], J[Y, V] = cd, -sd, sd, cd
    J[X, AU], J[X, AV] = cd * mean_time, -sd * mean_time
    J[Y, AU], J[Y, AV] = sd * mean_time, cd * mean_time
    dx_dyaw, dy_dyaw = -sd * um - cd * vm, cd * um - sd * vm
    J[X, YAW], J[Y, YAW] = dx_dyaw, dy_dyaw
    J[X, R], J[Y, R] = dx_dyaw * step.half_yaw, dy_dyaw * step.half_yaw
    T = np.array(EYE)  # the noise's position axes (body axes at mid-step) into the world
    T[X, X], T[X, Y], T[Y, X], T[Y, Y] = c, -s, s, c
    P_new = J @ P @ J.T + T @ step.Q @ T.T
    return x_new, P_new
