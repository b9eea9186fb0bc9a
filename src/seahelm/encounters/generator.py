"""One encounter drawn: the own vessel's course and goal, and one to a few targets, each placed
so that with nobody manoeuvring it comes closest at its drawn time and distance and classifies
as its type at the start (seahelm.colreg.encounter.classify on the courses and start
positions). Every draw comes from the generator the caller passes; the definitions and ranges
are :mod:`seahelm.encounters.settings`'. Angles are radians, yaw counter-clockwise from east;
bearings clockwise from the own bow, as trafficgen's beta.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from itertools import pairwise

import numpy as np

from seahelm.colreg.encounter import EncounterType, classify
from seahelm.encounters.closest_approach import closest_approach, place_target
from seahelm.encounters.settings import EncounterSettings, bearing_sector
from seahelm.errors import SeahelmError
from seahelm.geometry import wrap_angle, yaw_from_heading_deg

__all__ = [
    "Encounter",
    "EncounterTarget",
    "GenerationError",
    "Turn",
    "draw_encounter",
    "draw_target",
    "due_s",
    "encounter_of",
    "target_at",
    "turned_target",
]


#: how many times a set of targets is drawn again when a later one finds no room
RESTARTS = 20


class GenerationError(SeahelmError):
    """No encounter of the asked type within the settings' draws."""


@dataclass(frozen=True, slots=True)
class EncounterTarget:
    """A target as drawn: its type and the drawn parameters (bearing ``beta`` from the own bow
    [rad, in [0, 2 pi)], speed ratio, tcpa [s], dcpa [m]), and its track (world frame: where it
    is at t = 0 and its course = yaw, its rectangle along it); ``turn``: it sails another
    course until it turns onto that track (:meth:`legs`), None: the track from the start."""

    kind: EncounterType
    bearing_rad: float
    speed_ratio: float
    tcpa_s: float
    dcpa_m: float
    x_world_m: float
    y_world_m: float
    course_rad: float
    speed_mps: float
    length_m: float
    width_m: float
    turn: Turn | None = None

    @property
    def velocity_mps(self) -> tuple[float, float]:
        """World frame, along the course (after the turn, for a target that turns)."""
        return _velocity(self.course_rad, self.speed_mps)

    def legs(self) -> tuple[tuple[float, tuple[float, float], tuple[float, float]], ...]:
        """``(from_s, position there, velocity)`` of each straight leg, in time order: one for
        a target on a straight course; for one that turns, its first leg from the start, then
        the drawn track from the turn on. ``x_world_m``, ``y_world_m`` are where the drawn track
        is at t = 0, so a target that turns starts elsewhere."""
        track = (0.0, (self.x_world_m, self.y_world_m), self.velocity_mps)
        if self.turn is None:
            return (track,)
        at = self.turn.at_s
        vx, vy = self.velocity_mps
        here = (self.x_world_m + vx * at, self.y_world_m + vy * at)
        fx, fy = _velocity(self.turn.first_course_rad, self.speed_mps)
        return (0.0, (here[0] - fx * at, here[1] - fy * at), (fx, fy)), (at, here, (vx, vy))

    @property
    def start_m(self) -> tuple[float, float]:
        """Where it is at t = 0."""
        return self.legs()[0][1]


@dataclass(frozen=True, slots=True)
class Turn:
    """A target's turn onto its collision course at ``at_s``, at the same speed, from
    ``first_course_rad``, the course it sailed before (no risk to the own vessel there)."""

    at_s: float
    first_course_rad: float


def _velocity(course_rad: float, speed_mps: float) -> tuple[float, float]:
    return speed_mps * math.cos(course_rad), speed_mps * math.sin(course_rad)


@dataclass(frozen=True, slots=True)
class Encounter:
    """The own vessel from the origin on course ``own_course_rad`` at ``own_speed_mps``
    towards ``goal_m``, with ``targets``; ``duration_s`` is long enough to reach the goal."""

    own_course_rad: float
    own_speed_mps: float
    goal_m: tuple[float, float]
    duration_s: float
    targets: tuple[EncounterTarget, ...]


def _uniform(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    lo, hi = bounds
    return lo if lo == hi else float(rng.uniform(lo, hi))


def _separated(a: EncounterTarget, b: EncounterTarget, horizon_s: float, min_m: float) -> bool:
    """Whether targets ``a`` and ``b`` keep ``min_m`` apart over ``[0, horizon_s]``, each on its
    legs (the closest approach of each stretch on which both hold their course)."""
    times = sorted({0.0, horizon_s, *(t for t, _, _ in a.legs() + b.legs() if t < horizon_s)})
    for start, end in pairwise(times):
        (pa, va), (pb, vb) = _state(a, start), _state(b, start)
        p = (pb[0] - pa[0], pb[1] - pa[1])
        w = (vb[0] - va[0], vb[1] - va[1])
        t, _ = closest_approach(p, w)
        t = min(max(t, 0.0), end - start)
        if math.hypot(p[0] + w[0] * t, p[1] + w[1] * t) < min_m:
            return False
    return True


def _state(target: EncounterTarget, t_s: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """Position and velocity at ``t_s``, on the leg sailed then."""
    since, (x, y), (vx, vy) = [leg for leg in target.legs() if leg[0] <= t_s][-1]
    return (x + vx * (t_s - since), y + vy * (t_s - since)), (vx, vy)


def _turned(
    target: EncounterTarget,
    own_velocity_mps: tuple[float, float],
    rng: np.random.Generator,
    settings: EncounterSettings,
) -> EncounterTarget | None:
    """``target`` made to turn onto its track, its turn drawn from ``rng``
    (:func:`turned_target`)."""
    at = _uniform(rng, settings.turn_fraction)
    side = 1.0 if rng.random() < 0.5 else -1.0
    offset = side * _uniform(rng, settings.turn_offset_rad)
    return turned_target(target, own_velocity_mps, at, offset, settings)


def turned_target(
    target: EncounterTarget,
    own_velocity_mps: tuple[float, float],
    at_fraction: float,
    offset_rad: float,
    settings: EncounterSettings,
) -> EncounterTarget | None:
    """``target`` made to turn onto its track at ``at_fraction`` of its tcpa, from a first
    course ``offset_rad`` off it (positive: counter-clockwise); None when that first leg would
    be a risk of collision already (straight-line closest approach within ``risk_horizon_s``
    and nearer than ``first_leg_clear_m``)."""
    first = wrap_angle(target.course_rad + offset_rad)
    turning = replace(target, turn=Turn(at_fraction * target.tcpa_s, first))
    (x, y), (vx, vy) = _state(turning, 0.0)
    w = (vx - own_velocity_mps[0], vy - own_velocity_mps[1])
    t, d = closest_approach((x, y), w)
    if 0.0 <= t <= settings.risk_horizon_s and d < settings.first_leg_clear_m:
        return None
    return turning


def _own_velocity(own_course_rad: float, settings: EncounterSettings) -> tuple[float, float]:
    u = settings.own_speed_mps
    return u * math.cos(own_course_rad), u * math.sin(own_course_rad)


def _placed(
    kind: EncounterType,
    own_course_rad: float,
    drawn: tuple[float, float, float, float],
    settings: EncounterSettings,
) -> list[EncounterTarget]:
    """The targets of type ``kind`` on the tracks that meet the drawn bearing, speed ratio,
    tcpa and dcpa (none, one or two), not yet checked against their type or the others."""
    beta, ratio, tcpa, dcpa = drawn
    u = settings.own_speed_mps
    line = own_course_rad - beta  # world direction own -> target
    out = []
    for p in place_target(_own_velocity(own_course_rad, settings), line, ratio * u, tcpa, dcpa):
        course = math.atan2(p.vy_mps, p.vx_mps)
        out.append(EncounterTarget(
            kind, beta, ratio, tcpa, dcpa, p.x_m, p.y_m, course, ratio * u,
            settings.target_length_m, settings.target_width_m,
        ))  # fmt: skip
    return out


def _fits(
    target: EncounterTarget,
    own_course_rad: float,
    settings: EncounterSettings,
    others: Sequence[EncounterTarget],
    horizon_s: float,
) -> bool:
    """Whether ``target`` classifies as its type where it is on its track (at the start, or at
    the turn onto it) and keeps clear of the own vessel's start and of ``others``."""
    v_own = _own_velocity(own_course_rad, settings)
    at_s = target.turn.at_s if target.turn is not None else 0.0
    own = (v_own[0] * at_s, v_own[1] * at_s)
    here = _state(target, at_s)[0]
    typed = classify(own, own_course_rad, here, target.course_rad, settings.criteria)
    clear = math.hypot(*target.start_m) >= settings.min_separation_m and all(
        _separated(target, o, horizon_s, settings.min_separation_m) for o in others
    )
    return typed == target.kind and clear


def target_at(
    kind: EncounterType,
    own_course_rad: float,
    drawn: tuple[float, float, float, float],
    settings: EncounterSettings,
    others: Sequence[EncounterTarget] = (),
    horizon_s: float = math.inf,
    turn: tuple[float, float] | None = None,
) -> EncounterTarget | None:
    """The target of type ``kind`` with the given bearing [rad, clockwise from the own bow],
    speed ratio, tcpa [s] and dcpa [m] (``drawn``), turning onto its track as
    ``turn = (at_fraction, offset_rad)`` (:func:`turned_target`) or not at all: the first of
    its tracks that fits (:func:`draw_target`'s conditions), or None when none does. What a
    search proposes rather than draws."""
    for target in _placed(kind, own_course_rad, drawn, settings):
        if turn is not None:
            turned = turned_target(target, _own_velocity(own_course_rad, settings), *turn, settings)
            if turned is None:
                continue
            target = turned
        if _fits(target, own_course_rad, settings, others, horizon_s):
            return target
    return None


def draw_target(
    kind: EncounterType,
    own_course_rad: float,
    rng: np.random.Generator,
    settings: EncounterSettings,
    others: Sequence[EncounterTarget] = (),
    horizon_s: float = math.inf,
    turning: np.random.Generator | None = None,
) -> EncounterTarget:
    """A target of type ``kind`` for an own vessel leaving the origin on ``own_course_rad``,
    kept ``settings.min_separation_m`` from ``others`` until ``horizon_s``; drawn again until
    one fits, at most ``settings.max_draws`` times (else :class:`GenerationError`).
    ``turning``: the target turns onto its track, its turn drawn from this generator (and
    its type is that where it turns); None: it sails its track from the start."""
    v_own = _own_velocity(own_course_rad, settings)
    sector = bearing_sector(kind, settings.criteria)
    for _ in range(settings.max_draws):
        beta = _uniform(rng, sector) % (2.0 * math.pi)
        ratio = _uniform(rng, settings.speed_ratio[kind])
        tcpa, dcpa = _uniform(rng, settings.tcpa_s), _uniform(rng, settings.dcpa_m)
        fits = []
        for target in _placed(kind, own_course_rad, (beta, ratio, tcpa, dcpa), settings):
            if turning is not None:
                turned = _turned(target, v_own, turning, settings)
                if turned is None:
                    continue
                target = turned
            if _fits(target, own_course_rad, settings, others, horizon_s):
                fits.append(target)
        if fits:
            return fits[int(rng.integers(len(fits)))]
    raise GenerationError(
        f"no {kind} target found in {settings.max_draws} draws: widen the speed ratio, tcpa or "
        f"dcpa ranges, or lower min_separation_m"
    )


def _draw_targets(
    kinds: Sequence[EncounterType],
    own_course_rad: float,
    rng: np.random.Generator,
    settings: EncounterSettings,
    horizon_s: float,
    turning: Sequence[np.random.Generator | None],
) -> list[EncounterTarget]:
    """One target per kind, each clear of those before it; the whole set drawn again (at most
    ``RESTARTS`` times) when a later target finds no room beside the earlier ones."""
    for attempt in range(RESTARTS + 1):
        targets: list[EncounterTarget] = []
        try:
            for kind, turns in zip(kinds, turning, strict=True):
                targets.append(
                    draw_target(kind, own_course_rad, rng, settings, targets, horizon_s, turns)
                )
        except GenerationError:
            if not targets or attempt == RESTARTS:  # the first alone fails: no room to make
                raise
            continue
        return targets
    raise AssertionError("unreachable")


def draw_encounter(
    kinds: Sequence[EncounterType],
    rng: np.random.Generator,
    settings: EncounterSettings,
    turning: np.random.Generator | None = None,
) -> Encounter:
    """An encounter with one target per entry of ``kinds`` (drawn in that order, each kept
    clear of those before it until the own vessel is due at its goal). ``turning``: the
    generator of the manoeuvres, which target turns (each with ``settings.manoeuvring``'s
    chance) and how; apart from ``rng``, so that with no share the encounters of a seed are
    those drawn without manoeuvres."""
    if settings.own_heading_deg is None:
        own_course = wrap_angle(float(rng.uniform(0.0, 2.0 * math.pi)))
    else:
        own_course = yaw_from_heading_deg(settings.own_heading_deg)
    turns = [
        turning if turning is not None and turning.random() < settings.manoeuvring else None
        for _ in kinds
    ]
    targets = _draw_targets(kinds, own_course, rng, settings, due_s(settings), turns)
    return encounter_of(own_course, targets, settings)


def due_s(settings: EncounterSettings) -> float:
    """Until when targets keep clear of each other: the own vessel due at its goal after the
    latest tcpa the settings draw."""
    return settings.tcpa_s[1] + settings.goal_after_cpa_s


def encounter_of(
    own_course_rad: float, targets: Sequence[EncounterTarget], settings: EncounterSettings
) -> Encounter:
    """The encounter of ``targets`` for the own vessel leaving the origin on
    ``own_course_rad``: its goal ``goal_after_cpa_s`` past the latest closest approach, and
    its duration."""
    u = settings.own_speed_mps
    reach_m = u * (max(t.tcpa_s for t in targets) + settings.goal_after_cpa_s)
    goal = (reach_m * math.cos(own_course_rad), reach_m * math.sin(own_course_rad))
    # time to spare for going round the targets; a run ends 10 s after its goal anyway
    duration = math.ceil(1.5 * reach_m / u + 60.0)
    return Encounter(own_course_rad, u, goal, float(duration), tuple(targets))
