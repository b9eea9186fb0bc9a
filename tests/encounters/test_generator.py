"""Generated encounters reproduce the families' geometry (issue: the generator's acceptance).

Every check reads the scenario as its file says it (positions, velocities, the own vessel's
heading and cruise speed) and computes the closest approach, the bearing and the encounter type
here, from those numbers, against what the encounter says was asked."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
import yaml

from seahelm.colreg.encounter import EncounterType, classify
from seahelm.encounters import FAMILIES, EncounterSettings, GenerationError, generate
from seahelm.encounters.closest_approach import closest_approach, place_target
from seahelm.encounters.families import family_types, parse_range
from seahelm.encounters.generator import draw_target
from seahelm.errors import SeahelmError
from seahelm.geometry import yaw_from_heading_deg
from seahelm.parameters import colreg_thresholds
from seahelm.scenario import Scenario, parse_scenario
from seahelm.schema.colreg import Colreg

Generated = list[tuple[dict[str, Any], Scenario]]

SEEDS = (0, 1, 2)
TOLERANCE_M, TOLERANCE_S = 0.5, 1.0

# trafficgen's sectors of the relative bearing (deg, clockwise from the own bow; assign_beta)
# and its speed ratios (relativeSpeed), written here from its settings, not read from seahelm
SECTOR_DEG = {
    EncounterType.OVERTAKING_STAND_ON: (112.5, 247.5),
    EncounterType.OVERTAKING_GIVE_WAY: (-67.5, 67.5),
    EncounterType.HEAD_ON: (-5.0, 5.0),
    EncounterType.CROSSING_GIVE_WAY: (0.0, 112.5),
    EncounterType.CROSSING_STAND_ON: (-247.5, 5.0),
}
RATIO = {
    EncounterType.OVERTAKING_STAND_ON: (1.5, 2.0),
    EncounterType.OVERTAKING_GIVE_WAY: (0.25, 0.75),
    EncounterType.HEAD_ON: (0.5, 1.5),
    EncounterType.CROSSING_GIVE_WAY: (0.5, 1.5),
    EncounterType.CROSSING_STAND_ON: (0.5, 1.5),
}


def _from_file(text: str) -> Scenario:
    return parse_scenario(yaml.safe_load(text), "generated.yaml")


def _own(sc: Scenario) -> tuple[float, tuple[float, float]]:
    course = yaw_from_heading_deg(sc.vessel.start.heading_deg)
    u = sc.mission.cruise_speed_mps
    return course, (u * math.cos(course), u * math.sin(course))


def _cpa(sc: Scenario, i: int) -> tuple[float, float]:
    """Time and distance of the closest approach of target ``i`` on straight lines: the own
    vessel from its start at its cruise speed, the target from its start at its velocity."""
    _, (ux, uy) = _own(sc)
    o, v = sc.obstacles[i], sc.obstacles[i].velocity
    px, py = o.east_m - sc.vessel.start.east_m, o.north_m - sc.vessel.start.north_m
    wx, wy = v.east_mps - ux, v.north_mps - uy
    ts = np.linspace(0.0, sc.duration_s, int(sc.duration_s * 100) + 1)  # a 0.01 s grid
    d = np.hypot(px + wx * ts, py + wy * ts)
    k = int(np.argmin(d))
    return float(ts[k]), float(d[k])


def _in_sector(bearing_deg: float, sector: tuple[float, float]) -> bool:
    lo, hi = sector
    return any(lo <= bearing_deg + turn <= hi for turn in (-360.0, 0.0, 360.0))


@pytest.fixture(scope="module")
def generated() -> Generated:
    """Every family, 1, 2 and 3 targets, seeds 0-2: each encounter's parameters and its file."""
    out: Generated = []
    for seed in SEEDS:
        for n in (1, 2, 3):
            for e in generate("all", 2, (n, n), seed):
                out.append((e.parameters(), _from_file(e.yaml())))
    return out


def test_every_family_and_target_count_is_generated(generated: Generated) -> None:
    seen = {(p["family"], len(p["targets"])) for p, _ in generated}
    assert seen == {(str(k), n) for k in FAMILIES for n in (1, 2, 3)}


def test_the_straight_line_closest_approach_is_the_one_asked(generated: Generated) -> None:
    for p, sc in generated:
        for i, asked in enumerate(p["targets"]):
            t, d = _cpa(sc, i)
            assert t == pytest.approx(asked["tcpa_s"], abs=TOLERANCE_S), (sc.name, i)
            assert d == pytest.approx(asked["dcpa_m"], abs=TOLERANCE_M), (sc.name, i)
            assert asked["dcpa_m"] == 0.0 and 200.0 <= asked["tcpa_s"] <= 300.0


def test_each_target_classifies_as_its_type_at_the_start(generated: Generated) -> None:
    for p, sc in generated:
        own_course, _ = _own(sc)
        for o, asked in zip(sc.obstacles, p["targets"], strict=True):
            course = math.atan2(o.velocity.north_mps, o.velocity.east_mps)
            criteria = colreg_thresholds(sc.colreg).criteria  # the evaluator's entry criteria
            kind = classify((0.0, 0.0), own_course, (o.east_m, o.north_m), course, criteria)
            assert kind == asked["type"] == p["family"], sc.name
            # the rectangle lies along the course
            assert yaw_from_heading_deg(o.heading_deg) == pytest.approx(course, abs=1e-5)


def test_the_generator_classifies_by_the_evaluators_default_criteria() -> None:
    ours, evaluators = EncounterSettings().criteria, colreg_thresholds(Colreg()).criteria
    for f in ("overtaking_rad", "head_on_rad", "crossing_rad"):
        assert getattr(ours, f) == pytest.approx(getattr(evaluators, f))
    assert ours.aft_sector_rad == pytest.approx(evaluators.aft_sector_rad)


def test_bearing_and_speed_are_drawn_in_the_family_ranges(generated: Generated) -> None:
    for p, sc in generated:
        own_course, _ = _own(sc)
        u = sc.mission.cruise_speed_mps
        for o, asked in zip(sc.obstacles, p["targets"], strict=True):
            kind = EncounterType(asked["type"])
            line = math.atan2(o.north_m, o.east_m)
            bearing = math.degrees(own_course - line) % 360.0  # clockwise from the bow
            assert bearing == pytest.approx(asked["bearing_deg"], abs=1e-3)
            assert _in_sector(bearing, SECTOR_DEG[kind]), (sc.name, bearing)
            speed = math.hypot(o.velocity.east_mps, o.velocity.north_mps)
            assert speed == pytest.approx(asked["speed_ratio"] * u, abs=1e-5)
            lo, hi = RATIO[kind]
            assert lo <= asked["speed_ratio"] <= hi
            assert (o.length_m, o.width_m) == (12.0, 4.0)


def test_the_goal_lies_ahead_beyond_the_encounters_and_can_be_reached(generated: Generated) -> None:
    for p, sc in generated:
        own_course, _ = _own(sc)
        goal = sc.mission.waypoints[-1]
        u = sc.mission.cruise_speed_mps
        reach = math.hypot(goal.east_m, goal.north_m)
        assert math.atan2(goal.north_m, goal.east_m) == pytest.approx(own_course, abs=1e-6)
        latest = max(t["tcpa_s"] for t in p["targets"])
        assert reach == pytest.approx(u * (latest + 200.0), abs=1e-3)
        assert sc.duration_s >= reach / u + 60.0
        assert sc.vessel.length_m == 3.0 and sc.vessel.width_m == 1.5 and u == 1.0


def test_targets_keep_clear_of_each_other_until_the_goal_is_due(generated: Generated) -> None:
    for _, sc in generated:
        ts = np.linspace(0.0, 500.0, 5001)
        tracks = [
            np.stack([o.east_m + o.velocity.east_mps * ts, o.north_m + o.velocity.north_mps * ts])
            for o in sc.obstacles
        ]
        for a in range(len(tracks)):
            for b in range(a):
                gap = np.hypot(*(tracks[a] - tracks[b])).min()
                assert gap >= 15.0 - 1e-3, (sc.name, a, b, gap)


def test_a_closest_approach_distance_range_is_met_too() -> None:
    settings = EncounterSettings(dcpa_m=(5.0, 30.0))
    for e in generate("all", 3, (1, 2), 11, settings):
        sc = _from_file(e.yaml())
        for i, asked in enumerate(e.parameters()["targets"]):
            assert 5.0 <= asked["dcpa_m"] <= 30.0
            t, d = _cpa(sc, i)
            assert t == pytest.approx(asked["tcpa_s"], abs=TOLERANCE_S)
            assert d == pytest.approx(asked["dcpa_m"], abs=TOLERANCE_M)


def test_the_same_seed_gives_the_same_files_and_a_shorter_family_is_a_prefix() -> None:
    first = [e.yaml() for e in generate("crossing-stand-on", 5, (1, 3), 4)]
    assert first == [e.yaml() for e in generate("crossing-stand-on", 5, (1, 3), 4)]
    assert first[:2] == [e.yaml() for e in generate("crossing-stand-on", 2, (1, 3), 4)]
    alone = [e.yaml() for e in generate("head-on", 3, (1, 3), 4)]
    assert alone == [e.yaml() for e in generate("all", 3, (1, 3), 4) if e.family == "head-on"]
    other = [e.yaml() for e in generate("crossing-stand-on", 5, (1, 3), 5)]
    assert not set(first) & set(other)


def test_place_target_meets_the_asked_approach_or_finds_no_course() -> None:
    rng = np.random.default_rng(123)
    for _ in range(200):
        course = rng.uniform(-math.pi, math.pi)
        v_own = (1.3 * math.cos(course), 1.3 * math.sin(course))
        line, speed = rng.uniform(-math.pi, math.pi), rng.uniform(0.2, 3.0)
        tcpa, dcpa = rng.uniform(50.0, 400.0), rng.choice([0.0, rng.uniform(0.0, 50.0)])
        for p in place_target(v_own, line, speed, tcpa, dcpa):
            assert math.atan2(p.y_m, p.x_m) == pytest.approx(line)
            assert math.hypot(p.vx_mps, p.vy_mps) == pytest.approx(speed, abs=1e-6)
            w = (p.vx_mps - v_own[0], p.vy_mps - v_own[1])
            assert closest_approach((p.x_m, p.y_m), w) == pytest.approx((tcpa, dcpa), abs=1e-4)


def test_a_slower_target_has_no_collision_course_from_abeam_or_astern() -> None:
    # a target slower than the own vessel meets it only from ahead, where the own vessel's
    # speed across the line of sight (|sin bearing|) does not exceed the target's
    east = (1.0, 0.0)
    assert place_target(east, -math.pi / 2, 0.5, 200.0, 0.0) == ()  # abeam to starboard
    assert place_target(east, math.pi, 0.9, 200.0, 0.0) == ()  # astern
    assert len(place_target(east, math.radians(-20.0), 0.5, 200.0, 0.0)) == 2  # sin 20 < 0.5
    assert len(place_target(east, math.radians(-20.0), 1.5, 200.0, 0.0)) == 1  # faster: one


def test_impossible_settings_fail_with_one_line() -> None:
    # overtaking give-way needs a slower target; at twice the own speed there is none
    fast = EncounterSettings(
        speed_ratio={EncounterType.OVERTAKING_GIVE_WAY: (2.0, 2.5)}, max_draws=50
    )
    with pytest.raises(GenerationError, match="no overtaking-give-way target found in 50"):
        draw_target(EncounterType.OVERTAKING_GIVE_WAY, 0.0, np.random.default_rng(0), fast)


@pytest.mark.parametrize(
    ("call", "expected"),
    [
        (lambda: family_types("crossing"), "--family: expected one of head-on"),
        (lambda: generate("head-on", 0), "--count: expected 1 to"),
        (lambda: generate("head-on", 1, (0, 2)), "--targets: expected a range within 1-"),
        (lambda: parse_range("2-1", "--targets", 1, 10), "--targets: expected"),
        (lambda: parse_range("1.5", "--targets", 1, 10, integers=True), "a whole number"),
        (lambda: parse_range("abc", "--tcpa", 1, 1e5), "--tcpa: expected a value"),
        (lambda: parse_range("nan", "--dcpa", 0, 1e4), "--dcpa: expected a value"),
    ],
)
def test_bad_arguments_are_refused_with_one_line(call: object, expected: str) -> None:
    with pytest.raises(SeahelmError, match=expected) as err:
        call()  # type: ignore[operator]
    assert "\n" not in str(err.value)


def test_settings_refuse_unordered_or_non_finite_ranges() -> None:
    with pytest.raises(ValueError, match="tcpa_s"):
        EncounterSettings(tcpa_s=(300.0, 200.0))
    with pytest.raises(ValueError, match="dcpa_m"):
        EncounterSettings(dcpa_m=(0.0, math.inf))


def test_a_generated_vessel_starts_under_way_at_its_cruise_speed() -> None:
    """The field's geometry has the own vessel at its cruise speed from t = 0 (a start from rest
    would leave it behind the line every CPA was placed on)."""
    from seahelm.runner import run_scenario

    for e in generate("overtaking-stand-on", 2, (1, 1), seed=11):
        sc = e.scenario().model_copy(update={"duration_s": 2.0})
        res = run_scenario(sc, sc.seed, "oracle")
        cruise = sc.mission.cruise_speed_mps
        assert sc.vessel.start.surge_mps == cruise
        surge = res.table[:, 4]  # the truth's surge, every control step
        assert abs(surge[0] - cruise) < 0.05 * cruise


@pytest.fixture(scope="module")
def turning() -> Generated:
    """Every family with half the targets manoeuvring, 1-3 targets, seeds 0-2."""
    settings = EncounterSettings(manoeuvring=0.5)
    return [
        (e.parameters(), _from_file(e.yaml()))
        for seed in SEEDS
        for e in generate("all", 6, (1, 3), seed, settings)
    ]


def _legs(sc: Scenario, i: int) -> tuple[float, tuple[float, float], tuple[float, float], float]:
    """A turning target as its file says: when it turns, where it is then, its velocity after
    (heading clockwise from north and speed, as the scenario's manoeuvre), its course before."""
    o = sc.obstacles[i]
    (m,) = o.manoeuvres
    at = m.window_s[0]
    here = (o.east_m + o.velocity.east_mps * at, o.north_m + o.velocity.north_mps * at)
    after = math.radians(90.0 - m.heading_deg)
    before = math.atan2(o.velocity.north_mps, o.velocity.east_mps)
    return at, here, (m.speed_mps * math.cos(after), m.speed_mps * math.sin(after)), before


def test_a_share_of_targets_turns_onto_its_collision_course(turning: Generated) -> None:
    turns = [
        bool(sc.obstacles[i].manoeuvres) for _, sc in turning for i in range(len(sc.obstacles))
    ]
    # half of them, as asked: a binomial share within 4 standard deviations
    n = len(turns)
    assert abs(sum(turns) - n / 2) < 4 * math.sqrt(n / 4), (sum(turns), n)
    criteria = colreg_thresholds(Colreg()).criteria
    own_r = 0.5 * math.hypot(3.0, 1.5)  # the default vessel, 3 x 1.5 m
    for p, sc in turning:
        own_course, (ux, uy) = _own(sc)
        for i, asked in enumerate(p["targets"]):
            if not sc.obstacles[i].manoeuvres:
                continue
            at, (x, y), (vx, vy), before = _legs(sc, i)
            assert 0.3 * asked["tcpa_s"] <= at <= 0.7 * asked["tcpa_s"]
            change = abs(math.remainder(math.atan2(vy, vx) - before, 2 * math.pi))
            assert math.radians(30.0) - 1e-6 <= change <= math.radians(90.0) + 1e-6
            # from the turn on: the closest approach asked, on a 0.01 s grid
            ts = np.linspace(0.0, sc.duration_s, int(sc.duration_s * 100) + 1)
            d = np.hypot(x + vx * ts - ux * (at + ts), y + vy * ts - uy * (at + ts))
            k = int(np.argmin(d))
            assert at + ts[k] == pytest.approx(asked["tcpa_s"], abs=TOLERANCE_S), sc.name
            assert d[k] == pytest.approx(asked["dcpa_m"], abs=TOLERANCE_M), sc.name
            # its type where it turns, by the evaluator's criteria
            kind = classify((ux * at, uy * at), own_course, (x, y), math.atan2(vy, vx), criteria)
            assert kind == asked["type"] == p["family"], sc.name
            # before the turn, no risk of collision: its straight-line closest approach, the
            # first leg kept, outside the rules' horizon or farther than their passing distance
            o = sc.obstacles[i]
            wx, wy = o.velocity.east_mps - ux, o.velocity.north_mps - uy
            t = max(0.0, -(o.east_m * wx + o.north_m * wy) / (wx * wx + wy * wy))
            gap = math.hypot(o.east_m + wx * t, o.north_m + wy * t)
            gap -= 0.5 * math.hypot(o.length_m, o.width_m) + own_r
            assert t > Colreg().horizon_s or gap >= Colreg().preferred_passing_m, sc.name
