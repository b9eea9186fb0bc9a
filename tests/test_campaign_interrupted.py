"""An interrupted campaign keeps every run that finished: each summary is on disk as soon as
its run ends, and Ctrl-C or SIGTERM stops the workers, prints the finished runs' aggregate and
exits non-zero."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

SEEDS = range(40)  # far more than can finish between the first summary and the signal


@pytest.mark.parametrize("jobs", [1, 2])
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_an_interrupted_campaign_keeps_the_finished_runs(
    tmp_path: Path, tiny_scenario: Path, signum: int, jobs: int
) -> None:
    scenario = tiny_scenario
    out = tmp_path / "campaign"
    argv = [sys.executable, "-m", "seahelm", "campaign", str(scenario), "--perception", "oracle"]
    argv += ["--seeds", f"{SEEDS[0]}-{SEEDS[-1]}", "--jobs", str(jobs), "--out", str(out)]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 180.0
        while not list(out.glob("*.json")) and time.monotonic() < deadline:
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.05)
        first = {p.name for p in out.glob("*.json")}
        assert first, "no summary was written while the campaign ran"
        os.kill(proc.pid, signum)
        printed, errors = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode != 0, errors
    kept = {p.name: json.loads(p.read_text()) for p in out.glob("*.json")}  # each valid JSON
    assert first <= set(kept) and len(kept) < len(SEEDS)
    assert all(s["scenario"] == "tiny" and s["seed"] in SEEDS for s in kept.values())
    table = out / "runs.parquet"  # the finished runs' rows
    assert not [p for p in out.iterdir() if p.name not in kept and p != table]  # nothing half
    assert pq.read_table(table).num_rows == len(kept)
    aggregate = json.loads(printed)  # of the runs that finished
    assert aggregate["runs"] == len(kept)
    assert sorted(aggregate["seeds"]) == sorted(s["seed"] for s in kept.values())
    assert "interrupted" in errors and f"{len(kept)} of {len(SEEDS)}" in errors
    assert "Traceback" not in errors
