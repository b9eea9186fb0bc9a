"""The fault-injection matrix: every case is a valid scenario whose fault covers the encounter."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from seahelm.bench.faults import CASES, ENCOUNTERS, encounter_time_s, fault_scenario, run
from seahelm.interface import CAMERA_NAMES
from seahelm.scenario import bundled_scenarios, load_scenario


def test_encounter_time_is_the_closest_approach_of_the_nominal_tracks() -> None:
    # head-on: the vessel from 0 east at 1 m/s, the boat from 500 east at -1 m/s: they meet
    # at 250 s; crossing: the boat from 150 m south at 0.5 m/s crosses the track at 300 east
    # when the vessel is there, at 300 s
    for name, expected in (("head-on", 250.0), ("crossing", 300.0)):
        raw = yaml.safe_load(bundled_scenarios()[name].read_text(encoding="utf-8"))
        assert encounter_time_s(raw) == pytest.approx(expected, abs=1.0)


@pytest.mark.parametrize("name", ENCOUNTERS)
def test_every_case_loads_and_its_fault_is_on_at_the_encounter(name: str, tmp_path: Path) -> None:
    raw = yaml.safe_load(bundled_scenarios()[name].read_text(encoding="utf-8"))
    t_s = encounter_time_s(raw)
    for case in CASES:
        path = tmp_path / f"{case}.yaml"
        path.write_text(yaml.safe_dump(fault_scenario(name, case)), encoding="utf-8")
        scenario = load_scenario(path)
        sensors = scenario.sensors
        windows = [
            *sensors.dropouts,
            *sensors.faults,
            *scenario.perception.faults,
            *scenario.control.planner.faults,
        ]
        # the cameras silent: one dropout per camera, over the same window
        assert len(windows) == (len(CAMERA_NAMES) if case == "camera-silent" else 1), case
        assert all(w.start_s <= t_s <= w.end_s for w in windows), case


def test_nan_fixes_are_counted_and_the_summaries_stay_json(tmp_path: Path) -> None:
    figures = run(tmp_path, [0], ("oracle",), ("dock",), ("gnss-nan",), jobs=1)
    (row,) = figures["cases"]
    assert row["runs"] == 1 and row["crashes"] == 0 and row["invalid_json"] == 0
    assert row["fusion_rejected"] > 0
    for path in (tmp_path / "runs").rglob("*.json"):
        json.loads(path.read_text(encoding="utf-8"))


def test_forced_planner_failures_are_counted_and_the_run_goes_on(tmp_path: Path) -> None:
    figures = run(tmp_path, [0], ("oracle",), ("dock",), ("planner-fail",), jobs=1)
    (row,) = figures["cases"]
    assert row["runs"] == 1 and row["crashes"] == 0 and row["invalid_json"] == 0
    assert row["collisions"] == 0 and row["planner_failures_forced"] > 0
