"""Failures found, not waited for: a search over a family's encounter parameters for the runs
that come closest.

Where a campaign draws its encounters uniformly (seahelm.encounters), the search proposes them
with Optuna's TPE sampler (multivariate, with a constant liar for the proposals of one batch
run side by side), minimising the run's closest approach (``min_clearance_m``, negative inside
a hull). Each target has the generator's own parameters within the generator's own ranges
(:func:`dimensions`): its bearing in its type's sector, its speed ratio, its tcpa and its dcpa
(a range of one value is that value, not searched); a target that manoeuvres (settings with a
share of manoeuvring targets: then every target turns) also the fraction of its tcpa at which
it turns and the offset of its first course (``turn_offset_rad``, to either side: the sign of
``turn_side``). A proposal with no track of its type there (where the generator would draw
again) costs no run (the budget is runs) and is told to Optuna as a very poor one
(:data:`NO_ENCOUNTER_M`), so that its sampler learns where the family's encounters are: told
as failed trials instead, which TPE leaves out, 1,228 of 1,428 proposals had no encounter in a
search of 200 runs on crossing-stand-on. Several targets are proposed jointly, and rarely does
every one of them fit (3 crossing stand-on targets: none in 4,001 proposals): the search then
stops with a one-line error. Each run has its trial's number as its seed.

The runs are a campaign's (:func:`seahelm.campaign.run_jobs`, on one Dask cluster for the whole
search): each summary kept in ``out`` as its run ends, marked with the family, what was
proposed (``encounter``, as for a generated one) and the ``search`` trial; each run's scenario
file is written to ``out/scenarios`` first, so that one command replays it
(:func:`replay_command`). The sampler is seeded and told each batch in trial order: the same
search on the same folder proposes the same encounters and runs only those not yet there.
"""

from __future__ import annotations

import math
from contextlib import nullcontext
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

from seahelm.campaign import Job, cluster, run_jobs
from seahelm.colreg.encounter import EncounterType
from seahelm.encounters.generator import (
    EncounterTarget,
    GenerationError,
    due_s,
    encounter_of,
    target_at,
)
from seahelm.encounters.scenario_file import EncounterScenario
from seahelm.encounters.settings import EncounterSettings, bearing_sector
from seahelm.geometry import yaw_from_heading_deg

__all__ = ["Dimension", "SearchResult", "dimensions", "proposed", "replay_command", "search"]

#: proposals without a track of their type, per run of the budget, before the search gives up
MAX_INFEASIBLE_PER_RUN = 20
#: what a proposal with no encounter is told to the sampler: far more than any closest
#: approach [m]
NO_ENCOUNTER_M = 1e6
#: proposals per batch, per job: run side by side, then told to the sampler
BATCH_PER_JOB = 2


@dataclass(frozen=True, slots=True)
class Dimension:
    """One parameter: ``name`` (``t<k>_<parameter>`` for target k) within [low, high]."""

    name: str
    low: float
    high: float


@dataclass(frozen=True, slots=True)
class SearchResult:
    """A search's runs in trial order (their summaries, as a campaign keeps them), the
    proposals that had no track of their type, and each run's scenario file by name."""

    summaries: list[dict[str, Any]]
    infeasible: int
    files: dict[str, Path]


def dimensions(kind: EncounterType, targets: int, settings: EncounterSettings) -> list[Dimension]:
    """Every parameter of ``targets`` targets of ``kind`` (module docstring); those whose
    range is one value are not searched."""
    per_target = [
        ("bearing_rad", bearing_sector(kind, settings.criteria)),
        ("speed_ratio", settings.speed_ratio[kind]),
        ("tcpa_s", settings.tcpa_s),
        ("dcpa_m", settings.dcpa_m),
    ]
    if settings.manoeuvring > 0.0:
        per_target += [
            ("turn_fraction", settings.turn_fraction),
            ("turn_offset_rad", settings.turn_offset_rad),
            ("turn_side", (-1.0, 1.0)),
        ]
    return [
        Dimension(f"t{k}_{name}", float(lo), float(hi))
        for k in range(targets)
        for name, (lo, hi) in per_target
    ]


def proposed(
    kind: EncounterType, values: dict[str, float], targets: int, settings: EncounterSettings
) -> EncounterScenario | None:
    """The encounter of one proposal (every parameter of :func:`dimensions` by name), unnamed
    and with seed 0; None when a target has no track of its type there or none clear of the
    targets before it."""
    heading = settings.own_heading_deg if settings.own_heading_deg is not None else 90.0
    own = yaw_from_heading_deg(heading)
    placed: list[EncounterTarget] = []
    for k in range(targets):
        p = {name.split("_", 1)[1]: v for name, v in values.items() if name.startswith(f"t{k}_")}
        drawn = (p["bearing_rad"] % (2.0 * math.pi), p["speed_ratio"], p["tcpa_s"], p["dcpa_m"])
        turn = None
        if settings.manoeuvring > 0.0:
            turn = (p["turn_fraction"], math.copysign(p["turn_offset_rad"], p["turn_side"]))
        target = target_at(kind, own, drawn, settings, placed, due_s(settings), turn)
        if target is None:
            return None
        placed.append(target)
    return EncounterScenario("", kind, 0, encounter_of(own, placed, settings))


def _marked(marks: dict[str, dict[str, Any]], summary: dict[str, Any]) -> dict[str, Any]:
    return {**summary, **marks[summary["scenario"]]}


def replay_command(path: Path, seed: int, perception: str | None) -> str:
    """The command that runs one run of a search again, bit for bit."""
    chosen = f" --perception {perception}" if perception is not None else ""
    return f"seahelm run {path} --seed {seed}{chosen}"


def _propose(
    study: Any,
    dims: list[Dimension],
    kind: EncounterType,
    targets: int,
    settings: EncounterSettings,
) -> tuple[Any, EncounterScenario | None]:
    """One trial asked of the sampler and its encounter (named by the trial, seeded with its
    number), or None, told to the sampler at once, when it has none."""
    trial = study.ask()
    values = {
        d.name: trial.suggest_float(d.name, d.low, d.high) if d.high > d.low else d.low
        for d in dims
    }
    found = proposed(kind, values, targets, settings)
    if found is None:
        study.tell(trial, NO_ENCOUNTER_M)
        return trial, None
    name = f"search-{kind}-{trial.number:04d}"
    return trial, EncounterScenario(name, kind, trial.number, found.encounter)


def _written(
    batch: list[tuple[Any, EncounterScenario]], out: Path, perception: str | None, seed: int
) -> tuple[list[Job], dict[str, dict[str, Any]], dict[str, Path]]:
    """A batch's jobs, what marks each summary, and each scenario file, written first."""
    work: list[Job] = []
    marks: dict[str, dict[str, Any]] = {}
    files: dict[str, Path] = {}
    for trial, e in batch:
        files[e.name] = out / "scenarios" / f"{e.name}.yaml"
        files[e.name].write_text(e.yaml())
        work.append((e.scenario(), e.seed, perception))
        marks[e.name] = {
            "family": str(e.family),
            "encounter": e.parameters(),
            "search": {"trial": trial.number, "seed": seed},
        }
    return work, marks, files


def search(
    kind: EncounterType,
    budget: int,
    seed: int,
    out: Path,
    settings: EncounterSettings | None = None,
    targets: int = 1,
    jobs: int = 2,
    perception: str | None = None,
    scheduler: str | None = None,
) -> SearchResult:
    """``budget`` runs of encounters of ``kind`` with ``targets`` targets proposed by the
    sampler seeded with ``seed`` (module docstring), kept in ``out``; as the sampler's start,
    as many proposals as a fifth of the budget (at least 20, with or without an encounter)
    are drawn at random."""
    import optuna

    chosen = settings if settings is not None else EncounterSettings()
    dims = dimensions(kind, targets, chosen)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.TPESampler(
        seed=seed, n_startup_trials=max(20, budget // 5), multivariate=True, constant_liar=True
    )
    study = optuna.create_study(direction="minimize", sampler=sampler)
    (out / "scenarios").mkdir(parents=True, exist_ok=True)
    summaries: list[dict[str, Any]] = []
    files: dict[str, Path] = {}
    infeasible = 0
    local = nullcontext(None) if jobs <= 1 and scheduler is None else cluster(jobs, scheduler)
    with local as client:
        while len(summaries) < budget:
            batch: list[tuple[Any, EncounterScenario]] = []
            while len(batch) < min(max(1, jobs * BATCH_PER_JOB), budget - len(summaries)):
                if infeasible > MAX_INFEASIBLE_PER_RUN * budget:
                    raise GenerationError(
                        f"{infeasible} proposals had no encounter of {targets} {kind} targets "
                        "(each of its type, clear of the others): search fewer targets"
                    )
                trial, found = _propose(study, dims, kind, targets, chosen)
                infeasible += found is None
                if found is not None:
                    batch.append((trial, found))
            work, marks, written = _written(batch, out, perception, seed)
            files.update(written)
            done = run_jobs(work, jobs, out, partial(_marked, marks), client=client)
            for (trial, _), summary in zip(batch, done, strict=True):
                value = summary.get("min_clearance_m")
                if "error" in summary or value is None:
                    study.tell(trial, state=optuna.trial.TrialState.FAIL)
                else:
                    study.tell(trial, float(value))
            summaries += done
    return SearchResult(summaries, infeasible, files)
