"""Tests of the sensor-fusion EKF (report II): accuracy against simulated truth, dropouts,
NaNs, outliers, heading wrap-around, determinism and the exact process discretisation."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import cache

import numpy as np
import pytest
import scipy.linalg
import scipy.stats

from seahelm.errors import SeahelmError
from seahelm.estimation.ekf import (
    STATE_NAMES,
    FusionParams,
    FusionState,
    chi2_quantile,
    initial_state,
    predict,
    to_odometry,
    update_body_velocity,
    update_heading,
    update_position,
)
from seahelm.geometry import wrap_angle
from seahelm.parameters import fusion_params, vessel_params
from seahelm.schema.fusion import Fusion
from seahelm.schema.sensors import Sensors
from seahelm.schema.world import Vessel
from seahelm.sim.vessel import VesselState, step_vessel

DT_S = 0.05  # truth step and filter cycle (20 Hz); GNSS + heading every 4th step, twist every 2nd
GNSS_STD_M = 0.5
GNSS_BIAS_WALK = 0.01
HEADING_STD_RAD = math.radians(1.0)
VELOCITY_STD_MPS = 0.05
YAW_RATE_STD_RPS = 0.01
PARAMS = fusion_params(Fusion(), Sensors())
SETTLE_S = 10.0  # errors are scored after the filter has converged


# --- truth and measurements --------------------------------------------------------------------


@dataclass(frozen=True)
class Track:
    """Ground truth sampled every DT_S: columns of STATE_NAMES' meaning, world frame."""

    t: np.ndarray
    xy: np.ndarray  # (n, 2)
    yaw: np.ndarray
    v_world: np.ndarray  # (n, 2)
    body: np.ndarray  # (n, 3) surge, sway, yaw rate


@cache
def _track(duration_s: float, yaw0: float, turn: tuple[tuple[float, float, float], ...]) -> Track:
    """Constant thrust plus piecewise-constant yaw moments (t0, t1, N), a weak current."""
    vp = vessel_params(Vessel())
    s = VesselState(0.0, 0.0, yaw0, 0.0, 0.0, 0.0)
    rows = []
    n = round(duration_s / DT_S) + 1
    for k in range(n):
        rows.append(s)
        t = k * DT_S
        moment = sum(m for t0, t1, m in turn if t0 <= t < t1)
        s = step_vessel(s, 60.0, 0.0, moment, DT_S, vp, 0.1, -0.05)
    a = np.array(rows)
    c, sn = np.cos(a[:, 2]), np.sin(a[:, 2])
    v_world = np.column_stack([c * a[:, 3] - sn * a[:, 4], sn * a[:, 3] + c * a[:, 4]])
    return Track(np.arange(n) * DT_S, a[:, :2], a[:, 2], v_world, a[:, 3:6])


TURNS = ((20.0, 45.0, 8.0), (55.0, 75.0, -12.0))


def _nominal_track() -> Track:
    return _track(100.0, 0.3, TURNS)


@dataclass(frozen=True)
class Measurements:
    """NaN where a sensor has no sample at that step."""

    gnss: np.ndarray  # (n, 2) ENU metres, truth + random-walk bias + white noise
    heading: np.ndarray  # (n,)
    twist: np.ndarray  # (n, 3) surge, sway, yaw rate
    bias: np.ndarray  # (n, 2) the GNSS bias at every step (no NaNs)


def _measure(track: Track, rng: np.random.Generator) -> Measurements:
    n = len(track.t)
    bias = np.cumsum(rng.normal(0.0, GNSS_BIAS_WALK * math.sqrt(DT_S), (n, 2)), axis=0)
    gnss = track.xy + bias + rng.normal(0.0, GNSS_STD_M, (n, 2))
    heading = np.array([wrap_angle(y) for y in track.yaw + rng.normal(0.0, HEADING_STD_RAD, n)])
    twist = track.body + rng.normal(0.0, 1.0, (n, 3)) * [
        VELOCITY_STD_MPS,
        VELOCITY_STD_MPS,
        YAW_RATE_STD_RPS,
    ]
    pose_steps = np.arange(n) % 4 == 0
    gnss[~pose_steps] = np.nan
    heading[~pose_steps] = np.nan
    twist[np.arange(n) % 2 != 0] = np.nan
    return Measurements(gnss, heading, twist, bias)


@dataclass(frozen=True)
class Run:
    x: np.ndarray  # (n, 8) estimate after each step's updates
    odom: np.ndarray  # (n, 9) the Odometry after each step, columns as ODOM below
    final: FusionState

    @property
    def pos_std(self) -> np.ndarray:
        return self.odom[:, 8]

    @property
    def odom_yaw(self) -> np.ndarray:
        return self.odom[:, 2]


ODOM = (
    "x_world_m",
    "y_world_m",
    "yaw_rad",
    "surge_mps",
    "sway_mps",
    "yaw_rate_rps",
    "ax_world_mps2",
    "ay_world_mps2",
    "position_std_m",
)


Skip = Callable[[str, float], bool]


def _run(
    track: Track,
    meas: Measurements,
    params: FusionParams = PARAMS,
    skip: Skip = lambda sensor, t: False,
) -> Run:
    """The fusion loop as a node runs it: predict to the step, then fuse what arrived."""
    state = initial_state(params)
    xs, odoms = [], []
    for k, t in enumerate(track.t.tolist()):
        state = predict(state, t, params)
        gx, gy = meas.gnss[k]
        if not math.isnan(gx) and not skip("gnss", t):
            state = update_position(state, gx, gy, params)
        if not math.isnan(meas.heading[k]) and not skip("heading", t):
            state = update_heading(state, float(meas.heading[k]), params)
        u, v, r = meas.twist[k]
        if not math.isnan(u) and not skip("twist", t):
            state = update_body_velocity(state, u, v, r, params)
        odom = to_odometry(state)
        xs.append(state.x)
        odoms.append([getattr(odom, name) for name in ODOM])
    return Run(np.array(xs), np.array(odoms), state)


def _rms(err: np.ndarray) -> float:
    """RMS of scalar errors (n,) or of the norms of vector errors (n, d)."""
    sq = err**2 if err.ndim == 1 else np.sum(err**2, axis=1)
    return float(np.sqrt(np.mean(sq)))


@pytest.fixture(scope="module")
def nominal() -> tuple[Track, Measurements, Run]:
    track = _nominal_track()
    meas = _measure(track, np.random.default_rng(7))
    return track, meas, _run(track, meas)


# --- accuracy ----------------------------------------------------------------------------------


def test_position_rms_is_several_times_below_gnss_noise(
    nominal: tuple[Track, Measurements, Run],
) -> None:
    track, meas, run = nominal
    scored = track.t >= SETTLE_S
    has_fix = scored & ~np.isnan(meas.gnss[:, 0])
    raw = _rms(meas.gnss[has_fix] - track.xy[has_fix])
    fused = _rms(run.x[scored, :2] - track.xy[scored])
    # The slow GNSS bias (here up to ~0.3 m) cannot be told from motion: against the truth the
    # gain is a factor ~3 (0.24 m against 0.75 m); against the biased GNSS frame, which is all
    # the filter can observe, the white noise shrinks by a factor ~8.
    assert fused < raw / 2.5
    gnss_frame = track.xy + meas.bias
    raw_white = _rms(meas.gnss[has_fix] - gnss_frame[has_fix])
    assert _rms(run.x[scored, :2] - gnss_frame[scored]) < raw_white / 6.0
    assert run.final.rejected <= 2


def test_heading_rms_below_raw_heading_noise(nominal: tuple[Track, Measurements, Run]) -> None:
    track, meas, run = nominal
    scored = track.t >= SETTLE_S
    fused = _rms(np.array([wrap_angle(a) for a in run.odom_yaw[scored] - track.yaw[scored]]))
    has = scored & ~np.isnan(meas.heading)
    raw = _rms(np.array([wrap_angle(a) for a in meas.heading[has] - track.yaw[has]]))
    # measured: ~0.45 deg against ~1.0 deg
    assert fused < raw / 1.6


def test_velocity_and_acceleration_tracked(nominal: tuple[Track, Measurements, Run]) -> None:
    track, _, run = nominal
    scored = track.t >= SETTLE_S
    v_err = _rms(run.odom[scored, 3:5] - track.body[scored, :2])
    # raw twist noise is 0.05 m/s per axis, 0.071 m/s as a 2-D RMS
    assert v_err < 0.06
    r_err = _rms(run.odom[scored, 5] - track.body[scored, 2])
    assert r_err < 1.2 * YAW_RATE_STD_RPS  # follows the gyro without lag through the turns
    a_true = np.gradient(track.v_world, DT_S, axis=0)
    a_err = _rms(run.odom[scored, 6:8] - a_true[scored])
    # differentiating 0.05 m/s noise: the acceleration is the noisiest output (~0.1 m/s^2),
    # but averaged over 1 s it follows the truth well
    assert a_err < 0.2
    window = np.ones(20) / 20
    smooth = np.column_stack([np.convolve(run.odom[:, 6 + i], window, "same") for i in (0, 1)])
    inner = scored & (track.t < track.t[-1] - 1.0)
    assert _rms(smooth[inner] - a_true[inner]) < 0.5 * _rms(a_true[inner])


def test_consistent_on_its_own_process_model() -> None:
    """Truth drawn from the filter's own model: the mean NEES of all 8 states is about 8."""
    params = replace(PARAMS, gnss_bias_walk_m_per_sqrt_s=0.0)
    rng = np.random.default_rng(3)
    dt = 0.1
    truth = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 3.0, 0.05])
    state = initial_state(params)
    nees = []
    for k in range(900):
        if k:  # one step of the model from the truth: the mean and Q come out of predict
            step = predict(
                FusionState(truth, np.zeros((8, 8)), (k - 1) * dt, True, 0), k * dt, params
            )
            truth = step.x + np.linalg.cholesky(step.P + 1e-18 * np.eye(8)) @ rng.normal(size=8)
        state = predict(state, k * dt, params)
        if k % 2 == 0:
            gx, gy = truth[:2] + rng.normal(0.0, params.position_std_m, 2)
            state = update_position(state, gx, gy, params)
            yaw = wrap_angle(truth[6] + rng.normal(0.0, params.heading_std_rad))
            state = update_heading(state, yaw, params)
        noise = rng.normal(0.0, 1.0, 3) * [
            params.velocity_std_mps,
            params.velocity_std_mps,
            params.yaw_rate_std_rps,
        ]
        u, v, r = (truth[[2, 3, 7]] + noise).tolist()
        state = update_body_velocity(state, u, v, r, params)
        if k >= 100:
            e = state.x - truth
            e[6] = wrap_angle(e[6])
            nees.append(e @ np.linalg.solve(state.P, e))
    assert 6.5 < np.mean(nees) < 9.5


# --- process model -----------------------------------------------------------------------------


def _van_loan(params: FusionParams, dt: float) -> tuple[np.ndarray, np.ndarray]:
    A = np.zeros((8, 8))
    W = np.zeros((8, 8))
    for ip, iv, ia in ((0, 2, 4), (1, 3, 5)):
        A[ip, iv] = A[iv, ia] = 1.0
        A[ia, ia] = -1.0 / params.accel_time_constant_s
        W[ia, ia] = params.jerk_std_mps3**2
        W[ip, ip] = params.gnss_bias_walk_m_per_sqrt_s**2
    A[6, 7] = 1.0
    A[7, 7] = -1.0 / params.yaw_rate_time_constant_s
    W[7, 7] = params.yaw_accel_std_rps2**2
    E = scipy.linalg.expm(np.block([[-A, W], [np.zeros((8, 8)), A.T]]) * dt)
    F = E[8:, 8:].T
    return F, F @ E[:8, 8:]


def _predicted_from_zero(params: FusionParams, dt: float, P0: np.ndarray) -> np.ndarray:
    """P after one predict from the zero state (yaw 0: body axes = world axes), where the
    model is linear: F P0 F^T + Q."""
    s = FusionState(np.zeros(8), P0, 0.0, True, 0, True, True)
    return predict(s, dt, params).P


@pytest.mark.parametrize("tau_s", [5.0, 0.7, math.inf])
@pytest.mark.parametrize("dt", [1e-3, 0.05, 0.1, 0.37, 1.5])
def test_discretisation_is_exact(tau_s: float, dt: float) -> None:
    params = replace(
        PARAMS,
        accel_time_constant_s=tau_s,
        yaw_rate_time_constant_s=tau_s * 1.3,
    )
    F_ref, Q_ref = _van_loan(params, dt)
    np.testing.assert_allclose(
        _predicted_from_zero(params, dt, np.zeros((8, 8))), Q_ref, rtol=1e-9, atol=1e-22
    )
    A = np.random.default_rng(0).normal(size=(8, 8))
    P0 = A @ A.T
    np.testing.assert_allclose(
        _predicted_from_zero(params, dt, P0), F_ref @ P0 @ F_ref.T + Q_ref, rtol=1e-9, atol=1e-12
    )


def test_constant_acceleration_limit_is_the_textbook_white_jerk_model() -> None:
    params = replace(
        PARAMS,
        accel_time_constant_s=math.inf,
        gnss_bias_walk_m_per_sqrt_s=0.0,
    )
    dt, q = 0.2, params.jerk_std_mps3**2
    Q = _predicted_from_zero(params, dt, np.zeros((8, 8)))[np.ix_([0, 2, 4], [0, 2, 4])]
    expected = q * np.array(
        [
            [dt**5 / 20, dt**4 / 8, dt**3 / 6],
            [dt**4 / 8, dt**3 / 3, dt**2 / 2],
            [dt**3 / 6, dt**2 / 2, dt],
        ]
    )
    np.testing.assert_allclose(Q, expected, rtol=1e-12)


@pytest.mark.parametrize("dt", [0.05, 0.2, 3.0])
def test_constant_turn_follows_the_circle(dt: float) -> None:
    """Surge 2 m/s, sway 0.3 m/s, yaw rate 0.2 rad/s, no noise: a circle through the origin."""
    params = replace(PARAMS, yaw_rate_time_constant_s=math.inf)
    u, v, r, yaw0 = 2.0, 0.3, 0.2, 1.0
    s = FusionState(
        np.array([0.0, 0.0, u, v, 0.0, 0.0, yaw0, r]), np.zeros((8, 8)), 0.0, True, 0, True, True
    )
    for k in range(1, round(12.0 / dt) + 1):
        s = predict(s, k * dt, params)
    t = s.stamp_s
    # p(t) = int R(yaw0 + r tau) [u, v] dtau
    sx = (math.sin(yaw0 + r * t) - math.sin(yaw0)) / r
    cx = (math.cos(yaw0) - math.cos(yaw0 + r * t)) / r
    expected = np.array([u * sx - v * cx, u * cx + v * sx])
    assert np.hypot(*(s.x[:2] - expected)) < 1e-3 * np.hypot(*expected)
    assert s.x[6] == pytest.approx(wrap_angle(yaw0 + r * t))
    odom = to_odometry(s)  # centripetal acceleration r * speed, pointing at the centre
    assert math.hypot(odom.ax_world_mps2, odom.ay_world_mps2) == pytest.approx(r * math.hypot(u, v))


# --- dropouts, NaNs, outliers ------------------------------------------------------------------


def test_gnss_dropout_dead_reckons_on_velocity(nominal: tuple[Track, Measurements, Run]) -> None:
    """No position and heading for 30 s in the middle of a turn: velocity carries on."""
    track, meas, _ = nominal
    t0, t1 = 40.0, 70.0
    run = _run(track, meas, skip=lambda sensor, t: sensor != "twist" and t0 <= t < t1)
    err = np.hypot(*(run.x[:, :2] - track.xy).T)
    during = (track.t >= t0) & (track.t < t1)
    std = run.pos_std[during]
    assert np.all(np.diff(std) > 0.0)  # the covariance only grows while dead reckoning
    assert std[-1] > 3.0 * std[0]
    assert err[during].max() < 1.0  # bounded drift (measured: at most 0.3 m in 30 s)
    assert err[during].max() < 3.0 * std.max()  # and the filter knows roughly how large
    after = track.t >= t1 + 10.0
    assert run.pos_std[after].max() < 1.5 * std[0]  # shrinks once GNSS is back
    assert err[after].max() < 0.6
    assert run.final.resets == 0


def test_nan_measurements_leave_the_state_untouched() -> None:
    state = update_heading(
        update_position(predict(initial_state(PARAMS), 0.0, PARAMS), 1.0, 2.0, PARAMS), 0.5, PARAMS
    )
    state = predict(state, 0.1, PARAMS)
    cases: list[tuple[Callable[..., FusionState], tuple[float, ...]]] = []
    for b in (math.nan, math.inf, -math.inf):
        cases += [
            (update_position, (b, 0.0)),
            (update_position, (0.0, b)),
            (update_heading, (b,)),
            (update_body_velocity, (b, 0.0, 0.0)),
            (update_body_velocity, (1.0, b, 0.0)),
            (update_body_velocity, (1.0, 0.0, b)),
            (predict, (b,)),
        ]
    for fn, args in cases:
        out = fn(state, *args, PARAMS)
        assert out.rejected == state.rejected + 1
        np.testing.assert_array_equal(out.x, state.x)
        np.testing.assert_array_equal(out.P, state.P)
        assert out.stamp_s == state.stamp_s


def test_nan_samples_equal_missing_samples(nominal: tuple[Track, Measurements, Run]) -> None:
    """NaN in a fifth of the samples gives exactly the estimate of leaving them out."""
    track, meas, _ = nominal
    rng = np.random.default_rng(11)
    n = len(track.t)
    mask = {name: rng.random(n) < 0.2 for name in ("gnss", "heading", "twist")}
    gnss, heading, twist = meas.gnss.copy(), meas.heading.copy(), meas.twist.copy()
    gnss[mask["gnss"], 1] = np.nan  # one coordinate is enough to reject the fix
    heading[mask["heading"] & ~np.isnan(heading)] = np.inf
    twist[mask["twist"], 2] = np.nan
    with_nan = _run(track, Measurements(gnss, heading, twist, meas.bias))
    k_of = {t: k for k, t in enumerate(track.t.tolist())}
    without = _run(track, meas, skip=lambda sensor, t: bool(mask[sensor][k_of[t]]))
    np.testing.assert_array_equal(with_nan.x, without.x)
    offered = sum(
        int(np.sum(mask[name] & ~np.isnan(first)))
        for name, first in (
            ("gnss", meas.gnss[:, 0]),
            ("heading", meas.heading),
            ("twist", meas.twist[:, 0]),
        )
    )
    assert offered > 100
    assert with_nan.final.rejected - without.final.rejected == offered


def test_gross_gnss_outlier_is_gated(nominal: tuple[Track, Measurements, Run]) -> None:
    _, _, run = nominal
    state = run.final
    out = update_position(state, state.x[0] + 50.0, state.x[1], PARAMS)
    assert out.rejected == state.rejected + 1
    assert out.position_streak == state.position_streak + 1
    np.testing.assert_array_equal(out.x, state.x)
    ungated = replace(PARAMS, gate_probability=1.0)
    moved = update_position(state, state.x[0] + 50.0, state.x[1], ungated)
    assert moved.x[0] > state.x[0] + 0.5


def test_persistent_jump_reinitialises_after_the_rejection_streak(
    nominal: tuple[Track, Measurements, Run],
) -> None:
    """GNSS jumps 40 m east for good (a new datum): after the streak the filter follows."""
    track, meas, _ = nominal
    gnss = meas.gnss.copy()
    jump_at = track.t >= 50.0
    gnss[jump_at, 0] += 40.0
    run = _run(track, Measurements(gnss, meas.heading, meas.twist, meas.bias))
    fixes_to_reset = PARAMS.max_consecutive_rejections
    reset_t = 50.0 + 0.2 * fixes_to_reset
    late = track.t >= reset_t + 5.0
    assert run.final.resets == 1
    assert np.abs(run.x[late, 0] - (track.xy[late, 0] + 40.0)).max() < 0.6
    before = (track.t >= 50.0) & (track.t < reset_t - 0.2)
    assert np.abs(run.x[before, 0] - track.xy[before, 0]).max() < 0.6  # ignored until then


# --- angles ------------------------------------------------------------------------------------


def test_heading_update_wraps_the_innovation() -> None:
    state = update_position(predict(initial_state(PARAMS), 0.0, PARAMS), 0.0, 0.0, PARAMS)
    state = update_heading(state, math.pi - 0.01, PARAMS)
    out = update_heading(state, -math.pi + 0.01, PARAMS)  # 0.02 rad further, across +-pi
    assert out.rejected == state.rejected
    moved = wrap_angle(out.x[6] - state.x[6])
    assert 0.005 < moved < 0.015  # equal weights: about half way, the short way round
    assert -math.pi <= out.x[6] < math.pi


def test_turning_through_pi_has_no_jump() -> None:
    track = _track(60.0, math.pi - 0.4, ((5.0, 60.0, 10.0),))
    assert np.any(np.abs(np.diff(track.yaw)) > math.pi)  # the truth does cross +-pi
    meas = _measure(track, np.random.default_rng(5))
    run = _run(track, meas)
    scored = track.t >= SETTLE_S
    yaw_err = np.array([wrap_angle(a) for a in run.odom_yaw - track.yaw])[scored]
    assert np.abs(yaw_err).max() < math.radians(3.0)
    steps = np.array([wrap_angle(a) for a in np.diff(run.odom_yaw)])
    assert np.abs(steps).max() < 0.05
    assert np.all((run.odom_yaw >= -math.pi) & (run.odom_yaw < math.pi))
    assert _rms(run.odom[scored, 3:5] - track.body[scored, :2]) < 0.06
    assert run.final.rejected <= 2


# --- determinism, API --------------------------------------------------------------------------


def test_identical_seeds_identical_results() -> None:
    track = _nominal_track()
    runs = [_run(track, _measure(track, np.random.default_rng(seed))) for seed in (21, 21, 22)]
    np.testing.assert_array_equal(runs[0].x, runs[1].x)
    np.testing.assert_array_equal(runs[0].final.P, runs[1].final.P)
    assert not np.array_equal(runs[0].x, runs[2].x)


def test_initialisation_order() -> None:
    s = initial_state(PARAMS)
    assert not s.initialised and s.rejected == 0 and s.x.shape == (8,) and s.P.shape == (8, 8)
    assert len(STATE_NAMES) == 8
    s = predict(s, 3.0, PARAMS)
    assert s.stamp_s == 3.0
    s = update_body_velocity(s, 1.0, 0.0, 0.2, PARAMS)  # body axes: usable before the heading
    assert s.x[7] == pytest.approx(0.2, abs=1e-3)
    assert s.x[2] == pytest.approx(1.0, abs=1e-2)
    s = update_position(s, 10.0, -4.0, PARAMS)
    assert s.position_initialised and not s.initialised
    assert (s.x[0], s.x[1]) == (10.0, -4.0)
    assert s.P[0, 0] == PARAMS.position_std_m**2
    s = update_heading(s, 7.0, PARAMS)
    assert s.initialised and s.x[6] == pytest.approx(wrap_angle(7.0))
    s = update_body_velocity(s, 1.0, 0.2, 0.2, PARAMS)
    odom = to_odometry(s)
    assert odom.surge_mps > 0.5 and odom.sway_mps > 0.05


def test_predict_time_handling() -> None:
    s = update_heading(
        update_position(predict(initial_state(PARAMS), 1.0, PARAMS), 0, 0, PARAMS), 0.0, PARAMS
    )
    s = update_body_velocity(s, 2.0, 0.0, 0.0, PARAMS)
    assert predict(s, 1.0, PARAMS) is s
    assert predict(s, 0.5, PARAMS) is s  # older than the state: no-op
    moved = predict(s, 2.0, PARAMS)
    assert moved.x[0] == pytest.approx(s.x[0] + s.x[2] + 0.5 * s.x[4], abs=0.05)
    lost = predict(s, 1.0 + PARAMS.max_gap_s + 1.0, PARAMS)
    assert not lost.initialised and lost.resets == s.resets + 1
    assert lost.stamp_s == 1.0 + PARAMS.max_gap_s + 1.0


def test_functions_do_not_mutate_their_input(nominal: tuple[Track, Measurements, Run]) -> None:
    state = nominal[2].final
    x, P = state.x.copy(), state.P.copy()
    s = predict(state, state.stamp_s + 0.1, PARAMS)
    s = update_position(s, 1.0, 1.0, replace(PARAMS, gate_probability=1.0))
    s = update_heading(state, 1.0, replace(PARAMS, gate_probability=1.0))
    s = update_body_velocity(state, 0.0, 1.0, 0.3, replace(PARAMS, gate_probability=1.0))
    np.testing.assert_array_equal(state.x, x)
    np.testing.assert_array_equal(state.P, P)
    assert s is not state


def test_to_odometry_rotates_and_summarises() -> None:
    P = np.diag([0.09, 0.25, 1, 1, 1, 1, 1, 1.0])
    x = np.array([1.0, 2.0, 1.5, 0.0, 0.1, -0.2, math.pi / 2 + 2 * math.pi, 0.05])
    odom = to_odometry(FusionState(x, P, 4.0, True, 0, True, True))
    assert odom.stamp_s == 4.0
    assert (odom.x_world_m, odom.y_world_m, odom.surge_mps, odom.sway_mps) == (1, 2, 1.5, 0)
    assert odom.yaw_rad == pytest.approx(math.pi / 2) and odom.yaw_rate_rps == 0.05
    # body rates (0.1, -0.2 + r u = -0.125) turned by +90 deg
    assert odom.ax_world_mps2 == pytest.approx(0.125)
    assert odom.ay_world_mps2 == pytest.approx(0.1)
    assert odom.position_std_m == pytest.approx(math.sqrt(0.17))


def test_covariance_stays_symmetric_positive_definite(
    nominal: tuple[Track, Measurements, Run],
) -> None:
    P = nominal[2].final.P
    np.testing.assert_array_equal(P, P.T)
    assert np.linalg.eigvalsh(P).min() > 0.0


@pytest.mark.parametrize("dof", [1, 2, 3])
@pytest.mark.parametrize("p", [0.5, 0.99, 0.9999, 1 - 1e-9])
def test_chi2_quantile_matches_scipy(dof: int, p: float) -> None:
    assert chi2_quantile(p, dof) == pytest.approx(scipy.stats.chi2.ppf(p, dof), rel=1e-9)
    assert chi2_quantile(1.0, dof) == math.inf


@pytest.mark.parametrize(
    "field, value",
    [
        ("position_std_m", 0.0),
        ("heading_std_rad", -1.0),
        ("velocity_std_mps", math.nan),
        ("jerk_std_mps3", -0.1),
        ("gate_probability", 0.0),
        ("gate_probability", 1.5),
        ("max_consecutive_rejections", -1),
        ("accel_time_constant_s", 0.0),
        ("max_gap_s", math.inf),
    ],
)
def test_params_are_validated(field: str, value: float) -> None:
    with pytest.raises(SeahelmError, match=field):
        replace(PARAMS, **{field: value})  # type: ignore[arg-type]
