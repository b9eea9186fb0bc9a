"""`seahelm graph` and `seahelm bench transport` as a user meets them."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from seahelm.bench import transport
from seahelm.errors import SeahelmError


def _seahelm(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "seahelm", *args], capture_output=True, text=True, check=False
    )


def test_graph_rejects_an_unknown_runtime_in_one_line(tmp_path: Path) -> None:
    done = _seahelm("graph", "paper-single-obstacle", "--runtime", "ros3", "--out", str(tmp_path))
    assert done.returncode == 2
    assert done.stderr.strip() == (
        "seahelm: error: --runtime: expected one of inprocess, ros1, ros2, got 'ros3'"
    )


def test_graph_inprocess_writes_the_summary_of_seahelm_run(tmp_path: Path) -> None:
    done = _seahelm(
        "graph", "paper-single-obstacle", "--duration", "3", "--seed", "4", "--out", str(tmp_path)
    )
    assert done.returncode == 0, done.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert (summary["seed"], summary["sim_time_s"], summary["control_steps"]) == (4, 2.9, 30)
    assert summary["fault"] is None and (tmp_path / "timeseries.csv").exists()


def test_bench_reports_a_missing_runtime_instead_of_failing(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def missing(runtime: str) -> None:
        raise SeahelmError(f"--runtime {runtime}: ROS 2 not installed: No module named 'rclpy'")

    monkeypatch.setattr("seahelm.ros.launch.check_runtime", missing)
    figures = transport.run(samples=10)
    assert figures["ros2"] == {
        "available": False,
        "reason": "--runtime ros2: ROS 2 not installed: No module named 'rclpy'",
    }
    inprocess = figures["inprocess"]
    assert inprocess["available"]  # measured: the timings' sizes are the machine's
    assert 0.0 < inprocess["twist"]["median_ms"] <= inprocess["twist"]["p99_ms"] < math.inf
    assert 0.0 < inprocess["twist_messages_per_s"] < math.inf
