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

import difflib
import math
from collections.abc import Iterable
from dataclasses import dataclass, fields
from typing import Any, ClassVar, Generic, NamedTuple, Protocol, Self, TypeGuard, TypeVar

from seahelm.errors import ScenarioError, UnknownNameError

__all__ = [
    "INNER_LOOP_CONTROLLERS",
    "InnerLoopController",
    "InnerLoopOutput",
    "MRACController",
    "MRACParams",
    "MRACState",
    "NominalModel",
    "PIController",
    "PIParams",
    "PIState",
    "make_inner_loop",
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

    def initial_state(self) -> S:
        """State of a controller that has not run yet (vessel at rest)."""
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


def _clamp(value: float, limit: float) -> float:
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
# MRAC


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


class MRACState(NamedTuple):
    """MRAC state: reference-model outputs and the four adaptive gains of eq. 17."""

    surge_ref_mps: float
    yaw_rate_ref_rps: float
    k11: float
    k12: float
    k21: float
    k22: float


class _Channel(NamedTuple):
    """Precomputed constants of one MRAC channel."""

    a_m: float  # reference-model pole
    inv_mass: float  # 1 / nominal mass (inertia), for the saturation deficit
    rate: float  # gamma a_m^2 m_n: numerator of the normalised adaptive law
    n0_sq: float  # (eps v_full)^2
    leak: float  # nu v_full / (m_n a_m): e-modification gain per unit |e~|
    k1_0: float  # nominal matching gains, where the e-modification pulls
    k2_0: float
    k1_lo: float
    k1_hi: float
    k2_lo: float
    k2_hi: float


def _mrac_channel(
    ch: _Channel,
    ref: float,
    k1: float,
    k2: float,
    cmd: float,
    meas: float,
    dt: float,
    limit: float,
    sat_feedback: bool,
) -> tuple[float, float, float, float, bool]:
    """One MRAC channel: returns (clamped force, new ref, new k1, new k2, saturated)."""
    if not math.isfinite(cmd) or not math.isfinite(meas):
        # documented fallback: no force, hold the gains, restart the reference model from the
        # measured velocity (or hold it when the measurement itself is broken)
        return 0.0, (meas if math.isfinite(meas) else ref), k1, k2, False
    u = k1 * meas + k2 * cmd  # eq. 17
    u_sat = _clamp(u, limit)
    saturated = u_sat != u
    if dt > 0.0:
        err = ref - meas  # e~ = v_m - v
        g = ch.rate / (ch.n0_sq + meas * meas + cmd * cmd)  # c / n^2
        leak = ch.leak * (err if err >= 0.0 else -err)  # e-modification: nu' |e~|
        g1 = g * (meas * err - leak * (k1 - ch.k1_0))  # k1' = c (v e~ - ...) / n^2
        g2 = g * (cmd * err - leak * (k2 - ch.k2_0))  # k2' = c (v_d e~ - ...) / n^2
        if saturated:
            # do not adapt in the direction that asks for even more force
            if g1 * meas * u > 0.0:
                g1 = 0.0
            if g2 * cmd * u > 0.0:
                g2 = 0.0
        # projection: an update that would push a gain out of its box is zeroed
        # (discrete form: clip at the bound; a gain outside may only move back in)
        k1n = k1 + dt * g1
        if k1n > ch.k1_hi and g1 > 0.0:
            k1n = max(k1, ch.k1_hi)
        elif k1n < ch.k1_lo and g1 < 0.0:
            k1n = min(k1, ch.k1_lo)
        k2n = k2 + dt * g2
        if k2n > ch.k2_hi and g2 > 0.0:
            k2n = max(k2, ch.k2_hi)
        elif k2n < ch.k2_lo and g2 < 0.0:
            k2n = min(k2, ch.k2_lo)
        dref = ch.a_m * (cmd - ref)
        if sat_feedback:
            dref += (u_sat - u) * ch.inv_mass
        ref += dt * dref
        k1, k2 = k1n, k2n
    return u_sat, ref, k1, k2, saturated


class MRACController:
    """Direct MRAC for the two first-order channels of eq. 16 (Ioannou & Sun), eq. 17.

    Per channel (surge shown; yaw is the same with ``I``, ``k_w``, ``omega`` and ``k21, k22``):

    Reference model::

        v_m' = a_m (v_d - v_m) + (u_sat - u) / m_n          (second term: saturation feedback)

    Control law (eq. 17)::

        u = k11 v + k12 v_d,      u_f = clamp(u, +-force_limit)

    Matching conditions: with ``k11* = k_v - m a_m`` and ``k12* = m a_m`` the plant of eq. 16
    becomes the reference model. The gains start from the matching gains of the nominal model.

    Adaptive law (gradient law of the Lyapunov design, normalised, with e-modification)::

        e~    = v_m - v
        k11'  = c (v   e~ - nu' |e~| (k11 - k11*_n)) / n^2
        k12'  = c (v_d e~ - nu' |e~| (k12 - k12*_n)) / n^2
        c     = gamma a_m^2 m_n,   n^2 = (eps v_full)^2 + v^2 + v_d^2,   nu' = nu v_full / (m_n a_m)

    with ``k1*_n, k2*_n`` the nominal matching gains. Without the ``nu'`` terms this is eq. 17's
    adaptation ``k11' = c11 v e~``, ``k12' = c12 v_d e~`` with a normalised ``c``.

    Error and reference model: the report writes the error as ``v_d - v``, i.e. it takes the
    command itself as the reference model (an infinitely fast one). After a step of the
    command that error is large whatever the gains, because no finite force makes the
    velocity jump, and the adaptation misreads it as wrong gains. The standard form used here
    asks the plant for a response it can have (``v_m``), so ``e~`` is only the part of the
    error caused by wrong gains; as it goes to zero, ``v`` follows ``v_m`` and hence ``v_d``
    with the time constant ``1 / a_m``, whatever the true mass and drag.

    Normalisation: the rate is scaled by the nominal mass (inertia) ``m_n``, because the
    gains are forces per velocity of that size, by ``a_m^2`` and by ``1 / n^2``, which removes
    the size of the signals. The gain/error loop then has a natural frequency of at most
    ``a_m sqrt(gamma m_n / m)`` in both channels, so one default ``gamma`` fits both. The
    adaptive laws are integrated by forward Euler with the step's ``dt_s``.

    e-modification: measurement noise enters both the regressor ``v`` and the error ``e~``, so
    their product has a negative mean ``-sigma^2`` and, with no command to excite the loop,
    ``k11`` drifts to ever higher feedback gain (to the projection bound within minutes with
    0.03 m/s of noise). The ``nu' |e~|`` leakage towards the nominal gains balances that drift
    near the nominal gains and vanishes as ``e~`` does, so it costs nothing in noise-free
    tracking.

    Gain bounds (projection): ``k11`` in ``[k_v / f - m a_m f, k_v f - m a_m / f]`` and
    ``k12`` in ``[m a_m / f, m a_m f]`` with the nominal ``m``, ``k_v`` and
    ``f = gain_bound_factor``: the matching gains of every plant whose mass and drag are within
    a factor ``f`` of nominal. An update that would leave the box is zeroed (a gain already
    outside, which cannot happen from the initial state, may only move back in).

    Actuator saturation, handled twice:

    * the deficit ``u_sat - u`` (scaled by ``1 / m_n``) is fed into the reference model, so
      that while the actuator is at its limit ``v_m`` slows down to what the limited force can
      do and the error ``e~`` stays the error caused by the gains, not by the actuator (the
      usual reference-model modification of MRAC under input constraints; switch it off with
      ``saturation_feedback=False``). After a long saturation the vessel then rejoins a
      reachable command much sooner than with a reference model that ran far ahead;
    * while saturated, a gain update that would deepen the saturation (ask for more ``|u|``)
      is frozen; updates that reduce the demand go on.
    """

    __slots__ = ("_limit", "_sat_feedback", "_surge", "_yaw", "nominal", "params")
    params_type: ClassVar[type[MRACParams]] = MRACParams

    @classmethod
    def create(cls, nominal: NominalModel, **params: Any) -> Self:
        """Controller for ``nominal`` with :class:`MRACParams` built from ``params``."""
        return cls(nominal, MRACParams(**params))

    def __init__(self, nominal: NominalModel, params: MRACParams):
        self.nominal = nominal
        self.params = params
        n, p = self.nominal, self.params
        self._limit = n.force_limit
        self._sat_feedback = p.saturation_feedback
        self._surge = self._channel(n.mass_kg, n.surge_drag_nspm, p.surge_ref_rate_rps)
        self._yaw = self._channel(n.yaw_inertia_kgm2, n.yaw_drag_nmsprad, p.yaw_ref_rate_rps)

    def _channel(self, m: float, d: float, a_m: float) -> _Channel:
        p, f = self.params, self.params.gain_bound_factor
        v_full = self.nominal.force_limit / d
        return _Channel(
            a_m=a_m,
            inv_mass=1.0 / m,
            rate=p.adaptation_rate * a_m * a_m * m,
            n0_sq=(p.normalization_fraction * v_full) ** 2,
            leak=p.leakage * v_full / (m * a_m),
            k1_0=d - m * a_m,
            k2_0=m * a_m,
            k1_lo=d / f - m * a_m * f,
            k1_hi=d * f - m * a_m / f,
            k2_lo=m * a_m / f,
            k2_hi=m * a_m * f,
        )

    def matching_gains(self) -> tuple[float, float, float, float]:
        """Matching gains ``(k11*, k12*, k21*, k22*)`` of the nominal model (initial gains)."""
        n, p = self.nominal, self.params
        a_u, a_r = p.surge_ref_rate_rps, p.yaw_ref_rate_rps
        return (
            n.surge_drag_nspm - n.mass_kg * a_u,
            n.mass_kg * a_u,
            n.yaw_drag_nmsprad - n.yaw_inertia_kgm2 * a_r,
            n.yaw_inertia_kgm2 * a_r,
        )

    def gain_bounds(self) -> tuple[tuple[float, float], ...]:
        """``((k11_lo, k11_hi), (k12_lo, k12_hi), (k21_lo, k21_hi), (k22_lo, k22_hi))``."""
        u, r = self._surge, self._yaw
        return ((u.k1_lo, u.k1_hi), (u.k2_lo, u.k2_hi), (r.k1_lo, r.k1_hi), (r.k2_lo, r.k2_hi))

    def initial_state(self, surge_mps: float = 0.0, yaw_rate_rps: float = 0.0) -> MRACState:
        """Nominal matching gains; the reference model starts at the given (measured) velocity."""
        k11, k12, k21, k22 = self.matching_gains()
        return MRACState(surge_mps, yaw_rate_rps, k11, k12, k21, k22)

    def step(
        self,
        state: MRACState,
        surge_cmd_mps: float,
        yaw_rate_cmd_rps: float,
        surge_mps: float,
        yaw_rate_rps: float,
        dt_s: float,
    ) -> InnerLoopOutput[MRACState]:
        """One control period (forces clamped; see the module docstring for the fallbacks)."""
        dt = dt_s if (dt_s > 0.0 and dt_s < math.inf) else 0.0
        f_u, ref_u, k11, k12, sat_u = _mrac_channel(
            self._surge, state.surge_ref_mps, state.k11, state.k12,
            surge_cmd_mps, surge_mps, dt, self._limit, self._sat_feedback,
        )  # fmt: skip
        f_r, ref_r, k21, k22, sat_r = _mrac_channel(
            self._yaw, state.yaw_rate_ref_rps, state.k21, state.k22,
            yaw_rate_cmd_rps, yaw_rate_rps, dt, self._limit, self._sat_feedback,
        )  # fmt: skip
        return InnerLoopOutput(
            MRACState(ref_u, ref_r, k11, k12, k21, k22),
            f_u,
            f_r,
            sat_u or sat_r,
            state.surge_ref_mps,
            state.yaw_rate_ref_rps,
            (state.k11, state.k12, state.k21, state.k22),
        )


# --------------------------------------------------------------------------------------------
# PI baseline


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


class PIState(NamedTuple):
    """PI state: the integral terms (already in N and N m)."""

    surge_integral_n: float
    yaw_integral_nm: float


def _pi_channel(
    kp: float,
    ki: float,
    ff: float,
    k_aw: float,
    integral: float,
    cmd: float,
    meas: float,
    dt: float,
    limit: float,
) -> tuple[float, float, bool]:
    """One PI channel: returns (clamped force, new integral, saturated)."""
    if not math.isfinite(cmd) or not math.isfinite(meas):
        return 0.0, integral, False  # documented fallback: no force, hold the integrator
    err = cmd - meas
    u = ff * cmd + kp * err + integral
    u_sat = _clamp(u, limit)
    saturated = u_sat != u
    if dt > 0.0:
        d_int = ki * err
        if saturated and d_int * u > 0.0:
            d_int = 0.0  # conditional integration: never integrate deeper into the limit
        new = integral + dt * d_int
        if saturated:
            # back-calculation: bleed the integrator by the deficit, but only back towards
            # zero: it must unwind the integral, not cancel the drag feedforward of a command
            # the vessel cannot reach (which would leave it far too low when the command drops)
            bled = new + dt * k_aw * (u_sat - u)
            new = max(bled, 0.0) if new > 0.0 else (min(bled, 0.0) if new < 0.0 else new)
        # the integral term alone never needs to exceed the actuator range
        integral = _clamp(new, limit)
    return u_sat, integral, saturated


class PIController:
    """PI baseline with nominal drag feedforward, pole placement on the nominal model.

    Per channel (surge shown, yaw alike)::

        u = k_v v_d + Kp (v_d - v) + Ki integral(v_d - v),     u_f = clamp(u, +-force_limit)

    On the nominal plant of eq. 16 the feedforward cancels the drag in steady state and the
    error ``e = v_d - v`` obeys ``m e'' + (k_v + Kp) e' + Ki e = m v_d''``. The gains place both
    closed-loop poles at ``-a_m / 2`` (critically damped)::

        Kp = m a_m - k_v,     Ki = m a_m^2 / 4

    which gives the same closed-loop speed as the MRAC reference model ``a_m / (s + a_m)``: the
    same initial error decay ``e' = -a_m e`` after a step and exactly the same integral of the
    squared error for a step, ``1 / (2 a_m)`` (the error of a step is ``(1 - a_m t / 2)
    exp(-a_m t / 2)``, which even rises faster, 63 % at ``0.8 / a_m``, at the price of 13.5 %
    overshoot). On the nominal hull both controllers therefore track equally well and the
    comparison shows only what the adaptation buys under model error.

    Anti-windup: conditional integration (no integration that deepens the saturation) plus
    back-calculation with gain ``antiwindup_gain``; the integral term is also kept within the
    actuator range.
    """

    __slots__ = ("_gains_r", "_gains_u", "_limit", "nominal", "params")
    params_type: ClassVar[type[PIParams]] = PIParams

    @classmethod
    def create(cls, nominal: NominalModel, **params: Any) -> Self:
        """Controller for ``nominal`` with :class:`PIParams` built from ``params``."""
        return cls(nominal, PIParams(**params))

    def __init__(self, nominal: NominalModel, params: PIParams):
        self.nominal = nominal
        self.params = params
        n, p = self.nominal, self.params
        self._limit = n.force_limit
        self._gains_u = self._design(n.mass_kg, n.surge_drag_nspm, p.surge_ref_rate_rps)
        self._gains_r = self._design(n.yaw_inertia_kgm2, n.yaw_drag_nmsprad, p.yaw_ref_rate_rps)

    @staticmethod
    def _design(m: float, d: float, a_m: float) -> tuple[float, float, float]:
        return m * a_m - d, 0.25 * m * a_m * a_m, d

    def gains(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """``((Kp, Ki, k_v), (Kp, Ki, k_w))`` of the surge and yaw channels."""
        return self._gains_u, self._gains_r

    def initial_state(self, surge_mps: float = 0.0, yaw_rate_rps: float = 0.0) -> PIState:
        """Empty integrators (the velocity arguments exist for symmetry with the MRAC)."""
        del surge_mps, yaw_rate_rps
        return PIState(0.0, 0.0)

    def step(
        self,
        state: PIState,
        surge_cmd_mps: float,
        yaw_rate_cmd_rps: float,
        surge_mps: float,
        yaw_rate_rps: float,
        dt_s: float,
    ) -> InnerLoopOutput[PIState]:
        """One control period (forces clamped; see the module docstring for the fallbacks)."""
        dt = dt_s if (dt_s > 0.0 and dt_s < math.inf) else 0.0
        k_aw = self.params.antiwindup_gain
        kp, ki, ff = self._gains_u
        f_u, i_u, sat_u = _pi_channel(
            kp, ki, ff, k_aw, state.surge_integral_n, surge_cmd_mps, surge_mps, dt, self._limit
        )
        kp, ki, ff = self._gains_r
        f_r, i_r, sat_r = _pi_channel(
            kp, ki, ff, k_aw, state.yaw_integral_nm, yaw_rate_cmd_rps, yaw_rate_rps, dt,
            self._limit,
        )  # fmt: skip
        return InnerLoopOutput(PIState(i_u, i_r), f_u, f_r, sat_u or sat_r)


# --------------------------------------------------------------------------------------------
# Registry


INNER_LOOP_CONTROLLERS: dict[str, type[MRACController] | type[PIController]] = {
    "mrac": MRACController,
    "pi": PIController,
}
"""Inner-loop controllers by name; each class has ``params_type`` and ``create``."""


def make_inner_loop(name: str, nominal: NominalModel, **params: Any) -> InnerLoopController[Any]:
    """Build the inner-loop controller ``name`` (``"mrac"`` or ``"pi"``) for ``nominal``.

    ``params`` are fields of :class:`MRACParams` or :class:`PIParams`. An unknown controller or
    parameter name raises :class:`~seahelm.errors.UnknownNameError` that lists the options
    (and suggests a close match); a bad value raises :class:`~seahelm.errors.ScenarioError`.
    """
    cls = INNER_LOOP_CONTROLLERS.get(name)
    if cls is None:
        options = sorted(INNER_LOOP_CONTROLLERS)
        raise UnknownNameError(
            f"inner loop controller {name!r}: expected one of "
            f"{', '.join(options)}{_did_you_mean(name, options)}"
        )
    allowed = [f.name for f in fields(cls.params_type)]
    for key in params:
        if key not in allowed:
            raise UnknownNameError(
                f"inner loop controller {name!r}: unknown parameter {key!r}, expected one of "
                f"{', '.join(allowed)}{_did_you_mean(key, allowed)}"
            )
    return cls.create(nominal, **params)


def _did_you_mean(name: str, options: Iterable[str]) -> str:
    close = difflib.get_close_matches(name, list(options), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""
