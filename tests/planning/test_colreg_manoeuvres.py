"""Planning by the rules of the road, without a node: the roles kept, the manoeuvre each role
calls for, the keep-out zones grown on the side the rules forbid.

Geometry is stated in the own vessel's terms (own at the origin heading east at 1 m/s, the
mission 600 m ahead); the expected side and sign of each manoeuvre come from the rules'
text (COLREG 14, 15, 17 c), not from the implementation.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from seahelm.colreg.encounter import EncounterType, Role
from seahelm.geometry import wrap_angle
from seahelm.messages import Obstacle
from seahelm.parameters import colreg_planning, planner_params, replanning_params
from seahelm.planning import colreg_manoeuvres as cm
from seahelm.planning import colreg_zones as cz
from seahelm.planning.keep_out import KeepOut, polygons_for
from seahelm.planning.mission import MissionPlan
from seahelm.planning.relative_motion import boat_radius, cpa, passed_turning, time_to_pass
from seahelm.planning.replanning import ReplanState, Situation, plan_step
from seahelm.planning.spline_planner import SplinePlanner
from seahelm.planning.verification import MovingPolygon, point_polygon_distance
from seahelm.schema.colreg import Colreg
from seahelm.schema.control import Safety
from seahelm.schema.planning import Planner
from seahelm.schema.world import Vessel

P = colreg_planning(Colreg(), Vessel(), Planner())
TH = P.thresholds
OWN = np.zeros(2)
EAST = np.array([1.0, 0.0])  # the mission course and speed


def _boat(i: int, range_m: float, bearing_deg: float, course_deg: float, speed: float) -> Obstacle:
    """A 12 x 4 m boat at ``range_m`` on the relative bearing ``bearing_deg`` (clockwise from
    the own bow, east), on ``course_deg`` (counter-clockwise from east)."""
    b = -math.radians(bearing_deg)
    c = math.radians(course_deg)
    return Obstacle(
        i,
        range_m * math.cos(b),
        range_m * math.sin(b),
        c,
        12.0,
        4.0,
        speed * math.cos(c),
        speed * math.sin(c),
    )


def _collision_course(i: int, bearing_deg: float, speed: float, tcpa_s: float) -> Obstacle:
    """A boat that reaches the own vessel's position in ``tcpa_s`` (the own vessel going east
    at 1 m/s): it starts ``tcpa_s`` of its own track away from the meeting point."""
    meet = EAST * tcpa_s
    b = -math.radians(bearing_deg)
    # on the bearing from the own vessel, at the range where the boat's track meets the point
    for r in np.linspace(1.0, 2000.0, 200_000):
        p = r * np.array([math.cos(b), math.sin(b)])
        if abs(float(np.hypot(*(meet - p))) - speed * tcpa_s) < 0.02:
            v = (meet - p) / tcpa_s
            return Obstacle(i, float(p[0]), float(p[1]), math.atan2(v[1], v[0]), 12.0, 4.0, *v)
    raise AssertionError("no collision course from that bearing")


def _course_change_deg(m: cm.Manoeuvre) -> float:
    """Positive to starboard."""
    return -math.degrees(m.course_rad)


def test_a_head_on_boat_within_the_give_way_range_brings_a_readily_apparent_starboard_turn():
    boat = _boat(0, 0.9 * P.give_way_range_m, 0.0, 180.0, 1.0)
    state = cm.update(cm.ColregState(), 0.0, OWN, EAST, [boat], P)
    assert state.engaged[0].kind is EncounterType.HEAD_ON
    assert state.manoeuvre is not None
    assert _course_change_deg(state.manoeuvre) >= math.degrees(TH.apparent_course_rad)


def test_a_head_on_boat_farther_than_the_give_way_range_is_engaged_without_a_manoeuvre_yet():
    boat = _boat(0, 0.5 * (P.give_way_range_m + TH.entry_range_m), 0.0, 180.0, 1.0)
    state = cm.update(cm.ColregState(), 0.0, OWN, EAST, [boat], P)
    assert state.engaged[0].role is Role.BOTH
    assert state.manoeuvre is None


def test_a_boat_crossing_from_starboard_is_given_way_to_by_a_turn_to_starboard():
    boat = _collision_course(0, 60.0, 1.0, 150.0)
    state = cm.update(cm.ColregState(), 0.0, OWN, EAST, [boat], P)
    assert state.engaged[0].kind is EncounterType.CROSSING_GIVE_WAY
    assert state.manoeuvre is not None
    assert _course_change_deg(state.manoeuvre) >= math.degrees(TH.apparent_course_rad)


def test_a_slow_boat_is_overtaken_faster_and_not_turned_back_to_ahead_of_its_bow() -> None:
    # a boat 150 m dead ahead on the own course at 0.75 m/s: overtaken at the overtaking
    # speed (1.5 times the mission's 1 m/s, below the planner's 1.6 m/s top), not the
    # mission's; the manoeuvre ends only when the closest approach on the mission course is
    # not ahead of the boat's bow (rule 13)
    boat = _boat(0, 150.0, 0.0, 0.0, 0.75)
    state = cm.update(cm.ColregState(), 0.0, OWN, EAST, [boat], P)
    assert state.engaged[0].kind is EncounterType.OVERTAKING_GIVE_WAY
    assert state.manoeuvre is not None
    assert state.manoeuvre.speed_mps == pytest.approx(
        min(Colreg().overtaking_speed_factor, 0.95 * Planner().max_speed_mps)
    )
    head_on = cm.update(cm.ColregState(), 0.0, OWN, EAST, [_boat(0, 200.0, 0.0, 180.0, 1.0)], P)
    assert head_on.manoeuvre is not None and head_on.manoeuvre.speed_mps == 1.0
    # 40 m to port of the boat, 30 m ahead of its beam, the mission course back to the boat's
    # track 60 m ahead of the vessel clears it (27 m between the hulls) but passes 8 deg off
    # its bow: the manoeuvre holds; 100 m ahead, the course back to the track 200 m on opens
    # the range at once, and the manoeuvre ends
    m = state.manoeuvre
    for ahead_m, back_m, ends in ((30.0, 60.0, False), (100.0, 200.0, True)):
        x = np.array([boat.x_world_m + ahead_m, boat.y_world_m + 40.0])
        v = np.array([back_m, -40.0]) / math.hypot(back_m, 40.0)  # at the mission's 1 m/s
        after = cm.update(replace(state, manoeuvre=m), 100.0, x, v, [boat], P)
        assert (after.manoeuvre is None) == ends, ahead_m


def _moved(o: Obstacle, dt_s: float) -> Obstacle:
    return Obstacle(
        o.id,
        o.x_world_m + o.vx_world_mps * dt_s,
        o.y_world_m + o.vy_world_mps * dt_s,
        o.yaw_rad,
        o.length_m,
        o.width_m,
        o.vx_world_mps,
        o.vy_world_mps,
    )


def test_a_boat_crossing_from_port_is_stood_on_beyond_stage_3_and_never_turned_to_port_for():
    boat = _collision_course(0, -60.0, 1.0, 200.0)
    assert math.hypot(boat.x_world_m, boat.y_world_m) > TH.stage3_range_m
    state = cm.update(cm.ColregState(), 0.0, OWN, EAST, [boat], P)
    assert state.engaged[0].kind is EncounterType.CROSSING_STAND_ON
    # keep course and speed: the planner does not avoid it yet
    assert state.manoeuvre is None and cz.planner_view(state, OWN, [boat], P) == ()
    # 110 s on, both on their courses: inside stage 3, act by slowing or to starboard
    x, near = EAST * 110.0, _moved(boat, 110.0)
    assert math.hypot(near.x_world_m - x[0], near.y_world_m - x[1]) < TH.stage3_range_m
    state = cm.update(state, 110.0, x, EAST, [near], P)
    assert cz.planner_view(state, x, [near], P) == (near,)
    assert state.manoeuvre is not None
    assert _course_change_deg(state.manoeuvre) >= 0.0  # never to port
    assert _course_change_deg(state.manoeuvre) > 0.0 or state.manoeuvre.speed_mps < 1.0


def test_a_boat_first_seen_inside_stage_3_gets_no_manoeuvre_only_its_zone_grown_the_rules_way():
    """Too close for a manoeuvre by the rules (a camera's velocity of a few frames), but rules
    14 and 15 still say on which side to pass: ahead of a crossing boat's bow is closed, and
    a head-on boat's starboard side."""
    crossing = _collision_course(0, 60.0, 1.0, 60.0)  # from starboard, 60 s off
    head_on = _boat(1, 100.0, 0.0, 180.0, 1.0)  # heading west, 50 s off: its starboard is north
    boats = [crossing, head_on]
    for boat in boats:
        assert math.hypot(boat.x_world_m, boat.y_world_m) < TH.stage3_range_m
        assert cpa(OWN, EAST, boat)[0] < P.engage_tcpa_s
    state = cm.update(cm.ColregState(), 0.0, OWN, EAST, boats, P)
    assert state.manoeuvre is None
    kinds = {i: (e.kind, e.late) for i, e in state.engaged.items()}
    assert kinds == {0: (EncounterType.CROSSING_GIVE_WAY, True), 1: (EncounterType.HEAD_ON, True)}
    assert cz.planner_view(state, OWN, boats, P) == tuple(boats)
    zones = polygons_for(boats, KeepOut(0.6, 3.0))
    grown = cz.grown(state, OWN, boats, zones, P)
    bow = np.array([crossing.x_world_m, crossing.y_world_m]) + 20.0 * _unit(crossing.yaw_rad)
    assert _inside(bow, grown[0]) and not _inside(bow, zones[0])
    north = np.array([100.0, 25.0])
    assert _inside(north, grown[1]) and not _inside(north, zones[1])
    # and still no manoeuvre for them as they close
    later = cm.update(state, 10.0, 10.0 * EAST, EAST, [_moved(b, 10.0) for b in boats], P)
    assert later.manoeuvre is None and set(later.engaged) == {0, 1}
    # first at risk inside stage 4 (close quarters), a boat is the planner's alone
    close = _collision_course(2, 60.0, 1.0, 15.0)
    assert math.hypot(close.x_world_m, close.y_world_m) < TH.stage4_range_m
    assert cm.update(cm.ColregState(), 0.0, OWN, EAST, [close], P) == cm.ColregState()


def test_a_role_is_kept_while_the_bearings_change_and_let_go_once_the_boat_has_passed():
    boat = _boat(0, 0.9 * P.give_way_range_m, 0.0, 180.0, 1.0)
    state = cm.update(cm.ColregState(), 0.0, OWN, EAST, [boat], P)
    # later, turned away: the boat now lies 40 deg on the port bow, which alone is no head-on
    x = np.array([60.0, -40.0])
    later = Obstacle(0, 120.0, 0.0, math.pi, 12.0, 4.0, -1.0, 0.0)
    state = cm.update(state, 30.0, x, EAST, [later], P)
    assert state.engaged[0].kind is EncounterType.HEAD_ON
    assert state.manoeuvre is not None
    # past it: the boat astern and opening, the manoeuvre over, the role let go
    passed = Obstacle(0, -20.0, 0.0, math.pi, 12.0, 4.0, -1.0, 0.0)
    state = cm.update(state, 90.0, np.array([100.0, -40.0]), EAST, [passed], P)
    assert state.manoeuvre is None
    assert 0 not in state.engaged


def _stood_on(course_deg: float) -> cm.ColregState:
    """A boat crossing from port stood on, the own vessel on ``course_deg`` (ccw from east) at
    1 m/s since its mission course east."""
    kept = cm.Engagement(EncounterType.CROSSING_STAND_ON, Role.STAND_ON, 0.0)
    return cm.ColregState({0: kept}, cm.Manoeuvre(math.radians(course_deg), 1.0, 0.0, 0.0, 0.0))


def test_a_stand_on_vessel_comes_back_parallel_to_its_course_once_the_boat_is_past_on_its_own():
    # altered 65 deg to starboard for a boat from port going south-east at 1.4 m/s, which stays
    # on its port side for minutes; once the boat is past its closest approach on the course
    # held, the course back to the mission's (no alteration to port of it: rule 17 c) clears
    # it by far more than the passing distance: the vessel goes on parallel to its course
    c = math.radians(-70.0)
    v_boat = (1.4 * math.cos(c), 1.4 * math.sin(c))
    for north_m, parallel in ((0.0, True), (30.0, False)):  # past on the course held, or not
        boat = Obstacle(0, 100.0, north_m, c, 12.0, 4.0, *v_boat)
        held = np.array([math.cos(math.radians(-65.0)), math.sin(math.radians(-65.0))])
        assert (cpa(OWN, held, boat)[0] <= 0.0) is parallel
        assert cpa(OWN, EAST, boat)[0] > 0.0  # not yet past on the mission course
        state = cm.update(_stood_on(-65.0), 100.0, OWN, EAST, [boat], P)
        assert state.manoeuvre is not None and 0 in state.engaged
        assert math.degrees(state.manoeuvre.course_rad) == pytest.approx(0.0 if parallel else -65.0)


def test_the_manoeuvre_ends_only_when_the_boat_is_past_on_every_course_of_the_turn_back():
    # on the parallel course east, the mission course now north-east (back to the track): a boat
    # 60 m off on a bearing between the two is past its closest approach on both courses, but
    # turning between them heads at it (its speed away from the vessel, 0.97 m/s, is less than
    # the vessel's 1 m/s towards it): held; the same boat 60 deg off is past on every course
    north_east = np.array([math.cos(math.pi / 4.0), math.sin(math.pi / 4.0)])
    for bearing_deg, ends in ((20.0, False), (60.0, True)):
        b = math.radians(bearing_deg)
        away, across = np.array([math.cos(b), math.sin(b)]), np.array([math.sin(b), -math.cos(b)])
        v_boat = 0.97 * away + 0.8 * across
        boat = Obstacle(0, *(60.0 * away), math.atan2(v_boat[1], v_boat[0]), 12.0, 4.0, *v_boat)
        assert cpa(OWN, EAST, boat)[0] <= 0.0 and cpa(OWN, north_east, boat)[0] <= 0.0
        state = cm.update(_stood_on(0.0), 100.0, OWN, north_east, [boat], P)
        assert (state.manoeuvre is None) is ends, bearing_deg
        assert (0 in state.engaged) is not ends


def _passes_within(held: np.ndarray, mission: np.ndarray, boat: Obstacle, limit_s: float) -> bool:
    """Both on straight lines, one second at a time: the boat is past on every course of the
    turn back from ``held`` to ``mission`` within ``limit_s``."""
    for t in np.arange(0.0, limit_s + 1.0, 1.0):
        x = held * t
        moved = _moved(boat, float(t))
        if passed_turning(x, held, mission, moved):
            return True
    return False


def test_a_stand_on_vessel_running_beside_a_boat_going_its_way_changes_to_a_manoeuvre_that_ends():
    # altered 65 deg to starboard, with a boat from port now 60 m abeam to port on the same
    # course at the same speed: it never draws ahead, and the manoeuvre would never end (the
    # vessel ran hundreds of metres off its track, out of time). Looked at again, the vessel
    # takes a manoeuvre no further to port (rule 17 c) after which the boat is past within
    # ends_within_s
    c = math.radians(-65.0)
    held = np.array([math.cos(c), math.sin(c)])
    abeam = 60.0 * np.array([-math.sin(c), math.cos(c)])  # to port of the course held
    boat = Obstacle(0, *abeam, c, 12.0, 4.0, *held)
    assert not _passes_within(held, EAST, boat, 3600.0)
    state = cm.update(_stood_on(-65.0), cm.REVIEW_S, OWN, EAST, [boat], P)
    m = state.manoeuvre
    assert m is not None and 0 in state.engaged
    assert math.degrees(wrap_angle(m.course_rad - c)) <= 1e-6  # not to port of the course held
    v = np.array([m.speed_mps * math.cos(m.course_rad), m.speed_mps * math.sin(m.course_rad)])
    assert _passes_within(v, EAST, boat, P.ends_within_s)
    # the boat stays clear on it: its straight-line closest approach beyond the passing distance
    tcpa, dcpa = cpa(OWN, v, boat)
    assert dcpa - boat_radius(boat) - P.own_radius_m >= TH.preferred_passing_m or tcpa <= 0.0


def _hull_gap(v: np.ndarray, boat: Obstacle) -> float:
    """The straight-line closest approach between the hulls ahead (the range now if opening)."""
    tcpa, dcpa = cpa(OWN, v, boat)
    if tcpa <= 0.0:
        dcpa = math.hypot(boat.x_world_m, boat.y_world_m)
    return dcpa - boat_radius(boat) - P.own_radius_m


def test_a_stand_on_vessel_chosen_again_for_a_boat_that_changed_turns_to_port_only_if_it_must():
    # rule 17 c: altered to starboard for a boat from port, the vessel chooses again when the
    # boat's gap on the course held falls below min_passing_m; to port of the course held only
    # when no course from it to the largest alteration to starboard clears the boat
    rng = np.random.default_rng(17)
    largest = -max(P.alterations_rad)
    chosen_again = 0
    for _ in range(400):
        held_deg = -float(rng.choice(np.degrees(P.alterations_rad)))
        c = math.radians(held_deg)
        held = np.array([math.cos(c), math.sin(c)])
        bearing = c + rng.uniform(0.2, 1.4)  # to port of the course held, ahead of the beam
        at = rng.uniform(40.0, 140.0) * np.array([math.cos(bearing), math.sin(bearing)])
        meet = held * rng.uniform(30.0, 120.0)  # heading for a point on the course held
        v_boat = (meet - at) / float(np.hypot(*(meet - at))) * rng.uniform(0.5, 1.5)
        boat = Obstacle(0, *at, math.atan2(v_boat[1], v_boat[0]), 12.0, 4.0, *v_boat)
        if _hull_gap(held, boat) >= TH.min_passing_m:
            continue
        chosen_again += 1
        m = cm.update(_stood_on(held_deg), 1.0, OWN, EAST, [boat], P).manoeuvre
        assert m is not None
        if wrap_angle(m.course_rad - c) > 1e-9:  # to port of the course held
            starboard = np.linspace(c, largest, 16) if c > largest else np.array([c])
            units = np.column_stack([np.cos(starboard), np.sin(starboard)])
            assert all(_hull_gap(u, boat) < TH.preferred_passing_m for u in units)
    assert chosen_again > 100


def test_time_to_pass_is_when_the_boat_is_first_past_on_every_course_of_the_turn_back():
    rng = np.random.default_rng(20261225)
    checked = 0
    for _ in range(300):
        held = rng.uniform(0.2, 1.5) * _unit(rng.uniform(-math.pi, math.pi))
        mission = rng.uniform(0.2, 1.5) * _unit(rng.uniform(-math.pi, math.pi))
        v_boat = rng.uniform(0.0, 2.0) * _unit(rng.uniform(-math.pi, math.pi))
        at = rng.uniform(-150.0, 150.0, 2)
        boat = Obstacle(0, *at, 0.0, 12.0, 4.0, *v_boat)
        t = time_to_pass(OWN, held, mission, boat)
        steps = np.arange(0.0, 1200.0, 0.25)
        first = next(
            (s for s in steps if passed_turning(held * s, held, mission, _moved(boat, float(s)))),
            math.inf,
        )
        if math.isinf(first):
            assert t > 1200.0 - 0.25
        else:
            assert t == pytest.approx(first, abs=0.25)
            checked += 1
    assert checked > 100  # most draws pass within the window


def _unit(angle_rad: float) -> np.ndarray:
    return np.array([math.cos(angle_rad), math.sin(angle_rad)])


def test_without_the_rules_the_planner_sees_every_boat_and_nothing_is_engaged():
    """The same stand-on boat beyond stage 3, with the rules (left out of the path's obstacles)
    and with ``plan_by_rules: false`` (planned around, no role kept)."""
    boat = _collision_course(0, -60.0, 1.0, 160.0)
    assert TH.stage3_range_m < math.hypot(boat.x_world_m, boat.y_world_m) < 180.0  # in reach
    mission = MissionPlan(((600.0, 0.0),), (True,), (1.0,), (2.0,))
    now = Situation(0.0, OWN, EAST, mission, list(mission.waypoints_world_m), 0, (boat,), 0.0)
    planner = SplinePlanner(planner_params(Planner()))
    seen = {}
    for rules in (True, False):
        params = replanning_params(Planner(), Safety(), Vessel(), Colreg(plan_by_rules=rules))
        assert (params.colreg is None) is not rules
        state, path, _ = plan_step(planner, params, KeepOut(0.6, 3.6), ReplanState(), now, True)
        assert path is not None and state.current is not None
        seen[rules] = (set(state.current.obstacles), set(state.colreg.engaged))
    assert seen[True] == (set(), {0})
    assert seen[False] == ({0}, set())


def _inside(point: np.ndarray, polygon: MovingPolygon) -> bool:
    return float(point_polygon_distance(point.reshape(1, 2), polygon.vertices_world_m)[0]) <= 1e-9


def test_a_give_way_region_holds_the_zone_and_its_bow_and_starboard_translates():
    boat = Obstacle(0, 50.0, 20.0, 0.3, 12.0, 4.0, math.cos(0.3), math.sin(0.3))
    (zone,) = polygons_for([boat], KeepOut(0.6, 3.0))
    grown = cz.give_way_region(zone, 0.3, 30.0, 20.0)
    assert grown.vertices_world_m.shape == zone.vertices_world_m.shape  # one NLP shape
    np.testing.assert_array_equal(grown.velocity_world_mps, zone.velocity_world_mps)
    ahead = 30.0 * np.array([math.cos(0.3), math.sin(0.3)])
    right = 20.0 * np.array([math.sin(0.3), -math.cos(0.3)])
    for shift in (np.zeros(2), ahead, right, ahead + right):
        for v in zone.vertices_world_m + shift:
            assert _inside(v, grown)
    edges = np.roll(grown.vertices_world_m, -1, axis=0) - grown.vertices_world_m
    after = np.roll(edges, -1, axis=0)
    assert np.all(edges[:, 0] * after[:, 1] - edges[:, 1] * after[:, 0] >= -1e-9)  # convex, ccw
    port = np.array([50.0, 20.0]) - 15.0 * np.array([math.sin(0.3), -math.cos(0.3)])
    assert not _inside(port, grown)  # nothing grows to its port side


def test_a_head_on_boats_zone_grows_to_its_starboard_side_and_a_stand_on_boats_not_at_all():
    head_on = _boat(0, 100.0, 0.0, 180.0, 1.0)  # heading west: its starboard side is north
    crossing = _collision_course(1, -60.0, 1.0, 200.0)
    seen = [_moved(head_on, -60.0), _moved(crossing, -60.0)]  # both engaged from afar
    state = cm.update(cm.ColregState(), -60.0, -60.0 * EAST, EAST, seen, P)
    assert set(state.engaged) == {0, 1}
    zones = polygons_for([head_on, crossing], KeepOut(0.6, 3.0))
    grown = cz.grown(state, OWN, [head_on, crossing], zones, P)
    north = np.array([100.0, 0.0]) + np.array([0.0, 25.0])
    south = np.array([100.0, 0.0]) - np.array([0.0, 25.0])
    assert _inside(north, grown[0]) and not _inside(south, grown[0])
    assert grown[1] is zones[1]
