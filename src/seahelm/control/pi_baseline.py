"""The PI baseline of the inner velocity loop (report IV-D), pole placement on eq. 16."""

from __future__ import annotations

import math
from typing import Any, ClassVar, NamedTuple, Self

from seahelm.control.inner_loop import InnerLoopOutput, NominalModel, PIParams, clamp

__all__ = ["PIController", "PIState"]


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
    u_sat = clamp(u, limit)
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
        integral = clamp(new, limit)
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
