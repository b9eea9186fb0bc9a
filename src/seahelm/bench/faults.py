"""`seahelm bench faults`: the fault-injection matrix over the bundled encounter scenarios.

Each case adds one fault to a bundled scenario that has boats (`ENCOUNTERS`), timed around its
encounter: the moment the boat that would come nearest is nearest to the vessel's nominal
track (waypoints at cruise speed, boats at their constant velocities; `encounter_time_s`), so
that the fault hits while it matters. The cases (`CASES`), written as scenario files with the
scenario's own fault settings (``sensors.dropouts``, ``sensors.faults``, ``perception.faults``,
``control.planner.faults``), so that a user can run any of them with ``seahelm run``:

* ``gnss-dropout-30``, ``gnss-dropout-120``: no fix or heading on ``/nav/pose`` for 30 / 120 s;
* ``gnss-frozen``: the last fix again and again for 60 s (a hung receiver);
* ``gnss-nan``, ``gnss-spike``: NaN fixes for 60 s; one fix in five 20 m off for 120 s;
* ``twist-silent``: no ``/nav/twist`` for 120 s;
* ``camera-silent``: no frame from any camera for 60 s (camera perception only: the oracle
  does not see through the cameras);
* ``detector-miss``: every perception update loses its detections for 30 s (probability 1;
  the oracle's rectangles, or the camera detector's boxes before tracking);
* ``planner-fail``: every planning attempt fails for 60 s (forced: the kept path, or hold);
  60 s, not 30, since the planner renews its path about once a minute when nothing changes,
  and a 30 s window around the encounter can hold no attempt to fail.

Per case the figures are the runs' collisions, crashes (a run that ended on a fault),
summaries that are not valid JSON, the least clearance, the goal rate and what the run counted
of its fault (``fusion_rejected``, ``fusion_stale``, ``blind_steps``, ``safe_speed_steps``,
``detections``, ``planner_failures_forced`` summed over the runs; ``pose_silence_max_s``,
``twist_silence_max_s``: the longest silence of a run).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from seahelm.campaign import run_campaign
from seahelm.interface import CAMERA_NAMES
from seahelm.nodes import camera_topic
from seahelm.runner import SILENCE_FIGURES
from seahelm.scenario import bundled_scenarios

__all__ = ["CASES", "ENCOUNTERS", "encounter_time_s", "fault_scenario", "run"]

#: the bundled scenarios with boats to meet
ENCOUNTERS = ("paper-single-obstacle", "paper-multi-obstacle", "crossing", "head-on", "dock")
POSE, TWIST = "/nav/pose", "/nav/twist"
#: Njord's cameras' topics (a dropout of a camera the scenario does not choose is void)
CAMERAS = tuple(camera_topic(name) for name in CAMERA_NAMES)
Window = tuple[float, float]
#: where in a scenario document each fault list lies (its sections' keys)
DROPOUTS = ("sensors", "dropouts")
SENSOR_FAULTS = ("sensors", "faults")
DETECTOR_FAULTS = ("perception", "faults")
PLANNER_FAULTS = ("control", "planner", "faults")
Entries = dict[tuple[str, ...], list[dict[str, Any]]]


def _window(
    at: tuple[str, ...], before_s: float, after_s: float, **entry: Any
) -> Callable[[float], Entries]:
    """The fault ``entry`` on from ``before_s`` before the encounter (at the earliest the
    start) until ``after_s`` after it, added to the list at ``at``."""

    def add(t_s: float) -> Entries:
        start = max(t_s - before_s, 0.0)
        return {at: [{**entry, "start_s": start, "end_s": t_s + after_s}]}

    return add


def _dropout(
    topic: str, before_s: float, after_s: float, frozen: bool = False
) -> Callable[[float], Entries]:
    return _window(DROPOUTS, before_s, after_s, topic=topic, frozen=frozen)


def _cameras_dropout(before_s: float, after_s: float) -> Callable[[float], Entries]:
    """Every camera silent over the same window."""

    def add(t_s: float) -> Entries:
        windows = [_dropout(topic, before_s, after_s)(t_s)[DROPOUTS] for topic in CAMERAS]
        return {DROPOUTS: [entry for entries in windows for entry in entries]}

    return add


def _fault(
    kind: str, before_s: float, after_s: float, size: float = 0.0
) -> Callable[[float], Entries]:
    return _window(SENSOR_FAULTS, before_s, after_s, topic=POSE, kind=kind, size=size)


#: case -> the fault entries it adds (by where they lie in the scenario), given the encounter
#: time; the windows end after the encounter so that the vessel meets the boat with the fault on
CASES: dict[str, Callable[[float], Entries]] = {
    "gnss-dropout-30": _dropout(POSE, 20.0, 10.0),
    "gnss-dropout-120": _dropout(POSE, 90.0, 30.0),
    "gnss-frozen": _dropout(POSE, 40.0, 20.0, frozen=True),
    "gnss-nan": _fault("nan", 40.0, 20.0),
    "gnss-spike": _fault("spike", 60.0, 60.0, size=20.0),
    "twist-silent": _dropout(TWIST, 60.0, 60.0),
    "camera-silent": _cameras_dropout(40.0, 20.0),
    "detector-miss": _window(DETECTOR_FAULTS, 20.0, 10.0, kind="miss", probability=1.0),
    "planner-fail": _window(PLANNER_FAULTS, 40.0, 20.0, kind="fail"),
}
CAMERA_ONLY = frozenset({"camera-silent"})


def _nominal_track(raw: dict[str, Any], times_s: np.ndarray) -> np.ndarray:
    """The vessel's position [m, east/north] at ``times_s`` along its waypoints at cruise speed
    (a berth counts as its last waypoint)."""
    mission = raw["mission"]
    start = raw["vessel"]["start"]
    points = [(start["east_m"], start["north_m"])]
    points += [(w["east_m"], w["north_m"]) for w in mission.get("waypoints", [])]
    if "berth" in mission:
        points.append((mission["berth"]["east_m"], mission["berth"]["north_m"]))
    xy = np.array(points, dtype=float)
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    s = np.clip(times_s * float(mission.get("cruise_speed_mps", 1.0)), 0.0, arc[-1])
    return np.column_stack([np.interp(s, arc, xy[:, 0]), np.interp(s, arc, xy[:, 1])])


def encounter_time_s(raw: dict[str, Any]) -> float:
    """When the boat that comes nearest to the vessel's nominal track is nearest to it [s]."""
    times = np.arange(0.0, float(raw["duration_s"]) + 1.0, 1.0)
    track = _nominal_track(raw, times)
    best = (math.inf, 0.0)
    for o in raw.get("obstacles", []):
        v = o.get("velocity", {})
        east = o["east_m"] + v.get("east_mps", 0.0) * times
        north = o["north_m"] + v.get("north_mps", 0.0) * times
        d = np.hypot(track[:, 0] - east, track[:, 1] - north)
        i = int(np.argmin(d))
        best = min(best, (float(d[i]), float(times[i])))
    return best[1]


def fault_scenario(name: str, case: str) -> dict[str, Any]:
    """The bundled scenario ``name`` with the fault ``case`` added, as a scenario document."""
    raw: dict[str, Any] = yaml.safe_load(bundled_scenarios()[name].read_text(encoding="utf-8"))
    for (*sections, key), entries in CASES[case](encounter_time_s(raw)).items():
        section = raw
        for part in sections:
            section = section.setdefault(part, {})
        section[key] = [*section.get(key, []), *entries]
    raw["name"] = f"{name}-{case}"
    raw["description"] = f"{raw.get('description', name)}; fault: {case}"
    return raw


def _strict_json(path: Path) -> bool:
    def refuse(constant: str) -> None:
        raise ValueError(constant)

    try:
        json.loads(path.read_text(encoding="utf-8"), parse_constant=refuse)
    except ValueError:
        return False
    return True


SILENCES = tuple(SILENCE_FIGURES.values())


def _figures(summaries: list[dict[str, Any]], folder: Path) -> dict[str, Any]:
    clearance = [s["min_clearance_m"] for s in summaries if s.get("min_clearance_m") is not None]
    counted = (
        "fusion_rejected",
        "fusion_stale",
        "blind_steps",
        "safe_speed_steps",
        "detections",
        "planner_failures_forced",
    )
    return {
        "runs": len(summaries),
        "collisions": sum(bool(s.get("collision")) for s in summaries),
        # a fault ended the run, or the run raised (the campaign's error row)
        "crashes": sum(s.get("fault") is not None or "error" in s for s in summaries),
        "invalid_json": sum(not _strict_json(p) for p in sorted(folder.glob("*.json"))),
        "min_clearance_m": min(clearance) if clearance else None,
        "all_goals_rate": float(np.mean([bool(s.get("all_goals_reached")) for s in summaries])),
        **{k: sum(int(s.get(k) or 0) for s in summaries) for k in counted},
        **{k: max(float(s.get(k) or 0.0) for s in summaries) for k in SILENCES},
    }


def run(
    out: Path,
    seeds: list[int],
    perceptions: tuple[str, ...] = ("oracle", "camera"),
    scenarios: tuple[str, ...] = ENCOUNTERS,
    cases: tuple[str, ...] = tuple(CASES),
    jobs: int = 2,
) -> dict[str, Any]:
    """Every case of every scenario with every perception over ``seeds``; the scenario files
    and each run's summary are written under ``out``. Returns the figures per case and the
    totals."""
    rows: list[dict[str, Any]] = []
    for perception in perceptions:
        for name in scenarios:
            for case in cases:
                if case in CAMERA_ONLY and perception != "camera":
                    continue
                path = out / "scenarios" / f"{name}-{case}.yaml"
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(yaml.safe_dump(fault_scenario(name, case), sort_keys=False))
                folder = out / "runs" / perception / f"{name}-{case}"
                summaries = run_campaign(str(path), seeds, jobs, perception, folder)
                rows.append(
                    {
                        "scenario": name,
                        "case": case,
                        "perception": perception,
                        **_figures(summaries, folder),
                    }
                )
    totals = {k: sum(r[k] for r in rows) for k in ("runs", "collisions", "crashes", "invalid_json")}
    return {"seeds": seeds, "cases": rows, "totals": totals}
