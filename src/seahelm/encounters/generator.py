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
from dataclasses import dataclass

import numpy as np

from seahelm.colreg.encounter import EncounterType, classify
from seahelm.encounters.closest_approach import closest_approach, place_target
from seahelm.encounters.settings import EncounterSettings, bearing_sector
from seahelm.errors import SeahelmError
from seahelm.geometry import wrap_angle, yaw_from_heading_deg

__all__ = ["Encounter", "EncounterTarget", "GenerationError", "draw_encounter", "draw_target"]


#: how many times a set of targets is drawn again when a later one finds no room
RESTARTS = 20


class GenerationError(SeahelmError):
    """No encounter of the asked type within the settings' draws."""


@dataclass(frozen=True, slots=True)
class EncounterTarget:
    """A target as drawn: its type and the drawn parameters (bearing ``beta`` from the own bow
    [rad, in [0, 2 pi)], speed ratio, tcpa [s], dcpa [m]), and where it starts and how it sails
    (world frame; course = yaw, its rectangle along it)."""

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

    @property
    def velocity_mps(self) -> tuple[float, float]:
        """World frame, along the course."""
        c, s = math.cos(self.course_rad), math.sin(self.course_rad)
        return self.speed_mps * c, self.speed_mps * s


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
    """Whether targets ``a`` and ``b`` keep ``min_m`` apart on straight tracks over
    ``[0, horizon_s]``."""
    (avx, avy), (bvx, bvy) = a.velocity_mps, b.velocity_mps
    p = (b.x_world_m - a.x_world_m, b.y_world_m - a.y_world_m)
    w = (bvx - avx, bvy - avy)
    t, _ = closest_approach(p, w)
    t = min(max(t, 0.0), horizon_s)
    return math.hypot(p[0] + w[0] * t, p[1] + w[1] * t) >= min_m


def draw_target(
    kind: EncounterType,
    own_course_rad: float,
    rng: np.random.Generator,
    settings: EncounterSettings,
    others: Sequence[EncounterTarget] = (),
    horizon_s: float = math.inf,
) -> EncounterTarget:
    """A target of type ``kind`` for an own vessel leaving the origin on ``own_course_rad``,
    kept ``settings.min_separation_m`` from ``others`` until ``horizon_s``; drawn again until
    one fits, at most ``settings.max_draws`` times (else :class:`GenerationError`)."""
    u = settings.own_speed_mps
    v_own = (u * math.cos(own_course_rad), u * math.sin(own_course_rad))
    sector = bearing_sector(kind, settings.criteria)
    for _ in range(settings.max_draws):
        beta = _uniform(rng, sector) % (2.0 * math.pi)
        ratio = _uniform(rng, settings.speed_ratio[kind])
        tcpa, dcpa = _uniform(rng, settings.tcpa_s), _uniform(rng, settings.dcpa_m)
        line = own_course_rad - beta  # world direction own -> target
        fits = []
        for p in place_target(v_own, line, ratio * u, tcpa, dcpa):
            course = math.atan2(p.vy_mps, p.vx_mps)
            target = EncounterTarget(
                kind, beta, ratio, tcpa, dcpa, p.x_m, p.y_m, course, ratio * u,
                settings.target_length_m, settings.target_width_m,
            )  # fmt: skip
            typed = classify((0.0, 0.0), own_course_rad, (p.x_m, p.y_m), course, settings.criteria)
            clear = math.hypot(p.x_m, p.y_m) >= settings.min_separation_m and all(
                _separated(target, o, horizon_s, settings.min_separation_m) for o in others
            )
            if typed == kind and clear:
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
) -> list[EncounterTarget]:
    """One target per kind, each clear of those before it; the whole set drawn again (at most
    ``RESTARTS`` times) when a later target finds no room beside the earlier ones."""
    for attempt in range(RESTARTS + 1):
        targets: list[EncounterTarget] = []
        try:
            for kind in kinds:
                targets.append(draw_target(kind, own_course_rad, rng, settings, targets, horizon_s))
        except GenerationError:
            if not targets or attempt == RESTARTS:  # the first alone fails: no room to make
                raise
            continue
        return targets
    raise AssertionError("unreachable")


def draw_encounter(
    kinds: Sequence[EncounterType], rng: np.random.Generator, settings: EncounterSettings
) -> Encounter:
    """An encounter with one target per entry of ``kinds`` (drawn in that order, each kept
    clear of those before it until the own vessel is due at its goal)."""
    if settings.own_heading_deg is None:
        own_course = wrap_angle(float(rng.uniform(0.0, 2.0 * math.pi)))
    else:
        own_course = yaw_from_heading_deg(settings.own_heading_deg)
    u = settings.own_speed_mps
    due_s = settings.tcpa_s[1] + settings.goal_after_cpa_s  # the goal, for the latest tcpa
    targets = _draw_targets(kinds, own_course, rng, settings, due_s)
    reach_m = u * (max(t.tcpa_s for t in targets) + settings.goal_after_cpa_s)
    goal = (reach_m * math.cos(own_course), reach_m * math.sin(own_course))
    # time to spare for going round the targets; a run ends 10 s after its goal anyway
    duration = math.ceil(1.5 * reach_m / u + 60.0)
    return Encounter(own_course, u, goal, float(duration), tuple(targets))
