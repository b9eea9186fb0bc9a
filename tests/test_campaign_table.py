"""A campaign's runs as one Parquet table (seahelm.campaign_table): a row per run, read back
with pyarrow, holds the summary's figures."""

from __future__ import annotations

import json
from pathlib import Path

import pyarrow.parquet as pq
from typer.testing import CliRunner

from seahelm.cli import app


def test_a_campaign_writes_a_row_per_run_with_its_summarys_figures(
    tmp_path: Path, tiny_scenario: Path
) -> None:
    scenario = tiny_scenario
    out = tmp_path / "out"
    args = ["campaign", str(scenario), "--seeds", "0-2", "--jobs", "1", "--perception", "oracle"]
    done = CliRunner().invoke(app, [*args, "--out", str(out)])
    assert done.exit_code == 0, done.output
    table = pq.read_table(out / "runs.parquet").to_pylist()
    assert [r["seed"] for r in table] == [0, 1, 2]
    for r in table:
        summary = json.loads((out / f"tiny-seed{r['seed']}.json").read_text())
        for key in ("min_clearance_m", "collision", "sim_time_s", "all_goals_reached", "fault"):
            assert r[key] == summary[key], key
        for fallback, n in summary["planner_fallbacks"].items():
            assert r[f"fallback_{fallback}"] == n


def test_a_family_campaign_table_flattens_the_colreg_tally(tmp_path: Path) -> None:
    out = tmp_path / "out"
    args = ["campaign", "--family", "head-on", "--count", "1", "--targets", "1", "--jobs", "1"]
    done = CliRunner().invoke(app, [*args, "--perception", "oracle", "--out", str(out)])
    assert done.exit_code == 0, done.output
    (r,) = pq.read_table(out / "runs.parquet").to_pylist()
    (path,) = out.glob("head-on-*.json")
    summary = json.loads(path.read_text())
    assert r["family"] == "head-on"
    for rule, tally in summary["colreg"]["rules"].items():
        assert (r[f"rule_{rule}_encounters"], r[f"rule_{rule}_passed"]) == (
            tally["encounters"],
            tally["passed"],
        )
    assert r["encounters_head_on"] == summary["colreg"]["types"]["head-on"] >= 1
