"""``seahelm campaign search FAMILY --budget N``: the encounters of a family that come closest,
searched for (seahelm.search), each printed with the command that replays it."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from seahelm.cli.campaign import SCHEDULER_HELP
from seahelm.cli.checks import output_folder

if TYPE_CHECKING:
    from seahelm.colreg.encounter import EncounterType

__all__ = ["campaign_search"]

#: the closest runs the search prints
SHOWN = 5
#: the most runs one search makes
MAX_BUDGET = 100_000


def campaign_search(
    family: Annotated[str, typer.Argument(help="one encounter type, e.g. crossing-stand-on")],
    budget: Annotated[int, typer.Option(help="runs to spend")] = 200,
    seed: Annotated[int, typer.Option(help="the sampler's seed")] = 0,
    targets: Annotated[int, typer.Option(help="target ships per encounter")] = 1,
    manoeuvring: Annotated[
        bool, typer.Option(help="every target turns onto its collision course")
    ] = False,
    jobs: Annotated[int, typer.Option(help="parallel worker processes")] = 2,
    scheduler: Annotated[str | None, typer.Option(help=SCHEDULER_HELP)] = None,
    perception: Annotated[
        str | None, typer.Option(help="camera or oracle (default: the scenario files')")
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option(help="folder for the runs (default: runs/search-FAMILY-seedSEED)"),
    ] = None,
) -> None:
    """Search a family's encounter parameters for the runs with the smallest closest approach
    (Optuna's TPE sampler; docs/campaigns.md), print the closest and every collision or COLREG
    failure found, each with the command that replays it, as one JSON object."""
    from seahelm.campaign_table import TABLE_FILE, write_table
    from seahelm.cli.checks import worker_count
    from seahelm.encounters.settings import encounter_settings
    from seahelm.search import search

    kind = _checked(family, budget, seed, targets, perception)
    folder = output_folder(out if out is not None else Path("runs") / f"search-{family}-seed{seed}")
    settings = encounter_settings(manoeuvring=1.0 if manoeuvring else 0.0)
    result = search(
        kind, budget, seed, folder, settings, targets,
        worker_count(jobs, budget), perception, scheduler,
    )  # fmt: skip
    write_table(result.summaries, folder / TABLE_FILE)
    ran = [s for s in result.summaries if "error" not in s]
    closest = sorted(ran, key=lambda s: s["min_clearance_m"])[:SHOWN]
    shown = [_shown(s, result.files, perception) for s in ran]
    print(
        json.dumps(
            {
                "family": family,
                "budget": budget,
                "runs": len(ran),
                "errors": len(result.summaries) - len(ran),
                "infeasible_proposals": result.infeasible,
                "min_clearance_m_min": closest[0]["min_clearance_m"] if closest else None,
                "closest": [_shown(s, result.files, perception) for s in closest],
                "collisions": sum(bool(s["collision"]) for s in ran),
                "failures": [r for r in shown if r["collision"] or r["colreg_failed"]],
                "out": str(folder),
            },
            indent=2,
        )
    )
    if len(ran) < len(result.summaries):
        print(f"seahelm: campaign search: runs raised an error: see {folder}", file=sys.stderr)
        raise typer.Exit(1)


def _checked(
    family: str, budget: int, seed: int, targets: int, perception: str | None
) -> EncounterType:
    """The family's one encounter type, the other arguments checked: one line each."""
    from seahelm.encounters.families import MAX_TARGETS, family_types
    from seahelm.errors import SeahelmError, lookup
    from seahelm.graph import PERCEPTION

    kinds = family_types(family)
    if len(kinds) != 1:
        raise SeahelmError(f"FAMILY: expected one encounter type, got {family!r}")
    if not 1 <= budget <= MAX_BUDGET:
        raise SeahelmError(f"--budget: expected 1 to {MAX_BUDGET} runs, got {budget}")
    if not 0 <= seed < 2**32:
        raise SeahelmError(f"--seed: expected an integer from 0 to 2**32 - 1, got {seed}")
    if not 1 <= targets <= MAX_TARGETS:
        raise SeahelmError(f"--targets: expected 1 to {MAX_TARGETS}, got {targets}")
    if perception is not None:
        lookup(PERCEPTION, perception, "--perception")
    return kinds[0]


def _shown(s: dict[str, Any], files: dict[str, Path], perception: str | None) -> dict[str, Any]:
    """One run as the search prints it: its figures, the rules it failed, its replay."""
    from seahelm.search import replay_command

    failed = [
        f"rule {rule}, target {e['target']}"
        for e in (s.get("colreg") or {}).get("encounters", [])
        for rule, verdict in e["rules"].items()
        if not verdict["pass"]
    ]
    return {
        "scenario": s["scenario"],
        "min_clearance_m": s.get("min_clearance_m"),
        "collision": s.get("collision"),
        "colreg_failed": failed,
        "replay": replay_command(files[s["scenario"]], s["seed"], perception),
    }
