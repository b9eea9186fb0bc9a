"""The safety filter (report IV-C) and the inner loop (IV-D)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from seahelm.control.safe_speed import SafeSpeedParams
from seahelm.schema.base import Physical, Section

__all__ = [
    "InnerLoop",
    "MracTuning",
    "PiTuning",
    "Safety",
]


class SafetyAdvanced(Section):
    """The QP's numerics (seahelm.control.safety_filter)."""

    slack_weight: Annotated[
        Annotated[float, Field(gt=0.0, le=1e12)],
        Field(
            description="weight of the least-violation slack when QP 15 is infeasible: large, so "
            "that the relaxed command violates the barriers as little as it can"
        ),
    ] = 1e4
    active_tolerance: Annotated[
        Annotated[float, Field(ge=0.0, le=1.0)],
        Field(
            description="an obstacle constraint is reported active when it moves the command "
            "further than this from the box-clipped nominal [m/s, rad/s]"
        ),
    ] = 1e-6


class Safety(Section):
    """Report eq. 13-15: ellipse axis ratio, class-K gain, margins and input bounds.

    ``margin_m`` is added to the own hull's radius about the control point when the ellipses
    are inflated. ``disturbance_bound_mps`` makes each constraint robust to an unmodelled drift
    of x_eps of that speed (current, sway, estimation error, inner-loop lag): with the default
    0.2 m/s the barrier stays positive on the true state in the bundled scenarios, where 0 lets
    it dip to about -0.1.
    """

    axis_ratio: Annotated[float, Field(gt=0.0, le=1.0)] = 0.6
    alpha_per_s: Annotated[float, Field(gt=0.0, le=100.0)] = 0.3
    margin_m: Annotated[float, Field(ge=0.0, le=1000.0)] = 1.0
    disturbance_bound_mps: Annotated[float, Field(ge=0.0, le=50.0)] = 0.2
    surge_min_mps: Annotated[float, Field(ge=-50.0, le=50.0)] = -0.3
    surge_max_mps: Annotated[float, Field(gt=0.0, le=50.0)] = 2.0
    yaw_rate_max_rps: Annotated[float, Field(gt=0.0, le=10.0)] = 0.6
    #: slow down while perception is silent (seahelm.control.safe_speed)
    safe_speed: SafeSpeedParams = SafeSpeedParams()
    advanced: SafetyAdvanced = SafetyAdvanced()


_Rate = Annotated[float, Field(gt=0.0, le=100.0)]


class MracTuning(Section):
    """The MRAC's tuning (seahelm.control.inner_loop.MRACParams derives each choice); the
    defaults are the tested design."""

    surge_ref_rate_rps: Annotated[
        _Rate, Field(description="reference-model pole a_m of the surge channel [1/s]: 2 s")
    ] = 0.5
    yaw_ref_rate_rps: Annotated[
        _Rate, Field(description="reference-model pole a_m of the yaw channel [1/s]: 0.5 s")
    ] = 2.0
    adaptation_rate: Annotated[
        float,
        Field(
            ge=0.0,
            le=100.0,
            description="gamma of the normalised adaptive law; 0 freezes the gains at the "
            "nominal matching gains",
        ),
    ] = 1.0
    normalization_fraction: Annotated[
        float,
        Field(
            gt=0.0,
            le=10.0,
            description="eps of the normaliser: adaptation fades out for signals below eps "
            "times the nominal speed (yaw rate) at full force",
        ),
    ] = 0.1
    leakage: Annotated[
        float,
        Field(
            ge=0.0,
            le=100.0,
            description="nu of the e-modification pulling the gains back to the nominal "
            "matching gains; 0 switches it off",
        ),
    ] = 0.1
    gain_bound_factor: Annotated[
        float,
        Field(
            gt=1.0,
            le=100.0,
            description="each gain is kept between the matching gains of the plants whose "
            "mass (inertia) and drag lie within this factor of nominal",
        ),
    ] = 3.0
    saturation_feedback: Annotated[
        bool, Field(description="feed the saturation deficit into the reference model")
    ] = True


class PiTuning(Section):
    """The fixed-gain PI baseline's tuning (seahelm.control.inner_loop.PIParams)."""

    surge_ref_rate_rps: Annotated[
        _Rate, Field(description="closed-loop speed a_m of the surge channel [1/s]")
    ] = 0.5
    yaw_ref_rate_rps: Annotated[
        _Rate, Field(description="closed-loop speed a_m of the yaw channel [1/s]")
    ] = 2.0
    antiwindup_gain: Annotated[
        float,
        Field(
            ge=0.0,
            le=100.0,
            description="back-calculation gain k_aw [1/s] pulling the integrator back by the "
            "saturation deficit",
        ),
    ] = 2.0


class InnerLoop(Section):
    """Report eq. 16-17: ``mrac`` or the fixed-gain ``pi`` baseline, tuned on the nominal model."""

    kind: Literal["mrac", "pi"] = "mrac"
    rate_hz: Annotated[float, Field(ge=0.1, le=500.0)] = 20.0
    nominal_mass_kg: Physical = 150.0
    nominal_surge_drag_nspm: Physical = 50.0
    nominal_yaw_inertia_kgm2: Physical = 60.0
    nominal_yaw_drag_nmsprad: Physical = 80.0
    mrac: Annotated[MracTuning, Field(description="the tuning of kind mrac")] = MracTuning()
    pi: Annotated[PiTuning, Field(description="the tuning of kind pi")] = PiTuning()
