"""Monte Carlo campaigns: one scenario over many seeds, in parallel processes.

Each run is the deterministic closed loop of `seahelm.runner.run_scenario` for one seed, so a
campaign is reproducible whatever the number of workers. The aggregate answers the questions
a team asks of a change: does it always arrive, does it ever touch, how close does it come.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from seahelm.runner import run_scenario
from seahelm.scenario import load_scenario

__all__ = ["aggregate", "run_campaign"]


def _one(job: tuple[str, int, str | None]) -> dict[str, Any]:
    scenario, seed, perception = job
    return run_scenario(load_scenario(scenario), seed, perception).summary


def run_campaign(
    scenario: str, seeds: list[int], jobs: int = 2, perception: str | None = None
) -> list[dict[str, Any]]:
    """The summaries of ``scenario`` for every seed, in seed order (``perception`` as for
    `run_scenario`: None keeps the scenario's)."""
    load_scenario(scenario)  # fail fast, in this process, on a bad file
    work = [(scenario, seed, perception) for seed in seeds]
    if jobs <= 1:
        return [_one(w) for w in work]
    with ProcessPoolExecutor(jobs) as pool:
        return list(pool.map(_one, work))


def aggregate(summaries: list[dict[str, Any]]) -> dict[str, Any]:
    """Rates and extremes over the runs of a campaign."""

    def values(key: str) -> np.ndarray:
        return np.array([s[key] for s in summaries if s.get(key) is not None], dtype=float)

    clearance = values("min_clearance_m")
    out: dict[str, Any] = {
        "scenario": summaries[0]["scenario"],
        "runs": len(summaries),
        "seeds": [s["seed"] for s in summaries],
        "all_goals_reached_rate": float(np.mean([s["all_goals_reached"] for s in summaries])),
        "collisions": int(sum(s["collision"] for s in summaries)),
        "faults": int(sum(s["fault"] is not None for s in summaries)),
        "min_clearance_m_min": float(clearance.min()) if clearance.size else None,
        "min_clearance_m_median": float(np.median(clearance)) if clearance.size else None,
        "safety_filter_active_fraction_max": float(values("safety_filter_active_fraction").max()),
        "path_error_rms_m_median": float(np.median(values("path_error_rms_m"))),
        "fusion_position_rms_m_median": float(np.median(values("fusion_position_rms_m"))),
        "planner_failures_total": int(values("planner_failures").sum()),
        "fusion_rejected_total": int(values("fusion_rejected").sum()),
        "fusion_resets_total": int(values("fusion_resets").sum()),
        "sim_time_s_median": float(np.median(values("sim_time_s"))),
    }
    for key in ("final_position_error_m", "final_heading_error_deg", "final_speed_mps"):
        v = values(key)
        if v.size:
            out[f"{key}_max"] = float(v.max())
    return out


def write_summaries(summaries: list[dict[str, Any]], out: Path) -> None:
    import json

    out.mkdir(parents=True, exist_ok=True)
    for s in summaries:
        (out / f"{s['scenario']}-seed{s['seed']}.json").write_text(json.dumps(s, indent=2) + "\n")
