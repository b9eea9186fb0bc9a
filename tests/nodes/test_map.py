"""The obstacle-map node between its topics: it fuses ``/seahelm/detections`` and publishes
``/seahelm/obstacles`` every step, closest to the own vessel first (report II)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from seahelm.messages import Obstacle, ObstacleArray, Odometry
from seahelm.nodes import DETECTIONS, OBSTACLES, STATE
from seahelm.nodes.perception import MapNode
from seahelm.perception.obstacle_map import MapParams
from seahelm.runtime.node import Inputs


def _own(t_s: float, x_m: float = 0.0, y_m: float = 0.0) -> Odometry:
    return Odometry(t_s, x_m, y_m, 0.0, 0.0, 0.0, 0.0)


def _boat(id_: int, x_m: float, y_m: float = 0.0, length_m: float = 10.0) -> Obstacle:
    return Obstacle(id_, x_m, y_m, 0.0, length_m, 0.4 * length_m)


#: an exact oracle's map: each view taken as it is, no association gate, kept 300 s
ORACLE_LIKE: dict[str, Any] = {"forget_after_s": 300.0, "gain": 1.0, "velocity_gain": 0.005}
ORACLE_LIKE |= {"moving_min_mps": 0.1, "moving_min_age_s": 10.0, "gate_fraction": None}
ORACLE_LIKE |= {"gate_min_m": 5.0, "shrink_gain": None, "velocity_min_range_m": 0.0}


class _Map:
    """A map node with ``ORACLE_LIKE`` parameters but ``changed``, reset with a seed, stepped
    with what perception published since its last step; returns what it publishes."""

    def __init__(self, **changed: Any) -> None:
        self.node = MapNode(MapParams(**{**ORACLE_LIKE, **changed}), rate_hz=10.0)
        self.state = self.node.initial_state(np.random.default_rng(0))

    def step(
        self, t_s: float, *detections: ObstacleArray, own: Odometry | None = None
    ) -> ObstacleArray:
        own = own if own is not None else _own(t_s)
        latest = {STATE: own, **({DETECTIONS: detections[-1]} if detections else {})}
        step = self.node.step(
            t_s, self.state, Inputs({DETECTIONS: detections, STATE: (own,)}, latest)
        )
        self.state = step.state
        out: ObstacleArray = step.outputs[OBSTACLES]
        assert out.stamp_s == t_s
        return out


def test_the_map_publishes_every_step_and_stamps_the_last_perception_update() -> None:
    m = _Map()
    assert m.step(0.1) == ObstacleArray(0.1, (), None)  # nothing seen yet
    out = m.step(0.2, ObstacleArray(0.15, (_boat(1, 50.0),)))
    assert [o.id for o in out.obstacles] == [1] and out.sensed_s == 0.15
    out = m.step(0.3)  # no new detection: the boat again, the update's stamp kept
    assert [o.id for o in out.obstacles] == [1] and out.sensed_s == 0.15


def test_the_map_lists_the_boats_closest_to_the_own_vessel_first() -> None:
    m = _Map()
    seen = ObstacleArray(1.0, (_boat(1, 50.0), _boat(2, -20.0), _boat(3, 0.0, 100.0)))
    assert [o.id for o in m.step(1.0, seen, own=_own(1.0)).obstacles] == [2, 1, 3]
    assert [o.id for o in m.step(1.1, own=_own(1.1, 45.0)).obstacles] == [1, 2, 3]
    assert [o.id for o in m.step(1.2, own=_own(1.2, 0.0, 90.0)).obstacles] == [3, 2, 1]


@pytest.mark.parametrize("gain", [1.0, 0.5, 0.3])
def test_a_boat_seen_again_moves_towards_the_new_view_by_the_gain(gain: float) -> None:
    """An alpha filter on the centre: gain 1 takes each view as it is, below 1 averages."""
    m = _Map(gain=gain)
    m.step(1.0, ObstacleArray(1.0, (_boat(1, 50.0),)))
    (out,) = m.step(1.5, ObstacleArray(1.5, (_boat(1, 54.0, 2.0),))).obstacles
    assert (out.x_world_m, out.y_world_m) == pytest.approx((50.0 + gain * 4.0, gain * 2.0))


def test_every_view_since_the_last_step_is_fused_oldest_first() -> None:
    m = _Map()
    views = (
        ObstacleArray(1.0, (_boat(1, 40.0),)),
        ObstacleArray(1.1, (_boat(1, 48.0), _boat(2, 80.0))),
        ObstacleArray(1.2, (_boat(1, 56.0),)),
    )
    out = m.step(1.25, *views)
    assert [(o.id, o.x_world_m) for o in out.obstacles] == [(1, 56.0), (2, 80.0)]
    assert out.sensed_s == 1.2


@pytest.mark.parametrize(("shrink_gain", "shrunk_m"), [(None, 12.0 - 0.5 * 10.0), (0.25, 9.5)])
def test_a_smaller_view_shrinks_the_boat_by_the_shrink_gain(
    shrink_gain: float | None, shrunk_m: float
) -> None:
    """Gain 0.5: a longer view (14 m for 10 m) grows the boat by the gain, to 12 m; a shorter
    one (2 m), mostly a partial view, shrinks it by ``shrink_gain`` when set, else by the gain."""
    m = _Map(gain=0.5, shrink_gain=shrink_gain)
    m.step(1.0, ObstacleArray(1.0, (_boat(1, 50.0, length_m=10.0),)))
    (grown,) = m.step(1.5, ObstacleArray(1.5, (_boat(1, 50.0, length_m=14.0),))).obstacles
    assert grown.length_m == pytest.approx(12.0)
    (shrunk,) = m.step(2.0, ObstacleArray(2.0, (_boat(1, 50.0, length_m=2.0),))).obstacles
    assert shrunk.length_m == pytest.approx(shrunk_m)


@pytest.mark.parametrize("forget_after_s", [5.0, 60.0])
def test_a_boat_not_seen_for_forget_after_s_is_dropped(forget_after_s: float) -> None:
    m = _Map(forget_after_s=forget_after_s)
    m.step(10.0, ObstacleArray(10.0, (_boat(1, 50.0), _boat(2, 80.0))))
    m.step(12.0, ObstacleArray(12.0, (_boat(2, 80.0),)))  # boat 2 seen 2 s later
    kept = m.step(10.0 + forget_after_s - 0.1)
    assert [o.id for o in kept.obstacles] == [1, 2]
    later = m.step(10.0 + forget_after_s + 0.1)  # no detection needed to forget
    assert [o.id for o in later.obstacles] == [2]
    assert m.step(12.0 + forget_after_s + 0.1).obstacles == ()


@pytest.mark.parametrize("gate_fraction", [None, 0.3])
def test_a_new_track_id_near_a_mapped_boat_joins_it_only_with_a_gate(
    gate_fraction: float | None,
) -> None:
    """A camera track lost and found again under a new id 3 m off a boat 50 m ahead: within
    the gate (0.3 x 50 m) it stays the one obstacle under its first id; without a gate it is
    another obstacle beside it."""
    m = _Map(gate_fraction=gate_fraction)
    m.step(1.0, ObstacleArray(1.0, (_boat(1, 50.0),)))
    out = m.step(1.5, ObstacleArray(1.5, (_boat(7, 50.0, 3.0),))).obstacles
    if gate_fraction is None:
        assert sorted(o.id for o in out) == [1, 7]
    else:
        (joined,) = out
        assert joined.id == 1 and joined.y_world_m == pytest.approx(3.0)  # gain 1: the new view
