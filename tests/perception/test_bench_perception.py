"""`seahelm bench perception` on a short run: every figure it reports, from real episodes."""

from __future__ import annotations

import math

import pytest

from seahelm.bench.perception import BINS, run, true_shape_at_estimate
from seahelm.messages import Obstacle, Odometry


def test_bench_reports_every_figure_from_scored_episodes() -> None:
    figures = run(seed=0, episodes=1, duration_s=10.0, heldout_images=10, start_m=50.0)
    # the timings are there, each a measured wall time; their sizes are the machine's
    timings = ("render_ms", "detector_ms", "tracker_ms", "estimation_ms", "perception_step_ms")
    for key in (*timings, "perception_step_p95_ms", "real_time_factor"):
        assert isinstance(figures[key], float) and math.isfinite(figures[key]), key
        assert figures[key] > 0.0, key
    assert figures["perception_step_p95_ms"] >= figures["perception_step_ms"]  # one sample
    assert 0.0 < figures["map50_95"] <= figures["map50"] <= 1.0
    assert set(figures["range_error_pct"]) == set(BINS) == {"50", "100", "200"}
    assert figures["scored_outputs"]["50"] > 0  # a boat 50-65 m ahead is mapped within 10 s
    assert figures["range_error_pct"]["50"] is not None
    assert 0.0 <= figures["footprint_iou"] <= 1.0
    assert 0.0 < figures["footprint_iou_bound"] < 1.0
    assert 0.0 <= figures["footprint_iou_range_bound"] <= 1.0
    assert figures["camera"] == "640x360"


def test_bench_at_njords_camera_size_maps_the_boat_from_1920x1080_frames() -> None:
    figures = run(seed=0, episodes=1, duration_s=10.0, heldout_images=10, start_m=50.0,
                  camera_px=(1920, 1080))  # fmt: skip
    assert figures["camera"] == "1920x1080"
    assert figures["scored_outputs"]["50"] > 0 and figures["range_error_pct"]["50"] is not None
    assert 0.0 < figures["map50"] <= 1.0


def test_range_bound_keeps_only_the_estimates_near_edge_and_bearing() -> None:
    own = Odometry(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    true = Obstacle(0, 50.0, 0.0, 0.0, 12.0, 4.0)  # end on: its near edge 44 m off
    broadside_same_near_edge = Obstacle(1, 45.0, 0.0, math.pi / 2, 6.0, 2.0)
    assert true_shape_at_estimate(broadside_same_near_edge, true, own) == pytest.approx(1.0)
    two_m_far = Obstacle(1, 49.0, 0.0, 0.0, 6.0, 6.0)  # 12 x 4 moved 2 m: 40 / 56
    assert true_shape_at_estimate(two_m_far, true, own) == pytest.approx(40.0 / 56.0)
    one_m_aside = Obstacle(1, 47.0, 1.0, 0.0, 6.0, 6.0)  # 12 x 4 moved 1 m across: 36 / 60
    assert true_shape_at_estimate(one_m_aside, true, own) == pytest.approx(36.0 / 60.0)
