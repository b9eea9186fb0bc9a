"""Sensor fusion of the own vessel (report II, "SM"): an extended Kalman filter in pure numpy.

The filter estimates pose, velocity and acceleration of the own vessel from

* GNSS position, already converted to local ENU metres by the caller (white noise of
  ``position_std_m`` plus a slow random-walk bias, modelled as position process noise),
* heading (yaw) with white noise,
* body-frame velocity over ground (surge, sway) and yaw rate with white noise,

arriving at any rates, with dropouts and NaNs. The API is functional: a :class:`FusionState`
goes in and a new one comes out, nothing is mutated, so replay and Monte Carlo are free::

    state = initial_state(params)
    state = predict(state, t_s, params)          # then any of, in any order:
    state = update_position(state, x_world_m, y_world_m, params)
    state = update_heading(state, yaw_rad, params)
    state = update_body_velocity(state, surge_mps, sway_mps, yaw_rate_rps, params)
    odom = to_odometry(state)                    # meaningful once ``state.initialised``

State (:data:`STATE_NAMES`): position in the local ENU world frame, velocity over ground and its
rate of change in body axes (x forward, y to port), yaw counter-clockwise from east::

    x = [x_world_m, y_world_m, surge_mps, sway_mps, surge_rate_mps2, sway_rate_mps2,
         yaw_rad, yaw_rate_rps]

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

Why body-frame velocity: with world-frame velocity states, the measurement R(yaw)^T v_world,
linearised, makes yaw look observable from the velocity sensor alone, and during a GNSS dropout
in a turn the EKF then corrupts yaw (5-8 deg after 30 s where integrating the yaw rate gives
1.5 deg). Here every measurement is linear (position, wrapped yaw, and [u, v, r]) and the
nonlinearity sits in the kinematics, where it belongs.

Every update uses the Joseph form and re-symmetrises P. Non-finite measurements are ignored and
counted; innovations whose normalised square exceeds the chi-square quantile of
``gate_probability`` are rejected and counted; after ``max_consecutive_rejections`` gated
rejections in a row from one sensor the filter trusts that sensor again and re-initialises the
states it measures (the estimate had diverged, e.g. after a long dropout). No function raises
on numeric input during a run; a measurement that would make the state non-finite is rejected.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields
from fractions import Fraction
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from seahelm.errors import SeahelmError
from seahelm.messages import Odometry

__all__ = [
    "STATE_NAMES",
    "FusionParams",
    "FusionState",
    "chi2_quantile",
    "initial_state",
    "predict",
    "to_odometry",
    "update_body_velocity",
    "update_heading",
    "update_position",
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

_X, _Y, _U, _V, _AU, _AV, _YAW, _R = range(8)
_N = 8
_TWO_PI = 2.0 * math.pi
_EYE = np.eye(_N)
_EYE.flags.writeable = False


@dataclass(frozen=True, slots=True)
class FusionParams:
    """Noise model and tuning of the filter (SI units; scenario: ``fusion``).

    Measurement noise (standard deviations of white noise, per axis):
    ``position_std_m`` GNSS east/north, ``heading_std_rad`` yaw, ``velocity_std_mps`` surge and
    sway over ground, ``yaw_rate_std_rps`` yaw rate.

    Process noise: ``jerk_std_mps3`` and ``yaw_accel_std_rps2`` are the square roots of the
    spectral densities of the white jerk (per body axis, m^2/s^5) and white yaw acceleration
    (rad^2/s^3); ``accel_time_constant_s`` / ``yaw_rate_time_constant_s`` the correlation times
    of acceleration and yaw rate (``math.inf``: constant acceleration / constant turn rate);
    ``gnss_bias_walk_m_per_sqrt_s`` the GNSS bias random walk, added as position process noise
    so that the filter follows the slowly drifting GNSS frame instead of over-averaging it.
    The scenario's default process noise (0.5 and 0.5) keeps full-force manoeuvres of the
    simulated boat (+-100 N, +-100 N m steps) inside the gate; 0.3 already makes the gate reject
    good velocity and heading measurements in such manoeuvres and the estimate degrades.

    Initial uncertainty of the states that no first measurement sets (position and yaw start
    at their first measurement with the measurement's standard deviation):
    ``initial_velocity_std_mps``, ``initial_accel_std_mps2``, ``initial_yaw_rate_std_rps``.

    Robustness: ``gate_probability`` is the chi-square probability of the innovation gate
    (1.0 disables it); ``max_consecutive_rejections`` gated rejections in a row from one sensor
    re-initialise the states it measures (0 never does); a prediction over more than
    ``max_gap_s`` restarts the filter uninitialised (the clock jumped or the node was stalled).
    """

    position_std_m: float
    heading_std_rad: float
    velocity_std_mps: float
    yaw_rate_std_rps: float
    jerk_std_mps3: float
    yaw_accel_std_rps2: float
    accel_time_constant_s: float
    yaw_rate_time_constant_s: float
    gnss_bias_walk_m_per_sqrt_s: float
    initial_velocity_std_mps: float
    initial_accel_std_mps2: float
    initial_yaw_rate_std_rps: float
    gate_probability: float
    max_consecutive_rejections: int
    max_gap_s: float

    def __post_init__(self) -> None:
        """Check every field once, when the parameters are made (not during a run)."""
        positive = (
            "position_std_m",
            "heading_std_rad",
            "velocity_std_mps",
            "yaw_rate_std_rps",
            "accel_time_constant_s",
            "yaw_rate_time_constant_s",
            "initial_velocity_std_mps",
            "initial_accel_std_mps2",
            "initial_yaw_rate_std_rps",
            "max_gap_s",
        )
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "max_consecutive_rejections":
                ok = isinstance(value, int) and value >= 0
                expected = "an integer >= 0"
            elif f.name == "gate_probability":
                ok = isinstance(value, int | float) and 0.0 < value <= 1.0
                expected = "a probability in (0, 1]"
            elif f.name in positive:
                ok = isinstance(value, int | float) and value > 0.0 and not math.isnan(value)
                ok = ok and (math.isfinite(value) or f.name.endswith("time_constant_s"))
                expected = "a positive number"
            else:
                ok = isinstance(value, int | float) and math.isfinite(value) and value >= 0.0
                expected = "a finite number >= 0"
            if not ok:
                raise SeahelmError(f"FusionParams.{f.name}: expected {expected}, got {value!r}")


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


def _replace(s: FusionState, **changes: object) -> FusionState:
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


def initial_state(params: FusionParams) -> FusionState:
    """The uninitialised filter: the first position and heading measurements set those states.

    Velocity, acceleration and yaw rate start at zero with the initial standard deviations of
    ``params``. Position and yaw carry a large placeholder
    variance until their first measurement replaces it. Until the first heading the position is
    propagated along the placeholder yaw 0; Njord's ``/nav/pose`` carries position and heading
    together, so fuse both from the first message and this never matters.
    """
    p = params
    var = np.array(
        [
            1e6,
            1e6,
            p.initial_velocity_std_mps**2,
            p.initial_velocity_std_mps**2,
            p.initial_accel_std_mps2**2,
            p.initial_accel_std_mps2**2,
            math.pi**2,
            p.initial_yaw_rate_std_rps**2,
        ]
    )
    return FusionState(np.zeros(_N), np.diag(var), -math.inf, False, 0)


# --- exact discretisation of the process model ------------------------------------------------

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


class _Step(NamedTuple):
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


class _Derived(NamedTuple):
    """Constant matrices of one parameter set, computed once (see :func:`_derived`)."""

    params: FusionParams
    r_pos: FloatArray
    r_yaw: FloatArray
    r_vel: FloatArray
    R_pos: FloatArray
    R_yaw: FloatArray
    R_vel: FloatArray
    gate1: float
    gate2: float
    gate3: float
    transitions: dict[float, _Step]


_derived_cache: dict[int, _Derived] = {}
_CACHE_SIZE = 32


def _derived(p: FusionParams) -> _Derived:
    """The constants of ``p``, cached by identity (the entry keeps ``p`` alive, so the id is
    not reused while it is cached); equal parameter sets made separately share nothing."""
    hit = _derived_cache.get(id(p))
    if hit is not None and hit.params is p:
        return hit
    if len(_derived_cache) >= _CACHE_SIZE:
        _derived_cache.clear()
    pos, vel, rate = p.position_std_m**2, p.velocity_std_mps**2, p.yaw_rate_std_rps**2
    r_pos, r_yaw = np.array([pos, pos]), np.array([p.heading_std_rad**2])
    r_vel = np.array([vel, vel, rate])
    d = _Derived(
        p,
        r_pos,
        r_yaw,
        r_vel,
        np.diag(r_pos),
        np.diag(r_yaw),
        np.diag(r_vel),
        chi2_quantile(p.gate_probability, 1),
        chi2_quantile(p.gate_probability, 2),
        chi2_quantile(p.gate_probability, 3),
        {},
    )
    _derived_cache[id(p)] = d
    return d


_MAX_STEP_S = 0.25


def _transition(dt: float, p: FusionParams) -> _Step:
    """The cached :class:`_Step` for ``dt`` and the tuning ``p``."""
    dt = round(dt, 9)  # differences of timestamps jitter in the last bits; 1 ns is immaterial
    cache = _derived(p).transitions
    hit = cache.get(dt)
    if hit is not None:
        return hit
    step = _discretise(dt, p)
    if len(cache) >= _CACHE_SIZE:
        cache.clear()
    cache[dt] = step
    return step


def _discretise(dt: float, p: FusionParams) -> _Step:
    """Exact discretisation of the linear states: Singer model per body axis (with the
    position it would integrate to if the body frame did not turn), integrated
    Ornstein-Uhlenbeck yaw rate."""
    xa = dt / p.accel_time_constant_s
    xr = dt / p.yaw_rate_time_constant_s
    F = np.eye(_N)
    Q = np.zeros((_N, _N))
    qa = p.jerk_std_mps3**2
    f23, f33 = dt * _f23(xa), math.exp(-xa)
    q = (
        qa * dt**5 * _q11(xa),
        qa * dt**4 * _q12(xa),
        qa * dt**3 * _q13(xa),
        qa * dt**3 * _q22(xa),
        qa * dt**2 * _q23(xa),
        qa * dt * _q33(xa),
    )
    walk = p.gnss_bias_walk_m_per_sqrt_s**2 * dt
    for ip, iv, ia in ((_X, _U, _AU), (_Y, _V, _AV)):
        F[iv, ia] = f23
        F[ia, ia] = f33
        Q[ip, ip] = q[0] + walk
        Q[ip, iv] = Q[iv, ip] = q[1]
        Q[ip, ia] = Q[ia, ip] = q[2]
        Q[iv, iv] = q[3]
        Q[iv, ia] = Q[ia, iv] = q[4]
        Q[ia, ia] = q[5]
    qr = p.yaw_accel_std_rps2**2
    F[_YAW, _R] = dt * _f23(xr)
    F[_R, _R] = math.exp(-xr)
    Q[_YAW, _YAW] = qr * dt**3 * _q22(xr)
    Q[_YAW, _R] = Q[_R, _YAW] = qr * dt**2 * _q23(xr)
    Q[_R, _R] = qr * dt * _q33(xr)
    F.flags.writeable = False
    Q.flags.writeable = False
    return _Step(dt, F, Q, dt * _f13(xa), 0.5 * dt * _f23(0.5 * xr))


def _propagate(x: FloatArray, P: FloatArray, step: _Step) -> tuple[FloatArray, FloatArray]:
    """One EKF prediction step: exact for the linear states, mid-step yaw for the position."""
    dt, F, mean_time = step.dt, step.F, step.mean_time
    _, _, u, v, au, av, yaw, r = x.tolist()
    um, vm = u + mean_time * au, v + mean_time * av
    c, s = math.cos(yaw + step.half_yaw * r), math.sin(yaw + step.half_yaw * r)
    x_new = F @ x
    x_new[_X] += dt * (c * um - s * vm)
    x_new[_Y] += dt * (s * um + c * vm)
    x_new[_YAW] = (x_new[_YAW] + math.pi) % _TWO_PI - math.pi
    J = F.copy()
    cd, sd = c * dt, s * dt
    J[_X, _U], J[_X, _V], J[_Y, _U], J[_Y, _V] = cd, -sd, sd, cd
    J[_X, _AU], J[_X, _AV] = cd * mean_time, -sd * mean_time
    J[_Y, _AU], J[_Y, _AV] = sd * mean_time, cd * mean_time
    dx_dyaw, dy_dyaw = -sd * um - cd * vm, cd * um - sd * vm
    J[_X, _YAW], J[_Y, _YAW] = dx_dyaw, dy_dyaw
    J[_X, _R], J[_Y, _R] = dx_dyaw * step.half_yaw, dy_dyaw * step.half_yaw
    T = np.array(_EYE)  # the noise's position axes (body axes at mid-step) into the world
    T[_X, _X], T[_X, _Y], T[_Y, _X], T[_Y, _Y] = c, -s, s, c
    P_new = J @ P @ J.T + T @ step.Q @ T.T
    return x_new, P_new


def predict(state: FusionState, t_s: float, params: FusionParams) -> FusionState:
    """Propagate the state to time ``t_s``; a no-op for ``t_s <= state.stamp_s``.

    The first call only sets the stamp. A non-finite ``t_s`` is ignored (and counted in
    ``rejected``); a step longer than ``params.max_gap_s`` restarts the filter uninitialised at
    ``t_s`` (keeping the counters). Steps longer than 0.25 s are taken in equal parts.
    """
    if not math.isfinite(t_s):
        return _replace(state, rejected=state.rejected + 1)
    dt = t_s - state.stamp_s
    if not dt > 0.0:
        return state
    if state.stamp_s == -math.inf:
        return _replace(state, stamp_s=t_s)
    if dt > params.max_gap_s:
        fresh = initial_state(params)
        return _replace(fresh, stamp_s=t_s, rejected=state.rejected, resets=state.resets + 1)
    parts = 1 if dt <= _MAX_STEP_S else math.ceil(dt / _MAX_STEP_S)
    step = _transition(dt / parts, params)
    x, P = state.x, state.P
    for _ in range(parts):
        x, P = _propagate(x, P, step)
    if not math.isfinite(float(x.sum()) + float(P.sum())):
        return _replace(
            initial_state(params), stamp_s=t_s, rejected=state.rejected + 1, resets=state.resets + 1
        )
    return _replace(state, x=x, P=P, stamp_s=t_s)


# --- measurement updates ----------------------------------------------------------------------


@lru_cache(maxsize=32)
def chi2_quantile(probability: float, dof: int) -> float:
    """The chi-square quantile for 1 to 3 degrees of freedom (``inf`` for probability 1).

    Pure Python (bisection on the closed-form survival function), so the hot path needs no
    scipy; accurate to about 1e-12 relative.
    """
    if probability >= 1.0:
        return math.inf
    tail = 1.0 - probability

    def survival(x: float) -> float:
        if dof == 1:
            return math.erfc(math.sqrt(x / 2.0))
        if dof == 2:
            return math.exp(-x / 2.0)
        if dof == 3:
            return math.erfc(math.sqrt(x / 2.0)) + math.sqrt(2.0 * x / math.pi) * math.exp(-x / 2)
        raise ValueError(f"chi2_quantile: dof must be 1, 2 or 3, got {dof}")

    lo, hi = 0.0, 1.0
    while survival(hi) > tail:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if survival(mid) > tail:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-13 * hi:
            break
    return 0.5 * (lo + hi)


def _selector(*idx: int) -> FloatArray:
    H = np.zeros((len(idx), _N))
    for row, i in enumerate(idx):
        H[row, i] = 1.0
    H.flags.writeable = False
    return H


_H_POS = _selector(_X, _Y)
_H_YAW = _selector(_YAW)
_H_VEL = _selector(_U, _V, _R)


def _inverse(S: FloatArray) -> FloatArray | None:
    """Inverse of a small (1 to 3) symmetric positive definite matrix; None if it is not."""
    n = S.shape[0]
    if n == 1:
        s = float(S[0, 0])
        return np.array([[1.0 / s]]) if s > 0.0 and math.isfinite(s) else None
    if n == 2:
        (a, b), (_, d) = S.tolist()
        det = a * d - b * b
        if not (det > 0.0 and a > 0.0 and math.isfinite(det)):
            return None
        return np.array([[d / det, -b / det], [-b / det, a / det]])
    (a, b, c), (_, e, f), (_, _, i) = S.tolist()
    A, B, C = e * i - f * f, c * f - b * i, b * f - c * e
    det = a * A + b * B + c * C
    if not (det > 0.0 and a > 0.0 and math.isfinite(det)):
        return None
    E, F, I = a * i - c * c, b * c - a * f, a * e - b * b
    inv: FloatArray = np.array([[A, B, C], [B, E, F], [C, F, I]]) / det
    return inv


def _correct(
    state: FusionState,
    nu: FloatArray,
    H: FloatArray,
    r: FloatArray,
    R: FloatArray,
    gate: float,
) -> tuple[FloatArray, FloatArray] | None:
    """Joseph-form EKF update with innovation ``nu`` and noise ``R = diag(r)``.

    None when the normalised innovation squared exceeds ``gate`` or the numbers are not
    finite / positive definite.
    """
    P = state.P
    PHt = P @ H.T
    S_inv = _inverse(H @ PHt + R)
    if S_inv is None:
        return None
    d2 = float(nu @ S_inv @ nu)
    if not d2 <= gate:  # also catches NaN
        return None
    K = PHt @ S_inv
    x = state.x + K @ nu
    A = _EYE - K @ H
    P_new = A @ P @ A.T + (K * r) @ K.T
    P_new = 0.5 * (P_new + P_new.T)
    if not math.isfinite(float(x.sum()) + float(P_new.sum())):
        return None
    x[_YAW] = (x[_YAW] + math.pi) % _TWO_PI - math.pi
    return x, P_new


def _with_reset(P: FloatArray, idx: tuple[int, ...], var: tuple[float, ...]) -> FloatArray:
    """P with the rows and columns of ``idx`` cleared and their variances set to ``var``."""
    P = P.copy()
    for i, v in zip(idx, var, strict=True):
        P[i, :] = 0.0
        P[:, i] = 0.0
        P[i, i] = v
    return P


def update_position(
    state: FusionState, x_world_m: float, y_world_m: float, params: FusionParams
) -> FusionState:
    """Fuse a GNSS position in local ENU metres (the first one initialises the position)."""
    if not (math.isfinite(x_world_m) and math.isfinite(y_world_m)):
        return _replace(state, rejected=state.rejected + 1)
    d = _derived(params)
    limit = params.max_consecutive_rejections
    if not state.position_initialised or 0 < limit <= state.position_streak:
        x = state.x.copy()
        x[_X], x[_Y] = x_world_m, y_world_m
        var = params.position_std_m**2
        return _replace(
            state,
            x=x,
            P=_with_reset(state.P, (_X, _Y), (var, var)),
            position_initialised=True,
            initialised=state.heading_initialised,
            position_streak=0,
            resets=state.resets + state.position_initialised,
        )
    nu = np.array([x_world_m - state.x[_X], y_world_m - state.x[_Y]])
    out = _correct(state, nu, _H_POS, d.r_pos, d.R_pos, d.gate2)
    if out is None:
        return _replace(
            state, rejected=state.rejected + 1, position_streak=state.position_streak + 1
        )
    return _replace(state, x=out[0], P=out[1], position_streak=0)


def update_heading(state: FusionState, yaw_rad: float, params: FusionParams) -> FusionState:
    """Fuse a yaw measurement (counter-clockwise from east; the first one initialises yaw).

    The innovation is wrapped to [-pi, pi), so measurements either side of +-pi are close.
    """
    if not math.isfinite(yaw_rad):
        return _replace(state, rejected=state.rejected + 1)
    d = _derived(params)
    limit = params.max_consecutive_rejections
    if not state.heading_initialised or 0 < limit <= state.heading_streak:
        x = state.x.copy()
        x[_YAW] = (yaw_rad + math.pi) % _TWO_PI - math.pi
        return _replace(
            state,
            x=x,
            P=_with_reset(state.P, (_YAW,), (params.heading_std_rad**2,)),
            heading_initialised=True,
            initialised=state.position_initialised,
            heading_streak=0,
            resets=state.resets + state.heading_initialised,
        )
    nu = np.array([(yaw_rad - float(state.x[_YAW]) + math.pi) % _TWO_PI - math.pi])
    out = _correct(state, nu, _H_YAW, d.r_yaw, d.R_yaw, d.gate1)
    if out is None:
        return _replace(state, rejected=state.rejected + 1, heading_streak=state.heading_streak + 1)
    return _replace(state, x=out[0], P=out[1], heading_streak=0)


def update_body_velocity(
    state: FusionState,
    surge_mps: float,
    sway_mps: float,
    yaw_rate_rps: float,
    params: FusionParams,
) -> FusionState:
    """Fuse body-frame velocity over ground (surge forward, sway to port) and yaw rate.

    h(x) = [u, v, r] (linear: the velocity states are in body axes). After
    ``max_consecutive_rejections`` gated rejections in a row the three states are
    re-initialised from the measurement.
    """
    if not (math.isfinite(surge_mps) and math.isfinite(sway_mps) and math.isfinite(yaw_rate_rps)):
        return _replace(state, rejected=state.rejected + 1)
    d = _derived(params)
    limit = params.max_consecutive_rejections
    if 0 < limit <= state.velocity_streak:
        x = state.x.copy()
        x[_U], x[_V], x[_R] = surge_mps, sway_mps, yaw_rate_rps
        vel, rate = params.velocity_std_mps**2, params.yaw_rate_std_rps**2
        P = _with_reset(state.P, (_U, _V, _R), (vel, vel, rate))
        return _replace(state, x=x, P=P, velocity_streak=0, resets=state.resets + 1)
    x0 = state.x
    nu = np.array([surge_mps - x0[_U], sway_mps - x0[_V], yaw_rate_rps - x0[_R]])
    out = _correct(state, nu, _H_VEL, d.r_vel, d.R_vel, d.gate3)
    if out is None:
        return _replace(
            state, rejected=state.rejected + 1, velocity_streak=state.velocity_streak + 1
        )
    return _replace(state, x=out[0], P=out[1], velocity_streak=0)


def to_odometry(state: FusionState) -> Odometry:
    """The estimate as an :class:`Odometry` (body velocity over ground, world acceleration).

    The world acceleration is R(yaw) [a_u - r v, a_v + r u] (body-frame rates plus the turn of
    the body frame); ``position_std_m`` is sqrt of the mean of the east and north variances.
    Before ``state.initialised`` the numbers are placeholders: check the flag before publishing.
    """
    x, y, u, v, au, av, yaw, r = state.x.tolist()
    yaw = (yaw + math.pi) % _TWO_PI - math.pi
    c, s = math.cos(yaw), math.sin(yaw)
    ab_x, ab_y = au - r * v, av + r * u
    variance = 0.5 * (float(state.P[_X, _X]) + float(state.P[_Y, _Y]))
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
