"""The safety-control and inner-loop nodes between their topics (report IV-C and IV-D)."""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np
import pytest

from seahelm.control.path_following import PathFollowingParams
from seahelm.control.safe_speed import SafeSpeedParams
from seahelm.control.safety_filter import SafetyFilterParams, barrier, barrier_gradient
from seahelm.interface import NJORD, BoundarySigns, body_force
from seahelm.messages import (
    GeneralizedForce,
    Header,
    Obstacle,
    ObstacleArray,
    Odometry,
    SafetyStatus,
    Twist,
    TwistStamped,
    Vector3,
)
from seahelm.nodes import CMD_NOMINAL, CMD_SAFE, FORCE, OBSTACLES, SAFETY, STATE
from seahelm.nodes.control import InnerLoopNode, SafetyNode
from seahelm.parameters import inner_loop_controller, nominal_model
from seahelm.planning.keep_out import KeepOut, ellipse_for_obstacle
from seahelm.runtime.node import Inputs
from seahelm.schema.control import InnerLoop
from seahelm.schema.world import Vessel

Kind = Literal["mrac", "pi"]

FILTER = SafetyFilterParams(
    alpha_per_s=0.3,
    surge_min_mps=-0.3,
    surge_max_mps=2.0,
    yaw_rate_max_rps=0.6,
    disturbance_bound_mps=0.0,
    slack_weight=1e4,
    active_tolerance=1e-6,
)
FOLLOWER = PathFollowingParams(eps1_m=1.0, eps2_m=0.0, kp=0.3, k_e=0.5)  # x_eps 1 m ahead
KEEP_OUT = KeepOut(axis_ratio=0.5, inflation_m=1.5)
BLIND = SafeSpeedParams(blind_after_s=1.0, sight_m=10.0, unseen_speed_mps=1.0, decel_mps2=0.2)


def _cmd(t_s: float, surge_mps: float, yaw_rate_rps: float = 0.0) -> TwistStamped:
    return TwistStamped(
        Header(t_s, "base_link"),
        Twist(Vector3(surge_mps, 0.0, 0.0), Vector3(0.0, 0.0, yaw_rate_rps)),
    )


def _own(t_s: float, surge_mps: float = 0.0, yaw_rate_rps: float = 0.0) -> Odometry:
    """The own vessel at the origin heading east (yaw 0)."""
    return Odometry(t_s, 0.0, 0.0, 0.0, surge_mps, 0.0, yaw_rate_rps)


def _inputs(new: dict[str, Any]) -> Inputs:
    return Inputs({topic: (msg,) for topic, msg in new.items()}, new)


def _safety(safe_speed: SafeSpeedParams = BLIND) -> tuple[SafetyNode, Any]:
    node = SafetyNode(FILTER, FOLLOWER, KEEP_OUT, safe_speed=safe_speed)
    return node, node.initial_state(np.random.default_rng(0))


def _filtered(
    node: SafetyNode, state: Any, t_s: float, obstacles: ObstacleArray, nominal: TwistStamped
) -> tuple[TwistStamped, SafetyStatus]:
    step = node.step(
        t_s, state, _inputs({STATE: _own(t_s), OBSTACLES: obstacles, CMD_NOMINAL: nominal})
    )
    return step.outputs[CMD_SAFE], step.outputs[SAFETY]


BOAT_AHEAD = Obstacle(1, 9.0, 0.0, 0.0, 4.0, 2.0)  # 8 m ahead of the control point, beam on
BOAT_ASTERN = Obstacle(2, -20.0, 0.0, 0.0, 4.0, 2.0)


def test_safety_publishes_nothing_before_it_has_a_state_and_a_nominal_command() -> None:
    node, state = _safety()
    assert node.step(0.1, state, _inputs({})).outputs == {}
    assert node.step(0.1, state, _inputs({STATE: _own(0.1)})).outputs == {}
    assert node.step(0.1, state, _inputs({CMD_NOMINAL: _cmd(0.1, 1.0)})).outputs == {}


@pytest.mark.parametrize("surge_mps", [0.5, 1.5, 2.0])
def test_safety_passes_a_safe_nominal_command_through(surge_mps: float) -> None:
    """Away from the only boat: the command goes out as it came, and the filter says idle."""
    node, state = _safety()
    cmd, status = _filtered(
        node, state, 0.5, ObstacleArray(0.5, (BOAT_ASTERN,), 0.5), _cmd(0.5, surge_mps, 0.2)
    )
    assert (cmd.twist.linear.x, cmd.twist.angular.z) == (surge_mps, 0.2)
    assert cmd.header.stamp_s == 0.5
    assert not status.active and status.speed_cap_mps is None
    assert (status.nominal_surge_mps, status.nominal_yaw_rate_rps) == (surge_mps, 0.2)
    assert len(status.barrier_values) == 1 and status.barrier_values[0] > 0.0


def test_safety_bounds_a_command_toward_a_boat_by_the_barrier_rate() -> None:
    """Full speed at a boat 8 m ahead: the surge is cut so that h decays no faster than
    exp(-alpha t) (eq. 15), and a boat gone from the map releases the command again."""
    node, state = _safety()
    obstacles = ObstacleArray(0.5, (BOAT_AHEAD,), 0.5)
    cmd, status = _filtered(node, state, 0.5, obstacles, _cmd(0.5, 2.0))
    v, w = cmd.twist.linear.x, cmd.twist.angular.z
    assert status.active and 0.0 <= v < 2.0
    ellipse = ellipse_for_obstacle(BOAT_AHEAD, KEEP_OUT.axis_ratio, KEEP_OUT.inflation_m)
    x_eps = np.array([FOLLOWER.eps1_m, FOLLOWER.eps2_m])  # at yaw 0, in world axes
    velocity = np.array([v - FOLLOWER.eps2_m * w, FOLLOWER.eps1_m * w])  # eq. 8
    h = barrier(x_eps, ellipse)
    assert status.barrier_values == pytest.approx((h,))
    assert float(barrier_gradient(x_eps, ellipse) @ velocity) >= -FILTER.alpha_per_s * h - 1e-6

    cmd, status = _filtered(node, state, 0.6, ObstacleArray(0.6, (), 0.6), _cmd(0.6, 2.0))
    assert cmd.twist.linear.x == 2.0 and not status.active and status.barrier_values == ()


def test_safety_caps_the_surge_while_perception_is_silent() -> None:
    """The map's last perception update ``sensed_s`` ages: after ``blind_after_s`` the surge is
    capped, the cap falls as the free water last seen runs out, and a new update lifts it."""
    node, state = _safety()
    caps = []
    for blind_s in (0.5, 2.0, 2.5, 3.0, 5.0):
        t = 10.0 + blind_s
        cmd, status = _filtered(node, state, t, ObstacleArray(t, (), 10.0), _cmd(t, 2.0))
        caps.append(status.speed_cap_mps)
        if status.speed_cap_mps is not None:
            assert cmd.twist.linear.x <= status.speed_cap_mps + 1e-9
    assert caps[0] is None  # within blind_after_s: no cap
    capped = [c for c in caps[1:] if c is not None]
    assert len(capped) == 4 and capped == sorted(capped, reverse=True) and capped[0] < 2.0
    assert capped[-1] == 0.0  # the water seen free is used up: stop
    cmd, status = _filtered(node, state, 15.1, ObstacleArray(15.1, (), 15.1), _cmd(15.1, 2.0))
    assert status.speed_cap_mps is None and cmd.twist.linear.x == 2.0


def test_safety_without_the_safe_speed_rule_never_caps() -> None:
    off = SafeSpeedParams(blind_after_s=0.0, sight_m=10.0, unseen_speed_mps=1.0, decel_mps2=0.2)
    node, state = _safety(off)
    cmd, status = _filtered(node, state, 100.0, ObstacleArray(100.0, (), 0.0), _cmd(100.0, 2.0))
    assert status.speed_cap_mps is None and cmd.twist.linear.x == 2.0


def _inner(
    kind: Kind, rate_hz: float = 20.0, signs: BoundarySigns = NJORD, limit: float = 100.0
) -> tuple[InnerLoopNode, Any]:
    """The node with the scenario's default tuning of ``kind``, force limit ``limit``."""
    controller = inner_loop_controller(InnerLoop(kind=kind), Vessel(force_limit=limit))
    node = InnerLoopNode(controller, rate_hz, signs)
    return node, node.initial_state(np.random.default_rng(0))


def _force(
    node: InnerLoopNode, state: Any, t_s: float, cmd: TwistStamped, own: Odometry
) -> tuple[GeneralizedForce, Any]:
    step = node.step(t_s, state, _inputs({CMD_SAFE: cmd, STATE: own}))
    return step.outputs[FORCE], step.state


@pytest.mark.parametrize("kind", ["pi", "mrac"])
def test_inner_loop_publishes_zero_force_without_a_command_or_a_state(kind: Kind) -> None:
    node, state = _inner(kind)
    for inputs in ({}, {CMD_SAFE: _cmd(0.0, 1.0)}, {STATE: _own(0.0, 1.0)}):
        assert node.step(0.0, state, _inputs(inputs)).outputs == {FORCE: GeneralizedForce()}


@pytest.mark.parametrize("kind", ["pi", "mrac"])
def test_inner_loop_force_reduces_the_velocity_error(kind: Kind) -> None:
    """On the nominal hull (eq. 16: m v' = u - k_v v), the surge force accelerates the vessel
    towards the commanded surge, and the yaw moment turns it towards the commanded yaw rate."""
    model = nominal_model(InnerLoop(), Vessel())  # the hull the controllers are tuned on
    for v, v_d in [
        (0.0, 1.0),
        (0.0, 1.8),
        (0.5, 0.0),
        (0.5, 1.0),
        (1.5, 0.0),
        (1.5, 1.0),
        (1.5, 1.8),
    ]:
        for r, r_d in [(0.0, 0.5), (0.0, -0.5), (0.3, 0.0), (0.3, -0.5)]:
            node, state = _inner(kind)
            msg, _ = _force(node, state, 0.0, _cmd(0.0, v_d, r_d), _own(0.0, v, r))
            surge_n, _, yaw_ccw_nm = body_force(msg, NJORD)
            assert math.copysign(1.0, surge_n - model.surge_drag_nspm * v) == math.copysign(
                1.0, v_d - v
            ), (v, v_d)
            assert math.copysign(1.0, yaw_ccw_nm - model.yaw_drag_nmsprad * r) == math.copysign(
                1.0, r_d - r
            ), (r, r_d)


@pytest.mark.parametrize("kind", ["pi", "mrac"])
def test_inner_loop_yaw_moment_goes_out_with_the_boundarys_sign(kind: Kind) -> None:
    """A turn to port (counter-clockwise) is a negative n for Njord (SNAME: n to starboard)."""
    to_port = _cmd(0.0, 1.0, 0.5)
    msg, _ = _force(*_inner(kind), 0.0, to_port, _own(0.0, 1.0))
    assert msg.n < 0.0
    msg, _ = _force(
        *_inner(kind, signs=BoundarySigns(force_n="port")), 0.0, to_port, _own(0.0, 1.0)
    )
    assert msg.n > 0.0


@pytest.mark.parametrize("limit", [100.0, 40.0])
@pytest.mark.parametrize("kind", ["pi", "mrac"])
def test_inner_loop_force_stays_within_the_force_limit(kind: Kind, limit: float) -> None:
    """A command the vessel cannot follow, held for 20 s: the force and the moment sit at the
    limit and never beyond it."""
    node, state = _inner(kind, limit=limit)
    forces = []
    for k in range(400):
        t = k / node.rate_hz
        msg, state = _force(node, state, t, _cmd(t, 50.0, -10.0), _own(t, 0.2, 0.1))
        forces.append((msg.x, msg.n))
    assert np.abs(forces).max() == limit
    assert forces[-1] == (limit, limit)  # full ahead, and turning to starboard as hard as it can


def test_inner_loop_integrates_over_its_own_period() -> None:
    """The PI's integral of a constant error grows by Ki e dt per step, with dt = 1 / rate_hz:
    the returned state carries it to the next step."""
    growth = {}
    for rate_hz in (10.0, 20.0):
        node, state = _inner("pi", rate_hz)
        first, state = _force(node, state, 0.0, _cmd(0.0, 1.0), _own(0.0, 0.9))
        second, _ = _force(node, state, 1.0 / rate_hz, _cmd(0.1, 1.0), _own(0.1, 0.9))
        growth[rate_hz] = second.x - first.x
    assert growth[20.0] > 0.0
    assert growth[10.0] == pytest.approx(2.0 * growth[20.0], rel=1e-9)


@pytest.mark.parametrize("speed", [0.5, 1.0, 1.5])
def test_inner_loop_taking_over_a_vessel_under_way_holds_its_speed(speed: float) -> None:
    """The first command meets a vessel already at that speed (a generated encounter, or
    seahelm started on a moving boat): the force balances the hull's drag (eq. 16 at rest:
    u = k_v v) rather than braking towards a reference model started at rest."""
    model = nominal_model(InnerLoop(), Vessel())
    node, state = _inner("mrac")
    for k in range(20):  # one second
        t = k / 20.0
        msg, state = _force(node, state, t, _cmd(t, speed), _own(t, speed))
        surge_n, _, _ = body_force(msg, NJORD)
        assert surge_n == pytest.approx(model.surge_drag_nspm * speed, rel=0.05), (t, surge_n)
