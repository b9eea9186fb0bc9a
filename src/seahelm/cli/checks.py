"""Checks of the options that several commands share: seeds, the output folder, the graph."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from seahelm.errors import SeahelmError, UnknownNameError

if TYPE_CHECKING:
    from seahelm.scenario import Scenario

__all__ = [
    "CAMERAS_HELP",
    "MAX_SEEDS",
    "RUN_FILES",
    "check_graph",
    "check_seed",
    "output_folder",
    "parse_cameras",
    "parse_seeds",
    "with_cameras",
]


#: the most runs one campaign takes
MAX_SEEDS = 1_000_000
#: results of an earlier run that a new run in the same folder must not leave beside its own
RUN_FILES = ("summary.json", "timeseries.csv", "trajectory.png", "control.png", "camera.mp4")


def check_seed(seed: int) -> int:
    if not 0 <= seed < 2**63:
        raise SeahelmError(f"--seed: expected an integer from 0 to 2**63 - 1, got {seed}")
    return seed


def parse_seeds(text: str) -> list[int]:
    """``0-9`` or ``0,3,7`` or ``4``: each seed once, at most :data:`MAX_SEEDS`."""
    shape = f"expected a range like 0-9 or a list like 0,3,7, got {text!r}"
    try:
        if "-" in text.strip("-"):
            lo, hi = (int(v) for v in text.split("-", 1))
            if hi - lo + 1 > MAX_SEEDS:
                raise SeahelmError(f"--seeds: expected at most {MAX_SEEDS} seeds, got {text!r}")
            seeds = list(range(lo, hi + 1))
        else:
            seeds = [int(v) for v in text.split(",")]
    except ValueError:
        raise SeahelmError(f"--seeds: {shape}") from None
    if not seeds or min(seeds) < 0:
        raise SeahelmError(f"--seeds: {shape}")
    if len(set(seeds)) != len(seeds):
        raise SeahelmError(f"--seeds: expected each seed once, got {text!r}")
    if len(seeds) > MAX_SEEDS:
        raise SeahelmError(f"--seeds: expected at most {MAX_SEEDS} seeds, got {len(seeds)}")
    for seed in seeds:
        check_seed(seed)
    return seeds


def output_folder(out: Path) -> Path:
    """``out``, created and writable, without an earlier run's results; or a one-line error."""
    if out.exists() and not out.is_dir():
        raise SeahelmError(f"--out: expected a folder, got the file {out}")
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".seahelm-write-test"
        probe.write_bytes(b"")
        probe.unlink()
        for name in RUN_FILES:
            (out / name).unlink(missing_ok=True)
    except OSError as exc:
        why = exc.strerror or type(exc).__name__
        raise SeahelmError(f"--out: expected a writable folder, got {out} ({why})") from None
    return out


def check_graph(sc: Scenario, source: str, perception: str | None) -> None:
    """Build the scenario's graph once (every parameter checked) before anything is written."""
    from seahelm.graph import build_graph

    try:
        build_graph(sc, perception)
    except UnknownNameError:
        raise
    except SeahelmError as exc:
        raise SeahelmError(f"{source}: {exc}") from None


def worker_count(jobs: int, runs: int) -> int:
    """``--jobs`` capped at the runs and the cores: no worker without work, none without a
    core."""
    if jobs < 1:
        raise SeahelmError(f"--jobs: expected at least 1, got {jobs}")
    return min(jobs, runs, os.cpu_count() or 1)


CAMERAS_HELP = "the cameras, e.g. Front or Front,Starboard,Back,Port (default: the scenario's)"


def parse_cameras(option: str) -> tuple[str, ...]:
    """``--cameras``: Njord's camera names, comma-separated, each once."""
    from seahelm.errors import SeahelmError, lookup
    from seahelm.interface import CAMERA_NAMES

    names = tuple(name.strip() for name in option.split(","))
    for name in names:
        lookup(dict.fromkeys(CAMERA_NAMES), name, "--cameras")
    if len(set(names)) < len(names):
        raise SeahelmError(f"--cameras: expected each camera once, got {option}")
    return names


def with_cameras(sc: Scenario, cameras: str | None) -> Scenario:
    """``sc`` with ``perception.cameras`` set from ``--cameras`` (None: as it is)."""
    if cameras is None:
        return sc
    perception = sc.perception.model_copy(update={"cameras": parse_cameras(cameras)})
    return sc.model_copy(update={"perception": perception})
