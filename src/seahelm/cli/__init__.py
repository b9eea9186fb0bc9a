"""The ``seahelm`` command line: run scenarios, list them, benchmark.

A user mistake (bad scenario file, unknown name) prints one line ``seahelm: error: ...`` and
exits with code 2, never a traceback.
"""

from __future__ import annotations

import sys
from typing import Any

import typer
from typer.core import TyperGroup

from seahelm.cli import bench
from seahelm.cli.campaign import campaign
from seahelm.cli.campaign_report import campaign_report
from seahelm.cli.campaign_search import campaign_search
from seahelm.cli.detector import detector_eval, detector_train
from seahelm.cli.encounters import encounters
from seahelm.cli.graph import graph
from seahelm.cli.report import report
from seahelm.cli.run import run
from seahelm.cli.scenarios import scenarios
from seahelm.errors import SeahelmError

__all__ = ["app", "main"]


class _RunUnlessNamed(TyperGroup):
    """``seahelm campaign ARGS`` is ``seahelm campaign run ARGS`` unless ARGS start with one
    of its commands (report, search) or ask for help."""

    def parse_args(self, ctx: Any, args: list[str]) -> list[str]:  # typer's own click Context
        if not args or (args[0] not in self.commands and args[0] not in ("--help", "-h")):
            args = ["run", *args]
        return super().parse_args(ctx, args)


app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="seahelm: autonomous surface vessel navigation.",
)
bench_app = typer.Typer(no_args_is_help=True, help="Benchmarks that print figures.")
app.add_typer(bench_app, name="bench")
detector_app = typer.Typer(no_args_is_help=True, help="The boat detector: train and evaluate.")
app.add_typer(detector_app, name="detector")
campaign_app = typer.Typer(
    cls=_RunUnlessNamed,
    help="Monte Carlo campaigns: run one (the default command), report on one, search one.",
)
app.add_typer(campaign_app, name="campaign")
app.command()(run)
app.command()(report)
app.command()(graph)
campaign_app.command("run")(campaign)
campaign_app.command("report")(campaign_report)
campaign_app.command("search")(campaign_search)
app.command()(scenarios)
app.command()(encounters)
bench_app.command("loop")(bench.bench_loop)
bench_app.command("campaign")(bench.bench_campaign)
bench_app.command("safety")(bench.bench_safety)
bench_app.command("planner")(bench.bench_planner)
bench_app.command("signals")(bench.bench_signals)
bench_app.command("faults")(bench.bench_faults)
bench_app.command("perception")(bench.bench_perception)
bench_app.command("transport")(bench.bench_transport)
detector_app.command("train")(detector_train)
detector_app.command("eval")(detector_eval)


def main() -> None:
    """Entry point: usage errors exit 2 (click's own), user mistakes exit 2 with one line."""
    try:
        app()
    except SeahelmError as exc:
        print(f"seahelm: error: {exc}", file=sys.stderr)
        sys.exit(2)
