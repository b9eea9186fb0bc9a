"""The signs of Njord's /force_control and /nav/twist, one test per channel and side, checked
against what the other side defines: SNAME's axes (y to starboard, n and r about the downward
axis) and the heading of /nav/pose (degrees clockwise from north), both independent of
seahelm's internal frame."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from seahelm.errors import ScenarioError
from seahelm.geometry import GeodeticOrigin, yaw_from_heading_deg
from seahelm.interface import (
    NJORD,
    BoundarySigns,
    body_force,
    body_velocity,
    force_message,
    twist_message,
)
from seahelm.messages import GeneralizedForce, Header, Odometry
from seahelm.nodes import FORCE, GROUND_TRUTH, POSE, STATE, TWIST
from seahelm.nodes.fusion import FusionNode
from seahelm.nodes.simulator import SensorsNode, VesselSimNode
from seahelm.parameters import environment_params, fusion_params, sensor_params, vessel_params
from seahelm.runtime.executor import Executor
from seahelm.runtime.node import Inputs, Node, Step
from seahelm.scenario import parse_scenario
from seahelm.schema.fusion import Fusion
from seahelm.schema.sensors import Sensors
from seahelm.schema.world import Environment, Vessel
from seahelm.sim.vessel import VesselState

ORIGIN = GeodeticOrigin(63.4389, 10.3990, 0.0)
HEADING_DEG = 0.0  # bow north: starboard is east


class _Thruster(Node[None]):
    """Publishes one constant /force_control message, as a joystick or bridge would."""

    def __init__(self, force: GeneralizedForce) -> None:
        self.name, self.rate_hz, self.force = "thruster", 20.0, force
        self.inputs, self.outputs = {}, {FORCE: GeneralizedForce}

    def initial_state(self, rng: np.random.Generator) -> None:
        return None

    def step(self, t_s: float, state: None, inputs: Inputs) -> Step[None]:
        return Step(None, {FORCE: self.force})


class _Tap(Node[list[object]]):
    def __init__(self, topics: tuple[str, ...], kinds: tuple[type, ...]) -> None:
        self.name, self.rate_hz = "tap", 20.0
        self.inputs, self.outputs = dict(zip(topics, kinds, strict=True)), {}
        self.seen: dict[str, list[object]] = {t: [] for t in topics}

    def initial_state(self, rng: np.random.Generator) -> list[object]:
        return []

    def step(self, t_s: float, state: list[object], inputs: Inputs) -> Step[list[object]]:
        for topic in self.inputs:
            self.seen[topic] += inputs.new[topic]
        return Step(state)


def _drive(force: GeneralizedForce, signs: BoundarySigns, seconds: float = 8.0) -> _Tap:
    """The built-in simulator under a constant ``force``: what /nav/pose, /nav/twist say."""
    from seahelm.messages import PoseStamped, TwistStamped

    tap = _Tap((POSE, TWIST, GROUND_TRUTH), (PoseStamped, TwistStamped, Odometry))
    start = VesselState(0.0, 0.0, yaw_from_heading_deg(HEADING_DEG), 0.0, 0.0, 0.0)
    nodes: list[Node[object]] = [
        _Thruster(force),
        VesselSimNode(
            vessel_params(Vessel()), environment_params(Environment()), start, signs=signs
        ),
        SensorsNode(
            replace(
                sensor_params(Sensors(), ORIGIN, NJORD),
                gnss_noise_std_m=0.0,
                gnss_bias_walk_m_per_sqrt_s=0.0,
                heading_noise_std_deg=0.0,
                velocity_noise_std_mps=0.0,
                yaw_rate_noise_std_rps=0.0,
                signs=signs,
            )
        ),
        tap,
    ]
    Executor(nodes, seed=0).run(seconds)
    return tap


def _headings(tap: _Tap) -> list[float]:
    return [m.position.z for m in tap.seen[POSE]]  # type: ignore[attr-defined]


def _unwrapped_turn_deg(tap: _Tap) -> float:
    h = np.unwrap(np.radians(_headings(tap)))
    return float(np.degrees(h[-1] - h[0]))


@pytest.mark.parametrize(("side", "turn"), [("starboard", +1.0), ("port", -1.0)])
def test_a_positive_n_turns_the_bow_to_the_side_set(side: str, turn: float) -> None:
    """Njord's default: positive n turns the bow to starboard, the heading increasing."""
    tap = _drive(GeneralizedForce(n=50.0), BoundarySigns(force_n=side))  # type: ignore[arg-type]
    assert turn * _unwrapped_turn_deg(tap) > 5.0


@pytest.mark.parametrize(("side", "east"), [("starboard", +1.0), ("port", -1.0)])
def test_a_positive_y_pushes_the_hull_to_the_side_set(side: str, east: float) -> None:
    """Bow north, starboard is east: a positive y moves the vessel east under SNAME."""
    tap = _drive(GeneralizedForce(y=80.0), BoundarySigns(force_y=side))  # type: ignore[arg-type]
    lons = [m.position.y for m in tap.seen[POSE]]  # type: ignore[attr-defined]
    moved_east_m = ORIGIN.to_enu(63.4389, lons[-1])[0] - ORIGIN.to_enu(63.4389, lons[0])[0]
    assert east * moved_east_m > 0.5
    assert abs(_unwrapped_turn_deg(tap)) < 1.0  # sway alone does not turn it


@pytest.mark.parametrize(("side", "sign"), [("starboard", +1.0), ("port", -1.0)])
def test_twist_yaw_rate_is_positive_turning_to_the_side_set(side: str, sign: float) -> None:
    tap = _drive(GeneralizedForce(n=50.0), BoundarySigns(twist_yaw_rate=side))  # type: ignore[arg-type]
    assert _unwrapped_turn_deg(tap) > 5.0  # turning to starboard (n's sign is Njord's)
    rates = [m.twist.angular.z for m in tap.seen[TWIST]]  # type: ignore[attr-defined]
    assert sign * rates[-1] > 0.05


@pytest.mark.parametrize(("side", "sign"), [("starboard", +1.0), ("port", -1.0)])
def test_twist_sway_is_positive_moving_to_the_side_set(side: str, sign: float) -> None:
    tap = _drive(GeneralizedForce(y=80.0), BoundarySigns(twist_y=side))  # type: ignore[arg-type]
    sways = [m.twist.linear.y for m in tap.seen[TWIST]]  # type: ignore[attr-defined]
    assert sign * sways[-1] > 0.05  # moving to starboard (y's sign is Njord's)


def test_the_fusion_reads_a_starboard_turn_as_a_clockwise_yaw_rate() -> None:
    """SNAME's positive r (to starboard) is seahelm's negative (counter-clockwise) yaw rate."""
    fusion = FusionNode(ORIGIN, fusion_params(Fusion(), Sensors()), signs=NJORD)
    tap = _drive(GeneralizedForce(n=50.0), NJORD)
    state = fusion.initial_state(np.random.default_rng(0))
    pose, twist = tap.seen[POSE], tap.seen[TWIST]
    out = fusion.step(8.0, state, Inputs({POSE: tuple(pose), TWIST: tuple(twist)}, {}))  # type: ignore[arg-type]
    est = out.outputs[STATE]
    truth = tap.seen[GROUND_TRUTH][-1]
    assert truth.yaw_rate_rps < -0.05  # type: ignore[attr-defined]
    assert est.yaw_rate_rps == pytest.approx(truth.yaw_rate_rps, abs=0.02)  # type: ignore[attr-defined]


@pytest.mark.parametrize("signs", [NJORD, BoundarySigns("port", "port", "port", "port")])
def test_conversions_invert_each_other(signs: BoundarySigns) -> None:
    msg = force_message(12.5, -3.25, 7.0, signs)
    assert body_force(msg, signs) == (12.5, -3.25, 7.0)
    twist = twist_message(Header(0.0), 1.5, 0.25, -0.125, signs)
    assert body_velocity(twist, signs) == (1.5, 0.25, -0.125)


def test_njords_force_is_sname() -> None:
    msg = force_message(0.1, 1.0, 2.0, NJORD)  # to port, counter-clockwise
    assert (msg.x, msg.y, msg.n) == (0.1, -1.0, -2.0)  # SNAME: y to starboard, n clockwise


def test_the_scenario_sets_the_signs_and_refuses_a_third_side() -> None:
    base = {"name": "s", "duration_s": 1, "mission": {"waypoints": [{"east_m": 1, "north_m": 1}]}}
    assert parse_scenario(base, "s.yaml").interface == NJORD
    flipped = parse_scenario({**base, "interface": {"twist_yaw_rate": "port"}}, "s.yaml")
    assert flipped.interface == BoundarySigns(twist_yaw_rate="port")
    with pytest.raises(ScenarioError, match=r"s.yaml: interface\.force_n: expected 'starboard'"):
        parse_scenario({**base, "interface": {"force_n": "up"}}, "s.yaml")
    with pytest.raises(ScenarioError, match=r"s.yaml: interface\.forc_n: expected no such field"):
        parse_scenario({**base, "interface": {"forc_n": "port"}}, "s.yaml")
