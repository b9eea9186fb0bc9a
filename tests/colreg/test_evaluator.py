"""The COLREG evaluator on hand-made trajectories, each built from a rule's words.

The own vessel sails east from the origin at its cruise speed of 1 m/s; each target is placed
and steered as the rule describes the situation (head-on: on the reciprocal course dead ahead;
crossing: on a collision course from the own starboard or port side), and the own vessel's
manoeuvre is the one the test names. The expectations are the rules' own verdicts on those
manoeuvres, not figures read from the evaluator.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from seahelm.colreg.encounter import EncounterType
from seahelm.colreg.evaluator import Encounter, Track, evaluate
from seahelm.parameters import colreg_thresholds
from seahelm.schema.colreg import Colreg

TH = colreg_thresholds(Colreg())
DT_S = 0.5
EAST, WEST, NORTH, SOUTH = 0.0, math.pi, 0.5 * math.pi, -0.5 * math.pi
Program = Callable[[np.ndarray], np.ndarray]


def _sail(
    x0: float, y0: float, course: Program, speed: Program, size: tuple[float, float]
) -> Track:
    """A trajectory sailed at ``course(t)`` [rad] and ``speed(t)`` [m/s] from (x0, y0)."""
    t = np.arange(0.0, 700.0, DT_S)
    c, s = course(t), speed(t)
    vx, vy = s * np.cos(c), s * np.sin(c)
    x = x0 + np.concatenate([[0.0], np.cumsum(vx[:-1]) * DT_S])
    y = y0 + np.concatenate([[0.0], np.cumsum(vy[:-1]) * DT_S])
    return Track(t, x, y, c, vx, vy, *size)


def _steady(value: float) -> Program:
    return lambda t: np.full_like(t, value)


def _turn(at_s: float, starboard_deg: float, rate_deg_s: float = 3.0) -> Program:
    """East until ``at_s``, then a turn of ``starboard_deg`` (negative: to port)."""
    by = math.radians(abs(starboard_deg))
    side = -1.0 if starboard_deg > 0 else 1.0  # yaw is counter-clockwise: starboard is minus
    return lambda t: EAST + side * np.clip((t - at_s) * math.radians(rate_deg_s), 0.0, by)


CRUISE = _steady(1.0)


def _own(course: Program, speed: Program = CRUISE) -> Track:
    return _sail(0.0, 0.0, course, speed, (3.0, 1.5))


def _target(x0: float, y0: float, course: float, speed: float) -> Track:
    return _sail(x0, y0, _steady(course), _steady(speed), (12.0, 4.0))


def _one(own: Track, target: Track) -> Encounter:
    found = evaluate(own, {7: target}, TH, cruise_mps=1.0)
    assert len(found) == 1, found
    return found[0]


# head-on: the target dead ahead on the reciprocal course, 900 m off, closing at 2 m/s; the
# own vessel alters at t = 300 s, about 300 m off (inside the entry range, outside stage 3)
HEAD_ON = _target(900.0, 0.0, WEST, 1.0)


def test_a_starboard_turn_head_on_passes_rule_14_and_a_port_turn_fails_it() -> None:
    starboard = _one(_own(_turn(300.0, 35.0)), HEAD_ON)
    port = _one(_own(_turn(300.0, -35.0)), HEAD_ON)
    assert starboard.kind is port.kind is EncounterType.HEAD_ON
    assert starboard.rules["14"].passed and starboard.passing_side == "port"
    assert not port.rules["14"].passed and port.passing_side == "starboard"
    assert "to port 35.0 deg" in port.rules["14"].why


def test_a_course_change_of_10_deg_is_not_readily_apparent_and_35_deg_is() -> None:
    small = _one(_own(_turn(300.0, 10.0)), HEAD_ON)
    large = _one(_own(_turn(300.0, 35.0)), HEAD_ON)
    assert not small.rules["8"].passed and small.rules["8"].score < 1.0
    assert "neither readily apparent" in small.rules["8"].why
    assert large.rules["8"].passed and large.rules["8"].score == 1.0


def test_a_late_readily_apparent_turn_is_not_early() -> None:
    late = _one(_own(_turn(400.0, 35.0)), HEAD_ON)  # begun about 100 m off: inside stage 3
    assert not late.rules["8"].passed and "< 146.7 m: early" in late.rules["8"].why


# crossing give-way: the target on the own starboard side heading north at 0.5 m/s, on a
# collision course (both reach (300, 0) at t = 300 s); the own vessel changes speed at 20 s
CROSSING_FROM_STARBOARD = _target(300.0, -150.0, NORTH, 0.5)


def _change_speed(to_mps: float) -> Program:
    return lambda t: np.where(t < 20.0, 1.0, to_mps)


def test_crossing_ahead_of_the_target_fails_rule_15_and_passing_astern_passes_it() -> None:
    ahead = _one(_own(_steady(EAST), _change_speed(1.6)), CROSSING_FROM_STARBOARD)
    astern = _one(_own(_steady(EAST), _change_speed(0.3)), CROSSING_FROM_STARBOARD)
    assert ahead.kind is astern.kind is EncounterType.CROSSING_GIVE_WAY
    assert ahead.crossed_ahead is True and not ahead.rules["15"].passed
    assert astern.crossed_ahead is False and astern.rules["15"].passed
    assert {"8", "15", "16"} == set(ahead.rules) == set(astern.rules)


# crossing stand-on: the target on the own port side heading south at 0.5 m/s on a collision
# course; the own vessel keeps course and speed past stage 3 (146.7 m, reached at t = 169 s)
# and alters 40 deg at t = 175 s, as rule 17(a)(ii) allows, to one side or the other
CROSSING_FROM_PORT = _target(300.0, 150.0, SOUTH, 0.5)


def test_a_stand_on_vessel_turning_to_port_for_a_target_on_its_port_side_fails_rule_17() -> None:
    port = _one(_own(_turn(175.0, -40.0)), CROSSING_FROM_PORT)
    starboard = _one(_own(_turn(175.0, 40.0)), CROSSING_FROM_PORT)
    assert port.kind is starboard.kind is EncounterType.CROSSING_STAND_ON
    assert set(port.rules) == {"17"}
    assert not port.rules["17"].passed and "to port 40.0 deg (>=" in port.rules["17"].why
    # the port turn, not the course kept to stage 3, is what failed
    assert dict(port.rules["17"].tests) == {
        "keep course and speed": True, "act when need be": True, "not to port": False
    }  # fmt: skip
    assert starboard.rules["17"].passed, starboard.rules["17"].why


def test_a_stand_on_vessel_that_turns_before_stage_3_fails_to_keep_its_course() -> None:
    early = _one(_own(_turn(60.0, 40.0)), CROSSING_FROM_PORT)
    assert not early.rules["17"].passed and "not kept" in early.rules["17"].why
    assert dict(early.rules["17"].tests)["keep course and speed"] is False


def test_an_encounter_without_a_risk_of_collision_is_not_scored() -> None:
    own = _own(_steady(EAST))
    wide = _target(900.0, 100.0, WEST, 1.0)  # reciprocal course, passing 100 m off
    alongside = _target(0.0, 30.0, EAST, 1.0)  # same course and speed: no relative motion
    away = _target(100.0, 0.0, EAST, 1.5)  # ahead on the same course, drawing away
    assert evaluate(own, {1: wide, 2: alongside, 3: away}, TH, cruise_mps=1.0) == []


def test_nothing_is_judged_before_the_own_vessel_is_under_way() -> None:
    """From rest to its cruise speed in 100 s, with a target closing head-on from 300 m: the
    encounter enters when the own vessel first makes its cruise speed."""
    accelerating = _own(_steady(EAST), lambda t: np.minimum(t / 100.0, 1.0))
    assert _one(accelerating, _target(300.0, 0.0, WEST, 1.0)).entered_s == 100.0
