from __future__ import annotations

import math
from dataclasses import replace

import pytest

from seahelm.parameters import vessel_params
from seahelm.schema.world import Vessel
from seahelm.sim.vessel import VesselState, clamp_force, step_vessel

REST = VesselState(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize("model", ["rigid-body-3dof", "surge-yaw"])
def test_steady_surge_speed_is_force_over_drag(model: str) -> None:
    p = replace(vessel_params(Vessel()), model=model)
    s = REST
    for _ in range(int(60 / 0.05)):
        s = step_vessel(s, 50.0, 0.0, 0.0, 0.05, p)
    assert s.surge_mps == pytest.approx(50.0 / p.surge_drag_nspm, rel=1e-6)
    assert s.x_world_m > 50.0 and abs(s.y_world_m) < 1e-9


def test_rk4_matches_first_order_solution() -> None:
    p = replace(vessel_params(Vessel()), model="surge-yaw")
    s = REST
    for _ in range(100):
        s = step_vessel(s, 0.0, 0.0, 20.0, 0.05, p)
    tau = p.yaw_inertia_kgm2 / p.yaw_drag_nmsprad
    exact = 20.0 / p.yaw_drag_nmsprad * (1 - math.exp(-5.0 / tau))
    assert s.yaw_rate_rps == pytest.approx(exact, rel=1e-6)


def test_current_drifts_vessel_at_rest() -> None:
    for model in ("rigid-body-3dof", "surge-yaw"):
        s = REST
        for _ in range(int(200 / 0.05)):
            s = step_vessel(
                s, 0.0, 0.0, 0.0, 0.05, replace(vessel_params(Vessel()), model=model), 0.0, 0.3
            )
        assert s.y_world_m / 200.0 == pytest.approx(0.3, rel=0.05)


def test_turning_rigid_body_drifts_sideways() -> None:
    s = REST._replace(surge_mps=1.5)
    for _ in range(200):
        s = step_vessel(s, 75.0, 0.0, 40.0, 0.05, vessel_params(Vessel()))
    assert s.yaw_rate_rps > 0.3
    assert abs(s.sway_mps) > 0.01  # Coriolis coupling: sway appears in a turn


def test_clamp_force() -> None:
    assert clamp_force(250.0, 100.0) == 100.0
    assert clamp_force(-250.0, 100.0) == -100.0
    assert clamp_force(float("nan"), 100.0) == 0.0
