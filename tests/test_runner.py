"""Faults during a run: fallbacks, never a crash, and the logs up to the fault are kept."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import pytest

from seahelm.messages import PoseStamped
from seahelm.nodes import POSE
from seahelm.nodes.simulator import SensorsNode
from seahelm.runner import run_scenario
from seahelm.runtime.node import Inputs, Step
from seahelm.scenario import load_scenario
from seahelm.summary import COLUMNS


def test_nan_measurements_are_survived(monkeypatch: pytest.MonkeyPatch) -> None:
    """A GNSS receiver that emits NaN fixes for a minute: the filter skips them."""
    original = SensorsNode.step

    def broken(self: SensorsNode, t_s: float, state: Any, inputs: Inputs) -> Step[Any]:
        step = original(self, t_s, state, inputs)
        if 60.0 <= t_s < 120.0 and POSE in step.outputs:
            pose: PoseStamped = step.outputs[POSE]
            nan = type(pose.position)(math.nan, math.nan, math.nan)
            return Step(step.state, {**step.outputs, POSE: PoseStamped(pose.header, nan)})
        return step

    monkeypatch.setattr(SensorsNode, "step", broken)
    s = run_scenario(load_scenario("open-water"), 0, "oracle").summary
    assert s["fault"] is None
    assert s["all_goals_reached"]
    assert s["fusion_position_rms_m"] < 1.0


def test_a_bug_in_a_node_ends_the_run_but_keeps_the_log(
    fusion_fails_at: Callable[[float], None],
) -> None:
    fusion_fails_at(30.0)
    result = run_scenario(load_scenario("open-water"), 0, "oracle")
    assert result.summary["fault"] == "RuntimeError at t=30.00 s: simulated bug"
    t = result.table[:, COLUMNS.index("t_s")]
    assert len(t) > 250 and t[-1] < 30.0


def test_oracle_perception_scores_perfectly() -> None:
    """The perception figures of summary.json: exact rectangles give IoU 1 and no range error."""
    s = run_scenario(
        load_scenario("paper-multi-obstacle").model_copy(update={"duration_s": 500.0}), 0, "oracle"
    ).summary
    assert s["detections"] > 0 and s["obstacles_mapped"] >= 2
    assert s["footprint_iou_mean"] == pytest.approx(1.0, abs=1e-4)
    assert s["range_error_pct_mean"] == pytest.approx(0.0, abs=1e-6)
