"""The other boats' manoeuvres (``obstacles[].manoeuvres``): the motion by its definition, the
drawn times, the traffic node's messages, and the scenario's validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from seahelm.errors import ScenarioError
from seahelm.geometry import yaw_from_heading_deg
from seahelm.graph import build_graph
from seahelm.messages import Obstacle, ObstacleArray
from seahelm.nodes import TRUE_OBSTACLES
from seahelm.nodes.simulator import TrafficNode
from seahelm.parameters import traffic_targets
from seahelm.runtime.check import check_node
from seahelm.runtime.executor import Executor
from seahelm.runtime.node import Inputs
from seahelm.scenario import Scenario, parse_scenario
from seahelm.sim.traffic import Manoeuvre, Target, draw_times, legs, obstacle_at

BASE = """\
name: traffic
duration_s: 30
mission: {waypoints: [{east_m: 100.0, north_m: 0.0}]}
"""


def _scenario(obstacles: str) -> Scenario:
    return parse_scenario(yaml.safe_load(BASE + "obstacles:\n" + obstacles), "traffic.yaml")


def _boat(vx: float = 1.0, vy: float = 0.0, yaw: float = 0.0) -> Obstacle:
    return Obstacle(0, 3.0, -2.0, yaw, 12.0, 4.0, vx, vy)


def test_a_turn_puts_the_boat_where_the_two_straight_legs_say() -> None:
    # east at 1 m/s from (3, -2); at 10 s north at 2 m/s; at 25 s south-west at 0.5 m/s
    sw = -3.0 * math.pi / 4.0
    target = Target(_boat(), (Manoeuvre(10.0, 10.0, math.pi / 2, 2.0), Manoeuvre(25, 25, sw, 0.5)))
    boat_legs = legs(target, (10.0, 25.0))
    turn = (3.0 + 10.0, -2.0)  # where the first leg is at 10 s
    second = (turn[0], turn[1] + 2.0 * 15.0)  # 15 s north at 2 m/s
    cases = [
        (4.0, (3.0 + 4.0, -2.0), 0.0, (1.0, 0.0)),
        (10.0, turn, math.pi / 2, (0.0, 2.0)),
        (17.5, (turn[0], turn[1] + 2.0 * 7.5), math.pi / 2, (0.0, 2.0)),
        (
            40.0,
            (second[0] + 0.5 * 15 * math.cos(sw), second[1] + 0.5 * 15 * math.sin(sw)),
            sw,
            (0.5 * math.cos(sw), 0.5 * math.sin(sw)),
        ),
    ]
    for t_s, (x, y), yaw, (vx, vy) in cases:
        o = obstacle_at(boat_legs, t_s)
        assert (o.x_world_m, o.y_world_m) == pytest.approx((x, y), abs=1e-9), t_s
        assert o.yaw_rad == pytest.approx(yaw)
        assert (o.vx_world_mps, o.vy_world_mps) == pytest.approx((vx, vy), abs=1e-12)
        assert (o.id, o.length_m, o.width_m) == (0, 12.0, 4.0)


def test_the_position_has_no_drift_whatever_the_step() -> None:
    target = Target(_boat(0.3, -0.7), (Manoeuvre(1e3, 1e3, 1.0, 1.3),))
    boat_legs = legs(target, (1e3,))
    o = obstacle_at(boat_legs, 1e5)
    x_turn, y_turn = 3.0 + 0.3 * 1e3, -2.0 - 0.7 * 1e3
    expected = (x_turn + 1.3 * math.cos(1.0) * 99e3, y_turn + 1.3 * math.sin(1.0) * 99e3)
    assert (o.x_world_m, o.y_world_m) == pytest.approx(expected, rel=1e-12)


def test_windowed_times_are_drawn_inside_their_window_and_given_times_kept() -> None:
    target = Target(_boat(), (Manoeuvre(60.0, 180.0, 0.0, 1.0), Manoeuvre(200.0, 200.0, 1.0, 1.0)))
    draws = [draw_times(target, np.random.default_rng(seed)) for seed in range(50)]
    assert all(60.0 <= first <= 180.0 and second == 200.0 for first, second in draws)
    assert len({first for first, _ in draws}) == 50  # a draw, not a constant
    again = [draw_times(target, np.random.default_rng(seed)) for seed in range(50)]
    assert draws == again
    # the window spread over it: both halves hit
    assert min(f for f, _ in draws) < 120.0 < max(f for f, _ in draws)


def test_legs_refuse_times_out_of_order_or_of_the_wrong_count() -> None:
    target = Target(_boat(), (Manoeuvre(1, 1, 0, 1), Manoeuvre(2, 2, 0, 1)))
    with pytest.raises(ValueError, match="in order"):
        legs(target, (5.0, 2.0))
    with pytest.raises(ValueError, match="2 manoeuvre times"):
        legs(target, (5.0,))


def test_static_boats_come_as_the_same_tuple_every_step() -> None:
    sc = _scenario("  - {east_m: 5, north_m: 0, length_m: 4, width_m: 2}\n")
    node = TrafficNode(traffic_targets(sc.obstacles))
    state = node.initial_state(np.random.default_rng(0))
    sent = [node.step(t, state, Inputs({}, {})).outputs[TRUE_OBSTACLES] for t in (0.0, 0.1, 7.0)]
    assert sent[0].obstacles is sent[1].obstacles is sent[2].obstacles


def _published(sc: Scenario, seed: int, seconds: float) -> list[ObstacleArray]:
    node = build_graph(sc, "oracle").nodes[0]
    assert isinstance(node, TrafficNode)
    executor = Executor([node], seed=seed)
    sent: list[ObstacleArray] = []
    executor.tap(TRUE_OBSTACLES, lambda t_s, msg: sent.append(msg))
    executor.run(seconds)
    return sent


def test_the_traffic_node_publishes_the_course_speed_and_yaw_of_the_current_leg() -> None:
    sc = _scenario(
        "  - {east_m: 0, north_m: 50, heading_deg: 90, length_m: 2, width_m: 1,\n"
        "     velocity: {east_mps: 1.0, north_mps: 0.0},\n"
        "     manoeuvres: [{at_s: [5, 15], heading_deg: 180, speed_mps: 0.5}]}\n"
    )
    south = yaw_from_heading_deg(180.0)
    turns = set()
    for seed in range(5):
        sent = _published(sc, seed, 25.0)
        before = [m.obstacles[0] for m in sent if m.stamp_s < 5.0]
        after = [m.obstacles[0] for m in sent if m.stamp_s > 15.0]
        assert before and after
        for m, o in ((m, m.obstacles[0]) for m in sent if m.stamp_s < 5.0):
            assert (o.x_world_m, o.y_world_m) == pytest.approx((m.stamp_s, 50.0))
            assert (o.vx_world_mps, o.vy_world_mps, o.yaw_rad) == pytest.approx((1, 0, 0))
        last = after[-1]
        assert last.yaw_rad == pytest.approx(south)
        assert (last.vx_world_mps, last.vy_world_mps) == pytest.approx((0.0, -0.5), abs=1e-12)
        # the turn: where the first leg was at t_turn, and the second leg through there since
        t_end = sent[-1].stamp_s
        t_turn = t_end - (50.0 - last.y_world_m) / 0.5
        assert 5.0 <= t_turn <= 15.0
        assert last.x_world_m == pytest.approx(t_turn)
        turns.add(round(t_turn, 6))
    assert len(turns) == 5  # each seed its own time


def test_every_traffic_node_keeps_the_node_contract() -> None:
    sc = _scenario(
        "  - {east_m: 0, north_m: 5, length_m: 2, width_m: 1,\n"
        "     manoeuvres: [{at_s: [0.05, 0.2], heading_deg: 45, speed_mps: 1}]}\n"
    )
    check_node(TrafficNode(traffic_targets(sc.obstacles)))


MANOEUVRE = "  - {east_m: 5, north_m: 0, length_m: 4, width_m: 2, manoeuvres: %s}\n"


@pytest.mark.parametrize(
    ("manoeuvres", "expected"),
    [
        ("[{at_s: .nan, heading_deg: 0, speed_mps: 1}]", "at_s: expected finite times"),
        ("[{at_s: [1, .inf], heading_deg: 0, speed_mps: 1}]", "at_s: expected finite times"),
        ("[{at_s: -1, heading_deg: 0, speed_mps: 1}]", "at_s: expected finite times"),
        ("[{at_s: [180, 60], heading_deg: 0, speed_mps: 1}]", "earliest <= latest"),
        ("[{at_s: [1, 2, 3], heading_deg: 0, speed_mps: 1}]", "a time .s. or a window"),
        ("[{at_s: yes, heading_deg: 0, speed_mps: 1}]", "a time .s. or a window"),
        ("[{at_s: 1, heading_deg: .inf, speed_mps: 1}]", "heading_deg: expected a finite"),
        ("[{at_s: 1, heading_deg: 0, speed_mps: -0.5}]", "speed_mps: expected greater"),
        ("[{at_s: 1, heading_deg: 0, speed_mps: 1e9}]", "speed_mps: expected less"),
        ("[{at_s: 1, heading_deg: 0}]", "speed_mps: expected a value"),
        (
            "[{at_s: [10, 20], heading_deg: 0, speed_mps: 1}, {at_s: 15, heading_deg: 0, "
            "speed_mps: 1}]",
            r": expected manoeuvres in time order .* manoeuvres\.1\.at_s 15",
        ),
        (
            "[{at_s: 30, heading_deg: 0, speed_mps: 1}, {at_s: 30, heading_deg: 0, speed_mps: 1}]",
            "in time order",
        ),
    ],
)
def test_bad_manoeuvres_are_refused_with_one_line(manoeuvres: str, expected: str) -> None:
    with pytest.raises(ScenarioError, match=rf"^traffic\.yaml: obstacles\.0.*{expected}") as err:
        _scenario(MANOEUVRE % manoeuvres)
    assert "\n" not in str(err.value)
