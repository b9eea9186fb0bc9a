"""``seahelm campaign report``: a campaign read back from its folder, its closest approaches
plotted against each target's bearing and relative speed, and compared run by run with
another campaign of the same encounters."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from seahelm.campaign import run_family
from seahelm.campaign_report import PLOT_FILE, compare, target_points
from seahelm.cli import app
from seahelm.encounters import generate


def _summary(job: str, clearance: float, collision: bool, rule14: bool) -> dict[str, Any]:
    """A head-on run's summary, as a campaign keeps it: one target dead ahead on the
    reciprocal course, at the own vessel's speed."""
    return {
        "scenario": f"head-on-{job}", "seed": 0, "job": job, "family": "head-on",
        "collision": collision, "all_goals_reached": True, "min_clearance_m": clearance,
        "collision_boats": [0] if collision else [],
        "colreg": {"encounters": [{"target": 0, "type": "head-on", "cpa_m": clearance + 3.0,
                                   "rules": {"14": {"pass": rule14}}}]},
        "encounter": {"own_heading_deg": 90.0, "own_speed_mps": 1.0, "targets": [
            {"type": "head-on", "bearing_deg": 358.0, "speed_mps": 1.0, "heading_deg": 270.0}]},
    }  # fmt: skip


def test_runs_that_collide_or_fail_a_rule_now_are_worse_and_the_reverse_better() -> None:
    before = [
        _summary("a", 10.0, False, True),
        _summary("b", 10.0, False, True),
        _summary("c", 0.0, True, False),
        _summary("d", 10.0, False, True),
        _summary("e", 10.0, False, True),
    ]
    after = [
        _summary("a", -0.2, True, True),  # collides now
        _summary("b", 10.1, False, False),  # fails rule 14 now
        _summary("c", 6.0, False, True),  # passes clear now
        _summary("d", 10.2, False, True),  # the same, within noise
        _summary("f", 10.0, False, True),  # a run the other campaign has not
    ]
    c = compare(after, before)
    assert (c["shared_runs"], c["only_here"], c["only_there"]) == (4, 1, 1)
    assert {r["scenario"]: r["now_fails"] for r in c["worse"]} == {
        "head-on-a": ["no collision"],
        "head-on-b": ["rule 14, target 0"],
    }
    assert [r["scenario"] for r in c["better"]] == ["head-on-c"]
    assert c["better"][0]["now_passes"] == ["no collision", "rule 14, target 0"]
    assert c["collisions"] == [1, 1]  # now, before: over the shared runs


def test_a_head_on_target_closes_at_twice_the_speed_dead_ahead() -> None:
    (point,) = target_points([_summary("a", -0.5, True, False)])
    assert point["bearing_deg"] == pytest.approx(-2.0)
    assert point["relative_speed_mps"] == pytest.approx(2.0)
    assert point["cpa_m"] == 2.5 and point["touched"]


@pytest.fixture(scope="module")
def campaign_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A campaign of three generated encounters, cut to their first 30 s."""
    out = tmp_path_factory.mktemp("campaign")
    found = generate("all", 1, (1, 2), seed=11)[:3]
    short = {"duration_s": 30.0}
    encounters = [
        (str(e.family), e.scenario().model_copy(update=short), e.parameters()) for e in found
    ]
    run_family(encounters, jobs=1, perception="oracle", out=out)
    return out


def test_the_report_of_a_campaign_folder_is_its_aggregate_and_a_plot(campaign_folder: Path) -> None:
    done = CliRunner().invoke(app, ["campaign", "report", str(campaign_folder), "--json"])
    assert done.exit_code == 0, done.output
    result = json.loads(done.output)
    kept = [json.loads(p.read_text()) for p in campaign_folder.glob("*.json")]
    assert result["runs"] == len(kept) == 3
    assert set(result["by_family"]) == {s["family"] for s in kept}
    assert result["collisions"] == sum(s["collision"] for s in kept)
    assert len(result["code"]) == 1
    assert (
        result["plot"] == str(campaign_folder / PLOT_FILE)
        and (campaign_folder / PLOT_FILE).stat().st_size > 0
    )
    against = CliRunner().invoke(
        app,
        ["campaign", "report", str(campaign_folder), "--against", str(campaign_folder), "--json"],
    )
    same = json.loads(against.output)["against"]
    assert same["shared_runs"] == 3 and same["better"] == [] and same["worse"] == []
    table = CliRunner().invoke(app, ["campaign", "report", str(campaign_folder)])
    assert table.exit_code == 0 and "COLREG" in table.output


def test_a_folder_without_summaries_is_a_one_line_error(tmp_path: Path) -> None:
    (tmp_path / "notes.json").write_text(json.dumps({"hello": 1}))
    done = subprocess.run(
        [sys.executable, "-m", "seahelm", "campaign", "report", str(tmp_path)],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        f"seahelm: error: {tmp_path}: expected the run summaries of a campaign, found none"
    ]
