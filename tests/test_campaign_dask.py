"""A campaign on Dask: a local cluster (``--jobs``) and a separately started ``dask scheduler``
with two ``dask worker`` processes on the loopback give the runs of the same seeds in this
process, figure for figure; a job that kills its worker is an error row and the others run;
an unreachable scheduler is a one-line error."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from seahelm import campaign
from seahelm.campaign import Job, run_campaign, run_jobs
from seahelm.errors import SeahelmError
from seahelm.scenario import load_scenario
from seahelm.summary import WALL_CLOCK_FIGURES

SEEDS = [0, 1, 2]


def _runs(summaries: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [{k: v for k, v in s.items() if k not in WALL_CLOCK_FIGURES} for s in summaries]


@pytest.fixture
def dask_cluster(tmp_path: Path) -> Iterator[Path]:
    """A Dask scheduler and a worker host of two single-threaded processes, each its own
    command as an operator starts them, bound to 127.0.0.1; yields the scheduler file."""
    file = tmp_path / "scheduler.json"
    dask = [sys.executable, "-m", "dask"]
    local = ["--host", "127.0.0.1", "--dashboard-address", "127.0.0.1:0"]
    logs = (tmp_path / "scheduler.log").open("w"), (tmp_path / "workers.log").open("w")
    procs = [
        subprocess.Popen(
            [*dask, "scheduler", *local, "--port", "0", "--scheduler-file", str(file)],
            stdout=logs[0],
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
    ]
    try:
        deadline = time.monotonic() + 60.0
        while not file.exists() and time.monotonic() < deadline:
            assert procs[0].poll() is None, (tmp_path / "scheduler.log").read_text()
            time.sleep(0.1)
        worker = ["worker", "--scheduler-file", str(file), "--nworkers", "2", "--nthreads", "1"]
        procs.append(
            subprocess.Popen(
                [*dask, *worker, *local],
                stdout=logs[1],
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        )
        from distributed import Client

        with Client(scheduler_file=str(file), timeout="30s") as client:
            client.wait_for_workers(2, timeout=90)
            address = json.loads(file.read_text())["address"]
            assert address.startswith("tcp://127.0.0.1:"), address
        yield file
    finally:  # each command's whole group (the worker host's nanny and its workers) at once
        for proc in reversed(procs):
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(30)
        for log in logs:
            log.close()


def test_a_local_cluster_and_a_separate_one_give_the_runs_of_this_process(
    tiny_scenario: Path, dask_cluster: Path
) -> None:
    here = run_campaign(str(tiny_scenario), SEEDS, jobs=1, perception="oracle")
    tiny = load_scenario(str(tiny_scenario))
    listening: set[str] = set()

    def sample(summary: dict[str, Any]) -> dict[str, Any]:  # while the local cluster runs
        listening.update(_listening(os.getpid()))
        return summary

    local = run_jobs([(tiny, seed, "oracle") for seed in SEEDS], 2, mark=sample)
    assert listening == {"127.0.0.1"}  # every socket of the local cluster on the loopback
    remote = run_campaign(
        str(tiny_scenario), SEEDS, jobs=2, perception="oracle", scheduler=str(dask_cluster)
    )
    assert [s["seed"] for s in here] == SEEDS
    assert len({s["fusion_position_rms_m"] for s in here}) == len(SEEDS)  # the seeds differ
    assert _runs(local) == _runs(here)
    assert _runs(remote) == _runs(here)
    by_address = json.loads(dask_cluster.read_text())["address"]
    again = run_campaign(str(tiny_scenario), SEEDS[:1], perception="oracle", scheduler=by_address)
    assert _runs(again) == _runs(here[:1])


def test_an_unreachable_scheduler_is_a_one_line_error(
    tiny_scenario: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(campaign, "CONNECT_TIMEOUT_S", 1.0)  # nothing listens on port 9
    with pytest.raises(SeahelmError, match=r"^--scheduler: cannot reach 'tcp://127.0.0.1:9'"):
        run_campaign(str(tiny_scenario), SEEDS, perception="oracle", scheduler="tcp://127.0.0.1:9")


class _KillsItsWorker:
    """A job's scenario that ends the process running it at once (as a crash in native code
    would) when the run reads any of its fields; only its ``name`` is safe."""

    name = "killer"

    def __getattr__(self, field: str) -> Any:
        if field.startswith("__"):  # pickling and tokenizing ask for these
            raise AttributeError(field)
        os._exit(70)


def test_a_job_that_kills_its_worker_is_an_error_row_and_the_others_run(
    tiny_scenario: Path,
) -> None:
    import cloudpickle
    import dask

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers cannot import it
    tiny = load_scenario(str(tiny_scenario))
    work: list[Job] = [(tiny, 0, "oracle"), (_KillsItsWorker(), 1, "oracle"), (tiny, 2, "oracle")]  # type: ignore[list-item]
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):  # no retry: one death
        summaries = run_jobs(work, 2)
    assert [s["seed"] for s in summaries] == [0, 1, 2]
    assert summaries[1]["scenario"] == "killer" and "KilledWorker" in summaries[1]["error"]
    assert "error" not in summaries[0] and "error" not in summaries[2]
    assert _runs([summaries[0], summaries[2]]) == _runs(
        run_campaign(tiny, [0, 2], jobs=1, perception="oracle")
    )


def _listening(pid: int) -> set[str]:
    """The addresses that process ``pid`` and its children listen on."""
    import psutil

    here = psutil.Process(pid)
    found = set()
    for proc in [here, *here.children(recursive=True)]:
        try:
            found |= {
                c.laddr.ip for c in proc.net_connections("inet") if c.status == psutil.CONN_LISTEN
            }
        except psutil.NoSuchProcess:
            continue
    return found
