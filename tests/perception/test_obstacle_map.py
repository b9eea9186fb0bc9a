from __future__ import annotations

import numpy as np
import pytest

from seahelm.messages import Obstacle
from seahelm.perception.obstacle_map import MapEntry, predict_obstacles, update_map


def test_exact_detections_replace_and_stale_ones_expire() -> None:
    entries: dict[int, MapEntry] = {}
    entries = update_map(entries, [Obstacle(1, 10.0, 0.0, 0.0, 5.0, 2.0)], 0.0, 30.0)
    entries = update_map(entries, [Obstacle(1, 12.0, 0.0, 0.0, 5.0, 2.0)], 1.0, 30.0)
    assert entries[1].obstacle.x_world_m == 12.0
    assert update_map(entries, [], 40.0, 30.0) == {}


def test_noisy_footprints_are_averaged_and_give_a_velocity() -> None:
    """A boat at 0.5 m/s north reported without velocity and with 1 m noise, at 3 Hz."""
    rng = np.random.default_rng(0)
    entries: dict[int, MapEntry] = {}
    for k in range(300):
        t = k / 3.0
        x, y = 50.0 + rng.normal(0, 1.0), 0.5 * t + rng.normal(0, 1.0)
        entries = update_map(entries, [Obstacle(4, x, y, 0.0, 10.0, 3.0)], t, 30.0, gain=0.3)
    ob = entries[4].obstacle
    assert ob.vy_world_mps == pytest.approx(0.5, abs=0.1)
    assert ob.vx_world_mps == pytest.approx(0.0, abs=0.1)
    assert ob.y_world_m == pytest.approx(0.5 * 299 / 3.0, abs=1.0)
    (ahead,) = predict_obstacles(entries, 299 / 3.0 + 10.0, 0.0, 0.0)
    assert ahead.y_world_m == pytest.approx(0.5 * (299 / 3.0 + 10.0), abs=1.5)
