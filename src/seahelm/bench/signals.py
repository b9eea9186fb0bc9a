"""`seahelm bench signals`: runs stopped by Ctrl-C, SIGTERM or SIGKILL at random times.

Each run is ``seahelm run`` of :data:`BOXED_GOAL` (a goal inside a 40 x 40 m boat, duration
1e7 s: the planner fails and solves again all run long, up to its iteration limit each time),
with the oracle or the camera perception drawn at random; the signal comes a random 0 to
``max_delay_s`` seconds after the run's log appears. Figures per signal:

* ``stop_s``: from the signal to run.mcap being finished (its closing magic written), i.e. the
  run stopped and its log whole; ``summary_s``: to summary.json (and timeseries.csv) written;
  ``exit_s``: to the process's exit, the plots written too;
* ``exit_codes``, ``logs_readable`` (the mcap reader opens the file from its summary section),
  ``reports_match`` (``seahelm report`` of the log gives the run's summary.json and
  timeseries.csv);
* SIGKILL (0 to 2 ``max_delay_s`` after the log holds a first control step): ``reports_recovered``
  (``seahelm report`` of the cut log exits 0 and says the log is cut), ``messages_recovered``
  (the lossless messages a streaming read recovers) and ``seconds_recovered`` (its sim time).
"""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

__all__ = ["BOXED_GOAL", "Interrupted", "has_a_row", "interrupted_run", "report", "run"]

#: a goal the planner can never reach: inside a 40 x 40 m boat, and a run that never ends
BOXED_GOAL: dict[str, Any] = {
    "name": "boxed-goal",
    "description": "A goal inside a 40 x 40 m boat: the planner solves again all run long",
    "duration_s": 1e7,
    "vessel": {"start": {"east_m": 0.0, "north_m": 0.0, "heading_deg": 90.0}},
    "mission": {"waypoints": [{"east_m": 60.0, "north_m": 0.0}]},
    "obstacles": [
        {"east_m": 60.0, "north_m": 0.0, "heading_deg": 0.0, "length_m": 40.0, "width_m": 40.0}
    ],
    "perception": {"kind": "oracle", "detector": "oracle-boxes"},
}
MCAP_MAGIC = b"\x89MCAP0\r\n"
POLL_S = 0.005


@dataclass(frozen=True)
class Interrupted:
    """One run stopped by a signal, and what it left in ``out``."""

    signal: str
    delay_s: float
    returncode: int
    stop_s: float | None  # to a finished run.mcap (None: never finished)
    summary_s: float | None  # to summary.json (None: none written)
    exit_s: float | None  # to the process's exit (None: it did not exit)
    out: Path
    output: str


def _finished(path: Path) -> bool:
    try:
        with path.open("rb") as f:
            f.seek(-len(MCAP_MAGIC), os.SEEK_END)
            return f.read() == MCAP_MAGIC
    except OSError:
        return False


def _cli(*args: str, timeout_s: float = 300.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "seahelm", *args],
        capture_output=True,
        text=True,
        timeout=timeout_s,
        check=False,
    )


def write_scenario(folder: Path) -> Path:
    path = folder / "boxed-goal.yaml"
    path.write_text(yaml.safe_dump(BOXED_GOAL))
    return path


def interrupted_run(
    scenario: Path,
    out: Path,
    sig: signal.Signals,
    delay_s: float,
    perception: str = "oracle",
    timeout_s: float = 60.0,
    after_a_row: bool = False,
) -> Interrupted:
    """``seahelm run scenario`` sent ``sig`` ``delay_s`` after its run.mcap appears (with
    ``after_a_row``: after the file holds a control step, recoverable); waits up to
    ``timeout_s`` for it to stop (then kills it)."""
    log = out / "run.mcap"
    args = [str(scenario), "--out", str(out), "--quiet", "--perception", perception]
    proc = subprocess.Popen(
        [sys.executable, "-m", "seahelm", "run", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        deadline = time.monotonic() + timeout_s
        while not log.exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(POLL_S)
        while after_a_row and not has_a_row(log) and proc.poll() is None:
            if time.monotonic() > deadline:
                break
            time.sleep(0.05)
        time.sleep(delay_s)
        sent = time.perf_counter()
        proc.send_signal(sig)
        stop_s = summary_s = exit_s = None
        while time.perf_counter() - sent < timeout_s:
            if stop_s is None and _finished(log):
                stop_s = time.perf_counter() - sent
            if summary_s is None and (out / "summary.json").exists():
                summary_s = time.perf_counter() - sent
            if proc.poll() is not None:
                exit_s = time.perf_counter() - sent
                break
            time.sleep(POLL_S)
    finally:
        if proc.poll() is None:
            proc.kill()
        output, _ = proc.communicate()
    return Interrupted(sig.name, delay_s, proc.returncode, stop_s, summary_s, exit_s, out, output)


def has_a_row(path: Path) -> bool:
    """Whether a streaming read of ``path`` finds a ``/seahelm/safety`` message (a row)."""
    from seahelm.logs.report import stream_mcap
    from seahelm.nodes import SAFETY

    try:
        return any(topic == SAFETY for _, topic, _, _ in stream_mcap(path)[1])
    except Exception:
        return False


def log_readable(path: Path) -> bool:
    """Whether the mcap reader opens ``path`` from its summary section and reads every
    message."""
    from mcap.reader import make_reader

    try:
        with path.open("rb") as f:
            reader = make_reader(f)
            if reader.get_summary() is None:
                return False
            for _ in reader.iter_messages():
                pass
    except Exception:
        return False
    return True


def report(log: Path, out: Path) -> tuple[subprocess.CompletedProcess[str], dict[str, Any]]:
    """``seahelm report log --out out``, and the summary it wrote (empty: none)."""
    done = _cli("report", str(log), "--out", str(out))
    path = out / "summary.json"
    return done, json.loads(path.read_text()) if path.exists() else {}


def report_matches(run: Path, again: Path) -> bool:
    """Whether the report in ``again`` holds the run's summary.json and timeseries.csv."""
    same = json.loads((run / "summary.json").read_text()) == json.loads(
        (again / "summary.json").read_text()
    )
    return same and (run / "timeseries.csv").read_text() == (again / "timeseries.csv").read_text()


def _figures(values: list[float]) -> dict[str, float | None]:
    if not values:
        return {"median": None, "max": None}
    return {"median": round(float(np.median(values)), 3), "max": round(max(values), 3)}


def run(runs: int = 20, kills: int = 4, seed: int = 0, max_delay_s: float = 5.0) -> dict[str, Any]:
    """``runs`` runs, each stopped by SIGINT or SIGTERM (drawn), then ``kills`` SIGKILLed."""
    rng = random.Random(seed)
    figures: dict[str, Any] = {"seed": seed, "runs": runs, "kills": kills}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        scenario = write_scenario(folder)
        by_signal: dict[str, list[Interrupted]] = {"SIGINT": [], "SIGTERM": []}
        readable = matching = 0
        for i in range(runs):
            sig = rng.choice((signal.SIGINT, signal.SIGTERM))
            perception = rng.choice(("oracle", "camera"))
            done = interrupted_run(
                scenario, folder / f"run{i}", sig, rng.uniform(0.0, max_delay_s), perception
            )
            by_signal[sig.name].append(done)
            readable += log_readable(done.out / "run.mcap")
            if (done.out / "summary.json").exists():
                report(done.out / "run.mcap", folder / f"report{i}")
                matching += report_matches(done.out, folder / f"report{i}")
        for name, done_runs in by_signal.items():
            figures[name] = {
                "runs": len(done_runs),
                "stop_s": _figures([d.stop_s for d in done_runs if d.stop_s is not None]),
                "summary_s": _figures([d.summary_s for d in done_runs if d.summary_s is not None]),
                "exit_s": _figures([d.exit_s for d in done_runs if d.exit_s is not None]),
                "exit_codes": sorted({d.returncode for d in done_runs}),
            }
        figures["logs_readable"] = f"{readable}/{runs}"
        figures["reports_match"] = f"{matching}/{runs}"
        recovered = 0
        messages: list[int] = []
        seconds: list[float | None] = []
        for i in range(kills):
            done = interrupted_run(
                scenario,
                folder / f"kill{i}",
                signal.SIGKILL,
                rng.uniform(0.0, 2 * max_delay_s),
                after_a_row=True,
            )
            answer, summary = report(done.out / "run.mcap", folder / f"kill-report{i}")
            recovered += answer.returncode == 0 and summary.get("log_cut_at_s") is not None
            messages.append(_message_count(done.out / "run.mcap"))
            seconds.append(summary.get("log_cut_at_s"))
        figures["SIGKILL"] = {
            "reports_recovered": f"{recovered}/{kills}",
            "messages_recovered": sorted(messages),
            "seconds_recovered": seconds,
        }
    return figures


def _message_count(path: Path) -> int:
    from seahelm.logs.report import read_mcap

    try:
        return len(read_mcap(path).messages)
    except Exception:
        return 0
