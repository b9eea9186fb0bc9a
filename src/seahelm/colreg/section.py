"""The ``colreg`` section of a run's summary.json, and its tally over a campaign's runs.

One run's section (:func:`colreg_section`)::

    {"encounters": [{"target": 1, "type": "head-on", "role": "both-give-way",
                     "entered_s": 95.0, "cpa_s": 250.1, "cpa_m": 8.2,
                     "passing_side": "port", "crossed_ahead": null,
                     "rules": {"8": {"score": 0.4, "pass": false, "why": "...",
                                     "tests": {"readily apparent": false, "early": true}},
                               ...},
                     "pass": false}, ...],
     "rules": {"8": {"encounters": 1, "passed": 0}, ...},
     "types": {"head-on": 1}}

``cpa_m`` is between the hulls; ``passing_side`` the side of the own hull the target passes on
(port to port: ``"port"``); ``crossed_ahead`` whether the own vessel crossed ahead of the target
(crossing encounters; null otherwise); a rule's ``tests`` whether each of its tests met its
threshold (docs/colreg.md). Every number is finite (JSON-safe).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

from seahelm.colreg.evaluator import Encounter

__all__ = ["aggregate_colreg", "colreg_section"]


def _by_number(keys: Iterable[str]) -> list[str]:
    return sorted(keys, key=int)


def _encounter(e: Encounter) -> dict[str, Any]:
    return {
        "target": e.target,
        "type": e.kind.value,
        "role": e.role.value,
        "entered_s": round(e.entered_s, 3),
        "cpa_s": round(e.cpa_s, 3),
        "cpa_m": round(e.cpa_m, 3),
        "passing_side": e.passing_side,
        "crossed_ahead": e.crossed_ahead,
        "rules": {
            rule: {"score": s.score, "pass": s.passed, "why": s.why, "tests": dict(s.tests)}
            for rule, s in sorted(e.rules.items(), key=lambda item: int(item[0]))
        },
        "pass": e.passed,
    }


def _count(verdicts: Iterable[tuple[str, bool]]) -> dict[str, dict[str, int]]:
    """Per name: how many verdicts there were and how many passed, in first-seen order."""
    tally: dict[str, dict[str, int]] = {}
    for name, ok in verdicts:
        t = tally.setdefault(name, {"encounters": 0, "passed": 0})
        t["encounters"] += 1
        t["passed"] += bool(ok)
    return tally


def _tally(encounters: Sequence[dict[str, Any]]) -> dict[str, dict[str, int]]:
    """Per rule: the encounters it applied to and those that passed it."""
    tally = _count((rule, s["pass"]) for e in encounters for rule, s in e["rules"].items())
    return {rule: tally[rule] for rule in _by_number(tally)}


def colreg_section(encounters: Sequence[Encounter]) -> dict[str, Any]:
    """The summary's ``colreg`` section of one run's encounters."""
    rows = [_encounter(e) for e in encounters]
    types: dict[str, int] = {}
    for row in rows:
        types[row["type"]] = types.get(row["type"], 0) + 1
    return {"encounters": rows, "rules": _tally(rows), "types": dict(sorted(types.items()))}


def _tally_tests(encounters: Sequence[dict[str, Any]], rule: str) -> dict[str, dict[str, int]]:
    """Per test of ``rule``: the encounters it applied to and those that met it (summaries
    written before the tests were listed have none)."""
    return _count(
        (test, ok)
        for e in encounters
        for test, ok in e["rules"].get(rule, {}).get("tests", {}).items()
    )


def aggregate_colreg(summaries: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """A campaign's encounters by type: per type the encounters, those that passed every rule,
    and per rule the encounters it applied to, those that passed it, the pass rate and the same
    counts per test (summaries without a ``colreg`` section are left out)."""
    by_type: dict[str, list[dict[str, Any]]] = {}
    for s in summaries:
        for e in (s.get("colreg") or {}).get("encounters", []):
            by_type.setdefault(e["type"], []).append(e)
    out: dict[str, Any] = {}
    for kind in sorted(by_type):
        encounters = by_type[kind]
        rules = {
            rule: {
                **t,
                "pass_rate": round(t["passed"] / t["encounters"], 3),
                "tests": _tally_tests(encounters, rule),
            }
            for rule, t in _tally(encounters).items()
        }
        out[kind] = {
            "encounters": len(encounters),
            "passed": sum(bool(e["pass"]) for e in encounters),
            "rules": rules,
        }
    return out
