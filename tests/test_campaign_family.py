"""Campaigns of generated encounters: every encounter run once with its own seed, each summary
marked with its family and kept under --out, the aggregate also given per family."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from seahelm.campaign import aggregate_by_family, run_family
from seahelm.encounters import generate
from seahelm.runner import run_scenario
from seahelm.scenario import Scenario


def _short(
    family: str, count: int, duration_s: float
) -> list[tuple[str, Scenario, dict[str, Any]]]:
    found = generate(family, count, (1, 2), seed=3)
    short = {"duration_s": duration_s}
    return [(str(e.family), e.scenario().model_copy(update=short), e.parameters()) for e in found]


def test_a_family_campaign_runs_each_encounter_with_its_seed_and_aggregates_by_family(
    tmp_path: Path,
) -> None:
    encounters = [*_short("head-on", 2, 20.0), *_short("crossing-stand-on", 1, 20.0)]
    summaries = run_family(encounters, jobs=1, perception="oracle", out=tmp_path)
    assert [s["scenario"] for s in summaries] == [sc.name for _, sc, _ in encounters]
    assert [s["family"] for s in summaries] == ["head-on", "head-on", "crossing-stand-on"]
    assert [s["encounter"] for s in summaries] == [drawn for _, _, drawn in encounters]
    _, scenario, _ = encounters[2]
    alone = run_scenario(scenario, scenario.seed, "oracle").summary
    assert summaries[2]["seed"] == scenario.seed
    assert summaries[2]["min_clearance_m"] == alone["min_clearance_m"]
    kept = sorted(json.loads(p.read_text())["scenario"] for p in tmp_path.glob("*.json"))
    assert kept == sorted(s["scenario"] for s in summaries)
    agg = aggregate_by_family(summaries)
    assert agg["runs"] == 3
    assert {k: v["runs"] for k, v in agg["by_family"].items()} == {
        "crossing-stand-on": 1,
        "head-on": 2,
    }
    least = min(s["min_clearance_m"] for s in summaries[:2])
    assert agg["by_family"]["head-on"]["min_clearance_m_min"] == pytest.approx(least)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["head-on", "--family", "all"], "campaign: expected a scenario or --family, got both"),
        ([], "campaign: expected a scenario or --family, got neither"),
        (
            ["--family", "all", "--seeds", "0-3"],
            "--seeds: each generated encounter runs with its own seed; use --seed",
        ),
        (
            ["--family", "all", "--cameras", "Front,Back,Front"],
            "--cameras: expected each camera once, got Front,Back,Front",
        ),
        (
            ["head-on", "--manoeuvring", "0.5"],
            "--manoeuvring: expected with --family (a scenario's boats are its own)",
        ),
        (
            ["--family", "all", "--manoeuvring", "1.5"],
            "--manoeuvring: expected a share within 0-1, got 1.5",
        ),
    ],
)
def test_a_family_campaign_refuses_mixed_arguments_in_one_line(
    args: list[str], message: str
) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "seahelm", "campaign", *args],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [f"seahelm: error: {message}"]
