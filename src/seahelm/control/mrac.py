"""Direct model-reference adaptive control of the inner velocity loop (report IV-D, eq. 16-17)."""

from __future__ import annotations

import math
from typing import Any, ClassVar, NamedTuple, Self

from seahelm.control.inner_loop import InnerLoopOutput, MRACParams, NominalModel, clamp

__all__ = ["MRACController", "MRACState"]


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
    u_sat = clamp(u, limit)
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
