"""Tests of the inner velocity loop (report IV-D, eq. 16-17): MRAC and the PI baseline.

The closed-loop tests run the controllers against :func:`seahelm.sim.vessel.step_vessel` with
the vessel's mass, yaw inertia, surge drag and yaw drag scaled by 0.5, 1.0 and 1.5 relative
to the controller's nominal model, on the design model (``surge-yaw``, eq. 16) and on the
default ``rigid-body-3dof`` model (sway and Coriolis coupling).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, replace
from functools import cache
from typing import Any

import numpy as np
import pytest

from seahelm.control.inner_loop import (
    InnerLoopController,
    InnerLoopOutput,
    MRACParams,
    NominalModel,
    PIParams,
)
from seahelm.control.inner_loop_registry import INNER_LOOP_CONTROLLERS, make_inner_loop
from seahelm.control.mrac import MRACController, MRACState
from seahelm.control.pi_baseline import PIController, PIState
from seahelm.errors import ScenarioError, UnknownNameError
from seahelm.parameters import nominal_model, vessel_params
from seahelm.schema.control import InnerLoop, MracTuning, PiTuning
from seahelm.schema.world import Vessel
from seahelm.sim.vessel import VesselParams, VesselState, step_vessel

DT_S = 0.05
LIMIT = 100.0
NOMINAL = nominal_model(InnerLoop(), Vessel())
TUNING = {"mrac": MracTuning().model_dump(), "pi": PiTuning().model_dump()}
MRAC, PI = MRACParams(**TUNING["mrac"]), PIParams(**TUNING["pi"])
AT_REST = VesselState(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

# The deterministic command profile, 300 s: (start time, surge target, yaw-rate target, ramp
# duration); the command ramps linearly from the previous target over the ramp duration (0 is
# a step). It holds steps and ramps over 0..1.5 m/s and -0.4..0.4 rad/s; the 0 -> 1.5 m/s step
# saturates the surge actuator on the nominal hull, on the +50 % hull the 1.5 m/s segments need
# more than full thrust, and on the rigid-body model so do 0.4 rad/s turns at 1.5 m/s (the sway
# coupling adds m v r of surge demand).
_SEGMENTS = (
    (0.0, 0.0, 0.0, 0.0),
    (10.0, 0.5, 0.2, 0.0),
    (30.0, 1.0, -0.2, 0.0),
    (50.0, 0.3, 0.4, 0.0),
    (70.0, 1.5, -0.4, 20.0),
    (100.0, 1.5, 0.4, 20.0),
    (120.0, 0.0, 0.0, 0.0),
    (140.0, 1.5, 0.3, 0.0),
    (160.0, 0.2, -0.3, 30.0),
    (200.0, 0.8, -0.1, 0.0),
    (220.0, 1.5, 0.4, 0.0),
    (240.0, 0.6, -0.4, 0.0),
    (260.0, 1.0, 0.1, 20.0),
    (290.0, 0.0, 0.0, 0.0),
)
PROFILE_S = 300.0


def _profile_commands() -> list[tuple[float, float]]:
    out: list[tuple[float, float]] = []
    for i in range(round(PROFILE_S / DT_S)):
        t = i * DT_S
        prev_u, prev_r = 0.0, 0.0
        surge, yaw = 0.0, 0.0
        for start, u_target, r_target, ramp in _SEGMENTS:
            if t < start:
                break
            w = 1.0 if ramp == 0.0 else min(1.0, (t - start) / ramp)
            surge = prev_u + w * (u_target - prev_u)
            yaw = prev_r + w * (r_target - prev_r)
            prev_u, prev_r = u_target, r_target
        out.append((surge, yaw))
    return out


COMMANDS = _profile_commands()


def _plant(model: str, scale: float) -> VesselParams:
    nom = vessel_params(Vessel())
    return dataclasses.replace(
        nom,
        model=model,
        mass_kg=nom.mass_kg * scale,
        yaw_inertia_kgm2=nom.yaw_inertia_kgm2 * scale,
        surge_drag_nspm=nom.surge_drag_nspm * scale,
        yaw_drag_nmsprad=nom.yaw_drag_nmsprad * scale,
    )


@dataclass(frozen=True)
class Run:
    surge_rms: float
    yaw_rms: float
    saturated_fraction: float
    max_abs_force: float
    outputs: tuple[InnerLoopOutput[Any], ...]
    vessel: tuple[VesselState, ...]  # vessel state *after* each step


def _closed_loop(
    ctrl: InnerLoopController[Any],
    plant: VesselParams,
    commands: list[tuple[float, float]],
    measure: Any = None,
) -> Run:
    x, state = AT_REST, ctrl.initial_state()
    se = re = 0.0
    sat = 0
    fmax = 0.0
    outputs = []
    vessel = []
    for surge_cmd, yaw_cmd in commands:
        u, r = (x.surge_mps, x.yaw_rate_rps) if measure is None else measure(x)
        out = ctrl.step(state, surge_cmd, yaw_cmd, u, r, DT_S)
        state = out.state
        sat += out.saturated
        fmax = max(fmax, abs(out.surge_force_n), abs(out.yaw_moment_nm))
        x = step_vessel(x, out.surge_force_n, 0.0, out.yaw_moment_nm, DT_S, plant)
        se += (surge_cmd - x.surge_mps) ** 2
        re += (yaw_cmd - x.yaw_rate_rps) ** 2
        outputs.append(out)
        vessel.append(x)
    n = len(commands)
    return Run(math.sqrt(se / n), math.sqrt(re / n), sat / n, fmax, tuple(outputs), tuple(vessel))


@cache
def _profile_run(name: str, model: str, scale: float) -> Run:
    return _closed_loop(
        make_inner_loop(name, NOMINAL, **TUNING[name]), _plant(model, scale), COMMANDS
    )


CASES = [
    ("surge-yaw", 0.5),
    ("surge-yaw", 1.0),
    ("surge-yaw", 1.5),
    ("rigid-body-3dof", 0.5),
    ("rigid-body-3dof", 1.0),
    ("rigid-body-3dof", 1.5),
]


# --------------------------------------------------------------------------------------------
# The acceptance criterion: MRAC tracks no worse than the PI baseline under model error


@pytest.mark.parametrize(
    ("model", "scale"),
    [("surge-yaw", 0.5), ("surge-yaw", 1.5), ("rigid-body-3dof", 0.5), ("rigid-body-3dof", 1.5)],
)
def test_mrac_tracks_no_worse_than_pi_under_model_error(model: str, scale: float) -> None:
    mrac = _profile_run("mrac", model, scale)
    pi = _profile_run("pi", model, scale)
    assert mrac.surge_rms <= pi.surge_rms, (mrac.surge_rms, pi.surge_rms)
    assert mrac.yaw_rms <= pi.yaw_rms, (mrac.yaw_rms, pi.yaw_rms)
    # the profile really exercises the actuator limits (the MRAC, once adapted, asks a light
    # hull for less force than the PI's fixed gains do)
    assert pi.saturated_fraction > 0.0
    assert mrac.saturated_fraction > 0.0 or scale < 1.0


@pytest.mark.parametrize("model", ["surge-yaw", "rigid-body-3dof"])
def test_on_the_nominal_hull_both_designs_track_alike(model: str) -> None:
    """The PI is the fair design: same closed-loop speed, equal tracking on the nominal hull."""
    mrac = _profile_run("mrac", model, 1.0)
    pi = _profile_run("pi", model, 1.0)
    assert mrac.surge_rms == pytest.approx(pi.surge_rms, rel=0.03)
    assert mrac.yaw_rms == pytest.approx(pi.yaw_rms, rel=0.03)
    assert mrac.surge_rms < 0.2 and mrac.yaw_rms < 0.06  # and both actually track


@pytest.mark.parametrize(("model", "scale"), CASES)
def test_forces_are_clamped_for_the_whole_run(model: str, scale: float) -> None:
    for name in ("mrac", "pi"):
        run = _profile_run(name, model, scale)
        assert run.max_abs_force <= LIMIT
        for out in run.outputs:
            if out.saturated:
                assert max(abs(out.surge_force_n), abs(out.yaw_moment_nm)) == LIMIT


@pytest.mark.parametrize(("model", "scale"), CASES)
def test_mrac_gains_stay_within_their_bounds(model: str, scale: float) -> None:
    bounds = MRACController(NOMINAL, MRAC).gain_bounds()
    run = _profile_run("mrac", model, scale)
    for out in run.outputs:
        assert out.gains is not None
        for gain, (lo, hi) in zip(out.gains, bounds, strict=True):
            assert lo <= gain <= hi
    final = run.outputs[-1].state
    assert isinstance(final, MRACState)
    for gain, (lo, hi) in zip(final[2:], bounds, strict=True):
        assert lo <= gain <= hi


def test_projection_holds_gains_in_a_box_that_excludes_the_true_gains() -> None:
    # with f = 1.1 the matching gains of the +50 % hull (k12* = 112.5 > 1.1 * 75) lie outside
    # the box: the adaptation pushes against the bound and the projection must stop it there
    ctrl = MRACController(NOMINAL, replace(MRAC, gain_bound_factor=1.1))
    bounds = ctrl.gain_bounds()
    run = _closed_loop(ctrl, _plant("surge-yaw", 1.5), COMMANDS)
    at_bound = [False] * 4
    for out in run.outputs:
        assert out.gains is not None
        for i, (gain, (lo, hi)) in enumerate(zip(out.gains, bounds, strict=True)):
            assert lo <= gain <= hi
            at_bound[i] |= gain in (lo, hi)
    assert at_bound[1] and at_bound[3]  # k12 and k22 were held at their upper bounds


def test_gain_bounds_are_the_matching_gains_of_hulls_within_the_factor() -> None:
    nom = NOMINAL
    ctrl = MRACController(nom, replace(MRAC, gain_bound_factor=2.0))
    a_u, a_r = ctrl.params.surge_ref_rate_rps, ctrl.params.yaw_ref_rate_rps
    (k11, k12), (k21, k22) = ctrl.gain_bounds()[:2], ctrl.gain_bounds()[2:]
    assert k11 == pytest.approx((25.0 - 300.0 * a_u, 100.0 - 75.0 * a_u))
    assert k12 == pytest.approx((75.0 * a_u, 300.0 * a_u))
    assert k21 == pytest.approx((40.0 - 120.0 * a_r, 160.0 - 30.0 * a_r))
    assert k22 == pytest.approx((30.0 * a_r, 120.0 * a_r))
    # the initial (nominal matching) gains lie inside
    for gain, (lo, hi) in zip(ctrl.initial_state()[2:], ctrl.gain_bounds(), strict=True):
        assert lo < gain < hi


# --------------------------------------------------------------------------------------------
# MRAC behaviour


def _constant(surge: float, yaw: float, seconds: float) -> list[tuple[float, float]]:
    return [(surge, yaw)] * round(seconds / DT_S)


@pytest.mark.parametrize("scale", [0.5, 1.0, 1.5])
def test_reference_model_and_vessel_converge_to_the_command(scale: float) -> None:
    ctrl = MRACController(NOMINAL, MRAC)
    a_u, a_r = ctrl.params.surge_ref_rate_rps, ctrl.params.yaw_ref_rate_rps
    run = _closed_loop(ctrl, _plant("surge-yaw", scale), _constant(0.6, 0.25, 30.0))
    # the reference model is the first-order response a_m / (s + a_m) (forward Euler)
    for k in (round(1.0 / a_u / DT_S), round(1.0 / a_r / DT_S)):
        ref = run.outputs[k]
        assert ref.surge_ref_mps is not None and ref.yaw_rate_ref_rps is not None
        assert ref.surge_ref_mps == pytest.approx(0.6 * (1.0 - (1.0 - a_u * DT_S) ** k))
        assert ref.yaw_rate_ref_rps == pytest.approx(0.25 * (1.0 - (1.0 - a_r * DT_S) ** k))
    end = run.outputs[-1]
    assert end.surge_ref_mps == pytest.approx(0.6, abs=1e-4)
    assert end.yaw_rate_ref_rps == pytest.approx(0.25, abs=1e-4)
    assert run.vessel[-1].surge_mps == pytest.approx(0.6, abs=0.01)
    assert run.vessel[-1].yaw_rate_rps == pytest.approx(0.25, abs=0.005)


def test_nominal_gains_make_the_nominal_hull_follow_the_reference_model() -> None:
    """Matching conditions: k11* = k_v - m a_m, k12* = m a_m (and likewise for yaw)."""
    frozen = MRACController(NOMINAL, replace(MRAC, adaptation_rate=0.0))
    assert frozen.matching_gains() == pytest.approx((50 - 150 * 0.5, 150 * 0.5, 80 - 60 * 2, 120))
    run = _closed_loop(frozen, _plant("surge-yaw", 1.0), _constant(0.4, 0.2, 20.0))
    for out, x in zip(run.outputs[1:], run.vessel, strict=False):
        assert out.surge_ref_mps is not None and out.yaw_rate_ref_rps is not None
        assert abs(x.surge_mps - out.surge_ref_mps) < 0.005 * 0.4
        assert abs(x.yaw_rate_rps - out.yaw_rate_ref_rps) < 0.02 * 0.2


@pytest.mark.parametrize("scale", [0.5, 1.5])
def test_adaptation_makes_a_mismatched_hull_follow_the_reference_model(scale: float) -> None:
    square = []
    for i in range(round(200 / DT_S)):
        t = i * DT_S
        square.append((0.8 if (t // 10) % 2 == 0 else 0.4, 0.2 if (t // 8) % 2 == 0 else -0.2))

    def model_error(ctrl: MRACController) -> tuple[float, float]:
        """RMS of v_m - v over the second half (v_m of the next step pairs with v after it)."""
        run = _closed_loop(ctrl, _plant("surge-yaw", scale), square)
        su = sr = 0.0
        last = range(len(square) // 2, len(square) - 1)
        for i in last:
            ref = run.outputs[i + 1]
            assert ref.surge_ref_mps is not None and ref.yaw_rate_ref_rps is not None
            su += (ref.surge_ref_mps - run.vessel[i].surge_mps) ** 2
            sr += (ref.yaw_rate_ref_rps - run.vessel[i].yaw_rate_rps) ** 2
        return math.sqrt(su / len(last)), math.sqrt(sr / len(last))

    adaptive = model_error(MRACController(NOMINAL, MRAC))
    frozen = model_error(MRACController(NOMINAL, replace(MRAC, adaptation_rate=0.0)))
    assert adaptive[0] < 0.4 * frozen[0]
    assert adaptive[1] < 0.4 * frozen[1]


def test_measurement_noise_does_not_drive_the_gains_to_their_bounds() -> None:
    """The e-modification balances the noise-induced drift of k11, k21 near the nominal gains."""
    rng = np.random.default_rng(7)
    n = round(600.0 / DT_S)
    noise = list(
        zip(rng.normal(0.0, 0.03, n).tolist(), rng.normal(0.0, 0.01, n).tolist(), strict=True)
    )
    commands = _constant(0.0, 0.0, 600.0)  # no command: nothing excites the loop
    plant = _plant("rigid-body-3dof", 1.0)

    def final_gains(ctrl: MRACController) -> tuple[float, ...]:
        it = iter(noise)

        def noisy(x: VesselState) -> tuple[float, float]:
            du, dr = next(it)
            return x.surge_mps + du, x.yaw_rate_rps + dr

        run = _closed_loop(ctrl, plant, commands, measure=noisy)
        return tuple(run.outputs[-1].state[2:])

    default = MRACController(NOMINAL, MRAC)
    nominal = default.matching_gains()
    (k11_lo, _), _, (k21_lo, _), _ = default.gain_bounds()
    with_leak = final_gains(default)
    without = final_gains(MRACController(NOMINAL, replace(MRAC, leakage=0.0)))
    # without leakage the feedback gains drift towards their lower bound ...
    assert without[0] - nominal[0] < 0.5 * (k11_lo - nominal[0])
    assert without[2] - nominal[2] < 0.5 * (k21_lo - nominal[2])
    # ... with it they stay near nominal (the drift direction is always higher feedback gain)
    assert abs(with_leak[0] - nominal[0]) < 0.15 * abs(k11_lo - nominal[0])
    assert abs(with_leak[2] - nominal[2]) < 0.15 * abs(k21_lo - nominal[2])


def test_long_saturation_winds_up_neither_the_gains_nor_the_reference_model() -> None:
    # 60 s of a command the nominal hull cannot reach (2 m/s and 1.25 rad/s at full force),
    # then a reachable one
    commands = _constant(3.0, 1.5, 60.0) + _constant(1.0, 0.2, 30.0)
    plant = _plant("surge-yaw", 1.0)
    ctrl = MRACController(NOMINAL, MRAC)
    run = _closed_loop(ctrl, plant, commands)
    k_end = round(60.0 / DT_S) - 1
    end_sat = run.outputs[k_end]
    assert end_sat.saturated
    assert end_sat.gains == pytest.approx(ctrl.matching_gains(), rel=0.02)
    # the reference model waited at what full force achieves instead of running to 3 m/s
    assert end_sat.surge_ref_mps == pytest.approx(2.0, abs=0.05)
    assert end_sat.yaw_rate_ref_rps == pytest.approx(1.25, abs=0.05)

    no_feedback = MRACController(NOMINAL, replace(MRAC, saturation_feedback=False))
    run_nf = _closed_loop(no_feedback, plant, commands)

    def worst_after(r: Run, delay_s: float) -> float:
        start = k_end + round(delay_s / DT_S)
        return max(abs(1.0 - x.surge_mps) for x in r.vessel[start:])

    assert worst_after(run, 8.0) < 0.05
    assert worst_after(run, 8.0) < 0.5 * worst_after(run_nf, 8.0)


def test_pi_integrator_does_not_wind_up_in_saturation() -> None:
    commands = _constant(3.0, 1.5, 60.0) + _constant(1.0, 0.2, 30.0)
    run = _closed_loop(PIController(NOMINAL, PI), _plant("surge-yaw", 1.0), commands)
    k_end = round(60.0 / DT_S) - 1
    state = run.outputs[k_end].state
    assert run.outputs[k_end].saturated and isinstance(state, PIState)
    assert abs(state.surge_integral_n) < 1.0 and abs(state.yaw_integral_nm) < 1.0
    after = run.vessel[k_end:]
    # from 2 m/s down to 1 m/s: no more undershoot than the linear design's 13.5 % of the step
    assert min(x.surge_mps for x in after) > 1.0 - 0.15 * (2.0 - 1.0)
    assert min(x.yaw_rate_rps for x in after) > 0.2 - 0.15 * (1.25 - 0.2)
    start = round(25.0 / DT_S)
    assert max(abs(1.0 - x.surge_mps) for x in after[start:]) < 0.01
    assert max(abs(0.2 - x.yaw_rate_rps) for x in after[start:]) < 0.005


# --------------------------------------------------------------------------------------------
# PI design


def test_pi_gains_are_the_pole_placement_design() -> None:
    (kp_u, ki_u, ff_u), (kp_r, ki_r, ff_r) = PIController(NOMINAL, PI).gains()
    a_u, a_r = PI.surge_ref_rate_rps, PI.yaw_ref_rate_rps
    # characteristic polynomial m s^2 + (k_v + Kp) s + Ki = m (s + a_m / 2)^2
    assert (kp_u + ff_u, ki_u) == pytest.approx((150.0 * a_u, 150.0 * a_u**2 / 4))
    assert (kp_r + ff_r, ki_r) == pytest.approx((60.0 * a_r, 60.0 * a_r**2 / 4))
    assert (ff_u, ff_r) == (50.0, 80.0)
    assert (a_u, a_r) == (MRAC.surge_ref_rate_rps, MRAC.yaw_ref_rate_rps)


def test_pi_and_reference_model_have_the_same_step_error_on_the_nominal_hull() -> None:
    # small steps (no saturation): ISE of e = v_d - v is 1 / (2 a_m) per unit step for both
    steps = _constant(0.3, 0.1, 40.0)
    plant = _plant("surge-yaw", 1.0)
    a_u, a_r = PI.surge_ref_rate_rps, PI.yaw_ref_rate_rps
    ise = []
    for ctrl in (PIController(NOMINAL, PI), MRACController(NOMINAL, MRAC)):
        run = _closed_loop(ctrl, plant, steps)
        assert run.saturated_fraction == 0.0
        # the error before the first sample counts too: rectangle rule from t = 0
        ise_u = DT_S * (0.3**2 + sum((0.3 - x.surge_mps) ** 2 for x in run.vessel[:-1]))
        ise_r = DT_S * (0.1**2 + sum((0.1 - x.yaw_rate_rps) ** 2 for x in run.vessel[:-1]))
        # continuous-time value; sampling at a_m dt = 0.1 (yaw) adds up to about 10 %
        assert ise_u == pytest.approx(0.3**2 / (2 * a_u), rel=0.05)
        assert ise_r == pytest.approx(0.1**2 / (2 * a_r), rel=0.15)
        ise.append((ise_u, ise_r))
    assert ise[0] == pytest.approx(ise[1], rel=0.05)


# --------------------------------------------------------------------------------------------
# Fallbacks and the functional interface


@pytest.mark.parametrize("name", ["mrac", "pi"])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_command_gives_zero_force_on_its_channel(name: str, bad: float) -> None:
    ctrl = make_inner_loop(name, NOMINAL, **TUNING[name])
    state = ctrl.initial_state()
    for _ in range(20):  # get the controller going
        state = ctrl.step(state, 1.0, 0.3, 0.5, 0.1, DT_S).state

    out = ctrl.step(state, bad, 0.3, 0.5, 0.1, DT_S)
    assert out.surge_force_n == 0.0 and out.yaw_moment_nm != 0.0
    out = ctrl.step(state, 1.0, bad, 0.5, 0.1, DT_S)
    assert out.surge_force_n != 0.0 and out.yaw_moment_nm == 0.0
    out = ctrl.step(state, bad, bad, 0.5, 0.1, DT_S)
    assert (out.surge_force_n, out.yaw_moment_nm, out.saturated) == (0.0, 0.0, False)
    # the adaptation / integration is held
    if isinstance(state, MRACState):
        assert out.state[2:] == state[2:]
        # and the reference model restarts from the measured velocity
        assert (out.state.surge_ref_mps, out.state.yaw_rate_ref_rps) == (0.5, 0.1)
    else:
        assert out.state == state
    # a broken command for a while, then the loop resumes with finite forces
    for _ in range(10):
        state = ctrl.step(state, bad, bad, 0.5, 0.1, DT_S).state
    out = ctrl.step(state, 1.0, 0.3, 0.5, 0.1, DT_S)
    assert math.isfinite(out.surge_force_n) and math.isfinite(out.yaw_moment_nm)
    assert out.surge_force_n > 0.0 and out.yaw_moment_nm > 0.0


@pytest.mark.parametrize("name", ["mrac", "pi"])
def test_non_finite_measurement_gives_zero_force_and_holds_the_state(name: str) -> None:
    ctrl = make_inner_loop(name, NOMINAL, **TUNING[name])
    state = ctrl.initial_state()
    out = ctrl.step(state, 1.0, 0.3, math.nan, math.nan, DT_S)
    assert (out.surge_force_n, out.yaw_moment_nm) == (0.0, 0.0)
    assert out.state == state


@pytest.mark.parametrize("name", ["mrac", "pi"])
@pytest.mark.parametrize("dt", [0.0, -0.05, math.nan, math.inf])
def test_bad_time_step_integrates_nothing(name: str, dt: float) -> None:
    ctrl = make_inner_loop(name, NOMINAL, **TUNING[name])
    state = ctrl.initial_state()
    out = ctrl.step(state, 1.0, 0.3, 0.2, 0.0, dt)
    assert out.state == state
    assert math.isfinite(out.surge_force_n) and out.surge_force_n > 0.0


@pytest.mark.parametrize("name", ["mrac", "pi"])
def test_saturation_flag_and_clamping(name: str) -> None:
    ctrl = make_inner_loop(name, NOMINAL, **TUNING[name])
    state = ctrl.initial_state()
    big = ctrl.step(state, 50.0, -20.0, 0.0, 0.0, DT_S)
    assert big.saturated and (big.surge_force_n, big.yaw_moment_nm) == (LIMIT, -LIMIT)
    small = ctrl.step(state, 0.2, 0.05, 0.0, 0.0, DT_S)
    assert not small.saturated
    assert 0.0 < small.surge_force_n < LIMIT and 0.0 < small.yaw_moment_nm < LIMIT


@pytest.mark.parametrize("name", ["mrac", "pi"])
def test_state_lives_outside_the_controller(name: str) -> None:
    """Replay gives identical results and interleaved runs do not see each other."""
    ctrl = make_inner_loop(name, NOMINAL, **TUNING[name])
    commands = COMMANDS[:400]
    plant_a, plant_b = _plant("surge-yaw", 0.5), _plant("surge-yaw", 1.5)
    first = _closed_loop(ctrl, plant_a, commands)
    again = _closed_loop(ctrl, plant_a, commands)
    assert first.outputs == again.outputs
    # interleave two Monte Carlo samples on one controller object
    xa = xb = AT_REST
    sa = sb = ctrl.initial_state()
    for k, (u_cmd, r_cmd) in enumerate(commands):
        oa = ctrl.step(sa, u_cmd, r_cmd, xa.surge_mps, xa.yaw_rate_rps, DT_S)
        ob = ctrl.step(sb, u_cmd, r_cmd, xb.surge_mps, xb.yaw_rate_rps, DT_S)
        sa, sb = oa.state, ob.state
        xa = step_vessel(xa, oa.surge_force_n, 0.0, oa.yaw_moment_nm, DT_S, plant_a)
        xb = step_vessel(xb, ob.surge_force_n, 0.0, ob.yaw_moment_nm, DT_S, plant_b)
        assert oa == first.outputs[k]


def test_mrac_initial_state_can_start_from_a_moving_vessel() -> None:
    ctrl = MRACController(NOMINAL, MRAC)
    state = ctrl.initial_state(surge_mps=1.2, yaw_rate_rps=-0.1)
    assert (state.surge_ref_mps, state.yaw_rate_ref_rps) == (1.2, -0.1)
    assert state[2:] == ctrl.matching_gains()
    out = ctrl.step(state, 1.2, -0.1, 1.2, -0.1, DT_S)
    # at the matching equilibrium nothing moves: force balances the nominal drag
    assert out.surge_force_n == pytest.approx(50.0 * 1.2)
    assert out.yaw_moment_nm == pytest.approx(80.0 * -0.1)
    assert out.state == pytest.approx(state)


def test_pi_output_has_no_reference_or_gains() -> None:
    out = PIController(NOMINAL, PI).step(PIState(0.0, 0.0), 0.5, 0.1, 0.0, 0.0, DT_S)
    assert out.surge_ref_mps is None and out.yaw_rate_ref_rps is None and out.gains is None


# --------------------------------------------------------------------------------------------
# Parameters and registry


def test_nominal_model_defaults_equal_the_simulator_vessel() -> None:
    nom, vessel = NOMINAL, vessel_params(Vessel())
    for f in dataclasses.fields(NominalModel):
        assert getattr(nom, f.name) == getattr(vessel, f.name), f.name


def test_registry_builds_each_controller_with_its_parameters() -> None:
    assert set(INNER_LOOP_CONTROLLERS) == {"mrac", "pi"}
    nom = replace(NOMINAL, mass_kg=200.0)
    mrac = make_inner_loop("mrac", nom, **{**TUNING["mrac"], "adaptation_rate": 2.0})
    assert isinstance(mrac, MRACController)
    assert mrac.params.adaptation_rate == 2.0 and mrac.nominal is nom
    pi = make_inner_loop("pi", nom, **{**TUNING["pi"], "surge_ref_rate_rps": 0.4})
    assert isinstance(pi, PIController) and pi.params.surge_ref_rate_rps == 0.4


def test_unknown_controller_name_lists_the_options() -> None:
    with pytest.raises(UnknownNameError) as info:
        make_inner_loop("mracc", NOMINAL)
    message = str(info.value)
    assert "'mracc'" in message and "mrac, pi" in message and "did you mean 'mrac'" in message


def test_unknown_parameter_is_rejected_not_ignored() -> None:
    with pytest.raises(UnknownNameError) as info:
        make_inner_loop("mrac", NOMINAL, adaptation_rte=2.0)
    assert "adaptation_rate" in str(info.value)
    with pytest.raises(UnknownNameError):
        make_inner_loop("pi", NOMINAL, adaptation_rate=2.0)  # an MRAC-only parameter


@pytest.mark.parametrize(
    ("cls", "field", "value"),
    [
        (MRACParams, "surge_ref_rate_rps", 0.0),
        (MRACParams, "yaw_ref_rate_rps", math.nan),
        (MRACParams, "adaptation_rate", -1.0),
        (MRACParams, "gain_bound_factor", 1.0),
        (MRACParams, "leakage", math.inf),
        (MRACParams, "saturation_feedback", "yes"),
        (PIParams, "antiwindup_gain", -0.1),
        (NominalModel, "mass_kg", 0.0),
        (NominalModel, "force_limit", math.nan),
        (NominalModel, "yaw_drag_nmsprad", "80"),
    ],
)
def test_bad_parameter_values_name_the_field(cls: type, field: str, value: object) -> None:
    valid = {MRACParams: MRAC, PIParams: PI, NominalModel: NOMINAL}[cls]
    with pytest.raises(ScenarioError, match=field):
        replace(valid, **{field: value})


@pytest.mark.parametrize("cls", [MRACParams, PIParams])
def test_every_parameter_is_documented(cls: type) -> None:
    doc = cls.__doc__ or ""
    for f in dataclasses.fields(cls):
        assert f"``{f.name}``" in doc, f.name
