"""``seahelm campaign search``: encounters proposed at given parameters have those parameters;
a search runs its budget, keeps each run as a campaign does with a scenario file that replays
it bit for bit, and run again on its folder proposes the same encounters and runs none."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from seahelm.colreg.encounter import EncounterType
from seahelm.encounters.settings import EncounterSettings
from seahelm.runner import run_scenario
from seahelm.scenario import load_scenario
from seahelm.search import dimensions, proposed, search
from seahelm.summary import WALL_CLOCK_FIGURES

#: encounters of a few minutes: closest approach 40-60 s after the start
SHORT = EncounterSettings(tcpa_s=(40.0, 60.0), goal_after_cpa_s=20.0)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("kind", [EncounterType.HEAD_ON, EncounterType.CROSSING_GIVE_WAY])
def test_a_proposed_target_comes_closest_at_its_tcpa_and_dcpa(
    kind: EncounterType, seed: int
) -> None:
    settings = EncounterSettings(dcpa_m=(0.0, 30.0))
    rng = np.random.default_rng(seed)
    for _ in range(50):  # proposals uniform in the searched ranges, as the sampler's start
        values = {d.name: float(rng.uniform(d.low, d.high)) for d in dimensions(kind, 1, settings)}
        found = proposed(kind, values, 1, settings)
        if found is not None:
            break
    assert found is not None
    (target,) = found.encounter.targets
    own_v = np.array(
        [math.cos(found.encounter.own_course_rad), math.sin(found.encounter.own_course_rad)]
    )
    p = np.array(target.start_m)
    w = np.array(target.velocity_mps) - settings.own_speed_mps * own_v
    t = -float(p @ w) / float(w @ w)  # the straight-line closest approach, by hand
    assert t == pytest.approx(values["t0_tcpa_s"], abs=1e-6)
    assert float(np.linalg.norm(p + w * t)) == pytest.approx(values["t0_dcpa_m"], abs=1e-6)
    assert target.speed_mps == pytest.approx(values["t0_speed_ratio"] * settings.own_speed_mps)
    assert target.kind == kind


def test_a_slower_boat_cannot_overtake_so_its_proposal_has_no_encounter() -> None:
    values = {
        "t0_bearing_rad": math.pi,
        "t0_speed_ratio": 0.5,
        "t0_tcpa_s": 250.0,
        "t0_dcpa_m": 0.0,
    }
    assert proposed(EncounterType.OVERTAKING_STAND_ON, values, 1, EncounterSettings()) is None


def test_a_search_runs_its_budget_replayably_and_again_runs_nothing(tmp_path: Path) -> None:
    kind = EncounterType.CROSSING_STAND_ON
    first = search(kind, 4, seed=5, out=tmp_path, settings=SHORT, jobs=1, perception="oracle")
    assert len(first.summaries) == 4
    assert all(s["family"] == str(kind) and "search" in s for s in first.summaries)
    assert len({s["scenario"] for s in first.summaries}) == 4
    s = first.summaries[-1]
    replay = run_scenario(
        load_scenario(str(first.files[s["scenario"]])), s["seed"], "oracle"
    ).summary
    assert {k: v for k, v in replay.items() if k not in WALL_CLOCK_FIGURES} == {
        k: v for k, v in s.items() if k in replay and k not in WALL_CLOCK_FIGURES
    }
    stamps = {p.name: p.stat().st_mtime_ns for p in tmp_path.glob("*.json")}
    again = search(kind, 4, seed=5, out=tmp_path, settings=SHORT, jobs=1, perception="oracle")
    assert [x["scenario"] for x in again.summaries] == [x["scenario"] for x in first.summaries]
    assert [x["min_clearance_m"] for x in again.summaries] == [
        x["min_clearance_m"] for x in first.summaries
    ]
    assert {p.name: p.stat().st_mtime_ns for p in tmp_path.glob("*.json")} == stamps  # none ran


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["all"], "FAMILY: expected one encounter type, got 'all'"),
        (["head-on", "--budget", "0"], "--budget: expected 1 to 100000 runs, got 0"),
        (
            ["head-on", "--seed", "4294967296"],
            "--seed: expected an integer from 0 to 2**32 - 1, got 4294967296",
        ),
    ],
)
def test_bad_search_arguments_are_one_line(args: list[str], message: str, tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "seahelm", "campaign", "search", *args, "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [f"seahelm: error: {message}"]
