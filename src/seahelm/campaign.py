"""Monte Carlo campaigns: one scenario over many seeds, in parallel processes.

Each run is the deterministic closed loop of `seahelm.runner.run_scenario` for one seed, so a
campaign is reproducible whatever the number and the place of its workers. With more than one
job the runs go to Dask's distributed scheduler: a ``LocalCluster`` of ``jobs`` single-threaded
worker processes, every socket on 127.0.0.1, or an existing cluster by its scheduler's address
(``tcp://HOST:PORT``) or scheduler file, whose workers need only seahelm installed. A run whose
worker dies (a crash in native code, the OOM killer) is retried on another worker as Dask
retries (``distributed.scheduler.allowed-failures``), then kept as an error row.

The aggregate answers the questions a team asks of a change: does it always arrive, does it
ever touch, how close does it come, and does it pass by the rules of the road (``colreg``: per
encounter type, each COLREG rule's passes and pass rate,
:func:`seahelm.colreg.section.aggregate_colreg`).

Each run's summary is written to the output folder as soon as the run finishes (whole or not
at all: written beside and renamed), with its ``job``: a digest of the run's validated scenario,
seed and perception (:func:`job_key`), and the ``code`` that ran it
(:func:`seahelm.version.code_version`). Interrupted (Ctrl-C, SIGTERM), the campaign stops its
workers and raises :class:`CampaignInterrupted` with the summaries that finished; the runs in
progress are lost, the finished ones are on disk. Started again on the same folder, however it
stopped (a signal, SIGKILL, a power cut), a campaign takes every summary there whose ``job`` is
its run's and runs only the rest: its aggregate is the uninterrupted campaign's (runs are
deterministic). A summary of another run (other arguments, an edited scenario) is run again
and replaced; after changing seahelm itself, start a new folder.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import signal
import threading
import traceback
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager, nullcontext
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from distributed import Client

from seahelm import interrupt
from seahelm.colreg.section import aggregate_colreg
from seahelm.runner import run_scenario
from seahelm.scenario import Scenario, load_scenario
from seahelm.version import code_version

__all__ = [
    "CampaignInterrupted",
    "Job",
    "aggregate",
    "aggregate_by_family",
    "cluster",
    "job_key",
    "run_campaign",
    "run_family",
    "run_jobs",
    "summary_path",
    "write_summary",
]


class CampaignInterrupted(KeyboardInterrupt):
    """A campaign stopped by ``signal`` (SIGINT, SIGTERM); ``summaries``: the runs that
    finished, in seed order."""

    def __init__(self, summaries: list[dict[str, Any]], signum: int) -> None:
        super().__init__(f"interrupted by {signal.Signals(signum).name}")
        self.summaries, self.signum = summaries, signum


#: how long a campaign waits for the Dask scheduler given by ``--scheduler`` [s]
CONNECT_TIMEOUT_S = 10.0

#: one run of a campaign: the scenario (validated), its seed, the perception
Job = tuple[Scenario, int, str | None]


def _one(numbered: tuple[int, Job]) -> tuple[int, dict[str, Any]]:
    """One job's summary; a job that raises (a bug: a run's own faults are in its summary)
    gives an error row, ``error`` its traceback, and the campaign goes on."""
    i, (scenario, seed, perception) = numbered
    try:
        return i, run_scenario(scenario, seed, perception).summary
    except Exception:  # every bug of one job is that job's row
        return i, {"seed": seed, "error": traceback.format_exc()}  # named by run_jobs


def job_key(scenario: Scenario, seed: int, perception: str | None) -> str:
    """What identifies a run: a digest of its validated scenario (every field, defaults
    included), its seed and the perception asked for (None: the scenario's)."""
    text = json.dumps([scenario.model_dump(mode="json"), seed, perception], sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _finished(path: Path, key: str) -> dict[str, Any] | None:
    """The summary at ``path`` (without its ``job``) if it is whole JSON of the run ``key``,
    else None."""
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(summary, dict) or summary.pop("job", None) != key or "error" in summary:
        return None  # another run's, or a job that raised: run again
    return summary


@contextmanager
def cluster(jobs: int, scheduler: str | None = None) -> Iterator[Client]:
    """A Dask client: of the cluster at ``scheduler`` (an address, or the path of a scheduler
    file), else of a LocalCluster of ``jobs`` worker processes on the loopback. The local
    workers ignore SIGINT (Ctrl-C reaches the whole group: the parent stops them)."""
    from distributed import Client, LocalCluster

    from seahelm.errors import SeahelmError

    if scheduler is not None:
        named = (
            {"scheduler_file": scheduler} if Path(scheduler).is_file() else {"address": scheduler}
        )
        try:
            client = Client(**named, timeout=f"{CONNECT_TIMEOUT_S}s")
        except (OSError, ValueError, TypeError) as exc:
            raise SeahelmError(f"--scheduler: cannot reach {scheduler!r}: {exc}") from None
        with client:
            yield client
        return
    # a campaign reports what goes wrong in its runs (error rows); Dask's own logs of a cluster
    # stopped at a signal (heartbeats cut short, with tracebacks) are not for the user
    os.environ.setdefault("DASK_LOGGING__DISTRIBUTED", "critical")  # the spawned workers'
    logging.getLogger("distributed").setLevel(logging.CRITICAL)
    ignored = signal.signal(signal.SIGINT, signal.SIG_IGN)  # inherited by the spawned workers
    try:
        local = LocalCluster(
            n_workers=jobs,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address="127.0.0.1:0",  # its HTTP server (/metrics) on a free port
        )
    finally:
        signal.signal(signal.SIGINT, ignored)
    with local, Client(local) as client:
        yield client


def _on_cluster(
    numbered: Sequence[tuple[int, Job]], client: Client
) -> Iterator[tuple[int, dict[str, Any]]]:
    """Each job's ``(index, summary)`` as it finishes on the cluster; a job whose worker died
    more often than Dask retries is an error row."""
    from distributed import as_completed

    placed = {client.submit(_one, (i, job), pure=False): (i, job[1]) for i, job in numbered}
    for future in as_completed(placed):
        try:
            yield future.result()
        except Exception:  # the job never returned: its worker died (KilledWorker)
            i, seed = placed[future]
            yield i, {"seed": seed, "error": traceback.format_exc()}


@contextmanager
def _sigterm_interrupts() -> Iterator[list[int]]:
    """SIGTERM raises KeyboardInterrupt as Ctrl-C does (in the main thread); yields the
    signal received, if any."""
    received: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield received
        return

    def stop(signum: int, frame: object) -> None:
        received.append(signum)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        yield received
    finally:
        signal.signal(signal.SIGTERM, previous)


def run_campaign(
    scenario: str | Scenario,
    seeds: list[int],
    jobs: int = 2,
    perception: str | None = None,
    out: Path | None = None,
    scheduler: str | None = None,
) -> list[dict[str, Any]]:
    """The summaries of ``scenario`` for every seed, in seed order (``perception`` as for
    `run_scenario`: None keeps the scenario's); with ``out``, each also written there as its
    run finishes (:func:`summary_path`); ``scheduler``: a Dask cluster to run on (module
    docstring). Raises :class:`CampaignInterrupted` on Ctrl-C or SIGTERM, after stopping the
    workers."""
    if isinstance(scenario, str):
        scenario = load_scenario(scenario)  # once, in this process: a bad file fails fast
    return run_jobs([(scenario, seed, perception) for seed in seeds], jobs, out, None, scheduler)


def run_family(
    encounters: Sequence[tuple[str, Scenario, dict[str, Any]]],
    jobs: int = 2,
    perception: str | None = None,
    out: Path | None = None,
    scheduler: str | None = None,
) -> list[dict[str, Any]]:
    """The summaries of generated encounters (``(family, scenario, drawn)``, each run with its
    own seed; ``drawn``: its parameters, ``EncounterScenario.parameters``), in their order, each
    marked with its ``family`` and, as ``encounter``, what was drawn; otherwise as
    :func:`run_campaign`."""
    marks = {sc.name: {"family": kind, "encounter": drawn} for kind, sc, drawn in encounters}

    def marked(summary: dict[str, Any]) -> dict[str, Any]:
        return {**summary, **marks[summary["scenario"]]}

    work: list[Job] = [(sc, sc.seed, perception) for _, sc, _ in encounters]
    return run_jobs(work, jobs, out, marked, scheduler)


def run_jobs(
    work: Sequence[Job],
    jobs: int,
    out: Path | None = None,
    mark: Callable[[dict[str, Any]], dict[str, Any]] | None = None,
    scheduler: str | None = None,
    client: Client | None = None,
) -> list[dict[str, Any]]:
    """Every job's summary in the jobs' order: in this process for one job, else on Dask (in
    ``jobs`` local worker processes, on the cluster at ``scheduler``, or with ``client``, a
    :func:`cluster` kept open over several calls); ``mark``: what to add to each summary
    before it is kept. With ``out``, the jobs whose summary is already there (module
    docstring) are not run again."""
    done: dict[int, dict[str, Any]] = {}
    keys: list[str] = []  # each job's job_key, with ``out`` only: where it is looked for
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        keys = [job_key(*job) for job in work]
        for i, ((scenario, seed, _), key) in enumerate(zip(work, keys, strict=True)):
            path = summary_path({"scenario": scenario.name, "seed": seed}, out)
            summary = _finished(path, key)
            if summary is not None:
                done[i] = summary

    def keep(i: int, summary: dict[str, Any]) -> None:
        if "error" in summary:
            summary = {"scenario": work[i][0].name, **summary}
        summary = {**summary, "code": code_version()}
        done[i] = summary = mark(summary) if mark is not None else summary
        if out is not None:
            write_summary({**summary, "job": keys[i]}, out)

    numbered = [(i, job) for i, job in enumerate(work) if i not in done]
    with _sigterm_interrupts() as received:
        try:
            if jobs <= 1 and scheduler is None and client is None:  # stopped at its tick
                with interrupt.signals_stop_runs():
                    for job in numbered:
                        i, summary = _one(job)
                        if interrupt.requested() is not None:
                            raise KeyboardInterrupt  # the run cut short is not kept
                        keep(i, summary)
            elif numbered:  # leaving the block stops the local workers, whatever happened
                with nullcontext(client) if client is not None else cluster(jobs, scheduler) as on:
                    for i, summary in _on_cluster(numbered, on):
                        keep(i, summary)
        except KeyboardInterrupt:
            finished = [done[i] for i in range(len(work)) if i in done]
            stopped = interrupt.requested()
            signum = received[0] if received else signal.Signals[stopped or "SIGINT"]
            raise CampaignInterrupted(finished, signum) from None
    return [done[i] for i in range(len(work))]


def aggregate_by_family(summaries: list[dict[str, Any]]) -> dict[str, Any]:
    """A campaign of generated encounters: :func:`aggregate` over all runs, and over the runs
    of each family (``by_family``)."""
    families: dict[str, list[dict[str, Any]]] = {}
    for s in summaries:
        families.setdefault(s["family"], []).append(s)
    overall = aggregate(summaries)
    overall["scenario"] = "generated encounters"
    del overall["seeds"]
    by_family = {}
    for kind in sorted(families):
        group = aggregate(families[kind])
        group["scenarios"] = [s["scenario"] for s in families[kind]]
        del group["scenario"], group["seeds"]
        by_family[kind] = group
    return {**overall, "by_family": by_family}


def aggregate(summaries: list[dict[str, Any]]) -> dict[str, Any]:
    """Rates and extremes over the runs of a campaign; the jobs that raised are left out of
    them and listed in ``errors`` (scenario, seed, the traceback's last line)."""
    errors = [
        {"scenario": s["scenario"], "seed": s["seed"], "error": s["error"].strip().split("\n")[-1]}
        for s in summaries
        if "error" in s
    ]
    summaries = [s for s in summaries if "error" not in s]
    if not summaries:
        return {"scenario": None, "runs": 0, "seeds": [], "errors": errors}

    def values(key: str) -> np.ndarray:
        return np.array([s[key] for s in summaries if s.get(key) is not None], dtype=float)

    clearance = values("min_clearance_m")
    emergencies = [s.get("planner_fallbacks", {}).get("emergency", 0) for s in summaries]
    out: dict[str, Any] = {
        "scenario": summaries[0]["scenario"],
        "runs": len(summaries),
        "seeds": [s["seed"] for s in summaries],
        "all_goals_reached_rate": float(np.mean([s["all_goals_reached"] for s in summaries])),
        "collisions": int(sum(s["collision"] for s in summaries)),
        # a collision with boats each of which no escape cleared (seahelm.avoidability)
        "collisions_unavoidable": int(sum(bool(s.get("collision_unavoidable")) for s in summaries)),
        "unavoidable_encounters": [
            {"scenario": s["scenario"], "seed": s["seed"], **u}
            for s in summaries
            for u in s.get("unavoidable", ())
        ],
        "faults": int(sum(s["fault"] is not None for s in summaries)),
        "min_clearance_m_min": float(clearance.min()) if clearance.size else None,
        "min_clearance_m_median": float(np.median(clearance)) if clearance.size else None,
        "safety_filter_active_fraction_max": float(values("safety_filter_active_fraction").max()),
        "path_error_rms_m_median": float(np.median(values("path_error_rms_m"))),
        "fusion_position_rms_m_median": float(np.median(values("fusion_position_rms_m"))),
        "planner_failures_total": int(values("planner_failures").sum()),
        "emergency_manoeuvres_total": int(sum(emergencies)),
        "runs_with_emergency": sum(n > 0 for n in emergencies),
        "fusion_rejected_total": int(values("fusion_rejected").sum()),
        "fusion_resets_total": int(values("fusion_resets").sum()),
        "sim_time_s_median": float(np.median(values("sim_time_s"))),
    }
    for key in ("final_position_error_m", "final_heading_error_deg", "final_speed_mps"):
        v = values(key)
        if v.size:
            out[f"{key}_max"] = float(v.max())
    out["colreg"] = aggregate_colreg(summaries)
    out["errors"] = errors
    return out


def summary_path(summary: dict[str, Any], out: Path) -> Path:
    """Where a campaign keeps the summary of one run: ``OUT/SCENARIO-seedN.json``."""
    return out / f"{summary['scenario']}-seed{summary['seed']}.json"


def write_summary(summary: dict[str, Any], out: Path) -> Path:
    """Write one run's summary to :func:`summary_path`, whole or not at all."""
    path = summary_path(summary, out)
    part = path.with_name(f".{path.name}.part")
    part.write_text(json.dumps(summary, indent=2) + "\n")
    os.replace(part, path)
    return path
