"""``seahelm campaign``: a scenario over many seeds, one aggregate JSON object."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated

import typer

from seahelm.cli.checks import output_folder, parse_seeds, worker_count

__all__ = ["campaign"]


def campaign(
    scenario: Annotated[str, typer.Argument(help="bundled scenario name or path to a YAML file")],
    seeds: Annotated[str, typer.Option(help="seeds: a range 0-9 or a list 0,3,7")] = "0-9",
    jobs: Annotated[int, typer.Option(help="parallel worker processes")] = 2,
    out: Annotated[Path | None, typer.Option(help="folder for every run's summary")] = None,
    perception: Annotated[
        str | None, typer.Option(help="camera or oracle (default: the scenario's)")
    ] = None,
) -> None:
    """Monte Carlo: run a scenario for many seeds and print one aggregate JSON object."""
    from seahelm.campaign import CampaignInterrupted, aggregate, run_campaign
    from seahelm.errors import lookup
    from seahelm.graph import PERCEPTION

    if perception is not None:
        lookup(PERCEPTION, perception, "--perception")
    chosen = parse_seeds(seeds)
    jobs = worker_count(jobs, len(chosen))
    if out is not None:
        out = output_folder(out)
    try:
        summaries = run_campaign(scenario, chosen, jobs, perception, out)
    except CampaignInterrupted as stop:  # the finished runs' aggregate, and a failure
        if stop.summaries:
            print(json.dumps(aggregate(stop.summaries), indent=2))
        kept = f", their summaries in {out}" if out is not None and stop.summaries else ""
        print(
            f"seahelm: campaign {stop}: {len(stop.summaries)} of {len(chosen)} runs finished{kept}",
            file=sys.stderr,
        )
        raise typer.Exit(128 + stop.signum) from None
    print(json.dumps(aggregate(summaries), indent=2))
