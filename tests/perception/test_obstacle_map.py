from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from seahelm.geometry import obstacle_corners
from seahelm.messages import Obstacle
from seahelm.parameters import map_params
from seahelm.perception.obstacle_map import MapEntry, MapParams, predict_obstacles, update_map
from seahelm.schema.perception import ObstacleMapTuning

ORACLE_MAP = map_params(ObstacleMapTuning())


def _map(**changes: float) -> MapParams:
    """The oracle's map (the schema's defaults) with ``changes``."""
    return replace(ORACLE_MAP, **changes)


def test_exact_detections_replace_and_stale_ones_expire() -> None:
    entries: dict[int, MapEntry] = {}
    entries = update_map(
        entries, [Obstacle(1, 10.0, 0.0, 0.0, 5.0, 2.0)], 0.0, _map(forget_after_s=30.0)
    )
    entries = update_map(
        entries, [Obstacle(1, 12.0, 0.0, 0.0, 5.0, 2.0)], 1.0, _map(forget_after_s=30.0)
    )
    assert entries[1].obstacle.x_world_m == 12.0
    assert update_map(entries, [], 40.0, _map(forget_after_s=30.0)) == {}


def test_a_detection_with_a_field_not_finite_is_ignored() -> None:
    boat = Obstacle(1, 10.0, 0.0, 0.0, 5.0, 2.0)
    entries = update_map({}, [boat], 0.0, _map(forget_after_s=30.0, gain=0.3, gate_fraction=0.3))
    nan = replace(boat, x_world_m=float("nan"))
    for bad in (nan, replace(nan, id=2), replace(boat, id=3, vy_world_mps=float("inf"))):
        assert (
            update_map(entries, [bad], 1.0, _map(forget_after_s=30.0, gain=0.3, gate_fraction=0.3))
            == entries
        )


def test_noisy_footprints_are_averaged_and_give_a_velocity() -> None:
    """A boat at 0.5 m/s north reported without velocity and with 1 m noise, at 3 Hz."""
    rng = np.random.default_rng(0)
    entries: dict[int, MapEntry] = {}
    for k in range(300):
        t = k / 3.0
        x, y = 50.0 + rng.normal(0, 1.0), 0.5 * t + rng.normal(0, 1.0)
        entries = update_map(
            entries, [Obstacle(4, x, y, 0.0, 10.0, 3.0)], t, _map(forget_after_s=30.0, gain=0.3)
        )
    ob = entries[4].obstacle
    assert entries[4].moving  # it crosses the line of sight from (0, 0)
    assert ob.vy_world_mps == pytest.approx(0.5, abs=0.1)
    assert ob.vx_world_mps == pytest.approx(0.0, abs=0.1)
    assert ob.y_world_m == pytest.approx(0.5 * 299 / 3.0, abs=1.0)
    (ahead,) = predict_obstacles(entries, 299 / 3.0 + 10.0, 0.0, 0.0)
    assert ahead.y_world_m == pytest.approx(0.5 * (299 / 3.0 + 10.0), abs=1.5)


def test_a_boat_found_again_under_a_new_track_id_stays_one_obstacle() -> None:
    boat = Obstacle(4, 100.0, 10.0, 0.0, 10.0, 3.0)
    entries = update_map({}, [boat], 0.0, _map(forget_after_s=60.0, gain=0.3, gate_fraction=0.3))
    again = replace(boat, id=9, x_world_m=108.0)  # 8 m off at 100 m range: inside the gate
    entries = update_map(
        entries, [again], 1.0, _map(forget_after_s=60.0, gain=0.3, gate_fraction=0.3)
    )
    assert set(entries) == {4}
    assert entries[4].obstacle.id == 4 and entries[4].aliases == {9}
    assert 100.0 < entries[4].obstacle.x_world_m < 108.0  # averaged, not replaced
    entries = update_map(
        entries,
        [replace(again, x_world_m=104.0)],
        2.0,
        _map(forget_after_s=60.0, gain=0.3, gate_fraction=0.3),
    )
    assert set(entries) == {4}  # the alias finds it directly
    other = replace(boat, id=11, x_world_m=160.0)  # 55 m away: a second boat
    entries = update_map(
        entries, [other], 3.0, _map(forget_after_s=60.0, gain=0.3, gate_fraction=0.3)
    )
    assert set(entries) == {4, 11}
    # without the gate a new id is a new obstacle, as for the oracle
    assert set(
        update_map({}, [boat, replace(boat, id=9)], 0.0, _map(forget_after_s=60.0, gain=0.3))
    ) == {4, 9}


def test_a_range_error_that_drifts_on_the_approach_gives_no_velocity() -> None:
    """A static boat seen from a vessel closing at 1 m/s, its range 7 % long (a waterline bias
    that shrinks with the range: it reads as motion towards the vessel) with 3 m of range
    noise and 0.3 m across the line of sight: no velocity is published."""
    rng = np.random.default_rng(1)
    boat = np.array([200.0, 20.0])
    entries: dict[int, MapEntry] = {}
    speeds = []
    for k in range(450):
        t = k / 3.0
        own = np.array([t, 0.0])
        los = (boat - own) / np.linalg.norm(boat - own)
        rng_err = 0.07 * np.linalg.norm(boat - own) + rng.normal(0, 3.0)
        x, y = boat + rng_err * los + rng.normal(0, 0.3) * np.array([-los[1], los[0]])
        entries = update_map(
            entries,
            [Obstacle(4, x, y, 0.0, 10.0, 3.0)],
            t,
            _map(forget_after_s=30.0, gain=0.3),
            own_xy=(t, 0.0),
        )
        (ob,) = predict_obstacles(entries, t, t, 0.0)
        speeds.append(np.hypot(ob.vx_world_mps, ob.vy_world_mps))
    assert max(speeds[90:]) == 0.0  # after 30 s; the filter's own estimate reads 0.1 m/s


def test_a_new_entry_publishes_no_velocity_for_its_first_seconds() -> None:
    """A boat crossing the line of sight at 0.5 m/s: its velocity is published from 10 s on."""
    entries: dict[int, MapEntry] = {}
    published = []
    for k in range(60):
        t = k / 3.0
        entries = update_map(
            entries,
            [Obstacle(4, 60.0, 0.5 * t, 0.0, 10.0, 3.0)],
            t,
            _map(forget_after_s=30.0, gain=0.3),
        )
        (ob,) = predict_obstacles(entries, t, 0.0, 0.0)
        published.append(ob.vy_world_mps)
    assert all(v == 0.0 for v in published[:30]) and published[-1] > 0.2


def test_a_footprint_grows_at_the_gain_and_shrinks_at_the_shrink_gain() -> None:
    """A smaller footprint is mostly a partial view (a box cut by the image's edge, few
    features): with ``shrink_gain`` set the entry shrinks towards it slowly."""
    entries = update_map(
        {}, [Obstacle(1, 50.0, 0.0, 0.0, 10.0, 4.0)], 0.0, _map(forget_after_s=60.0, gain=0.3)
    )
    grown = update_map(
        entries,
        [Obstacle(1, 50.0, 0.0, 0.0, 12.0, 5.0)],
        0.3,
        _map(forget_after_s=60.0, gain=0.3, shrink_gain=0.05),
    )
    assert grown[1].obstacle.length_m == pytest.approx(10.6)
    assert grown[1].obstacle.width_m == pytest.approx(4.3)
    shrunk = update_map(
        entries,
        [Obstacle(1, 50.0, 0.0, 0.0, 2.0, 1.0)],
        0.3,
        _map(forget_after_s=60.0, gain=0.3, shrink_gain=0.05),
    )
    assert shrunk[1].obstacle.length_m == pytest.approx(9.6)
    assert shrunk[1].obstacle.width_m == pytest.approx(3.85)
    plain = update_map(
        entries, [Obstacle(1, 50.0, 0.0, 0.0, 2.0, 1.0)], 0.3, _map(forget_after_s=60.0, gain=0.3)
    )
    assert plain[1].obstacle.length_m == pytest.approx(7.6)


def test_two_tracks_on_one_boat_make_one_obstacle() -> None:
    """A second track on a mapped boat (a partial box of it, or a boat behind it ranged onto
    it) is dropped while the boat's own track updates the entry, in either order."""
    boat = Obstacle(4, 100.0, 10.0, 0.0, 10.0, 3.0)
    entries = update_map({}, [boat], 0.0, _map(forget_after_s=60.0, gain=0.3, gate_fraction=0.3))
    seen = replace(boat, x_world_m=102.0)
    part = replace(boat, id=9, x_world_m=103.0, length_m=4.0)
    for message in ([seen, part], [part, seen]):
        after = update_map(
            entries, message, 1.0, _map(forget_after_s=60.0, gain=0.3, gate_fraction=0.3)
        )
        assert set(after) == {4} and after[4].aliases == frozenset()
        assert after[4].obstacle.x_world_m == pytest.approx(100.6)  # from its own track
        assert after[4].obstacle.length_m == 10.0


def test_a_new_footprint_over_a_mapped_one_beyond_the_gate_replaces_it() -> None:
    """A long boat's entry from a far, early view, 20 m off the new track's: the footprints
    intersect, so the new view replaces the entry (its id kept), not a second obstacle."""
    boat = Obstacle(4, 100.0, 10.0, 0.0, 30.0, 4.0)
    entries = update_map(
        {}, [boat], 0.0, _map(forget_after_s=60.0, gain=0.3, gate_fraction=0.1)
    )  # gate 12 m at 120 m
    again = replace(boat, id=9, x_world_m=120.0)
    entries = update_map(
        entries, [again], 1.0, _map(forget_after_s=60.0, gain=0.3, gate_fraction=0.1)
    )
    assert set(entries) == {4} and entries[4].aliases == {9}
    assert entries[4].obstacle.x_world_m == 120.0 and entries[4].first_seen_s == 1.0
    apart = replace(boat, id=11, x_world_m=155.0)  # 35 m on: a 30 m boat there is another one
    entries = update_map(
        entries, [apart], 2.0, _map(forget_after_s=60.0, gain=0.3, gate_fraction=0.1)
    )
    assert set(entries) == {4, 11}


def test_a_footprint_drifting_near_the_vessel_gives_no_velocity() -> None:
    """A static boat passed 15 m off, its footprint drifting 0.5 m per frame with the view:
    within ``velocity_min_range_m`` the velocity is held (zero), beyond it it would grow."""

    def passed(min_range_m: float) -> MapEntry:
        entries: dict[int, MapEntry] = {}
        for k in range(30):
            t = k / 3.0
            ob = Obstacle(4, 50.0 + 0.5 * k, 15.0, 0.0, 10.0, 3.0)
            entries = update_map(
                entries,
                [ob],
                t,
                _map(forget_after_s=60.0, gain=0.3, velocity_min_range_m=min_range_m),
                own_xy=(50.0, 0.0),
            )
        return entries[4]

    held, learned = passed(30.0), passed(0.0)
    assert held.obstacle.vx_world_mps == 0.0 and held.obstacle.x_world_m > 60.0
    assert learned.obstacle.vx_world_mps > 0.3


def test_two_boats_on_one_entry_stay_covered() -> None:
    """Two 12 x 3 m boats whose footprints intersect, one track each: when the second's track
    took the entry over (the first missed a frame), the first's footprints widen the entry
    to cover it, so neither boat leaves the map."""
    a = Obstacle(1, 60.0, 0.0, 0.0, 12.0, 3.0)
    b = Obstacle(2, 66.0, 2.5, 0.0, 12.0, 3.0)
    entries = update_map({}, [a], 0.0, _map(forget_after_s=60.0, gain=0.3, gate_fraction=0.05))
    entries = update_map(
        entries, [b], 0.3, _map(forget_after_s=60.0, gain=0.3, gate_fraction=0.05)
    )  # a missed
    assert set(entries) == {1} and entries[1].aliases == {2}  # b's view replaced a's
    for k in range(3):
        entries = update_map(
            entries, [b, a], 0.6 + 0.3 * k, _map(forget_after_s=60.0, gain=0.3, gate_fraction=0.05)
        )
    (ob,) = predict_obstacles(entries, 1.2, 0.0, 0.0)
    assert (ob.x_world_m, ob.y_world_m) == pytest.approx((66.0, 2.5))  # b's track moves it
    for boat in (a, b):
        for x, y in obstacle_corners(boat):  # every corner inside the entry's rectangle
            assert abs(x - ob.x_world_m) <= ob.length_m / 2 + 1e-9
            assert abs(y - ob.y_world_m) <= ob.width_m / 2 + 1e-9


def test_a_measured_closing_velocity_is_published_at_once() -> None:
    """A boat coming down the line of sight at 1 m/s (x falling, the vessel at the origin): the
    camera's closing velocity (-1, 0) replaces the filter's component along it and is published
    at once, young as the entry is and crossing no line of sight, while detections carry it;
    a boat not seen again is predicted on with it."""
    entries: dict[int, MapEntry] = {}
    published = []
    for k in range(90):
        t = k / 3.0
        closing = (-1.0, 0.0) if k < 45 else (0.0, 0.0)  # measured for 15 s, then not
        boat = Obstacle(4, 100.0 - t, 5.0, 0.0, 10.0, 3.0, *closing)
        entries = update_map(entries, [boat], t, _map(forget_after_s=60.0, gain=0.3))
        if k == 44:
            seen = dict(entries)
        (ob,) = predict_obstacles(entries, t, 0.0, 0.0)
        published.append((ob.vx_world_mps, ob.vy_world_mps))
    assert all(v == pytest.approx((-1.0, 0.0), abs=0.05) for v in published[1:45])
    assert published[-1] == (0.0, 0.0)  # by the across-the-line rule, no velocity
    (gone,) = predict_obstacles(seen, 60.0, 0.0, 0.0)  # not seen after 14.7 s
    assert gone.x_world_m == pytest.approx(40.0, abs=1.0)
