"""`seahelm bench campaign`: the throughput of a campaign of generated encounters."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from seahelm.cli import app


def test_the_campaign_bench_reports_encounters_per_hour_from_its_own_runs() -> None:
    args = ["bench", "campaign", "--family", "head-on", "--count", "1", "--targets", "1"]
    done = CliRunner().invoke(app, [*args, "--jobs", "1", "--json"])
    assert done.exit_code == 0, done.output
    figures = json.loads(done.output)
    assert figures["runs"] == 1 and figures["jobs"] == 1
    assert figures["encounters_per_hour"] == pytest.approx(3600.0 / figures["wall_s"], rel=0.01)
    # one run: the campaign's wall time holds the run's and what it took to hand it out
    assert 0.0 < figures["run_wall_s_median"] <= figures["wall_s"]
    assert figures["overhead_s_per_run"] >= 0.0
    assert figures["sim_time_s_median"] > 200.0  # the encounter was sailed: tcpa 200-300 s
