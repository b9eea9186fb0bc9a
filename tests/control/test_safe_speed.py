"""The safe-speed rule: while perception is silent the surge is capped to what stops the vessel
within the water it last knew to be free, shrinking as it and an unseen boat may close, and the
vessel holds a heading altered to starboard of the one it went blind on."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seahelm.control.safe_speed import SafeSpeedParams, safe_speed_mps
from seahelm.messages import Header, ObstacleArray, Odometry, Twist, TwistStamped, Vector3
from seahelm.nodes import CMD_NOMINAL, CMD_SAFE, OBSTACLES, SAFETY, STATE
from seahelm.nodes.control import SafetyNode
from seahelm.parameters import path_following_params, safety_filter_params
from seahelm.planning.keep_out import KeepOut
from seahelm.runtime.node import Inputs
from seahelm.scenario import PathFollowing
from seahelm.schema.control import Safety

RULE = SafeSpeedParams(blind_after_s=2.0, sight_m=100.0, unseen_speed_mps=1.5, decel_mps2=0.2)


def test_no_cap_while_perception_speaks_or_with_the_rule_off() -> None:
    assert safe_speed_mps(1.9, 2.0, RULE) == math.inf
    assert safe_speed_mps(1e6, 2.0, SafeSpeedParams(blind_after_s=0.0)) == math.inf


@pytest.mark.parametrize("blind_s", [5.0, 12.0, 20.0, 27.0])
def test_the_capped_speed_stops_within_the_water_left_free(blind_s: float) -> None:
    """Braking at decel from the cap covers v^2 / (2 a): exactly the free distance left."""
    cap = safe_speed_mps(blind_s, 2.0, RULE)
    free_m = RULE.sight_m - (2.0 + RULE.unseen_speed_mps) * blind_s
    assert cap**2 / (2.0 * RULE.decel_mps2) == pytest.approx(free_m)
    assert safe_speed_mps(blind_s + 1.0, 2.0, RULE) < cap  # it only tightens while blind


def test_blind_long_enough_the_vessel_stops() -> None:
    assert safe_speed_mps(RULE.sight_m / 3.5 + 0.1, 2.0, RULE) == 0.0


def _node(rule: SafeSpeedParams) -> SafetyNode:
    """The safety node with the default filter and follower, and ``rule``."""
    return SafetyNode(
        safety_filter_params(Safety()),
        path_following_params(PathFollowing()),
        KeepOut(0.6, 3.0),
        safe_speed=rule,
    )


def _node_command(sensed_s: float | None, t_s: float) -> tuple[float, float | None]:
    node = _node(RULE)
    state = node.initial_state(np.random.default_rng(0))
    est = Odometry(t_s, 0.0, 0.0, 0.0, 1.5, 0.0, 0.0)
    nominal = TwistStamped(Header(t_s), Twist(Vector3(1.5, 0.0, 0.0), Vector3()))
    latest = {STATE: est, CMD_NOMINAL: nominal, OBSTACLES: ObstacleArray(t_s, (), sensed_s)}
    out = node.step(t_s, state, Inputs({k: (v,) for k, v in latest.items()}, latest)).outputs
    return out[CMD_SAFE].twist.linear.x, out[SAFETY].speed_cap_mps


def test_the_safety_node_caps_the_surge_while_perception_is_silent() -> None:
    assert _node_command(sensed_s=99.8, t_s=100.0) == (1.5, None)  # seeing: the nominal
    surge, cap = _node_command(sensed_s=72.5, t_s=100.0)  # 27.5 s blind: 3.75 m free
    assert cap is not None and surge == pytest.approx(cap) and cap < 1.5
    surge, cap = _node_command(sensed_s=None, t_s=100.0)  # never saw: not a metre is known
    assert surge == pytest.approx(0.0, abs=1e-9) and cap == 0.0


def _blind_steps(
    yaws_rad: list[float], nominal_yaw_rate_rps: float, rule: SafeSpeedParams = RULE
) -> list[float]:
    """The safety node's yaw-rate command at each of ``yaws_rad``, one step each, 27.5 s after
    the last perception update: blind throughout."""
    node = _node(rule)
    state = node.initial_state(np.random.default_rng(0))
    out = []
    for k, yaw in enumerate(yaws_rad):
        t_s = 100.0 + 0.1 * k
        est = Odometry(t_s, 0.0, 0.0, yaw, 0.0, 0.0, 0.0)
        nominal = TwistStamped(
            Header(t_s), Twist(Vector3(1.0, 0.0, 0.0), Vector3(0.0, 0.0, nominal_yaw_rate_rps))
        )
        latest = {STATE: est, CMD_NOMINAL: nominal, OBSTACLES: ObstacleArray(t_s, (), 72.5)}
        step = node.step(t_s, state, Inputs({k_: (v,) for k_, v in latest.items()}, latest))
        state = step.state
        out.append(step.outputs[CMD_SAFE].twist.angular.z)
    return out


def test_blind_the_vessel_turns_to_starboard_and_holds_that_heading() -> None:
    held = -math.radians(RULE.blind_alteration_deg)  # the heading went blind on: 0
    first, on_it, past = _blind_steps([0.0, held, held - 0.2], nominal_yaw_rate_rps=0.3)
    assert first < 0.0  # to starboard (counter-clockwise positive), whatever the nominal asks
    assert first == pytest.approx(RULE.blind_heading_gain_per_s * held)
    assert on_it == pytest.approx(0.0, abs=1e-9)  # held: no turning in place towards port
    assert past > 0.0  # swung beyond it: back


def test_with_no_alteration_the_nominal_yaw_rate_passes_while_blind() -> None:
    rule = SafeSpeedParams(blind_after_s=2.0, blind_alteration_deg=0.0)
    assert _blind_steps([0.0], 0.1, rule) == [pytest.approx(0.1)]
