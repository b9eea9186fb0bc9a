from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from seahelm.campaign import aggregate, run_campaign
from seahelm.runner import run_scenario
from seahelm.scenario import load_scenario


def test_a_campaign_is_the_single_runs_of_its_seeds_aggregated(tiny_scenario: Path) -> None:
    # in parallel on Dask, the same runs: tests/test_campaign_dask.py
    summaries = run_campaign(str(tiny_scenario), [2, 3], jobs=1, perception="oracle")
    direct = run_scenario(load_scenario(str(tiny_scenario)), 3, "oracle").summary
    assert [s["seed"] for s in summaries] == [2, 3]
    for key in ("fusion_position_rms_m", "path_error_rms_m", "sim_time_s", "control_steps"):
        assert summaries[1][key] == direct[key]
    agg = aggregate(summaries)
    assert agg["runs"] == 2 and agg["all_goals_reached_rate"] == 1.0 and agg["collisions"] == 0
    faulty = {**summaries[0], "fusion_rejected": 5, "fusion_resets": 2}  # a run whose GNSS jumped
    agg = aggregate([*summaries, faulty])
    assert (agg["fusion_rejected_total"], agg["fusion_resets_total"]) == (5, 2)


def test_bad_seed_range_is_a_one_line_error() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "seahelm", "campaign", "open-water", "--seeds", "zero-nine"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "seahelm: error: --seeds: expected a range like 0-9 or a list like 0,3,7, got 'zero-nine'"
    ]
