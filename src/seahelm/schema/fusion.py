"""The sensor fusion (report II): the extended Kalman filter's noise model and tuning.

The filter runs on the vessel: its noise model describes the vessel's GNSS and velocity sensors,
whichever they are. A field left out (``None``) follows the simulated sensor of the
``sensors`` section (at least the ``FOLLOW_FLOOR_*`` figure below): the filter is matched to
the simulator, as before this section existed. On a real vessel, set each to the sensor's
figure (:func:`seahelm.parameters.fusion_params` resolves them).
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from seahelm.schema.base import Section

__all__ = [
    "FOLLOW_FLOOR_HEADING_RAD",
    "FOLLOW_FLOOR_POSITION_M",
    "FOLLOW_FLOOR_VELOCITY_MPS",
    "FOLLOW_FLOOR_YAW_RATE_RPS",
    "Fusion",
    "FusionAdvanced",
]

#: least standard deviations a filter that follows the simulated sensors assumes: a noiseless
#: simulated sensor must not make the filter trust it infinitely
FOLLOW_FLOOR_POSITION_M = 0.05
FOLLOW_FLOOR_HEADING_RAD = 1e-3
FOLLOW_FLOOR_VELOCITY_MPS = 0.01
FOLLOW_FLOOR_YAW_RATE_RPS = 1e-3

_Std = Annotated[float, Field(gt=0.0, le=1e3)]
_TimeConstant = Annotated[float, Field(gt=0.0, le=1e6)]


class FusionAdvanced(Section):
    """The filter's process noise, start and robustness; the defaults are the tested design."""

    jerk_std_mps3: Annotated[
        _Std,
        Field(
            description="square root of the white jerk's spectral density per body axis: 0.5 keeps "
            "full-force manoeuvres (+-100 N, +-100 N m steps) inside the gate; 0.3 already rejects "
            "good measurements in them"
        ),
    ] = 0.5
    yaw_accel_std_rps2: Annotated[
        _Std, Field(description="square root of the white yaw acceleration's spectral density")
    ] = 0.5
    accel_time_constant_s: Annotated[
        _TimeConstant, Field(description="correlation time of the body acceleration")
    ] = 5.0
    yaw_rate_time_constant_s: Annotated[
        _TimeConstant, Field(description="correlation time of the yaw rate")
    ] = 5.0
    initial_velocity_std_mps: Annotated[
        _Std, Field(description="velocity uncertainty before the first velocity measurement")
    ] = 2.0
    initial_accel_std_mps2: Annotated[
        _Std, Field(description="initial acceleration uncertainty")
    ] = 1.0
    initial_yaw_rate_std_rps: Annotated[_Std, Field(description="initial yaw-rate uncertainty")] = (
        0.5
    )
    gate_probability: Annotated[
        Annotated[float, Field(gt=0.0, le=1.0)],
        Field(description="chi-square probability of the innovation gate; 1 disables the gate"),
    ] = 0.9999
    max_consecutive_rejections: Annotated[
        Annotated[int, Field(ge=0, le=10_000)],
        Field(
            description="gated rejections in a row from one sensor that re-initialise the states "
            "it measures; 0: never"
        ),
    ] = 10
    max_gap_s: Annotated[
        Annotated[float, Field(gt=0.0, le=1e6)],
        Field(description="a prediction over a longer gap restarts the filter uninitialised"),
    ] = 120.0


class Fusion(Section):
    """Measurement noise (standard deviations of white noise) of the filter's sensors."""

    position_std_m: Annotated[
        _Std | None,
        Field(description="GNSS fix, per axis; None: sensors.gnss.noise_std_m, at least 0.05 m"),
    ] = None
    heading_std_deg: Annotated[
        Annotated[float, Field(gt=0.0, le=180.0)] | None,
        Field(description="heading; None: sensors.gnss.heading_noise_std_deg, at least 1e-3 rad"),
    ] = None
    velocity_std_mps: Annotated[
        _Std | None,
        Field(
            description="surge and sway over ground; None: sensors.velocity.noise_std_mps, at "
            "least 0.01 m/s"
        ),
    ] = None
    yaw_rate_std_rps: Annotated[
        _Std | None,
        Field(
            description="yaw rate; None: sensors.velocity.yaw_rate_noise_std_rps, at least "
            "1e-3 rad/s"
        ),
    ] = None
    gnss_bias_walk_m_per_sqrt_s: Annotated[
        Annotated[float, Field(ge=0.0, le=10.0)] | None,
        Field(
            description="GNSS bias random walk, added as position process noise so that the "
            "filter follows the drifting GNSS frame; None: sensors.gnss.bias_walk_m_per_sqrt_s"
        ),
    ] = None
    advanced: Annotated[
        FusionAdvanced, Field(description="the process noise, start and robustness")
    ] = FusionAdvanced()
