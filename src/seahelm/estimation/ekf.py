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

Process model and its exact discretisation: :mod:`seahelm.estimation.process_model`.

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
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from seahelm.errors import SeahelmError
from seahelm.estimation.chi_square import chi2_quantile
from seahelm.estimation.kalman_update import correct, selector, with_reset
from seahelm.estimation.process_model import MAX_STEP_S, PredictionStep, discretise, propagate
from seahelm.estimation.state_vector import (
    STATE_NAMES,
    TWO_PI,
    YAW,
    FusionState,
    N,
    R,
    U,
    V,
    X,
    Y,
    replace_state,
    to_odometry,
)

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
    return FusionState(np.zeros(N), np.diag(var), -math.inf, False, 0)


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
    transitions: dict[float, PredictionStep]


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


def _transition(dt: float, p: FusionParams) -> PredictionStep:
    """The cached :class:`PredictionStep` for ``dt`` and the tuning ``p``."""
    dt = round(dt, 9)  # differences of timestamps jitter in the last bits; 1 ns is immaterial
    cache = _derived(p).transitions
    hit = cache.get(dt)
    if hit is not None:
        return hit
    step = discretise(
        dt,
        accel_time_constant_s=p.accel_time_constant_s,
        yaw_rate_time_constant_s=p.yaw_rate_time_constant_s,
        jerk_std_mps3=p.jerk_std_mps3,
        yaw_accel_std_rps2=p.yaw_accel_std_rps2,
        gnss_bias_walk_m_per_sqrt_s=p.gnss_bias_walk_m_per_sqrt_s,
    )
    if len(cache) >= _CACHE_SIZE:
        cache.clear()
    cache[dt] = step
    return step


def predict(state: FusionState, t_s: float, params: FusionParams) -> FusionState:
    """Propagate the state to time ``t_s``; a no-op for ``t_s <= state.stamp_s``.

    The first call only sets the stamp. A non-finite ``t_s`` is ignored (and counted in
    ``rejected``); a step longer than ``params.max_gap_s`` restarts the filter uninitialised at
    ``t_s`` (keeping the counters). Steps longer than 0.25 s are taken in equal parts.
    """
    if not math.isfinite(t_s):
        return replace_state(state, rejected=state.rejected + 1)
    dt = t_s - state.stamp_s
    if not dt > 0.0:
        return state
    if state.stamp_s == -math.inf:
        return replace_state(state, stamp_s=t_s)
    if dt > params.max_gap_s:
        fresh = initial_state(params)
        return replace_state(fresh, stamp_s=t_s, rejected=state.rejected, resets=state.resets + 1)
    parts = 1 if dt <= MAX_STEP_S else math.ceil(dt / MAX_STEP_S)
    step = _transition(dt / parts, params)
    x, P = state.x, state.P
    for _ in range(parts):
        x, P = propagate(x, P, step)
    if not math.isfinite(float(x.sum()) + float(P.sum())):
        return replace_state(
            initial_state(params), stamp_s=t_s, rejected=state.rejected + 1, resets=state.resets + 1
        )
    return replace_state(state, x=x, P=P, stamp_s=t_s)


# --- measurement updates ----------------------------------------------------------------------


_H_POS = selector(X, Y)
_H_YAW = selector(YAW)
_H_VEL = selector(U, V, R)


def update_position(
    state: FusionState, x_world_m: float, y_world_m: float, params: FusionParams
) -> FusionState:
    """Fuse a GNSS position in local ENU metres (the first one initialises the position)."""
    if not (math.isfinite(x_world_m) and math.isfinite(y_world_m)):
        return replace_state(state, rejected=state.rejected + 1)
    d = _derived(params)
    limit = params.max_consecutive_rejections
    if not state.position_initialised or 0 < limit <= state.position_streak:
        x = state.x.copy()
        x[X], x[Y] = x_world_m, y_world_m
        var = params.position_std_m**2
        return replace_state(
            state,
            x=x,
            P=with_reset(state.P, (X, Y), (var, var)),
            position_initialised=True,
            initialised=state.heading_initialised,
            position_streak=0,
            resets=state.resets + state.position_initialised,
        )
    nu = np.array([x_world_m - state.x[X], y_world_m - state.x[Y]])
    out = correct(state, nu, _H_POS, d.r_pos, d.R_pos, d.gate2)
    if out is None:
        return replace_state(
            state, rejected=state.rejected + 1, position_streak=state.position_streak + 1
        )
    return replace_state(state, x=out[0], P=out[1], position_streak=0)


def update_heading(state: FusionState, yaw_rad: float, params: FusionParams) -> FusionState:
    """Fuse a yaw measurement (counter-clockwise from east; the first one initialises yaw).

    The innovation is wrapped to [-pi, pi), so measurements either side of +-pi are close.
    """
    if not math.isfinite(yaw_rad):
        return replace_state(state, rejected=state.rejected + 1)
    d = _derived(params)
    limit = params.max_consecutive_rejections
    if not state.heading_initialised or 0 < limit <= state.heading_streak:
        x = state.x.copy()
        x[YAW] = (yaw_rad + math.pi) % TWO_PI - math.pi
        return replace_state(
            state,
            x=x,
            P=with_reset(state.P, (YAW,), (params.heading_std_rad**2,)),
            heading_initialised=True,
            initialised=state.position_initialised,
            heading_streak=0,
            resets=state.resets + state.heading_initialised,
        )
    nu = np.array([(yaw_rad - float(state.x[YAW]) + math.pi) % TWO_PI - math.pi])
    out = correct(state, nu, _H_YAW, d.r_yaw, d.R_yaw, d.gate1)
    if out is None:
        return replace_state(
            state, rejected=state.rejected + 1, heading_streak=state.heading_streak + 1
        )
    return replace_state(state, x=out[0], P=out[1], heading_streak=0)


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
        return replace_state(state, rejected=state.rejected + 1)
    d = _derived(params)
    limit = params.max_consecutive_rejections
    if 0 < limit <= state.velocity_streak:
        x = state.x.copy()
        x[U], x[V], x[R] = surge_mps, sway_mps, yaw_rate_rps
        vel, rate = params.velocity_std_mps**2, params.yaw_rate_std_rps**2
        P = with_reset(state.P, (U, V, R), (vel, vel, rate))
        return replace_state(state, x=x, P=P, velocity_streak=0, resets=state.resets + 1)
    x0 = state.x
    nu = np.array([surge_mps - x0[U], sway_mps - x0[V], yaw_rate_rps - x0[R]])
    out = correct(state, nu, _H_VEL, d.r_vel, d.R_vel, d.gate3)
    if out is None:
        return replace_state(
            state, rejected=state.rejected + 1, velocity_streak=state.velocity_streak + 1
        )
    return replace_state(state, x=out[0], P=out[1], velocity_streak=0)
