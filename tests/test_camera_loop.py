"""The closed loop on camera images (report III): the committed detector, tracking,
triangulation and waterline ranges, the map, the planner and the filter, on short stretches
of the report's scenarios. The whole scenarios over ten seeds are in the closing notes
(``seahelm campaign NAME --perception camera``): too long for the test suite."""

from __future__ import annotations

import os
from functools import cache
from typing import Any

import pytest
import yaml

from seahelm.nodes import CAMERA, DETECTIONS, OBSTACLES
from seahelm.runner import run_scenario
from seahelm.scenario import bundled_scenarios, parse_scenario

# The acceptance runs (marked `acceptance`): every case with SEAHELM_ACCEPTANCE=full
# (`make acceptance`), otherwise (`make test`) each stretch on seed 0.
FULL = os.environ.get("SEAHELM_ACCEPTANCE") == "full"


def _cases(cases: list[tuple[str, int]]) -> list[tuple[str, int]]:
    """Every case in full; else each on seed 0, but ``ahead``: the camera-dropout tests below
    run its stretch and pass its boat too."""
    if FULL:
        return cases
    return [(name, seed) for name, seed in cases if seed == 0 and name != "ahead"]


@cache
def _run(name: str, seed: int) -> dict[str, Any]:
    data = yaml.safe_load(bundled_scenarios()["paper-single-obstacle"].read_text())
    if name == "head-on":  # the bundled scenario from 260 m on: the boat 240 m ahead
        data = yaml.safe_load(bundled_scenarios()["head-on"].read_text())
        data["vessel"]["start"] = {"east_m": 260.0, "north_m": 0.0, "heading_deg": 90.0}
        data["mission"]["waypoints"] = [{"east_m": 400.0, "north_m": 0.0}]
    elif name == "ahead":  # the report's scenario 1 from 180 m before its boat to 100 m past
        data["vessel"]["start"] = {"east_m": 370.0, "north_m": 0.0, "heading_deg": 90.0}
        data["mission"]["waypoints"] = [{"east_m": 650.0, "north_m": 0.0}]
    else:  # two boats of scenario 2, the second behind the first, from 150 m before the first
        data["vessel"]["start"] = {"east_m": 60.0, "north_m": 25.0, "heading_deg": 67.4}
        data["mission"]["waypoints"] = [{"east_m": 330.0, "north_m": 137.5}]
        boat = {"length_m": 12.0, "width_m": 4.0}
        data["obstacles"] = [
            {"east_m": 200.0, "north_m": 60.0, "heading_deg": 20.0, **boat},
            {"east_m": 300.0, "north_m": 120.0, "heading_deg": 135.0, **boat},
        ]
    data["duration_s"] = 600.0
    data["perception"] = {"kind": "camera"}
    return run_scenario(parse_scenario(data, name), seed).summary


@pytest.mark.acceptance
@pytest.mark.parametrize(
    ("name", "seed"),
    # without the closing-speed estimate, head-on seed 0 passed at 0.09 m (docs/decisions.md)
    _cases([("ahead", 0), ("ahead", 1), ("two-boats", 0), ("two-boats", 1), ("head-on", 0)]),
)
def test_camera_perception_gets_there_without_touching(name: str, seed: int) -> None:
    s = _run(name, seed)
    assert s["fault"] is None
    assert s["all_goals_reached"], s
    assert not s["collision"]
    assert s["min_clearance_m"] > 2.0  # the planner's safety distance
    assert s["detections"] > 20 and s["obstacles_mapped"] >= 1
    assert s["range_error_pct_mean"] < 15.0


@pytest.mark.acceptance
@pytest.mark.parametrize("frozen", [False, True], ids=["silent", "frozen"])
def test_the_map_holds_the_boat_while_the_camera_is_silent(frozen: bool) -> None:
    """A camera dropout (``sensors.dropouts`` on the image topic) as the vessel closes on its
    boat: no frame (or, ``frozen``, the last one again and again) and no detection in the
    window (the perception node publishes only what a new frame showed), the map keeps
    publishing the boat, and the vessel passes it. The front camera alone: the others would
    see on (and cost two thirds of the run again)."""
    window = (130.0, 170.0)  # mapped from 112 s on; in the window 66 to 28 m ahead
    data = yaml.safe_load(bundled_scenarios()["paper-single-obstacle"].read_text())
    data["vessel"]["start"] = {"east_m": 370.0, "north_m": 0.0, "heading_deg": 90.0}
    data["mission"]["waypoints"] = [{"east_m": 650.0, "north_m": 0.0}]
    data["duration_s"] = 600.0
    data["perception"] = {"kind": "camera", "cameras": ["Front"]}
    data["sensors"] = {
        "dropouts": [
            {
                "topic": "/optical/Front/image_raw",
                "start_s": window[0],
                "end_s": window[1],
                "frozen": frozen,
            }
        ]
    }
    seen: dict[str, list[tuple[float, int]]] = {CAMERA: [], DETECTIONS: [], OBSTACLES: []}

    def observe(graph: Any, executor: Any) -> None:
        executor.tap(CAMERA, lambda t, m: seen[CAMERA].append((t, 1)))
        for topic in (DETECTIONS, OBSTACLES):
            executor.tap(topic, lambda t, m, k=topic: seen[k].append((t, len(m.obstacles))))

    s = run_scenario(parse_scenario(data, "camera-dropout"), 0, observe=observe).summary

    def inside(topic: str) -> list[int]:
        return [n for t, n in seen[topic] if window[0] <= t < window[1]]

    assert len(seen[CAMERA]) > 300 and len(inside(CAMERA)) == (120 if frozen else 0)
    assert len(seen[DETECTIONS]) > 300 and not inside(DETECTIONS)
    assert len(inside(OBSTACLES)) > 100 and min(inside(OBSTACLES)) >= 1
    assert s["fault"] is None and s["all_goals_reached"] and not s["collision"], s
    assert s["min_clearance_m"] > 2.0


#: camera silences about the head-on meeting (at about 250 s): the minute before it, and from
#: 40 s before to 20 s after (bench faults' camera-silent: the boat seen only from 100 to 80 m)
SILENCES = [(190.0, 250.0), (210.0, 270.0)]


@pytest.mark.acceptance
@pytest.mark.parametrize(
    ("silent", "seed"),
    [(w, seed) for w in SILENCES for seed in range(10)] if FULL else [(SILENCES[0], 0)],
    ids=lambda v: f"{v[0]:.0f}-{v[1]:.0f}s" if isinstance(v, tuple) else str(v),
)
def test_a_head_on_boat_met_with_the_camera_silent_is_passed_clear(
    silent: tuple[float, float], seed: int
) -> None:
    """The bundled head-on scenario with the front camera silent about the meeting: the
    safe-speed rule slows the vessel while it is blind, on a course altered to starboard.
    Before either it passed at 0.35 m (190-250 s, seed 0); before the alteration the later
    silence ran it down (seed 1, -0.10 m). The run ends once the boat is well past (330 s)."""
    data = yaml.safe_load(bundled_scenarios()["head-on"].read_text())
    data["duration_s"] = 330.0
    data["perception"] = {"kind": "camera"}
    data["sensors"] = {
        "dropouts": [
            {"topic": "/optical/Front/image_raw", "start_s": silent[0], "end_s": silent[1]}
        ]
    }
    s = run_scenario(parse_scenario(data, "blind-head-on"), seed).summary
    assert s["fault"] is None and not s["collision"], s
    assert s["safe_speed_steps"] > 0  # it was blind, and slowed
    assert s["min_clearance_m"] >= 5.0
