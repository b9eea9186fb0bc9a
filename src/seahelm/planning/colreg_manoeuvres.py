"""Planning by the rules of the road: each boat's COLREG role, kept, and what the planner makes
of it (COLREG rules 8 and 13-17; docs/colreg.md, "Planning by the rules").

Every planning step, :func:`update` looks at each boat on the map with a risk of collision: its
straight-line closest approach, own vessel on its mission course, less than
``preferred_passing_m`` between the hulls within ``horizon_s``. The first time it has one, seen
early enough to act by the rules (at least ``stage3_range_m`` off, or its closest approach at
least ``engage_tcpa_s`` away; a boat first seen closer, as the cameras see them, with a
velocity estimated from a few frames, is left to the planner's ordinary avoidance), the boat's
encounter is classified (seahelm.colreg.encounter, the evaluator's own criteria) and the role
is kept until the boat has passed (closest approach behind, the hulls at least
``preferred_passing_m`` apart), is lost from the map or is farther than :data:`LOST_FACTOR`
entry ranges: the rules fix a role once the situation exists (rule 13 d), so it does not
flicker as bearings change during the manoeuvre.

What the roles do to the planner (:func:`planner_view`, :func:`manoeuvre_leg`):

- **give-way** (crossing from starboard, overtaking) and **head-on**: once the boat is within
  ``give_way_range_m``, a manoeuvre: the own vessel takes the first course alteration of
  ``alterations_rad`` to starboard (for overtaking, to port if no starboard one clears) whose
  straight-line closest approach to every engaged boat is at least ``preferred_passing_m``,
  or the one that comes closest to it, and holds it (the planner's horizon goal lies on that
  course) until every engaged boat is past its closest approach on that course, on the
  mission course and on every course between (turning back earlier would be a turn to port,
  or towards a boat it has not passed), or, for a boat it overtakes,
  until the mission course clears it, on a course parallel to the mission's from when the
  offset clears the boat (a slow boat takes long to pass; holding the alteration ran the vessel
  hundreds of metres off its track), and at ``overtaking_speed_factor`` times the mission
  speed (up to ``top_speed_mps``: at the mission speed a boat at 0.75 of it took longer to
  pass than the run lasted); a course
  alteration of 30 deg or more is what rule 8 calls readily apparent. The boat's keep-out zone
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
    velocity_of,
)
from seahelm.planning.verification import MovingPolygon

__all__ = [
    "ColregPlanning",
    "ColregState",
    "Engagement",
    "Manoeuvre",
    "give_way_region",
    "grown",
    "manoeuvre_leg",
    "planner_view",
    "update",
]

FloatArray = NDArray[np.float64]

#: a boat engaged is let go beyond this many entry ranges (hysteresis: it was engaged inside)
LOST_FACTOR = 1.2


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


@dataclass(frozen=True, slots=True)
class Engagement:
    """One boat's encounter as the planner keeps it: its type, the own vessel's role, when it
    was classified."""

    kind: EncounterType
    role: Role
    since_s: float


@dataclass(frozen=True, slots=True)
class Manoeuvre:
    """The course held [rad] (ccw from east) at ``speed_mps``, from ``since_s``; ``from_rad``:
    the mission course it altered (overtaking, the own vessel comes back parallel to it)."""

    course_rad: float
    speed_mps: float
    since_s: float
    from_rad: float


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
    manoeuvre, speed = state.manoeuvre, float(np.hypot(*v))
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
        elif _moving(o, p) and _at_risk(x, v, o, p) and _in_time(x, v, o, p):
            target_course = math.atan2(o.vy_world_mps, o.vx_world_mps)
            kind = classify(
                (float(x[0]), float(x[1])),
                course,
                (o.x_world_m, o.y_world_m),
                target_course,
                p.thresholds.criteria,
            )
            if kind is not EncounterType.NO_RISK:
                engaged[o.id] = Engagement(kind, role_of(kind), t_s)
    by_id = {o.id: o for o in obstacles}
    acting = [by_id[i] for i, e in engaged.items() if _acting(e, x, by_id[i], p)]
    if manoeuvre is not None and held is not None:
        parallel = velocity_of(manoeuvre.from_rad, manoeuvre.speed_mps)
        if all(_resolved(engaged[o.id], x, held, v, o, p) for o in acting):
            manoeuvre = None  # resume the mission
        elif (
            manoeuvre.course_rad != manoeuvre.from_rad
            and all(_parallel_ok(engaged[o.id], x, held, o) for o in acting)
            and all(_gap(x, parallel, o, p) >= p.thresholds.preferred_passing_m for o in acting)
        ):  # far enough to the side: go on parallel to the mission course
            manoeuvre = replace(manoeuvre, course_rad=manoeuvre.from_rad)
        elif any(_gap(x, held, o, p) < p.thresholds.min_passing_m for o in acting):
            again = _choose(x, course, speed, acting, engaged, p, t_s)  # a boat changed
            if (again.course_rad, again.speed_mps) != (manoeuvre.course_rad, manoeuvre.speed_mps):
                manoeuvre = again
    elif any(_at_risk(x, v, o, p) for o in acting):
        manoeuvre = _choose(x, course, speed, acting, engaged, p, t_s)
    return ColregState(engaged, manoeuvre)


def _choose(
    x: FloatArray,
    course_rad: float,
    speed_mps: float,
    acting: Sequence[Obstacle],
    engaged: Mapping[int, Engagement],
    p: ColregPlanning,
    t_s: float,
) -> Manoeuvre:
    """The first manoeuvre that clears every acting boat by ``preferred_passing_m``, else the
    one that comes nearest to it. Tried in this order: standing on for a boat crossing from
    port, the mission course at each of ``stand_on_speed_fractions`` (it passes ahead); then
    the course alterations to starboard; then, when every acting boat is one overtaking or
    overtaken, to port. Overtaking only, the alterations are at ``overtaking_speed_factor``
    times the mission speed, up to ``top_speed_mps``."""
    kinds = {engaged[o.id].kind for o in acting}
    tries: list[tuple[float, float]] = []
    if EncounterType.CROSSING_STAND_ON in kinds:
        tries += [(course_rad, f * speed_mps) for f in p.stand_on_speed_fractions]
    if kinds == {EncounterType.OVERTAKING_GIVE_WAY}:  # overtaking: pass at a higher speed
        speed_mps = min(p.overtaking_speed_factor * speed_mps, max(p.top_speed_mps, speed_mps))
    tries += [(course_rad - a, speed_mps) for a in p.alterations_rad]
    overtaking = {EncounterType.OVERTAKING_GIVE_WAY, EncounterType.OVERTAKING_STAND_ON}
    if kinds <= overtaking:
        tries += [(course_rad + a, speed_mps) for a in p.alterations_rad]
    best, best_gap = tries[0], -math.inf
    for course, speed in tries:
        v = velocity_of(course, speed)
        gap = min(_gap(x, v, o, p) for o in acting)
        if gap >= p.thresholds.preferred_passing_m:
            return Manoeuvre(course, speed, t_s, course_rad)
        if gap > best_gap:
            best, best_gap = (course, speed), gap
    return Manoeuvre(*best, t_s, course_rad)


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


def give_way_region(
    polygon: MovingPolygon, course_rad: float, ahead_m: float, starboard_m: float
) -> MovingPolygon:
    """``polygon`` (convex, counter-clockwise) grown ``ahead_m`` along ``course_rad`` and
    ``starboard_m`` to the right of it: the polygon with the same edge directions that holds it
    and its translates, so with as many vertices (the NLP is built per vertex count), moving
    with it."""
    v = polygon.vertices_world_m
    ahead = ahead_m * np.array([math.cos(course_rad), math.sin(course_rad)])
    right = starboard_m * np.array([math.sin(course_rad), -math.cos(course_rad)])
    points = np.vstack([v, v + ahead, v + right, v + ahead + right])
    edges = np.roll(v, -1, axis=0) - v
    normals = np.column_stack([edges[:, 1], -edges[:, 0]])  # outward, counter-clockwise
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    support = (points @ normals.T).max(axis=0)  # each edge's line moved out to the points
    vertices = np.empty_like(v)
    for i in range(len(v)):  # vertex i: where the lines of edges i - 1 and i meet
        m = np.array([normals[i - 1], normals[i]])
        vertices[i] = np.linalg.solve(m, np.array([support[i - 1], support[i]]))
    return MovingPolygon(vertices, polygon.velocity_world_mps)


def planner_view(
    state: ColregState,
    x_world_m: FloatArray,
    obstacles: Sequence[Obstacle],
    p: ColregPlanning,
) -> tuple[Obstacle, ...]:
    """The obstacles the planner considers: all but a stand-on boat beyond stage 3."""

    def left_out(o: Obstacle) -> bool:
        e = state.engaged.get(o.id)
        return (
            e is not None
            and e.role is Role.STAND_ON
            and range_to(x_world_m, o) > p.thresholds.stage3_range_m
        )

    return tuple(o for o in obstacles if not left_out(o))


def grown(
    state: ColregState,
    x_world_m: FloatArray,
    near: Sequence[Obstacle],
    zones: Sequence[MovingPolygon],
    p: ColregPlanning,
) -> tuple[MovingPolygon, ...]:
    """Each obstacle's keep-out zone (``zones``, in the order of ``near``), grown for a boat
    the own vessel gives way to (module docstring): ahead of its bow while the own vessel is
    ahead of its beam (or overtaking it), head-on also to its starboard side."""
    out = []
    for o, zone in zip(near, zones, strict=True):
        e = state.engaged.get(o.id)
        overtaking = e is not None and e.kind is EncounterType.OVERTAKING_GIVE_WAY
        if (
            e is not None
            and e.role is not Role.STAND_ON
            and (overtaking or _ahead_of(x_world_m, o))
        ):
            course = math.atan2(o.vy_world_mps, o.vx_world_mps)
            ahead = math.hypot(o.vx_world_mps, o.vy_world_mps) * p.bow_block_s
            side = ahead if e.kind is EncounterType.HEAD_ON else 0.0
            zone = give_way_region(zone, course, ahead, side)
        out.append(zone)
    return tuple(out)


def _ahead_of(x: FloatArray, o: Obstacle) -> bool:
    """The own vessel lies ahead of the boat's beam."""
    along = (float(x[0]) - o.x_world_m) * o.vx_world_mps
    return along + (float(x[1]) - o.y_world_m) * o.vy_world_mps > 0.0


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
