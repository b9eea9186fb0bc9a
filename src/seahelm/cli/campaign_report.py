"""``seahelm campaign report DIR``: a campaign's runs per type and COLREG rule, its closest
approaches plotted, and with ``--against`` which runs got better or worse."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

__all__ = ["campaign_report"]

#: the runs listed in each of the comparison's better and worse tables
LISTED = 10


def campaign_report(
    folder: Annotated[Path, typer.Argument(help="a campaign's --out folder")],
    against: Annotated[
        Path | None, typer.Option(help="another campaign's folder, of the same encounters")
    ] = None,
    json_out: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
) -> None:
    """Print a campaign's figures per type (runs, collisions, goals, closest approach) and per
    COLREG rule, write closest-approach.png into its folder (generated encounters), and with
    --against list the runs that got better or worse."""
    from seahelm.campaign_report import (
        PLOT_FILE,
        compare,
        load_runs,
        plot_closest_approach,
        summarise,
    )

    runs = load_runs(folder)
    there = load_runs(against) if against is not None else None
    result: dict[str, Any] = {"folder": str(folder), **summarise(runs)}
    plot = plot_closest_approach(runs, folder / PLOT_FILE)
    result["plot"] = str(plot) if plot is not None else None
    if there is not None:
        result["against"] = {"folder": str(against), **compare(runs, there)}
    if json_out:
        print(json.dumps(result))
        return
    _print(result)


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100.0 * x:.1f} %"


def _m(x: float | None) -> str:
    return "-" if x is None else f"{x:.2f}"


def _print(result: dict[str, Any]) -> None:
    from rich.console import Console
    from rich.table import Table

    out = Console()
    groups = result.get("by_family") or {str(result["scenario"]): result}
    runs = Table(title=f"{result['runs']} runs in {result['folder']}")
    for col in ("type", "runs", "collisions", "unavoidable", "goals", "least m", "median m"):
        runs.add_column(col, justify="left" if col == "type" else "right", no_wrap=col == "type")
    for name, g in groups.items():
        runs.add_row(
            name, str(g["runs"]), str(g["collisions"]), str(g["collisions_unavoidable"]),
            _pct(g["all_goals_reached_rate"]), _m(g["min_clearance_m_min"]),
            _m(g["min_clearance_m_median"]),
        )  # fmt: skip
    out.print(runs)
    rules = Table(title="COLREG, by encounter type")
    for col in ("encounter type", "encounters", "rule", "passed", "pass rate", "failed tests"):
        left = col in ("encounter type", "failed tests")
        rules.add_column(col, justify="left" if left else "right", no_wrap=col != "failed tests")
    for kind, tally in result["colreg"].items():
        for rule, t in tally["rules"].items():
            failed = ", ".join(
                f"{name} {c['encounters'] - c['passed']}"
                for name, c in t.get("tests", {}).items()
                if c["passed"] < c["encounters"]
            )
            rules.add_row(
                kind, str(tally["encounters"]), rule, str(t["passed"]), _pct(t["pass_rate"]),
                failed,
            )  # fmt: skip
    out.print(rules)
    if result["errors"]:
        out.print(f"{len(result['errors'])} runs raised an error: see their summaries")
    if len(result["code"]) > 1:
        out.print(f"[yellow]runs of {len(result['code'])} code versions: {result['code']}")
    if result["plot"]:
        out.print(f"closest approach plotted: {result['plot']}")
    if "against" in result:
        _print_comparison(out, result["against"])


def _print_comparison(out: Any, c: dict[str, Any]) -> None:
    from rich.table import Table

    now, before = c["collisions"]
    out.print(
        f"against {c['folder']}: {c['shared_runs']} shared runs ({c['only_here']} only here, "
        f"{c['only_there']} only there); collisions {before} -> {now}; "
        f"{len(c['better'])} better, {len(c['worse'])} worse"
    )
    for title in ("worse", "better"):
        rows = c[title]
        if not rows:
            continue
        table = Table(
            title=f"{title} ({len(rows)}; the {min(len(rows), LISTED)} that changed most)"
        )
        for col in ("run", "least m before", "after", "now fails", "now passes"):
            table.add_column(col)
        for r in rows[:LISTED]:
            table.add_row(
                f"{r['scenario']} --seed {r['seed']}", _m(r["min_clearance_m_before"]),
                _m(r["min_clearance_m_after"]), ", ".join(r["now_fails"]),
                ", ".join(r["now_passes"]),
            )  # fmt: skip
        out.print(table)
