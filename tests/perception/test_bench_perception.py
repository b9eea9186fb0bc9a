"""`seahelm bench perception` on a short run: every figure of the issue, from real episodes."""

from __future__ import annotations

from seahelm.bench.perception import BINS, run


def test_bench_reports_every_figure_from_scored_episodes() -> None:
    figures = run(seed=0, episodes=1, duration_s=10.0, heldout_images=10, start_m=50.0)
    for key in ("render_ms", "detector_ms", "tracker_ms", "estimation_ms", "perception_step_ms"):
        assert figures[key] is not None and figures[key] > 0.0, key
    assert figures["perception_step_ms"] >= figures["detector_ms"] * 0.5
    assert 0.0 < figures["map50_95"] <= figures["map50"] <= 1.0
    assert set(figures["range_error_pct"]) == set(BINS) == {"50", "100", "200"}
    assert figures["scored_outputs"]["50"] > 0  # a boat 50-65 m ahead is mapped within 10 s
    assert figures["range_error_pct"]["50"] is not None
    assert 0.0 <= figures["footprint_iou"] <= 1.0
    assert 0.0 < figures["footprint_iou_bound"] < 1.0
