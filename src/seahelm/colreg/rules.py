"""The tests of COLREG rules 8 and 13-17 on what was measured of one encounter.

:class:`Measures` is what :mod:`seahelm.colreg.evaluator` measured of the own vessel in one
encounter; :func:`score_rules` applies to it the rules its type calls for:

- head-on: 8 and 14; overtaking give-way: 8, 13, 16; crossing give-way: 8, 15, 16;
- overtaking and crossing stand-on: 17 (its port-turn clause in crossing only).

Each rule is a few tests, each a figure against a threshold with a graded measure: 1 when the
threshold is met, falling to 0 as the figure falls short (a linear ramp, its ends stated at
each test). The rule's ``score`` is its weakest test's measure (1: passed; a failed test
measures at most :data:`FAILED_AT_MOST`), ``passed`` that every test met its threshold,
``why`` the figures against the thresholds. docs/colreg.md states every test with its source.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from seahelm.colreg.encounter import EncounterType
from seahelm.colreg.thresholds import ColregThresholds, safety_score

__all__ = ["RULES_OF", "Manoeuvre", "Measures", "RuleScore", "score_rules"]

RULES_OF: dict[EncounterType, tuple[str, ...]] = {
    EncounterType.HEAD_ON: ("8", "14"),
    EncounterType.OVERTAKING_GIVE_WAY: ("8", "13", "16"),
    EncounterType.CROSSING_GIVE_WAY: ("8", "15", "16"),
    EncounterType.OVERTAKING_STAND_ON: ("17",),
    EncounterType.CROSSING_STAND_ON: ("17",),
    EncounterType.NO_RISK: (),
}


@dataclass(frozen=True, slots=True)
class Manoeuvre:
    """The own vessel's changes over a stretch of an encounter, against its start: the largest
    course alteration to each side [rad], the largest relative speed change (a fraction of the
    speed at the start), and the range [m] at which the larger change (against its readily
    apparent threshold) began, None when neither was detectable."""

    starboard_rad: float
    port_rad: float
    speed_change: float
    onset_range_m: float | None


@dataclass(frozen=True, slots=True)
class Measures:
    """One encounter as measured: ``action`` from entry to the closest approach, ``keep`` from
    entry to stage 3 (or the closest approach), ``late`` from stage 4 to the closest approach
    (None: never that close); ``must_act``: at stage 4 the straight-line passing distance was
    below ``min_passing_m``; ``ahead_at_cpa``: the own vessel within ``ahead_rad`` of the
    target's bow at the closest approach."""

    kind: EncounterType
    entry_range_m: float
    cpa_m: float
    passing_side: str
    crossed_ahead: bool
    ahead_at_cpa: bool
    action: Manoeuvre
    keep: Manoeuvre
    late: Manoeuvre | None
    must_act: bool


@dataclass(frozen=True, slots=True)
class RuleScore:
    """``tests``: each test of the rule by its name (the table of docs/colreg.md), and whether
    it met its threshold."""

    score: float
    passed: bool
    why: str
    tests: tuple[tuple[str, bool], ...]


@dataclass(frozen=True, slots=True)
class _Test:
    name: str
    measure: float
    ok: bool
    why: str


def _ramp(value: float, zero: float, one: float) -> float:
    """0 at ``zero``, 1 at ``one``, linear between, clipped."""
    return min(1.0, max(0.0, (value - zero) / (one - zero)))


#: the most a failed test measures (one on its threshold's edge would round to 1)
FAILED_AT_MOST = 0.999


def _rule(*tests: _Test) -> RuleScore:
    measures = [t.measure if t.ok else min(t.measure, FAILED_AT_MOST) for t in tests]
    return RuleScore(
        round(min(measures), 3),
        all(t.ok for t in tests),
        "; ".join(t.why for t in tests),
        tuple((t.name, t.ok) for t in tests),
    )


def _at_least(value: float, threshold: float) -> bool:
    """``value >= threshold`` up to rounding (a turn of exactly 10 deg is one of 10 deg)."""
    return value >= threshold - 1e-9 * max(1.0, abs(threshold))


def _deg(rad: float) -> str:
    return f"{math.degrees(rad) + 0.0:.1f} deg"  # + 0.0: never "-0.0"


def _cmp(ok: bool) -> str:
    return ">=" if ok else "<"


def _early_range_m(m: Measures, th: ColregThresholds) -> float:
    """Where the give-way action must have begun: stage 3, or halfway from entry to stage 4
    for an encounter that entered closer than stage 3."""
    return min(th.stage3_range_m, 0.5 * (m.entry_range_m + th.stage4_range_m))


def _apparent(m: Measures, th: ColregThresholds) -> _Test:
    a = m.action
    course = max(a.starboard_rad, a.port_rad)
    ok = _at_least(course, th.apparent_course_rad) or _at_least(
        a.speed_change, th.apparent_speed_change
    )
    measure = max(
        _ramp(course, th.detectable_course_rad, th.apparent_course_rad),
        _ramp(a.speed_change, th.detectable_speed_change, th.apparent_speed_change),
    )
    why = (
        f"course change {_deg(course)}, speed change {a.speed_change:.2f} "
        f"({'' if ok else 'neither '}readily apparent: {_deg(th.apparent_course_rad)} or "
        f"{th.apparent_speed_change:.2f})"
    )
    return _Test("readily apparent", measure, ok, why)


def _early(m: Measures, th: ColregThresholds) -> _Test:
    onset = m.action.onset_range_m
    if onset is None:
        return _Test("early", 0.0, False, "no detectable action before the closest approach")
    early = _early_range_m(m, th)
    ok = _at_least(onset, early)
    measure = _ramp(onset, th.stage4_range_m, early)
    why = f"begun at {onset:.1f} m ({_cmp(ok)} {early:.1f} m: early)"
    return _Test("early", measure, ok, why)


def _clear(name: str, m: Measures, th: ColregThresholds) -> _Test:
    ok = _at_least(m.cpa_m, th.min_passing_m)
    why = f"closest approach {m.cpa_m:.1f} m ({_cmp(ok)} {th.min_passing_m:.1f} m)"
    return _Test(name, safety_score(m.cpa_m, th), ok, why)


def rule_8(m: Measures, th: ColregThresholds) -> RuleScore:
    """Action early and readily apparent: a course change of ``apparent_course_rad`` or a
    speed change of ``apparent_speed_change``, begun while the range was still at least the
    early range."""
    return _rule(_apparent(m, th), _early(m, th))


def rule_13(m: Measures, th: ColregThresholds) -> RuleScore:
    """Overtaking: keep clear of the overtaken vessel, not passing ahead of it."""
    ahead = _Test(
        "not ahead",
        0.0 if m.ahead_at_cpa else 1.0,
        not m.ahead_at_cpa,
        f"{'ahead' if m.ahead_at_cpa else 'not ahead'} of its bow at the closest approach",
    )
    return _rule(_clear("keep clear", m, th), ahead)


def rule_14(m: Measures, th: ColregThresholds) -> RuleScore:
    """Head-on: alter to starboard (a manoeuvre of ``manoeuvre_rad``), none to port, and
    pass port to port."""
    a = m.action
    starboard_ok = _at_least(a.starboard_rad, th.manoeuvre_rad)
    port_ok = not _at_least(a.port_rad, th.manoeuvre_rad)
    side_ok = m.passing_side == "port"
    return _rule(
        _Test(
            "to starboard",
            _ramp(a.starboard_rad, 0.0, th.manoeuvre_rad),
            starboard_ok,
            f"to starboard {_deg(a.starboard_rad)} ({_cmp(starboard_ok)} {_deg(th.manoeuvre_rad)})",
        ),
        _Test(
            "not to port",
            1.0 - _ramp(a.port_rad, th.manoeuvre_rad, th.apparent_course_rad),
            port_ok,
            f"to port {_deg(a.port_rad)} ({'<' if port_ok else '>='} {_deg(th.manoeuvre_rad)})",
        ),
        _Test(
            "port to port",
            float(side_ok),
            side_ok,
            f"passed on the own {m.passing_side} side ({'' if side_ok else 'not '}port to port)",
        ),
    )


def rule_15(m: Measures, th: ColregThresholds) -> RuleScore:
    """Crossing give-way: keep out of the way and avoid crossing ahead of the target."""
    ahead = _Test(
        "not crossing ahead",
        0.0 if m.crossed_ahead else 1.0,
        not m.crossed_ahead,
        "crossed ahead of it" if m.crossed_ahead else "did not cross ahead of it",
    )
    return _rule(ahead, _clear("keep out of the way", m, th))


def rule_16(m: Measures, th: ColregThresholds) -> RuleScore:
    """Give-way: early and substantial action (rule 8's tests), keeping well clear."""
    return _rule(_apparent(m, th), _early(m, th), _clear("well clear", m, th))


def _kept(k: Manoeuvre, th: ColregThresholds) -> _Test:
    course = max(k.starboard_rad, k.port_rad)
    ok = not _at_least(course, th.manoeuvre_rad) and not _at_least(
        k.speed_change, th.detectable_speed_change
    )
    measure = 1.0 - max(
        _ramp(course, th.manoeuvre_rad, th.apparent_course_rad),
        _ramp(k.speed_change, th.detectable_speed_change, th.apparent_speed_change),
    )
    why = (
        f"until stage 3 course changed {_deg(course)}, speed {k.speed_change:.2f} "
        f"({'kept' if ok else 'not kept'}: the limits {_deg(th.manoeuvre_rad)} and "
        f"{th.detectable_speed_change:.2f})"
    )
    return _Test("keep course and speed", measure, ok, why)


def _acted(m: Measures, th: ColregThresholds) -> _Test:
    if not m.must_act or m.late is None:
        return _Test("act when need be", 1.0, True, "no action needed at stage 4")
    late = m.late
    course = max(late.starboard_rad, late.port_rad)
    ok = _at_least(course, th.manoeuvre_rad) or _at_least(
        late.speed_change, th.detectable_speed_change
    )
    measure = max(
        _ramp(course, 0.0, th.manoeuvre_rad),
        _ramp(late.speed_change, 0.0, th.detectable_speed_change),
    )
    why = f"at stage 4 {'acted' if ok else 'did not act'}: course {_deg(course)}, speed "
    return _Test("act when need be", measure, ok, why + f"{late.speed_change:.2f}")


def rule_17(m: Measures, th: ColregThresholds) -> RuleScore:
    """Stand-on: keep course and speed until stage 3, act at stage 4 when the give-way
    vessel's action will not do, and in a crossing never alter to port for a vessel on the
    own port side."""
    tests = [_kept(m.keep, th), _acted(m, th)]
    if m.kind is EncounterType.CROSSING_STAND_ON:
        port = m.action.port_rad
        ok = not _at_least(port, th.manoeuvre_rad)
        tests.append(
            _Test(
                "not to port",
                1.0 - _ramp(port, th.manoeuvre_rad, th.apparent_course_rad),
                ok,
                f"to port {_deg(port)} ({'<' if ok else '>='} {_deg(th.manoeuvre_rad)})",
            )
        )
    return _rule(*tests)


_RULES = {
    "8": rule_8,
    "13": rule_13,
    "14": rule_14,
    "15": rule_15,
    "16": rule_16,
    "17": rule_17,
}


def score_rules(m: Measures, th: ColregThresholds) -> dict[str, RuleScore]:
    """Each rule that applies to an encounter of type ``m.kind``, scored."""
    return {rule: _RULES[rule](m, th) for rule in RULES_OF[m.kind]}
