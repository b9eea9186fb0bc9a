"""`seahelm report` of a run.mcap cut short (SIGKILL, a power cut): read up to the cut, said.

The cut points and kill times are random: the seed is fresh each session (SEAHELM_SIGNAL_SEED
repeats one) and is in every failure's message.
"""

from __future__ import annotations

import os
import random
import shutil
import signal
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from seahelm.bench.signals import has_a_row, interrupted_run, report, write_scenario
from seahelm.cli import app

SCENARIO = Path(__file__).parents[1] / "data" / "boat-ahead.yaml"
SEED = int(os.environ.get("SEAHELM_SIGNAL_SEED", random.SystemRandom().randrange(2**32)))


def _said(output: str) -> str:
    """What the console printed, its lines unwrapped."""
    return " ".join(output.split())


def _first_row_at(data: bytes, probe: Path) -> int:
    """The shortest prefix of a run.mcap's bytes that holds a control step (bisection: a longer
    prefix holds every message of a shorter one)."""
    lo, hi = 0, len(data)
    while lo < hi:
        mid = (lo + hi) // 2
        probe.write_bytes(data[:mid])
        lo, hi = (lo, mid) if has_a_row(probe) else (mid + 1, hi)
    return lo


def _rows(folder: Path) -> np.ndarray:
    return np.loadtxt(folder / "timeseries.csv", delimiter=",", skiprows=1, ndmin=2)


@pytest.fixture(scope="module")
def whole_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """`seahelm run` of SCENARIO (camera frames: a run.mcap of several chunks)."""
    out = tmp_path_factory.mktemp("whole") / "out"
    done = CliRunner().invoke(app, ["run", str(SCENARIO), "--quiet", "--out", str(out)])
    assert done.exit_code == 0, done.output
    return out


def test_report_of_a_cut_copy_recovers_the_rows_up_to_the_cut(
    whole_run: Path, tmp_path: Path
) -> None:
    data = (whole_run / "run.mcap").read_bytes()
    cut = random.Random(SEED).randrange(_first_row_at(data, tmp_path / "probe.mcap"), len(data))
    (tmp_path / "run.mcap").write_bytes(data[:cut])
    why = f"seed {SEED}: cut at byte {cut} of {len(data)}"
    answer, summary = report(tmp_path / "run.mcap", tmp_path / "report")
    assert answer.returncode == 0, f"{why}: {answer.stderr}"
    assert "cut short" in _said(answer.stderr), why
    assert summary["interrupted"] and summary["interrupted_by"] == "killed", why
    rows, full = _rows(tmp_path / "report"), _rows(whole_run)
    assert 0 < len(rows) <= len(full), why  # (a cut in the summary section loses no message)
    assert np.array_equal(rows, full[: len(rows)]), why  # the run's own rows, up to the cut
    assert rows[-1, 0] <= summary["log_cut_at_s"], why


def test_report_of_a_whole_log_is_not_cut(whole_run: Path, tmp_path: Path) -> None:
    shutil.copy(whole_run / "run.mcap", tmp_path / "run.mcap")
    answer, summary = report(tmp_path / "run.mcap", tmp_path / "report")
    assert answer.returncode == 0, answer.stderr
    assert "cut short" not in _said(answer.stderr)
    assert not summary["interrupted"] and "log_cut_at_s" not in summary


def test_report_of_a_sigkilled_run_recovers_and_says_where_it_was_cut(tmp_path: Path) -> None:
    delay_s = random.Random(SEED).uniform(0.0, 4.0)
    why = f"seed {SEED}: SIGKILL {delay_s:.2f} s after the log's first row"
    scenario = write_scenario(tmp_path)
    done = interrupted_run(scenario, tmp_path / "run", signal.SIGKILL, delay_s, after_a_row=True)
    assert done.returncode == -signal.SIGKILL, why
    assert not (done.out / "summary.json").exists(), why
    answer, summary = report(done.out / "run.mcap", tmp_path / "report")
    assert answer.returncode == 0, f"{why}: {answer.stderr}"
    assert f"cut short at t={summary['log_cut_at_s']:.2f} s" in _said(answer.stderr), why
    assert summary["interrupted_by"] == "killed" and summary["control_steps"] > 0, why
    assert summary["sim_time_s"] <= summary["log_cut_at_s"], why
