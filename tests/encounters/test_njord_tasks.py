"""The bundled njord-crossing and njord-parallel-turn are Njord's collision-avoidance tasks as
its handbook words them: set speed 2 kn, the Otter (2 x 1.08 m) at 2.5 kn entering from
starboard at 90 deg, or running parallel and turning onto a collision course at a random
time."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seahelm.colreg.encounter import EncounterType, classify
from seahelm.geometry import wrap_angle, yaw_from_heading_deg
from seahelm.parameters import traffic_targets
from seahelm.scenario import load_scenario
from seahelm.sim.traffic import legs, obstacle_at

KNOT_MPS = 1852.0 / 3600.0


def _own(name: str) -> tuple[float, np.ndarray]:
    sc = load_scenario(name)
    course = yaw_from_heading_deg(sc.vessel.start.heading_deg)
    speed = sc.mission.cruise_speed_mps
    assert speed == pytest.approx(2.0 * KNOT_MPS, abs=1e-3)  # the task's set speed
    return course, speed * np.array([math.cos(course), math.sin(course)])


def test_the_crossing_otter_enters_from_starboard_at_right_angles_at_2_5_kn() -> None:
    sc = load_scenario("njord-crossing")
    course, _ = _own("njord-crossing")
    (o,) = sc.obstacles
    assert (o.length_m, o.width_m) == (2.0, 1.08)
    v = np.array([o.velocity.east_mps, o.velocity.north_mps])
    assert np.hypot(*v) == pytest.approx(2.5 * KNOT_MPS, abs=1e-3)
    crossing = math.degrees(math.atan2(v[1], v[0]) - course) % 360.0
    assert 80.0 <= crossing <= 100.0  # crossing the own course from right to left
    target_course = math.atan2(v[1], v[0])
    kind = classify(
        (sc.vessel.start.east_m, sc.vessel.start.north_m),
        course,
        (o.east_m, o.north_m),
        target_course,
    )
    assert kind == EncounterType.CROSSING_GIVE_WAY  # on the own starboard side


def test_the_parallel_otter_turns_onto_a_collision_course_whenever_it_turns() -> None:
    sc = load_scenario("njord-parallel-turn")
    course, v_own = _own("njord-parallel-turn")
    (o,) = sc.obstacles
    assert (o.length_m, o.width_m) == (2.0, 1.08)
    (target,) = traffic_targets(sc.obstacles)
    first = np.array([target.start.vx_world_mps, target.start.vy_world_mps])
    assert first == pytest.approx(v_own)  # parallel, at the vessel's speed
    (turn,) = sc.obstacles[0].manoeuvres
    earliest, latest = turn.window_s
    assert latest > earliest  # a random time
    assert turn.speed_mps == pytest.approx(2.5 * KNOT_MPS, abs=1e-3)
    for t_turn in np.linspace(earliest, latest, 5):
        boat_legs = legs(target, (float(t_turn),))
        at_turn = obstacle_at(boat_legs, float(t_turn))
        # where a vessel that had sailed the set speed from 20 m astern of its start would be
        own = np.array([sc.vessel.start.east_m, sc.vessel.start.north_m]) + v_own * t_turn
        own -= 20.0 * np.array([math.cos(course), math.sin(course)])
        p = np.array([at_turn.x_world_m, at_turn.y_world_m]) - own
        w = np.array([at_turn.vx_world_mps, at_turn.vy_world_mps]) - v_own
        t_cpa = -(p @ w) / (w @ w)
        miss = np.hypot(*(p + w * t_cpa))
        assert t_cpa > 0.0 and miss < 0.5, (t_turn, t_cpa, miss)  # head straight at it
        off_abeam = math.atan2(p[1], p[0]) - (course - math.pi / 2)  # starboard beam
        assert abs(math.degrees(wrap_angle(off_abeam))) < 1.0
