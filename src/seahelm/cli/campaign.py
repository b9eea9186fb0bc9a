"""``seahelm campaign``: a scenario over many seeds, one aggregate JSON object."""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Annotated, Any

import typer

from seahelm.cli.checks import (
    CAMERAS_HELP,
    check_seed,
    output_folder,
    parse_seeds,
    with_cameras,
    worker_count,
)

__all__ = ["campaign", "family_runs"]


FAMILY_HELP = (
    "run generated encounters instead of a scenario: head-on, overtaking-give-way, "
    "overtaking-stand-on, crossing-give-way, crossing-stand-on, or all (docs/encounters.md)"
)

SCHEDULER_HELP = (
    "run on an existing Dask cluster: its scheduler's address (tcp://HOST:PORT) or scheduler "
    "file; --jobs is then the cluster's (default: a local cluster of --jobs workers)"
)


def campaign(
    scenario: Annotated[
        str | None, typer.Argument(help="bundled scenario name or path to a YAML file")
    ] = None,
    seeds: Annotated[
        str | None, typer.Option(help="seeds: a range 0-9 or a list 0,3,7 (default 0-9)")
    ] = None,
    jobs: Annotated[int, typer.Option(help="parallel worker processes")] = 2,
    scheduler: Annotated[str | None, typer.Option(help=SCHEDULER_HELP)] = None,
    out: Annotated[Path | None, typer.Option(help="folder for every run's summary")] = None,
    perception: Annotated[
        str | None, typer.Option(help="camera or oracle (default: the scenario's)")
    ] = None,
    family: Annotated[str | None, typer.Option(help=FAMILY_HELP)] = None,
    count: Annotated[int, typer.Option(help="with --family: encounters per family")] = 100,
    targets: Annotated[
        str, typer.Option(help="with --family: target ships per encounter: 2, or 1-3")
    ] = "1-3",
    seed: Annotated[int, typer.Option(help="with --family: the seed of the encounters")] = 0,
    cameras: Annotated[str | None, typer.Option(help=CAMERAS_HELP)] = None,
    manoeuvring: Annotated[
        float,
        typer.Option(help="with --family: share of targets that turn onto their collision course"),
    ] = 0.0,
) -> None:
    """Monte Carlo: run a scenario for many seeds, or generated encounters by family, and
    print one aggregate JSON object (with --family: by family too)."""
    from seahelm.campaign import CampaignInterrupted, aggregate, aggregate_by_family
    from seahelm.errors import lookup
    from seahelm.graph import PERCEPTION

    if perception is not None:
        lookup(PERCEPTION, perception, "--perception")
    _check_mix(scenario, family, seeds, manoeuvring)
    if out is not None:
        out = output_folder(out)
    if family:
        run, runs = family_runs(family, count, targets, seed, cameras, manoeuvring)
    else:
        run, runs = _seeds(scenario, seeds, cameras)
    summarise = aggregate_by_family if family else aggregate
    try:
        summaries = run(worker_count(jobs, runs), perception, out, scheduler)
    except CampaignInterrupted as stop:  # the finished runs' aggregate, and a failure
        if stop.summaries:
            _table(stop.summaries, out)
            print(json.dumps(summarise(stop.summaries), indent=2))
        kept = f", their summaries in {out}" if out is not None and stop.summaries else ""
        print(
            f"seahelm: campaign {stop}: {len(stop.summaries)} of {runs} runs finished{kept}",
            file=sys.stderr,
        )
        raise typer.Exit(128 + stop.signum) from None
    _table(summaries, out)
    result = summarise(summaries)
    print(json.dumps(result, indent=2))
    _exit_on_errors(result, runs, out)


def _exit_on_errors(result: dict[str, Any], runs: int, out: Path | None) -> None:
    """Exit 1, saying so in one line, when runs raised (the campaign's error rows)."""
    if result["errors"]:
        where = f" (their tracebacks in {out})" if out is not None else ""
        print(
            f"seahelm: campaign: {len(result['errors'])} of {runs} runs raised an error{where}: "
            "listed under errors; the other runs are aggregated",
            file=sys.stderr,
        )
        raise typer.Exit(1)


def _check_mix(
    scenario: str | None, family: str | None, seeds: str | None, manoeuvring: float
) -> None:
    """A scenario or generated encounters, and only the options of the one chosen."""
    from seahelm.errors import SeahelmError

    if (scenario is None) == (family is None):
        raise SeahelmError(
            "campaign: expected a scenario or --family, got "
            + ("both" if family is not None else "neither")
        )
    if family is not None and seeds is not None:
        raise SeahelmError("--seeds: each generated encounter runs with its own seed; use --seed")
    if family is None and manoeuvring != 0.0:
        raise SeahelmError("--manoeuvring: expected with --family (a scenario's boats are its own)")


#: how a campaign's runs are run: (jobs, perception, out, scheduler) -> their summaries
Runs = Callable[[int, str | None, Path | None, str | None], list[dict[str, Any]]]


def _table(summaries: list[dict[str, Any]], out: Path | None) -> None:
    """With ``--out``, every run's row in ``OUT/runs.parquet`` (seahelm.campaign_table)."""
    if out is not None:
        from seahelm.campaign_table import TABLE_FILE, write_table

        write_table(summaries, out / TABLE_FILE)


def _seeds(scenario: str | None, seeds: str | None, cameras: str | None) -> tuple[Runs, int]:
    """A scenario over seeds: how to run them, and how many."""
    from seahelm.campaign import run_campaign
    from seahelm.scenario import load_scenario

    assert scenario is not None
    chosen = parse_seeds(seeds if seeds is not None else "0-9")
    chosen_scenario = (
        scenario if cameras is None else with_cameras(load_scenario(scenario), cameras)
    )
    return partial(run_campaign, chosen_scenario, chosen), len(chosen)


def family_runs(
    family: str, count: int, targets: str, seed: int, cameras: str | None, manoeuvring: float
) -> tuple[Runs, int]:
    """Generated encounters: how to run them, and how many."""
    from seahelm.campaign import run_family
    from seahelm.encounters.families import MAX_TARGETS, generate, parse_range
    from seahelm.encounters.settings import encounter_settings

    lo, hi = parse_range(targets, "--targets", 1, MAX_TARGETS, integers=True)
    settings = encounter_settings(manoeuvring=manoeuvring)
    found = generate(family, count, (int(lo), int(hi)), check_seed(seed), settings)
    encounters = [
        (str(e.family), with_cameras(e.scenario(), cameras), e.parameters()) for e in found
    ]
    return partial(run_family, encounters), len(encounters)
