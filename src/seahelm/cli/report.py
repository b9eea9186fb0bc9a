"""``seahelm report``: a run's results and plots again, from its log or a ROS bag."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from seahelm.cli.console import console
from seahelm.scenario import load_scenario

__all__ = ["report"]


def report(
    log: Annotated[
        Path, typer.Argument(help="a run.mcap, or a ROS 1 or ROS 2 bag (folder, .mcap, .db3)")
    ],
    out: Annotated[Path | None, typer.Option(help="output folder (default: LOG's /report)")] = None,
    scenario: Annotated[
        str | None, typer.Option(help="a bag's scenario (a run.mcap holds its own)")
    ] = None,
    seed: Annotated[int | None, typer.Option(help="a bag's seed (default: the scenario's)")] = None,
) -> None:
    """Re-create summary.json, timeseries.csv and the plots of a run from its log."""
    from seahelm.logs.report import read_log, replay
    from seahelm.results import write_results

    run = read_log(log, None if scenario is None else load_scenario(scenario), seed)
    result = replay(run)
    out = out or log.parent / "report"
    out.mkdir(parents=True, exist_ok=True)
    write_results(result, out, run.scenario.vessel.force_limit)
    console.print(f"report of {log} in {out}/ (summary.json, timeseries.csv, plots)")
    s = result.summary
    if run.cut_at_s is not None:
        console.print(
            f"seahelm: {log} is cut short at t={run.cut_at_s:.2f} s (no end record: the run was "
            f"killed): the figures are those up to there"
        )
    elif s["interrupted_by"] is not None:
        console.print(
            f"seahelm: the run was stopped by {s['interrupted_by']} at t={s['sim_time_s']:.2f} s"
        )
