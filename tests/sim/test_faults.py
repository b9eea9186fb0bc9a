"""Sensor faults injected from a scenario (``sensors.faults``): NaN, bias and spike values on
/nav/pose and /nav/twist, written in YAML, no Python."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from seahelm.geometry import GeodeticOrigin
from seahelm.interface import NJORD
from seahelm.messages import Odometry, PoseStamped
from seahelm.nodes import GROUND_TRUTH, POSE, TWIST
from seahelm.nodes.simulator import SensorsNode
from seahelm.parameters import sensor_params
from seahelm.runner import run_scenario
from seahelm.runtime.node import Inputs
from seahelm.scenario import parse_scenario
from seahelm.schema.sensors import Sensors
from seahelm.sim.sensors import SPIKE_PROBABILITY

ORIGIN = GeodeticOrigin(63.4389, 10.3990, 0.0)
TRUTH = Odometry(0.0, 30.0, -20.0, 0.3, 1.0, 0.0, 0.0)


def _messages(
    fault: tuple[str, float, float, str, float], seconds: float = 40.0
) -> dict[str, list]:
    """What a noiseless sensor node sends over ``seconds`` with ``fault``."""
    node = SensorsNode(
        replace(
            sensor_params(Sensors(), ORIGIN, NJORD),
            gnss_noise_std_m=0.0,
            gnss_bias_walk_m_per_sqrt_s=0.0,
            heading_noise_std_deg=0.0,
            velocity_noise_std_mps=0.0,
            yaw_rate_noise_std_rps=0.0,
            faults=(fault,),
        )
    )
    state = node.initial_state(np.random.default_rng(3))
    sent: dict[str, list] = {POSE: [], TWIST: []}
    for k in range(round(seconds * node.rate_hz)):
        t = k / node.rate_hz
        step = node.step(t, state, Inputs({GROUND_TRUTH: (TRUTH,)}, {GROUND_TRUTH: TRUTH}))
        state = step.state
        for topic, msg in step.outputs.items():
            sent[topic].append(msg)
    return sent


def _pose_error_m(msg: PoseStamped) -> float:
    east, north = ORIGIN.to_enu(msg.position.x, msg.position.y)
    return math.hypot(east - TRUTH.x_world_m, north - TRUTH.y_world_m)


def _inside(msgs: list, t0: float = 10.0, t1: float = 30.0) -> tuple[list, list]:
    inside = [m for m in msgs if t0 <= m.header.stamp_s < t1]
    outside = [m for m in msgs if not t0 <= m.header.stamp_s < t1]
    return inside, outside


def test_a_bias_moves_every_fix_in_the_window_east_by_its_size() -> None:
    inside, outside = _inside(_messages((POSE, 10.0, 30.0, "bias", 25.0))[POSE])
    assert len(inside) == 20 * 5  # 5 Hz
    for msg in inside:
        east, north = ORIGIN.to_enu(msg.position.x, msg.position.y)
        assert east - TRUTH.x_world_m == pytest.approx(25.0, abs=1e-3)
        assert north == pytest.approx(TRUTH.y_world_m, abs=1e-3)
    assert max(_pose_error_m(m) for m in outside) < 1e-3


def test_a_spike_throws_about_one_fix_in_five_off_by_its_size() -> None:
    inside, outside = _inside(_messages((POSE, 10.0, 200.0, "spike", 40.0), 210.0)[POSE], 10, 200)
    errors = np.array([_pose_error_m(m) for m in inside])
    spiked = errors > 1.0
    assert np.allclose(errors[spiked], 40.0, atol=1e-3)
    assert abs(spiked.mean() - SPIKE_PROBABILITY) < 0.06  # 950 fixes: 4 standard deviations
    assert max(_pose_error_m(m) for m in outside) < 1e-3


@pytest.mark.parametrize("topic", [POSE, TWIST])
def test_nan_makes_every_value_of_the_window_nan(topic: str) -> None:
    inside, outside = _inside(_messages((topic, 10.0, 30.0, "nan", 0.0))[topic])
    values = (
        (lambda m: (m.position.x, m.position.y, m.position.z))
        if topic == POSE
        else (lambda m: (m.twist.linear.x, m.twist.linear.y, m.twist.angular.z))
    )
    assert inside and all(all(math.isnan(v) for v in values(m)) for m in inside)
    assert all(all(math.isfinite(v) for v in values(m)) for m in outside)


def test_a_twist_bias_adds_to_the_surge() -> None:
    inside, _ = _inside(_messages((TWIST, 10.0, 30.0, "bias", 0.5))[TWIST])
    assert all(m.twist.linear.x == pytest.approx(TRUTH.surge_mps + 0.5) for m in inside)


def test_faults_are_a_scenario_field_and_the_fusion_counts_them() -> None:
    base = {
        "name": "faulty",
        "duration_s": 40,
        "mission": {"waypoints": [{"east_m": 60, "north_m": 0}]},
        "vessel": {"start": {"heading_deg": 90}},
    }
    clean = run_scenario(parse_scenario(base, "faulty.yaml"), perception="oracle").summary
    faulty = {**base, "sensors": {"faults": [{"start_s": 10, "end_s": 20, "kind": "nan"}]}}
    s = run_scenario(parse_scenario(faulty, "faulty.yaml"), perception="oracle").summary
    assert s["fault"] is None and s["collision"] is False
    # every NaN fix of the 10 s at 5 Hz is refused (position and heading), none when clean
    assert s["fusion_rejected"] >= clean["fusion_rejected"] + 2 * 10 * 5
    assert s["fusion_position_rms_m"] < 2.0


def test_a_fault_window_backwards_is_refused() -> None:
    from seahelm.errors import ScenarioError

    data = {
        "name": "x",
        "duration_s": 1,
        "mission": {"waypoints": [{"east_m": 1, "north_m": 0}]},
        "sensors": {"faults": [{"start_s": 5, "end_s": 1, "kind": "bias"}]},
    }
    with pytest.raises(ScenarioError, match=r"sensors.faults.0: expected end_s >= start_s"):
        parse_scenario(data, "x.yaml")
