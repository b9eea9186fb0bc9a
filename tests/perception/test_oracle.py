"""The oracle sees what the chosen cameras cover: the union of their sectors within range."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from seahelm.interface import CAMERA_NAMES
from seahelm.messages import Obstacle
from seahelm.parameters import oracle_params
from seahelm.perception.oracle import visible_obstacles
from seahelm.schema.perception import Perception

#: a boat 60 m off on each camera's axis (the vessel at the origin heading east): 40 deg and
#: more outside the neighbouring cameras' 100 deg sectors (its corners within 6 deg of it)
ON_AXIS = {
    "Front": Obstacle(0, 60.0, 0.0, 0.0, 10.0, 3.0),
    "Starboard": Obstacle(1, 0.0, -60.0, 0.0, 10.0, 3.0),
    "Back": Obstacle(2, -60.0, 0.0, 0.0, 10.0, 3.0),
    "Port": Obstacle(3, 0.0, 60.0, 0.0, 10.0, 3.0),
}
SUBSETS = [c for n in range(1, 5) for c in itertools.combinations(CAMERA_NAMES, n)]


@pytest.mark.parametrize("cameras", SUBSETS, ids=["+".join(c) for c in SUBSETS])
def test_the_oracle_sees_a_boat_only_in_a_chosen_cameras_sector(cameras: tuple[str, ...]) -> None:
    params = oracle_params(Perception(kind="oracle", cameras=cameras))  # type: ignore[arg-type]
    seen = visible_obstacles(0.0, 0.0, 0.0, tuple(ON_AXIS.values()), params,
                             np.random.default_rng(0))  # fmt: skip
    assert {o.id for o in seen} == {ON_AXIS[name].id for name in cameras}


def test_a_boat_astern_is_seen_with_the_back_camera_only() -> None:
    """Astern, 50 m off and a few metres off the stern line, the vessel heading north-east."""
    yaw = math.radians(45.0)
    boat = Obstacle(7, -50.0 * math.cos(yaw) + 3.0, -50.0 * math.sin(yaw), yaw, 12.0, 4.0)
    for cameras in SUBSETS:
        params = oracle_params(Perception(kind="oracle", cameras=cameras))  # type: ignore[arg-type]
        seen = visible_obstacles(0.0, 0.0, yaw, (boat,), params, np.random.default_rng(0))
        assert bool(seen) == ("Back" in cameras), cameras


def test_the_oracle_sees_nothing_beyond_its_range_in_any_sector() -> None:
    far = tuple(Obstacle(o.id, 3.0 * o.x_world_m, 3.0 * o.y_world_m, 0.0, 10.0, 3.0)
                for o in ON_AXIS.values())  # fmt: skip
    params = oracle_params(Perception(kind="oracle", range_m=150.0))
    assert visible_obstacles(0.0, 0.0, 0.0, far, params, np.random.default_rng(0)) == ()
