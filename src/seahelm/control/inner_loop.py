"""Inner velocity loop (report IV-D, eq. 16-17): MRAC and a PI baseline.

The inner loop turns a velocity command (surge speed ``v_d`` [m/s], yaw rate ``omega_d``
[rad/s]) and the measured or estimated velocity (``v``, ``omega``) into a surge force ``u_f``
[N] and a yaw moment ``u_tau`` [N m]. Both outputs are clamped to ``+-force_limit`` (Njord's
``/force_control`` limit of 100), exactly as the actuators do.

Design model (eq. 16), one first-order plant per channel, parameters unknown::

    m v'     = -k_v v     + u_f          (surge)
    I omega' = -k_w omega + u_tau        (yaw)

The controllers only know the :class:`NominalModel` (the scenario's defaults equal its
simulated vessel's).

Two controllers implement the :class:`InnerLoopController` protocol:

``mrac``  :class:`MRACController`, direct model-reference adaptive control for first-order
          plants (Ioannou & Sun), the control law of eq. 17 with adaptive gains.
``pi``    :class:`PIController`, fixed-gain PI with drag feedforward, designed by pole placement
          on the nominal model for the same closed-loop speed (the baseline of the comparison).

The controllers are stateless objects: the state lives in the value returned by
``initial_state()`` and by each ``step`` (``InnerLoopOutput.state``), so reset, replay and
Monte Carlo need nothing more than keeping or dropping that value. ``step`` is plain float
arithmetic (no numpy), a few microseconds, since it runs at 20 Hz inside a simulation that
must run 200x real time.

Fallbacks (never an exception during a run): a command that is not finite (NaN, inf) gives
zero force on its channel, the adaptation and integration of that channel are held and the
MRAC reference model is reset to the measured velocity, so the loop resumes bumplessly when
the command comes back. A measurement that is not finite gives zero force on its channel and
holds its state. A time step that is not a positive finite number integrates nothing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Generic, Protocol, TypeGuard, TypeVar

from seahelm.errors import ScenarioError

__all__ = [
    "InnerLoopController",
    "InnerLoopOutput",
    "MRACParams",
    "NominalModel",
    "PIParams",
    "clamp",
]

S = TypeVar("S")


# --------------------------------------------------------------------------------------------
# Shared types


@dataclass(frozen=True, slots=True)
class NominalModel:
    """What the controller believes about the hull (eq. 16), SI units (scenario:
    ``control.inner_loop.nominal_*`` and ``vessel.force_limit``).

    The scenario's defaults equal its simulated vessel's (a 3 m, 150 kg survey boat): surge
    time constant ``m / k_v`` = 3 s, yaw time constant ``I / k_w`` = 0.75 s, 2 m/s and
    1.25 rad/s at full force.
    """

    mass_kg: float
    surge_drag_nspm: float
    yaw_inertia_kgm2: float
    yaw_drag_nmsprad: float
    force_limit: float

    def __post_init__(self) -> None:
        for f in fields(self):
            _check_nominal(f.name, getattr(self, f.name))


@dataclass(frozen=True, slots=True)
class InnerLoopOutput(Generic[S]):
    """Result of one controller step.

    ``surge_force_n`` and ``yaw_moment_nm`` are already clamped to ``+-force_limit``;
    ``saturated`` is true when either channel asked for more than the limit. ``state`` is the
    controller state to pass to the next ``step``. The MRAC fills, for logging, the
    reference-model outputs (``surge_ref_mps``, ``yaw_rate_ref_rps``) and the gains
    ``(k11, k12, k21, k22)`` of eq. 17 that this step used, i.e. the values at the time of the
    measurement (``state`` holds them advanced by ``dt_s``); the PI leaves them ``None``.
    """

    state: S
    surge_force_n: float
    yaw_moment_nm: float
    saturated: bool
    surge_ref_mps: float | None = None
    yaw_rate_ref_rps: float | None = None
    gains: tuple[float, float, float, float] | None = None


class InnerLoopController(Protocol[S]):
    """What every inner-loop controller offers (state held by the caller)."""

    def initial_state(self, surge_mps: float = 0.0, yaw_rate_rps: float = 0.0) -> S:
        """State of a controller that has not run yet, the vessel at the given velocity."""
        ...

    def step(
        self,
        state: S,
        surge_cmd_mps: float,
        yaw_rate_cmd_rps: float,
        surge_mps: float,
        yaw_rate_rps: float,
        dt_s: float,
    ) -> InnerLoopOutput[S]:
        """One control period: command and measured velocity in, clamped force out."""
        ...


def clamp(value: float, limit: float) -> float:
    return -limit if value < -limit else (limit if value > limit else value)


def _is_number(value: object) -> TypeGuard[float]:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _check_nominal(name: str, value: object) -> None:
    if not (_is_number(value) and value > 0.0):
        raise ScenarioError(f"nominal_model.{name}: expected a finite number > 0, got {value!r}")


def _check(owner: str, name: str, value: object, minimum: float, *, strict: bool) -> None:
    """Reject a parameter that is not a finite number above (or at) ``minimum``."""
    if _is_number(value) and (value > minimum or (not strict and value == minimum)):
        return
    bound = ">" if strict else ">="
    raise ScenarioError(
        f"inner_loop.{owner}.{name}: expected a finite number {bound} {minimum:g}, got {value!r}"
    )


# --------------------------------------------------------------------------------------------
# MRAC tuning (the controller: seahelm.control.mrac)


@dataclass(frozen=True, slots=True)
class MRACParams:
    """Tuning of :class:`MRACController` (scenario: ``control.inner_loop.mrac``, whose defaults
    are the tested design).

    ``surge_ref_rate_rps``, ``yaw_ref_rate_rps``
        Reference-model poles ``a_m`` (1/s), 0.5 and 2.0: time constants 2 s and 0.5 s, 1.5
        times faster than the nominal open-loop hull (3 s, 0.75 s). That is what the actuators
        allow: following the reference model on the nominal hull takes 75 N for a 1 m/s surge
        step from rest and 64 N m for a -0.4 -> 0.4 rad/s yaw-rate reversal, inside the limit
        of 100, so the model asks for a response the vessel can really have. (Much faster
        reference models make both controllers mostly saturate, and on a hull lighter than
        nominal a fixed high-gain loop then tracks the command better than any reference
        model: keep ``a_m`` below about twice ``k_v / m``.)
    ``adaptation_rate``
        Dimensionless ``gamma`` of the normalised adaptive law (see :class:`MRACController`),
        1.0. The gain/error loop then oscillates at most at ``a_m sqrt(gamma m_n / m)``, well
        damped, in both channels and whatever the size of the signals; 0 freezes the gains at
        the nominal matching gains.
    ``normalization_fraction``
        ``eps`` of the normaliser ``n^2 = (eps v_full)^2 + v^2 + v_d^2``, 0.1, with ``v_full``
        the nominal speed (yaw rate) at full force (2 m/s, 1.25 rad/s): adaptation fades out
        for signals below ``eps v_full``.
    ``leakage``
        ``nu`` of the e-modification that pulls the gains back to the nominal matching gains in
        proportion to ``|e~|`` (see :class:`MRACController`), 0.1; 0 switches it off.
    ``gain_bound_factor``
        ``f > 1``, 3.0: each gain is kept by projection between the matching gains of the plants
        whose mass (inertia) and drag lie within a factor ``f`` of nominal (see
        :meth:`MRACController.gain_bounds`).
    ``saturation_feedback``
        Feed the saturation deficit into the reference model (see :class:`MRACController`),
        true.
    """

    surge_ref_rate_rps: float
    yaw_ref_rate_rps: float
    adaptation_rate: float
    normalization_fraction: float
    leakage: float
    gain_bound_factor: float
    saturation_feedback: bool

    def __post_init__(self) -> None:
        _check("mrac", "surge_ref_rate_rps", self.surge_ref_rate_rps, 0.0, strict=True)
        _check("mrac", "yaw_ref_rate_rps", self.yaw_ref_rate_rps, 0.0, strict=True)
        _check("mrac", "adaptation_rate", self.adaptation_rate, 0.0, strict=False)
        _check("mrac", "normalization_fraction", self.normalization_fraction, 0.0, strict=True)
        _check("mrac", "leakage", self.leakage, 0.0, strict=False)
        _check("mrac", "gain_bound_factor", self.gain_bound_factor, 1.0, strict=True)
        if not isinstance(self.saturation_feedback, bool):
            raise ScenarioError(
                "inner_loop.mrac.saturation_feedback: expected true or false, "
                f"got {self.saturation_feedback!r}"
            )


# --------------------------------------------------------------------------------------------
# PI tuning (the controller: seahelm.control.pi_baseline)


@dataclass(frozen=True, slots=True)
class PIParams:
    """Tuning of :class:`PIController` (scenario: ``control.inner_loop.pi``).

    ``surge_ref_rate_rps``, ``yaw_ref_rate_rps``: the closed-loop speed ``a_m`` (1/s); the
    scenario's defaults equal the MRAC's reference-model poles, which is what makes the
    comparison fair. ``antiwindup_gain``: back-calculation gain ``k_aw`` (1/s) with which the
    integrator is pulled back by the saturation deficit.
    """

    surge_ref_rate_rps: float
    yaw_ref_rate_rps: float
    antiwindup_gain: float

    def __post_init__(self) -> None:
        _check("pi", "surge_ref_rate_rps", self.surge_ref_rate_rps, 0.0, strict=True)
        _check("pi", "yaw_ref_rate_rps", self.yaw_ref_rate_rps, 0.0, strict=True)
        _check("pi", "antiwindup_gain", self.antiwindup_gain, 0.0, strict=False)
