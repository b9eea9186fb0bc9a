"""The summary's ``colreg`` section from a real run, and its tally over a campaign."""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from seahelm.colreg.section import aggregate_colreg
from seahelm.runner import run_scenario
from seahelm.scenario import load_scenario, parse_scenario
from seahelm.summary import COLUMNS, colreg_figures, tracks_of

ENCOUNTER_KEYS = {
    "target",
    "type",
    "role",
    "entered_s",
    "cpa_s",
    "cpa_m",
    "passing_side",
    "crossed_ahead",
    "rules",
    "pass",
}

# a boat on the reciprocal course 3 m off the track, 250 m ahead: head-on by rule 14's words
HEAD_ON = {
    "name": "colreg-head-on",
    "duration_s": 140.0,
    "vessel": {"start": {"east_m": 0.0, "north_m": 0.0, "heading_deg": 90.0}},
    "mission": {"waypoints": [{"east_m": 600.0, "north_m": 0.0}]},
    "obstacles": [
        {
            "east_m": 250.0,
            "north_m": 3.0,
            "heading_deg": 270.0,
            "length_m": 12.0,
            "width_m": 4.0,
            "velocity": {"east_mps": -1.0, "north_mps": 0.0},
        }
    ],
}


def test_a_short_head_on_run_finds_its_encounter_in_a_json_valid_section() -> None:
    summary = run_scenario(parse_scenario(HEAD_ON, "test"), 0, "oracle").summary
    section = json.loads(json.dumps(summary["colreg"], allow_nan=False))
    assert set(section) == {"encounters", "rules", "types"}
    (encounter,) = section["encounters"]
    assert set(encounter) == ENCOUNTER_KEYS
    assert (encounter["target"], encounter["type"], encounter["role"]) == (
        0,
        "head-on",
        "both-give-way",
    )
    assert set(encounter["rules"]) == {"8", "14"} and encounter["crossed_ahead"] is None
    for rule in encounter["rules"].values():
        assert set(rule) == {"score", "pass", "why", "tests"} and 0.0 <= rule["score"] <= 1.0
        assert rule["pass"] == all(rule["tests"].values())
    # the tests of docs/colreg.md's table, by name
    assert set(encounter["rules"]["8"]["tests"]) == {"readily apparent", "early"}
    assert set(encounter["rules"]["14"]["tests"]) == {"to starboard", "not to port", "port to port"}
    assert encounter["pass"] == all(r["pass"] for r in encounter["rules"].values())
    assert encounter["passing_side"] in ("port", "starboard")
    assert encounter["entered_s"] < encounter["cpa_s"] <= summary["sim_time_s"]
    # between the hulls, as the summary's clearance: the closest approach is the least one
    assert encounter["cpa_m"] == round(summary["min_clearance_m"], 3)
    assert section["types"] == {"head-on": 1}
    assert section["rules"] == {
        rule: {"encounters": 1, "passed": int(s["pass"])} for rule, s in encounter["rules"].items()
    }


def test_a_run_without_boats_has_an_empty_section() -> None:
    table = np.zeros((0, len(COLUMNS)))
    scenario = load_scenario("open-water")
    assert colreg_figures(scenario, *tracks_of(scenario, table, [])) == {
        "encounters": [],
        "rules": {},
        "types": {},
    }


def _encounter(kind: str, **passes: bool) -> dict[str, object]:
    rules = {rule.removeprefix("r"): {"pass": ok, "tests": {}} for rule, ok in passes.items()}
    return {"type": kind, "rules": rules, "pass": all(passes.values())}


def test_a_campaign_tallies_each_rule_by_encounter_type() -> None:
    runs: list[dict[str, Any]] = [
        {"colreg": {"encounters": [_encounter("head-on", r8=False, r14=True)]}},
        {"colreg": {"encounters": [_encounter("head-on", r8=True, r14=True)]}},
        {
            "colreg": {
                "encounters": [
                    _encounter("crossing-give-way", r8=False, r15=True, r16=False),
                    _encounter("head-on", r8=False, r14=False),
                ]
            }
        },
        {"scenario": "from before the evaluator: no colreg section"},
    ]
    got = aggregate_colreg(runs)
    assert set(got) == {"head-on", "crossing-give-way"}
    head_on = got["head-on"]
    assert (head_on["encounters"], head_on["passed"]) == (3, 1)
    assert head_on["rules"]["8"] == {
        "encounters": 3, "passed": 1, "pass_rate": round(1 / 3, 3), "tests": {}
    }  # fmt: skip
    assert head_on["rules"]["14"]["passed"] == 2
    crossing = got["crossing-give-way"]
    assert crossing["rules"]["15"]["pass_rate"] == 1.0 and crossing["passed"] == 0


def _stand_on(**tests: bool) -> dict[str, Any]:
    named = {k.replace("_", " "): v for k, v in tests.items()}
    rule = {"pass": all(named.values()), "tests": named}
    return {"type": "crossing-stand-on", "rules": {"17": rule}, "pass": rule["pass"]}


def test_a_campaign_tallies_each_test_of_a_rule() -> None:
    """Rule 17's port-turn test counted apart from its keep-course test: a rule passed in 1 of
    3 encounters whose port test passed in 2 and keep test in 1."""
    runs = [
        {"colreg": {"encounters": [_stand_on(keep_course_and_speed=False, not_to_port=True)]}},
        {"colreg": {"encounters": [_stand_on(keep_course_and_speed=True, not_to_port=False)]}},
        {"colreg": {"encounters": [_stand_on(keep_course_and_speed=True, not_to_port=True)]}},
    ]
    rule = aggregate_colreg(runs)["crossing-stand-on"]["rules"]["17"]
    assert (rule["encounters"], rule["passed"]) == (3, 1)
    assert rule["tests"] == {
        "keep course and speed": {"encounters": 3, "passed": 2},
        "not to port": {"encounters": 3, "passed": 2},
    }
