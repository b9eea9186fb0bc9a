"""The files of a run: ``summary.json``, ``timeseries.csv``, ``trajectory.png``, ``control.png``.

``seahelm run``, ``seahelm graph`` and ``seahelm report`` write the same files.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np

from seahelm.runner import RunResult
from seahelm.summary import COLUMNS

__all__ = ["write_results"]


def write_results(result: RunResult, out: Path, force_limit: float, plots: bool = True) -> None:
    """``summary.json``, ``timeseries.csv``, ``trajectory.png`` and ``control.png`` in ``out``
    (``seahelm run``, ``seahelm graph`` and ``seahelm report`` write the same files). Each is
    written beside its place and renamed into it: whatever ends the process, a file is there
    whole or not at all. The figures come first, the plots (seconds) last, and only with
    ``plots`` (a run stopped by a signal leaves them to ``seahelm report``, so that it exits
    at once)."""
    out.mkdir(parents=True, exist_ok=True)

    def whole(name: str, write: Callable[[Path], object]) -> None:
        part = out / f".{name}.part{Path(name).suffix}"  # the suffix tells savefig the format
        write(part)
        part.replace(out / name)

    whole(
        "timeseries.csv",
        lambda path: np.savetxt(
            path,
            result.table,
            delimiter=",",
            header=",".join(COLUMNS),
            comments="",
            fmt="%.6g",
        ),
    )
    summary = json.dumps(result.summary, indent=2, allow_nan=False) + "\n"
    whole("summary.json", lambda path: path.write_text(summary))
    if not plots:
        return
    from seahelm.plots import plot_control, plot_trajectory  # matplotlib: after the figures

    whole("trajectory.png", lambda path: plot_trajectory(result, path))  # the slow part
    whole("control.png", lambda path: plot_control(result, path, force_limit))
