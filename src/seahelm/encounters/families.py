"""Families of generated encounters: ``count`` encounters of one type (or of each of the five),
each with one to a few targets of that type, reproducible from one seed; and their files.

Encounter ``i`` of family ``f`` is drawn from ``numpy.random.default_rng([seed, k, i])`` (``k``
the family's place in :data:`~seahelm.encounters.settings.FAMILIES`): the same encounter
whatever ``count`` and whether the family is generated alone or with ``all`` (the first 10 of
100 are the 10). Its number of targets is drawn uniformly in ``targets``; its scenario is named
``<family>-<i:03d>`` and runs with seed ``i``. Which of its targets manoeuvre, and how, is drawn
from ``default_rng([seed, k, i, 1])``: with no share of manoeuvring targets (the default) the
encounters are those of trafficgen's straight families, the same as before manoeuvres existed.

The campaign calls :func:`generate` (or :func:`scenarios`) to have a family in memory;
``seahelm encounters`` calls :func:`write_family` to have it on disk with an index.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from seahelm.colreg.encounter import EncounterType
from seahelm.encounters.generator import draw_encounter
from seahelm.encounters.scenario_file import EncounterScenario
from seahelm.encounters.settings import FAMILIES, EncounterSettings
from seahelm.errors import SeahelmError, lookup
from seahelm.scenario import Scenario

__all__ = [
    "ALL",
    "INDEX_FILE",
    "MAX_COUNT",
    "MAX_TARGETS",
    "family_types",
    "generate",
    "parse_range",
    "scenarios",
    "write_family",
]

#: the family name that stands for the five
ALL = "all"
#: the most encounters per family, and targets per encounter, one call makes
MAX_COUNT = 100_000
MAX_TARGETS = 10
#: the index ``seahelm encounters`` writes beside the scenario files
INDEX_FILE = "index.json"


def family_types(name: str | EncounterType, option: str = "--family") -> tuple[EncounterType, ...]:
    """The types a family name stands for: one of :data:`FAMILIES` by its value
    (``crossing-give-way``), or all five for ``all``; else an error naming ``option``."""
    if name == ALL:
        return FAMILIES
    named = {str(kind): (kind,) for kind in FAMILIES} | {ALL: FAMILIES}
    return lookup(named, str(name), option)


def parse_range(
    text: str, option: str, lowest: float, highest: float, integers: bool = False
) -> tuple[float, float]:
    """``"1-3"`` -> (1, 3), ``"0"`` -> (0, 0): a range low-high (or one value) within
    [lowest, highest] (whole numbers with ``integers``); else a one-line error naming
    ``option``."""
    kind = "a whole number or a range low-high" if integers else "a value or a range low-high"
    shape = f"{option}: expected {kind} within {lowest:g}-{highest:g}"
    try:
        parts = [float(v) for v in text.split("-", 1)] if "-" in text.strip("-") else [float(text)]
    except ValueError:
        raise SeahelmError(f"{shape}, got {text!r}") from None
    lo, hi = parts[0], parts[-1]
    whole = not integers or all(v.is_integer() for v in parts)
    if not (whole and lowest <= lo <= hi <= highest):
        raise SeahelmError(f"{shape}, got {text!r}")
    return lo, hi


def _check(count: int, targets: tuple[int, int]) -> None:
    if not 1 <= count <= MAX_COUNT:
        raise SeahelmError(f"--count: expected 1 to {MAX_COUNT}, got {count}")
    lo, hi = targets
    if not 1 <= lo <= hi <= MAX_TARGETS:
        raise SeahelmError(f"--targets: expected a range within 1-{MAX_TARGETS}, got {lo}-{hi}")


def generate(
    family: str | EncounterType,
    count: int,
    targets: tuple[int, int] = (1, 3),
    seed: int = 0,
    settings: EncounterSettings | None = None,
) -> list[EncounterScenario]:
    """``count`` encounters of ``family`` (a type's value, or ``all``: ``count`` of each type,
    family by family), each with ``targets[0]``-``targets[1]`` targets of its type, drawn from
    ``seed`` (module docstring); ``settings``: the draws' ranges (default: trafficgen's,
    scaled). Raises :class:`~seahelm.errors.SeahelmError` on a bad argument and
    :class:`~seahelm.encounters.generator.GenerationError` when the settings leave no room."""
    kinds = family_types(family)
    _check(count, targets)
    chosen = settings if settings is not None else EncounterSettings()
    out = []
    for kind in kinds:
        k = FAMILIES.index(kind)
        for i in range(count):
            rng = np.random.default_rng([seed, k, i])
            n = int(rng.integers(targets[0], targets[1] + 1))
            turning = np.random.default_rng([seed, k, i, 1])  # the manoeuvres' own stream
            encounter = draw_encounter([kind] * n, rng, chosen, turning)
            out.append(EncounterScenario(f"{kind}-{i:03d}", kind, i, encounter))
    return out


def scenarios(
    family: str | EncounterType,
    count: int,
    targets: tuple[int, int] = (1, 3),
    seed: int = 0,
    settings: EncounterSettings | None = None,
) -> list[Scenario]:
    """:func:`generate`'s encounters as validated scenarios, ready for ``run_scenario``."""
    return [e.scenario() for e in generate(family, count, targets, seed, settings)]


def write_family(encounters: Sequence[EncounterScenario], out: Path, call: dict[str, Any]) -> Path:
    """Each encounter as ``out/<name>.yaml`` and ``out/index.json`` listing each file with its
    parameters under ``call`` (how they were generated); returns the index's path. Each file is
    written beside and renamed: whole or not at all."""
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for e in encounters:
        path = out / f"{e.name}.yaml"
        _write(path, e.yaml())
        rows.append({"file": path.name, **e.parameters()})
    index = out / INDEX_FILE
    _write(index, json.dumps({**call, "encounters": rows}, indent=2) + "\n")
    return index


def _write(path: Path, text: str) -> None:
    partial = path.with_name(path.name + ".partial")
    partial.write_text(text, encoding="utf-8")
    partial.replace(path)
