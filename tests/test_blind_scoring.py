"""The scoring never goes blind: what the vessel side knows does not decide what the summary
says. A vessel whose GNSS never speaks drifts on a current into a boat; the run is scored from
the simulator's truth and clock, and failed."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from seahelm.geometry import GeodeticOrigin
from seahelm.messages import Header, Point, PoseStamped
from seahelm.nodes import POSE, TWIST
from seahelm.nodes.fusion import FusionNode
from seahelm.parameters import fusion_params
from seahelm.results import write_results
from seahelm.runner import run_scenario
from seahelm.runtime.node import Inputs
from seahelm.scenario import parse_scenario
from seahelm.schema.fusion import Fusion
from seahelm.schema.sensors import Sensors

#: a 12 x 12 m boat 60 m east, a current of 0.5 m/s east that sets the vessel onto it
BLIND = {
    "name": "blind",
    "duration_s": 300,
    "environment": {"current": {"east_mps": 0.5, "north_mps": 0.0}},
    "mission": {"waypoints": [{"east_m": 0, "north_m": 400}]},
    "obstacles": [{"east_m": 60, "north_m": 0, "length_m": 12, "width_m": 12}],
}


@pytest.mark.parametrize(
    "sensors",
    [
        {"dropouts": [{"topic": "/nav/pose", "start_s": 0, "end_s": 300}]},
        {"drop_probability": 1.0},
    ],
    ids=["pose-silent", "every-message-lost"],
)
def test_a_vessel_that_never_localises_is_scored_from_the_truth(
    sensors: dict[str, object], tmp_path: Path
) -> None:
    scenario = parse_scenario({**BLIND, "sensors": sensors}, "blind.yaml")
    result = run_scenario(scenario, perception="oracle")
    s = result.summary
    assert s["sim_time_s"] == pytest.approx(300.0, abs=0.2)  # the simulated clock, not 0
    # drifting 0.5 m/s east from 60 m - 6 m - the hull's half length: inside the boat by 108 s
    assert s["collision"] is True and s["min_clearance_m"] < 0.0
    assert s["blind_steps"] >= 0.9 * 300 * scenario.control.path_following.rate_hz
    assert s["fault"] is not None and "never localised" in s["fault"]
    write_results(result, tmp_path, scenario.vessel.force_limit)
    assert json.loads((tmp_path / "summary.json").read_text())["collision"] is True


def test_a_summary_holds_no_nan_or_infinity() -> None:
    from seahelm.summary import finite_figures

    figures = finite_figures({"a": 1.0, "b": math.nan, "c": {"d": math.inf}, "e": None})
    assert figures["a"] == 1.0 and figures["b"] is None and figures["c"] == {"d": None}
    assert set(figures["not_computed"]) == {"b", "c.d"}
    json.dumps(figures, allow_nan=False)  # valid JSON


def test_a_nan_fix_is_counted_as_rejected() -> None:
    origin = GeodeticOrigin(59.9, 10.7)
    node = FusionNode(origin, fusion_params(Fusion(), Sensors()))
    state = node.initial_state(np.random.default_rng(0))
    lat, lon = origin.to_geodetic(0.0, 0.0)
    fixes = [
        PoseStamped(Header(0.0), Point(lat, lon, 90.0)),
        PoseStamped(Header(0.2), Point(math.nan, lon, 90.5)),
        PoseStamped(Header(0.4), Point(lat, math.nan, 91.0)),
    ]
    rejected = []
    for fix in fixes:
        step = node.step(fix.header.stamp_s, state, Inputs({POSE: (fix,), TWIST: ()}, {}))
        state = step.state
        rejected.append(state.filter.rejected)
    assert rejected == [0, 1, 2]
