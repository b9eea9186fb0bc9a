"""A campaign started again on its folder runs only what is missing: killed outright (SIGKILL)
halfway and restarted with the same arguments, it gives the uninterrupted campaign's aggregate,
and it keeps the summaries that were finished; a summary of another run is run again. A run
that raises is an error row, and the campaign goes on."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from seahelm import campaign
from seahelm.runner import RunResult
from seahelm.scenario import Scenario

SEEDS = "0-5"


def _argv(scenario: Path, out: Path) -> list[str]:
    argv = [sys.executable, "-m", "seahelm", "campaign", str(scenario), "--perception", "oracle"]
    return [*argv, "--seeds", SEEDS, "--jobs", "1", "--out", str(out)]


def _campaign(scenario: Path, out: Path) -> dict[str, object]:
    done = subprocess.run(_argv(scenario, out), capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    aggregate: dict[str, object] = json.loads(done.stdout)
    return aggregate


def _stamps(out: Path) -> dict[str, int]:
    return {p.name: p.stat().st_mtime_ns for p in out.glob("*.json")}


def test_a_campaign_killed_halfway_and_started_again_is_the_uninterrupted_one(
    tmp_path: Path, tiny_scenario: Path
) -> None:
    scenario = tiny_scenario
    out = tmp_path / "killed"
    proc = subprocess.Popen(_argv(scenario, out), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 180.0
        while len(list(out.glob("*.json"))) < 3 and time.monotonic() < deadline:
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)  # no handler runs: as a power cut
        proc.wait(30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    before = _stamps(out)
    assert 3 <= len(before) < 6, before  # killed halfway
    resumed = _campaign(scenario, out)
    after = _stamps(out)
    assert len(after) == 6
    assert all(after[name] == stamp for name, stamp in before.items())  # kept, not run again
    assert resumed == _campaign(scenario, tmp_path / "whole")  # the same totals

    # a summary of another run in the folder (here the scenario edited since) is run again
    scenario.write_text(scenario.read_text().replace("east_m: 15.0", "east_m: 16.0"))
    again = _campaign(scenario, out)
    assert all(_stamps(out)[name] != stamp for name, stamp in after.items())
    assert again["runs"] == 6 and again != resumed


def test_a_run_that_raises_is_an_error_row_and_the_campaign_goes_on(
    tmp_path: Path, tiny_scenario: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    scenario = tiny_scenario
    original = campaign.run_scenario

    def run(sc: Scenario, seed: int, perception: str | None = None) -> RunResult:
        if seed == 1:
            raise RuntimeError("a bug in one run")
        return original(sc, seed, perception)

    monkeypatch.setattr(campaign, "run_scenario", run)
    out = tmp_path / "out"
    summaries = campaign.run_campaign(str(scenario), [0, 1, 2], 1, "oracle", out)
    assert [s["seed"] for s in summaries] == [0, 1, 2]
    assert "error" not in summaries[0] and "error" not in summaries[2]
    assert (
        summaries[1]["scenario"] == "tiny"
        and "RuntimeError: a bug in one run" in summaries[1]["error"]
    )
    figures = campaign.aggregate(summaries)
    assert figures["runs"] == 2 and figures["seeds"] == [0, 2]
    assert figures["errors"] == [
        {"scenario": "tiny", "seed": 1, "error": "RuntimeError: a bug in one run"}
    ]
    # started again, only the row that raised runs again (and now succeeds)
    monkeypatch.setattr(campaign, "run_scenario", original)
    kept = {p.name: p.stat().st_mtime_ns for p in out.glob("*.json")}
    again = campaign.run_campaign(str(scenario), [0, 1, 2], 1, "oracle", out)
    assert all("error" not in s for s in again)
    stamps = {p.name: p.stat().st_mtime_ns for p in out.glob("*.json")}
    assert stamps["tiny-seed0.json"] == kept["tiny-seed0.json"]
    assert stamps["tiny-seed1.json"] != kept["tiny-seed1.json"]
