"""A campaign's runs as one table: a row per run with every scalar figure of its summary, the
planner's fallbacks and the safety filter's statuses as counts, and the COLREG section
flattened (per rule, the encounters it applied to and those passed; per type, the
encounters), written as Parquet (pyarrow) for DuckDB, pandas or polars to query:

    duckdb -c "SELECT family, count(*), sum(collision::int), min(min_clearance_m)
               FROM 'runs/families/runs.parquet' GROUP BY family"

A generated encounter's row also holds what was drawn: ``encounter_*`` columns and its targets
as a list column ``targets`` (bearing, speed ratio, tcpa, dcpa, turn, ...); ``code`` is the
seahelm that ran it. A figure a run does not have (a berth's final errors, a rule no
encounter of it applied to) is null in its row. The per-run summaries stay the record; the
table is made from them.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

__all__ = ["TABLE_FILE", "row", "write_table"]

#: the table's file in a campaign's ``--out``
TABLE_FILE = "runs.parquet"

#: the mappings of counts in a summary, each flattened as ``PREFIX_KEY`` columns
COUNTS = {"planner_fallbacks": "fallback", "safety_filter_status": "safety"}


def row(summary: dict[str, Any]) -> dict[str, Any]:
    """One run's summary as a flat row (module docstring); ``unavoidable`` and
    ``collision_boats`` as their counts, ``error`` (a run that raised) as its last line."""
    out: dict[str, Any] = {}
    for key, value in summary.items():
        if key in COUNTS and isinstance(value, dict):
            out.update({f"{COUNTS[key]}_{k}": v for k, v in value.items()})
        elif key in ("unavoidable", "collision_boats"):
            out[f"{key}_count"] = len(value)
        elif key == "error":
            out[key] = str(value).strip().split("\n")[-1]
        elif key == "encounter" and isinstance(value, dict):
            out.update(_encounter(value))
        elif key == "colreg" and isinstance(value, dict):
            for rule, tally in value.get("rules", {}).items():
                out[f"rule_{rule}_encounters"] = tally["encounters"]
                out[f"rule_{rule}_passed"] = tally["passed"]
            for kind, n in value.get("types", {}).items():
                out[f"encounters_{kind.replace('-', '_')}"] = n
        elif value is None or isinstance(value, bool | int | float | str):
            out[key] = value
    return out


#: what each generated target's entry in the ``targets`` column holds (null where it has not)
TARGET_FIELDS = (
    "type", "bearing_deg", "speed_ratio", "speed_mps", "tcpa_s", "dcpa_m", "east_m", "north_m",
    "heading_deg", "turn_s", "first_heading_deg",
)  # fmt: skip


def _encounter(drawn: dict[str, Any]) -> dict[str, Any]:
    """A generated encounter's parameters as ``encounter_*`` columns and its targets as one
    list column ``targets`` (DuckDB: ``unnest(targets)``)."""
    out = {
        f"encounter_{k}": v
        for k, v in drawn.items()
        if k not in ("name", "family", "seed", "targets")
    }
    out["targets"] = [{f: t.get(f) for f in TARGET_FIELDS} for t in drawn.get("targets", ())]
    return out


def write_table(summaries: Iterable[dict[str, Any]], path: Path) -> Path:
    """The summaries' rows as one Parquet file at ``path`` (written beside and renamed: whole
    or not at all); every column of any row, null where a row lacks it."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    rows: Sequence[dict[str, Any]] = [row(s) for s in summaries]
    columns = list(dict.fromkeys(k for r in rows for k in r))
    data = {c: [r.get(c) for r in rows] for c in columns}
    for c, values in data.items():  # a figure that is 0 in one run and 0.5 in another: float
        kinds = {type(v) for v in values if v is not None}
        if kinds == {int, float}:
            data[c] = [None if v is None else float(v) for v in values]
    table = pa.table(data)
    part = path.with_name(f".{path.name}.part")
    pq.write_table(table, part)
    part.replace(path)
    return path
