"""A sensor's dropout is counted in the summary: the longest silence of each sensor topic."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from seahelm.runner import run_scenario
from seahelm.scenario import load_scenario


@pytest.mark.parametrize("topic", ["/nav/pose", "/nav/twist"])
def test_the_longest_silence_is_the_dropout(topic: str, tmp_path: Path) -> None:
    start_s, end_s = 50.0, 95.0
    doc = {
        "name": "silence",
        "duration_s": 120,
        "mission": {"waypoints": [{"east_m": 150, "north_m": 0}]},
        "perception": {"kind": "oracle"},
        "sensors": {"dropouts": [{"topic": topic, "start_s": start_s, "end_s": end_s}]},
    }
    path = tmp_path / "silence.yaml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    scenario = load_scenario(path)
    summary = run_scenario(scenario, 0).summary
    rate_hz = (
        scenario.sensors.gnss.rate_hz
        if topic == "/nav/pose"
        else (scenario.sensors.velocity.rate_hz)
    )
    silent, other = (
        ("pose_silence_max_s", "twist_silence_max_s")
        if topic == "/nav/pose"
        else ("twist_silence_max_s", "pose_silence_max_s")
    )
    # from the last message before the dropout to the first after it
    assert end_s - start_s <= summary[silent] <= end_s - start_s + 2.0 / rate_hz + 1e-6
    assert summary[other] < 0.5
