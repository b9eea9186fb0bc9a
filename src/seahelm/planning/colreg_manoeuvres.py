"""Planning by the rules of the road: each boat's COLREG role, kept, and what the planner makes
of it (COLREG rules 8 and 13-17; docs/colreg.md, "Planning by the rules").

Every planning step, :func:`update` looks at each boat on the map with a risk of collision: its
straight-line closest approach, own vessel on its mission course, less than
``preferred_passing_m`` between the hulls within ``horizon_s``. The first time it has one, seen
early enough to act by the rules (at least ``stage3_range_m`` off, or its closest approach at
least ``engage_tcpa_s`` away; a boat first seen closer, as the cameras see them, with a velocity
estimated from a few frames, gets no manoeuvre, only, head-on or crossing from starboard outside
stage 4, its zone grown to the side rules 14 and 15 forbid: ``late``), the boat's encounter is
classified (seahelm.colreg.encounter, the evaluator's own criteria) and the role is kept until
the boat has passed (closest approach behind, the hulls at least ``preferred_passing_m`` apart),
is lost from the map or is farther than :data:`LOST_FACTOR` entry ranges: the rules fix a role
once the situation exists (rule 13 d), so it does not flicker as bearings change during the
manoeuvre.

What the roles do to the planner (:func:`manoeuvre_leg`; the zones and the boats it sees:
seahelm.planning.colreg_zones):

- **give-way** (crossing from starboard, overtaking) and **head-on**: once the boat is within
  ``give_way_range_m``, a manoeuvre: the own vessel takes the first course alteration of
  ``alterations_rad`` to starboard (for overtaking, to port if no starboard one clears) whose
  straight-line closest approach to every engaged boat is at least ``preferred_passing_m``,
  or the one that comes closest to it, and holds it (the planner's horizon goal lies on that
  course) until every engaged boat is past its closest approach on that course, on the
  mission course and on every course between (turning back earlier would be a turn to port,
  or towards a boat it has not passed), or, for a boat it overtakes, until the mission course
  clears it, parallel to the mission's from when the offset clears the boat, and at
  ``overtaking_speed_factor`` times the mission speed (up to ``top_speed_mps``: a slow boat
  took longer to pass than the run lasted); a course alteration of 30 deg or more is what
  rule 8 calls readily apparent. The boat's keep-out zone
  grows ahead of its bow by its speed times ``bow_block_s`` (rules 15 and 13: do not cross
  ahead of it) and, head-on, as far again to its starboard side (rule 14: pass port to port),
  so that the separating hyperplanes (eq. 3) can only pass it on the side the rules ask.
- **stand-on** (crossing from port, being overtaken): the boat is left out of the planner's
  obstacles while it is farther than ``stage3_range_m`` (rule 17 a i: keep course and speed;
  the safety filter still guards it), then planned around and, if the risk is still there,
  a manoeuvre: for a boat crossing from port, first the mission course at each of
  ``stand_on_speed_fractions`` of the mission speed (the boat then passes ahead), then the
  alterations to starboard only (rule 17 c: never to port for a boat on the own port side),
  back parallel to the mission course (not to port of it) once every boat is past on the
  course held and the parallel course clears them; for a boat overtaking, the alterations to
  either side.
- **a manoeuvre that ends**: of those that clear, the first whose boats are past on the way
  back within ``ends_within_s``, else the one that ends soonest (a starboard alteration beside
  a boat from port going the vessel's way at its speed never ended); one that would last
  longer is looked at again every :data:`REVIEW_S` and changed for one that ends in time, no
  further to port (:func:`_review`).

The alteration search is the finite set of course offsets of scenario-based MPC (Johansen,
Perez and Cristofaro, IEEE T-ITS 2016), taken in the order of the rules' preference rather
than by a cost. Angles are radians, counter-clockwise from east (a starboard alteration is a
negative change of course).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from seahelm.colreg.encounter import EncounterType, Role, classify, role_of
from seahelm.colreg.thresholds import ColregThresholds
from seahelm.geometry import wrap_angle
from seahelm.messages import Obstacle
from seahelm.planning.local_goal import Leg
from seahelm.planning.relative_motion import (
    boat_radius,
    course_of,
    cpa,
    passed,
    passed_turning,
    range_to,
    time_to_pass,
    velocity_of,
)

__all__ = [
    "ColregPlanning",
    "ColregState",
    "Engagement",
    "Manoeuvre",
    "manoeuvre_leg",
    "update",
]

FloatArray = NDArray[np.float64]

#: a boat engaged is let go beyond this many entry ranges (hysteresis: it was engaged inside)
LOST_FACTOR = 1.2
#: a manoeuvre that would last longer than ``ends_within_s`` is looked at again this often [s]
REVIEW_S = 10.0
#: the encounters whose rules name a side (14: port to port; 15: astern), kept for a boat at
#: risk too late for a manoeuvre, outside stage 4 (inside, the zone grown left no path)
SIDED = (EncounterType.HEAD_ON, EncounterType.CROSSING_GIVE_WAY)


@dataclass(frozen=True, slots=True)
class ColregPlanning:
    """The parameters (module docstring); ``thresholds``: the evaluator's (the ``colreg``
    section), ``own_radius_m`` and each boat's half-diagonal turn centre distances into the
    distances between hulls."""

    thresholds: ColregThresholds
    give_way_range_m: float
    alterations_rad: tuple[float, ...]
    stand_on_speed_fractions: tuple[float, ...]
    bow_block_s: float
    engage_tcpa_s: float
    own_radius_m: float
    overtaking_speed_factor: float
    top_speed_mps: float
    ends_within_s: float


@dataclass(frozen=True, slots=True)
class Engagement:
    """One boat's encounter as the planner keeps it: its type, the own vessel's role, when it
    was classified, and whether that was too late for a manoeuvre (:func:`_in_time`)."""

    kind: EncounterType
    role: Role
    since_s: float
    late: bool = False


@dataclass(frozen=True, slots=True)
class Manoeuvre:
    """The course held [rad] (ccw from east) at ``speed_mps``, from ``since_s``; ``from_rad``:
    the mission course it altered (the own vessel comes back parallel to it); ``reviewed_s``:
    when it was last looked at again (:func:`_review`)."""

    course_rad: float
    speed_mps: float
    since_s: float
    from_rad: float
    reviewed_s: float = field(compare=False)  # bookkeeping: the same manoeuvre, no new plan


@dataclass(frozen=True, slots=True)
class ColregState:
    engaged: Mapping[int, Engagement] = field(default_factory=dict)
    manoeuvre: Manoeuvre | None = None


def _hull_cpa(x: FloatArray, v: FloatArray, o: Obstacle, p: ColregPlanning) -> tuple[float, float]:
    """``(tcpa, dcpa)`` with dcpa between the hulls (circles about them)."""
    tcpa, dcpa = cpa(x, v, o)
    return tcpa, dcpa - boat_radius(o) - p.own_radius_m


def _at_risk(x: FloatArray, v: FloatArray, o: Obstacle, p: ColregPlanning) -> bool:
    tcpa, dcpa = _hull_cpa(x, v, o, p)
    th = p.thresholds
    return 0.0 < tcpa <= th.horizon_s and dcpa < th.preferred_passing_m


def _in_time(x: FloatArray, v: FloatArray, o: Obstacle, p: ColregPlanning) -> bool:
    """Seen early enough to act by the rules: beyond stage 3, or its closest approach at least
    ``engage_tcpa_s`` away."""
    return range_to(x, o) >= p.thresholds.stage3_range_m or cpa(x, v, o)[0] >= p.engage_tcpa_s


def _moving(o: Obstacle, p: ColregPlanning) -> bool:
    return math.hypot(o.vx_world_mps, o.vy_world_mps) >= p.thresholds.target_min_speed_mps


def _acting(e: Engagement, x: FloatArray, o: Obstacle, p: ColregPlanning) -> bool:
    """Whether the role calls for action now: give-way and head-on within
    ``give_way_range_m``, stand-on inside stage 3."""
    limit = p.thresholds.stage3_range_m if e.role is Role.STAND_ON else p.give_way_range_m
    return range_to(x, o) <= limit


def update(
    state: ColregState,
    t_s: float,
    x_world_m: FloatArray,
    mission_velocity_world_mps: FloatArray,
    obstacles: Sequence[Obstacle],
    p: ColregPlanning,
) -> ColregState:
    """The roles and the manoeuvre after a look at ``obstacles`` from ``x_world_m``, the own
    vessel on its way at ``mission_velocity_world_mps`` (the mission course and speed)."""
    x, v = x_world_m, mission_velocity_world_mps
    course = course_of(v)
    engaged: dict[int, Engagement] = {}
    manoeuvre = state.manoeuvre
    held = None if manoeuvre is None else velocity_of(manoeuvre.course_rad, manoeuvre.speed_mps)
    for o in obstacles:
        kept = state.engaged.get(o.id)
        if kept is not None:
            apart = range_to(x, o) - boat_radius(o) - p.own_radius_m  # between the hulls, now
            if held is None or kept.kind is EncounterType.OVERTAKING_GIVE_WAY:
                gone = passed(x, v, o)
            else:  # past it on the way back to the mission course too
                gone = passed_turning(x, held, v, o)
            done = gone and apart >= p.thresholds.preferred_passing_m
            if not done and range_to(x, o) <= LOST_FACTOR * p.thresholds.entry_range_m:
                engaged[o.id] = kept
        elif _moving(o, p) and _at_risk(x, v, o, p):
            own, boat = (float(x[0]), float(x[1])), (o.x_world_m, o.y_world_m)
            boat_course = math.atan2(o.vy_world_mps, o.vx_world_mps)
            kind = classify(own, course, boat, boat_course, p.thresholds.criteria)
            late = not _in_time(x, v, o, p)
            near = range_to(x, o) < p.thresholds.stage4_range_m  # close quarters: planner only
            if kind is not EncounterType.NO_RISK and (not late or (kind in SIDED and not near)):
                engaged[o.id] = Engagement(kind, role_of(kind), t_s, late)
    by_id = {o.id: o for o in obstacles}
    acting = [by_id[i] for i, e in engaged.items() if not e.late and _acting(e, x, by_id[i], p)]
    if manoeuvre is not None:
        manoeuvre = _review(manoeuvre, x, v, acting, engaged, p, t_s)
    elif any(_at_risk(x, v, o, p) for o in acting):
        manoeuvre = _choose(x, v, acting, engaged, p, t_s)[0]
    return ColregState(engaged, manoeuvre)


def _review(
    m: Manoeuvre,
    x: FloatArray,
    v: FloatArray,
    acting: Sequence[Obstacle],
    engaged: Mapping[int, Engagement],
    p: ColregPlanning,
    t_s: float,
) -> Manoeuvre | None:
    """The manoeuvre ``m`` after a look at the acting boats, mission velocity ``v``: ended
    (None) when they are past; parallel to the mission course when they are past on the course
    held and that course clears them; chosen again when a boat changed (the gap held fell below
    ``min_passing_m``); and, every :data:`REVIEW_S` while it would last longer than
    ``ends_within_s``, changed for one no further to port that ends within it (a boat it
    altered for has passed, and slowing lets another draw ahead)."""
    held = velocity_of(m.course_rad, m.speed_mps)
    parallel = velocity_of(m.from_rad, m.speed_mps)
    if all(_resolved(engaged[o.id], x, held, v, o, p) for o in acting):
        return None  # resume the mission
    if (
        m.course_rad != m.from_rad
        and all(_parallel_ok(engaged[o.id], x, held, o) for o in acting)
        and all(_gap(x, parallel, o, p) >= p.thresholds.preferred_passing_m for o in acting)
    ):  # far enough to the side: go on parallel to the mission course
        return replace(m, course_rad=m.from_rad)
    # a manoeuvre to starboard goes no further to port while it lasts (rule 17 c)
    limit = m.course_rad if wrap_angle(m.course_rad - m.from_rad) <= 1e-9 else None
    if any(_gap(x, held, o, p) < p.thresholds.min_passing_m for o in acting):
        again, _, clears = _choose(x, v, acting, engaged, p, t_s, limit)  # a boat changed
        if not clears:  # to port after all, if only that clears (rule 17 b: best aid)
            again = _choose(x, v, acting, engaged, p, t_s)[0]
        if again is None or (again.course_rad, again.speed_mps) == (m.course_rad, m.speed_mps):
            return m
        return again
    if t_s - m.reviewed_s >= REVIEW_S:
        if max(_ends_in(engaged[o.id], x, held, v, o) for o in acting) > p.ends_within_s:
            again, ends, _ = _choose(x, v, acting, engaged, p, t_s, limit, slower=True)
            if again is not None and ends <= p.ends_within_s:
                return again
        return replace(m, reviewed_s=t_s)
    return m


def _choose(
    x: FloatArray,
    mission: FloatArray,
    acting: Sequence[Obstacle],
    engaged: Mapping[int, Engagement],
    p: ColregPlanning,
    t_s: float,
    starboard_of: float | None = None,
    slower: bool = False,
) -> tuple[Manoeuvre | None, float, bool]:
    """The first manoeuvre of :func:`_tries` that clears every acting boat by
    ``preferred_passing_m`` and ends within ``ends_within_s``; else, of those that clear, the
    one that ends soonest; else the one nearest to clearing; with how long it lasts (``inf``:
    never, or it does not clear) and whether it clears. With ``starboard_of``, only the courses
    not to port of it, and (``slower``) that course first at the stand-on fractions."""
    course_rad, kinds = course_of(mission), {engaged[o.id].kind for o in acting}
    tries = _tries(mission, kinds, p, slower)
    if starboard_of is not None:
        tries = [t for t in tries if wrap_angle(t[0] - starboard_of) <= 1e-9]
        if slower and EncounterType.CROSSING_STAND_ON in kinds:
            speed_mps = float(np.hypot(*mission))
            tries = [(starboard_of, f * speed_mps) for f in p.stand_on_speed_fractions] + tries
        if not tries:
            return None, math.inf, False
    best, best_gap = tries[0], -math.inf
    clear, clear_ends = None, math.inf
    for course, speed in tries:
        v = velocity_of(course, speed)
        gap = min(_gap(x, v, o, p) for o in acting)
        if gap >= p.thresholds.preferred_passing_m:
            ends = max(_ends_in(engaged[o.id], x, v, mission, o) for o in acting)
            if ends <= p.ends_within_s:
                return Manoeuvre(course, speed, t_s, course_rad, t_s), ends, True
            if clear is None or ends < clear_ends:
                clear, clear_ends = (course, speed), ends
        if gap > best_gap:
            best, best_gap = (course, speed), gap
    return Manoeuvre(*(clear or best), t_s, course_rad, t_s), clear_ends, clear is not None


def _tries(
    mission: FloatArray, kinds: set[EncounterType], p: ColregPlanning, slower: bool
) -> list[tuple[float, float]]:
    """The manoeuvres (course, speed) in the rules' order of preference: standing on for a boat
    crossing from port, the mission course at each of ``stand_on_speed_fractions`` (it passes
    ahead); then the course alterations to starboard; then, when every acting boat is one
    overtaking or overtaken, to port; last, ``slower`` and standing on for a boat from port,
    the alterations to starboard at each of the fractions (a boat going the vessel's way draws
    ahead: at its speed the vessel ran beside it for minutes; only on review, since slowing
    while it turns away from a near boat let one come within 6 m). Overtaking only, the
    alterations are at ``overtaking_speed_factor`` times the mission speed, up to
    ``top_speed_mps``."""
    course_rad, speed_mps = course_of(mission), float(np.hypot(*mission))
    tries: list[tuple[float, float]] = []
    stand_on = EncounterType.CROSSING_STAND_ON in kinds
    if stand_on:
        tries += [(course_rad, f * speed_mps) for f in p.stand_on_speed_fractions]
    alter_speed = speed_mps
    if kinds == {EncounterType.OVERTAKING_GIVE_WAY}:  # overtaking: pass at a higher speed
        alter_speed = min(p.overtaking_speed_factor * speed_mps, max(p.top_speed_mps, speed_mps))
    tries += [(course_rad - a, alter_speed) for a in p.alterations_rad]
    overtaking = {EncounterType.OVERTAKING_GIVE_WAY, EncounterType.OVERTAKING_STAND_ON}
    if kinds <= overtaking:
        tries += [(course_rad + a, alter_speed) for a in p.alterations_rad]
    if stand_on and slower:
        tries += [
            (course_rad - a, f * speed_mps)
            for f in p.stand_on_speed_fractions
            for a in p.alterations_rad
        ]
    return tries


def _ends_in(e: Engagement, x: FloatArray, held: FloatArray, v: FloatArray, o: Obstacle) -> float:
    """How long the manoeuvre ``held`` lasts for this boat (:func:`_resolved`, both on straight
    lines): until the boat is past on the way back to the mission velocity ``v``; 0 for a boat
    the own vessel overtakes (it comes back parallel, :func:`_parallel_ok`)."""
    if e.kind is EncounterType.OVERTAKING_GIVE_WAY:
        return 0.0
    return time_to_pass(x, held, v, o)


def _resolved(
    e: Engagement, x: FloatArray, held: FloatArray, v: FloatArray, o: Obstacle, p: ColregPlanning
) -> bool:
    """Whether the manoeuvre for this boat may end (own vessel at ``held``, mission velocity
    ``v``): the boat past its closest approach on both courses, or, overtaking it, the mission
    course clear of it and its closest approach on that course not ahead of the boat's bow
    (the zone ahead of its bow keeps the own vessel from cutting in close; turning back too
    early brings the closest approach ahead of its bow, which rule 13 forbids)."""
    if e.kind is EncounterType.OVERTAKING_GIVE_WAY:
        return not _at_risk(x, v, o, p) and not _ahead_at_cpa(x, v, o, p)
    return passed_turning(x, held, v, o)


def _parallel_ok(e: Engagement, x: FloatArray, held: FloatArray, o: Obstacle) -> bool:
    """Whether the own vessel may come back parallel to its mission course for this boat (when
    that course clears it): a slow boat it overtakes, or a boat it stood on for that is past
    its closest approach on the course held. Back on its course before the boat's closest
    approach, not across it: no alteration to port of the course it had when the boat came
    (rule 17 c); held to starboard instead until the boat passed on the mission course too,
    a stand-on vessel ran for minutes beside a faster boat going its way (docs/colreg.md)."""
    if e.kind is EncounterType.OVERTAKING_GIVE_WAY:
        return True
    return e.kind is EncounterType.CROSSING_STAND_ON and passed(x, held, o)


def _ahead_at_cpa(x: FloatArray, v: FloatArray, o: Obstacle, p: ColregPlanning) -> bool:
    """At the closest approach still ahead, the own vessel at ``v`` is within the evaluator's
    ``ahead_rad`` of the boat's bow."""
    tcpa, _ = cpa(x, v, o)
    if tcpa <= 0.0:
        return False
    dx = float(x[0]) + float(v[0]) * tcpa - (o.x_world_m + o.vx_world_mps * tcpa)
    dy = float(x[1]) + float(v[1]) * tcpa - (o.y_world_m + o.vy_world_mps * tcpa)
    off_bow = abs(wrap_angle(math.atan2(dy, dx) - math.atan2(o.vy_world_mps, o.vx_world_mps)))
    return off_bow < p.thresholds.ahead_rad


def _gap(x: FloatArray, v: FloatArray, o: Obstacle, p: ColregPlanning) -> float:
    """The closest approach between the hulls ahead (the range now when it opens)."""
    tcpa, dcpa = _hull_cpa(x, v, o, p)
    return dcpa if tcpa > 0.0 else range_to(x, o) - boat_radius(o) - p.own_radius_m


def manoeuvre_leg(
    state: ColregState, x_world_m: FloatArray, horizon_m: float, mission_speed_mps: float
) -> Leg | None:
    """The horizon goal on the manoeuvre's course, passed at its speed, as far ahead as the
    mission's horizon takes at that speed (a slower manoeuvre, a nearer goal: the vessel slows
    now, not at the end of the horizon). None: no manoeuvre."""
    m = state.manoeuvre
    if m is None:
        return None
    direction = np.array([math.cos(m.course_rad), math.sin(m.course_rad)])
    reach = horizon_m * min(1.0, m.speed_mps / max(mission_speed_mps, 1e-9))
    return Leg(x_world_m + reach * direction, direction * m.speed_mps, False, m.speed_mps)
