"""``seahelm campaign --jobs``: never more workers than runs or cores."""

from __future__ import annotations

import os
from typing import Any

import pytest
from typer.testing import CliRunner

import seahelm.campaign
from seahelm.cli import app


class _StartedError(Exception):
    pass


@pytest.mark.parametrize(("seeds", "runs"), [("0", 1), ("0-2", 3), ("0-99", 100)])
def test_jobs_are_capped_at_the_runs_and_the_cores(
    seeds: str, runs: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    asked: list[int] = []

    def fake(scenario: str, chosen: list[int], jobs: int, *args: Any) -> list[Any]:
        assert len(chosen) == runs
        asked.append(jobs)
        raise _StartedError

    monkeypatch.setattr(seahelm.campaign, "run_campaign", fake)
    result = CliRunner().invoke(app, ["campaign", "open-water", "--seeds", seeds, "--jobs", "40"])
    assert isinstance(result.exception, _StartedError), result.output
    assert asked == [min(40, runs, os.cpu_count() or 1)]
