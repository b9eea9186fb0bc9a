"""Vessel models of the simulator: generalized force in, motion out, fixed-step RK4.

Two models share one state ``(x_world_m, y_world_m, yaw_rad, surge_mps, sway_mps, yaw_rate_rps)``:

``rigid-body-3dof`` (default, as Gemini's Unity rigid body with linear and angular drag)::

    m (u' - v r) = -d_u u_r + X          u_r, v_r: velocity relative to the water
    m (v' + u r) = -d_v v_r + Y
    I_z r'       = -d_r r   + N

``surge-yaw`` (the report's eq. 16, the model the inner loop is designed for)::

    m u'   = -k_v u_r + u_f,     I omega' = -k_w omega + u_tau,     no sway through the water

Kinematics for both: p_world' = R(psi) [u, v] (over ground; the current is added to the
velocity through the water), psi' = r. Forces are clamped to +-``force_limit`` (Njord's
``/force_control`` limit of 100) before they act.

Default parameters describe a 3 m, 150 kg survey boat: top speed 2 m/s at full thrust,
cruise 1 m/s at half thrust, surge time constant m/d_u = 3 s, yaw time constant I_z/d_r = 0.75 s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

__all__ = [
    "VESSEL_MODELS",
    "VesselParams",
    "VesselState",
    "clamp_force",
    "step_vessel",
]


class VesselState(NamedTuple):
    """True state of the vessel: pose in the world, velocity over ground in the body frame."""

    x_world_m: float
    y_world_m: float
    yaw_rad: float
    surge_mps: float
    sway_mps: float
    yaw_rate_rps: float


@dataclass(frozen=True, slots=True)
class VesselParams:
    """Physical parameters (SI). ``model`` selects the equations of motion (scenario:
    ``vessel``)."""

    model: str
    length_m: float
    width_m: float
    mass_kg: float
    yaw_inertia_kgm2: float
    surge_drag_nspm: float
    sway_drag_nspm: float
    yaw_drag_nmsprad: float
    force_limit: float


VESSEL_MODELS = ("rigid-body-3dof", "surge-yaw")


def clamp_force(value: float, limit: float) -> float:
    """Clamp one generalized-force component to [-limit, limit] (NaN counts as zero)."""
    if value != value:  # NaN: a broken command must not propagate into the physics
        return 0.0
    return max(-limit, min(limit, value))


def _derivative(
    s: VesselState,
    surge_force: float,
    sway_force: float,
    yaw_moment: float,
    current_east_mps: float,
    current_north_mps: float,
    p: VesselParams,
) -> VesselState:
    c, sn = math.cos(s.yaw_rad), math.sin(s.yaw_rad)
    # current expressed in the body frame
    uc = c * current_east_mps + sn * current_north_mps
    vc = -sn * current_east_mps + c * current_north_mps
    u, v, r = s.surge_mps, s.sway_mps, s.yaw_rate_rps
    m = p.mass_kg
    if p.model == "surge-yaw":
        du = (-p.surge_drag_nspm * (u - uc) + surge_force) / m
        # no sway through the water: the body moves sideways only with the current
        return VesselState(
            c * u - sn * vc,
            sn * u + c * vc,
            r,
            du,
            0.0,
            (-p.yaw_drag_nmsprad * r + yaw_moment) / p.yaw_inertia_kgm2,
        )
    du = v * r + (-p.surge_drag_nspm * (u - uc) + surge_force) / m
    dv = -u * r + (-p.sway_drag_nspm * (v - vc) + sway_force) / m
    dr = (-p.yaw_drag_nmsprad * r + yaw_moment) / p.yaw_inertia_kgm2
    return VesselState(c * u - sn * v, sn * u + c * v, r, du, dv, dr)


def step_vessel(
    s: VesselState,
    surge_force: float,
    sway_force: float,
    yaw_moment: float,
    dt_s: float,
    p: VesselParams,
    current_east_mps: float = 0.0,
    current_north_mps: float = 0.0,
) -> VesselState:
    """Advance the vessel by ``dt_s`` with one classical RK4 step, forces held constant.

    The forces are the total generalized force on the hull (actuators already clamped with
    :func:`clamp_force`, plus any environmental force in body axes). In the surge-yaw model
    the sway state stays the sway over ground caused by the current.
    """
    args = (surge_force, sway_force, yaw_moment, current_east_mps, current_north_mps, p)
    k1 = _derivative(s, *args)
    s2 = VesselState(*(a + 0.5 * dt_s * b for a, b in zip(s, k1, strict=True)))
    k2 = _derivative(s2, *args)
    s3 = VesselState(*(a + 0.5 * dt_s * b for a, b in zip(s, k2, strict=True)))
    k3 = _derivative(s3, *args)
    s4 = VesselState(*(a + dt_s * b for a, b in zip(s, k3, strict=True)))
    k4 = _derivative(s4, *args)
    out = VesselState(
        *(
            a + dt_s / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
            for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4, strict=True)
        )
    )
    if p.model == "surge-yaw":
        c, sn = math.cos(out.yaw_rad), math.sin(out.yaw_rad)
        out = out._replace(sway_mps=-sn * current_east_mps + c * current_north_mps)
    return out._replace(yaw_rad=(out.yaw_rad + math.pi) % (2.0 * math.pi) - math.pi)
