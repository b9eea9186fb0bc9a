"""A finished (or interrupted) campaign read back from its folder: its runs per type, its
closest approaches against each target's bearing and relative speed, and how it compares with
another campaign of the same encounters.

The record is the folder's per-run summaries (``SCENARIO-seedN.json``, seahelm.campaign): they
are there for a campaign cut short too, where ``runs.parquet`` may not be. Runs are grouped by
their ``family`` (generated encounters), else by scenario. Two campaigns are compared run by
run over the runs they share (the same ``job``: the same validated scenario, seed and
perception), whatever code ran each: a run is *worse* when it now collides where it did not,
misses a goal it reached, fails a COLREG rule it passed, or comes closer by more than
:data:`CLOSER_M`; *better* the other way round.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from seahelm.campaign import aggregate, aggregate_by_family
from seahelm.errors import SeahelmError

__all__ = [
    "CLOSER_M",
    "PLOT_FILE",
    "compare",
    "load_runs",
    "plot_closest_approach",
    "summarise",
    "target_points",
]

#: a change of closest approach [m] that counts as better or worse on its own
CLOSER_M = 0.5
#: the plot ``seahelm campaign report`` writes into the campaign's folder
PLOT_FILE = "closest-approach.png"


def load_runs(folder: Path) -> list[dict[str, Any]]:
    """The run summaries in ``folder`` (a campaign's ``--out``), in name order; a folder
    without any is a one-line error naming it."""
    if not folder.is_dir():
        raise SeahelmError(f"{folder}: expected the --out folder of a campaign, got no folder")
    runs = []
    for path in sorted(folder.glob("*.json")):
        try:
            summary = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue  # not a summary (or a file cut short, which the campaign runs again)
        if isinstance(summary, dict) and {"scenario", "seed", "job"} <= summary.keys():
            runs.append(summary)
    if not runs:
        raise SeahelmError(f"{folder}: expected the run summaries of a campaign, found none")
    return runs


def summarise(runs: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The campaign's aggregate (by family for generated encounters, seahelm.campaign) and the
    code versions that ran it (more than one: the folder was resumed after a change)."""
    families = all("family" in s for s in runs)
    out = aggregate_by_family(list(runs)) if families else aggregate(list(runs))
    out["code"] = sorted({str(s.get("code")) for s in runs})
    return out


def _verdicts(summary: dict[str, Any]) -> dict[str, bool]:
    """What a run passed: no collision, every goal, each COLREG rule of each encounter."""
    out = {"no collision": not summary.get("collision"), "goals": summary.get("all_goals_reached")}
    for e in (summary.get("colreg") or {}).get("encounters", []):
        for rule, verdict in e["rules"].items():
            out[f"rule {rule}, target {e['target']}"] = bool(verdict["pass"])
    return {k: bool(v) for k, v in out.items()}


def compare(runs: Sequence[dict[str, Any]], against: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """How ``runs`` did against ``against`` (module docstring): the shared runs, those better
    and worse (each with what changed and its closest approach before and after), and the
    counts of runs only one campaign has."""
    before = {s["job"]: s for s in against if "error" not in s}
    now = {s["job"]: s for s in runs if "error" not in s}
    shared = [job for job in now if job in before]
    better, worse = [], []
    for job in shared:
        old, new = _verdicts(before[job]), _verdicts(now[job])
        lost = [k for k in new if not new[k] and old.get(k, False)]
        gained = [k for k in new if new[k] and not old.get(k, True)]
        a, b = before[job].get("min_clearance_m"), now[job].get("min_clearance_m")
        closer = a is not None and b is not None and b < a - CLOSER_M
        wider = a is not None and b is not None and b > a + CLOSER_M
        row = {
            "scenario": now[job]["scenario"],
            "seed": now[job]["seed"],
            "min_clearance_m_before": a,
            "min_clearance_m_after": b,
        }
        if lost or (closer and not gained):
            worse.append({**row, "now_fails": lost, "now_passes": gained})
        elif gained or wider:
            better.append({**row, "now_fails": lost, "now_passes": gained})

    def change(r: dict[str, Any]) -> float:
        a, b = r["min_clearance_m_before"], r["min_clearance_m_after"]
        return 0.0 if a is None or b is None else b - a

    return {
        "shared_runs": len(shared),
        "only_here": len(now) - len(shared),
        "only_there": len(before) - len(shared),
        "better": sorted(better, key=change, reverse=True),
        "worse": sorted(worse, key=change),
        "collisions": [sum(bool(s["collision"]) for s in (now[j] for j in shared)),
                       sum(bool(s["collision"]) for s in (before[j] for j in shared))],
    }  # fmt: skip


def target_points(runs: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per target of each generated encounter: its type, drawn bearing [deg, -180..180, from
    the own bow], speed relative to the own vessel [m/s, from the drawn courses], the closest
    approach the run measured to it [m] and whether it was touched."""
    points = []
    for s in runs:
        drawn = s.get("encounter")
        if not drawn or "error" in s:
            continue
        cpa = {e["target"]: e["cpa_m"] for e in (s.get("colreg") or {}).get("encounters", [])}
        own = math.radians(drawn["own_heading_deg"])
        u = drawn["own_speed_mps"]
        for k, t in enumerate(drawn["targets"]):
            if k not in cpa:
                continue
            h = math.radians(t["heading_deg"])
            dx = t["speed_mps"] * math.sin(h) - u * math.sin(own)
            dy = t["speed_mps"] * math.cos(h) - u * math.cos(own)
            points.append(
                {
                    "type": t["type"],
                    "bearing_deg": (t["bearing_deg"] + 180.0) % 360.0 - 180.0,
                    "relative_speed_mps": math.hypot(dx, dy),
                    "cpa_m": cpa[k],
                    "touched": k in s.get("collision_boats", ()),
                }
            )
    return points


def plot_closest_approach(runs: Sequence[dict[str, Any]], path: Path) -> Path | None:
    """Closest approach against bearing and against relative speed, per target type, touched
    targets marked; None (nothing drawn) when the runs hold no generated encounter."""
    points = target_points(runs)
    if not points:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5), sharey=True)
    kinds = sorted({p["type"] for p in points})
    for ax, key, label in (
        (axes[0], "bearing_deg", "target's bearing from the own bow [deg]"),
        (axes[1], "relative_speed_mps", "relative speed [m/s]"),
    ):
        for kind in kinds:
            mine = [p for p in points if p["type"] == kind]
            ax.scatter([p[key] for p in mine], [p["cpa_m"] for p in mine], s=12, label=kind)
        hit = [p for p in points if p["touched"]]
        if hit:
            ax.scatter([p[key] for p in hit], [p["cpa_m"] for p in hit], s=80, marker="x",
                       color="red", label="collision")  # fmt: skip
        ax.set_xlabel(label)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("closest approach [m]")
    axes[1].legend(fontsize=8)
    fig.suptitle(f"closest approach of {len(points)} targets in {len(runs)} runs")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
