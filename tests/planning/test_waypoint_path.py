from __future__ import annotations

import numpy as np
import pytest

from seahelm.planning.path import PathEvaluator
from seahelm.planning.waypoint_path import waypoint_path


def test_path_passes_near_waypoints_at_cruise_speed() -> None:
    wps = [(300.0, 0.0), (300.0, 300.0), (0.0, 300.0)]
    msg = waypoint_path((0.0, 0.0), wps, 1.5, 7, 3.0)
    assert msg.id == 7 and msg.stamp_s == 3.0
    path = PathEvaluator.from_message(msg)
    g = np.linspace(path.gamma_start, path.gamma_end, 20000)
    speed = np.linalg.norm(path.derivative(g), axis=1)
    assert speed.min() > 0.9 * 1.5 and speed.max() < 1.1 * 1.5
    pts = path.spline(g)
    for w in wps:
        assert (
            np.linalg.norm(pts - np.array(w), axis=1).min() <= 2.0 * 1.01
        )  # the arc, up to interpolation error
    assert pts[0] == pytest.approx([0.0, 0.0])
    assert pts[-1] == pytest.approx(wps[-1])


def test_single_waypoint_is_a_straight_line() -> None:
    path = PathEvaluator.from_message(waypoint_path((0.0, 0.0), [(100.0, 50.0)], 1.0, 0, 0.0))
    pts = path.sample(200)
    direction = np.array([100.0, 50.0]) / np.hypot(100.0, 50.0)
    lateral = pts @ np.array([-direction[1], direction[0]])
    assert np.abs(lateral).max() < 1e-6
