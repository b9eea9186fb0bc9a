"""The figures of a run's ``summary.json``, computed from its table of control steps.

The table has one row per control step and the columns of :data:`COLUMNS` (true state,
estimate, commands, forces, barrier values, clearance, path error); :func:`summarize` turns it
into the figures (the ``colreg`` section by :func:`colreg_figures`: seahelm.colreg),
:func:`berth_errors` adds the final errors against a berth, and :func:`finite_figures` makes
the whole JSON-safe. Every figure is a function of the scenario and the seed, except those of
:data:`WALL_CLOCK_FIGURES`, which measure the machine.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from seahelm.avoidability import touched, unavoidable_encounters
from seahelm.colreg.evaluator import Track, evaluate
from seahelm.colreg.section import colreg_section
from seahelm.geometry import wrap_angle
from seahelm.messages import FORCED_FAILURE, Obstacle, PlannerStatus
from seahelm.parameters import avoidability, colreg_thresholds
from seahelm.planning.mission import MissionPlan
from seahelm.scenario import Scenario

__all__ = [
    "COLUMNS",
    "WALL_CLOCK_FIGURES",
    "avoidance_figures",
    "berth_errors",
    "colreg_figures",
    "finite_figures",
    "planner_figures",
    "summarize",
    "target_tracks",
    "tracks_of",
]

COLUMNS = (
    "t_s",
    "x_true_m",
    "y_true_m",
    "yaw_true_rad",
    "surge_true_mps",
    "sway_true_mps",
    "yaw_rate_true_rps",
    "x_est_m",
    "y_est_m",
    "yaw_est_rad",
    "surge_est_mps",
    "yaw_rate_est_rps",
    "surge_nominal_mps",
    "yaw_rate_nominal_rps",
    "surge_cmd_mps",
    "yaw_rate_cmd_rps",
    "surge_force_n",
    "yaw_moment_nm",
    "safety_active",
    "barrier_min_est",
    "barrier_min_true",
    "clearance_m",
    "path_error_m",
    "gamma",
    "waypoints_reached",
)

#: the figures that measure the machine's speed, not the run: they differ between two runs of
#: one scenario and seed
WALL_CLOCK_FIGURES = frozenset(
    {"wall_time_s", "real_time_factor", "planner_solve_ms_median", "planner_solve_ms_max"}
)


def _rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(values)))) if values.size else 0.0


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def summarize(
    scenario: Scenario,
    mission: MissionPlan,
    seed: int,
    table: np.ndarray,
    true_reached: int,
    wall_time_s: float,
    paths: int,
    traffic: list[tuple[float, tuple[Obstacle, ...]]],
) -> dict[str, Any]:
    """The figures of ``summary.json`` from a recorded table and the boats' samples
    (``traffic``: :attr:`seahelm.runner.Recorder.traffic`)."""
    col = {name: table[:, i] for i, name in enumerate(COLUMNS)}
    sim_time = float(col["t_s"][-1]) if len(table) else 0.0
    total = len(mission.waypoints_world_m)
    moving = col["waypoints_reached"] < total
    min_clearance = float(col["clearance_m"].min()) if len(table) else math.inf
    dx = col["x_est_m"] - col["x_true_m"]
    dy = col["y_est_m"] - col["y_true_m"]
    own, targets = tracks_of(scenario, table, traffic)
    return {
        "scenario": scenario.name,
        "seed": seed,
        "sim_time_s": round(sim_time, 6),
        "wall_time_s": round(wall_time_s, 3),
        "real_time_factor": round(sim_time / wall_time_s, 1) if wall_time_s > 0 else None,
        "goals_reached": true_reached,
        "goals_total": total,
        "all_goals_reached": true_reached == total,
        "collision": bool(min_clearance <= 0.0),
        "min_clearance_m": _finite(min_clearance),
        "path_error_rms_m": _rms(col["path_error_m"][moving]),
        "path_error_max_m": float(col["path_error_m"][moving].max()) if moving.any() else 0.0,
        "surge_error_rms_mps": _rms(col["surge_cmd_mps"] - col["surge_true_mps"]),
        "yaw_rate_error_rms_rps": _rms(col["yaw_rate_cmd_rps"] - col["yaw_rate_true_rps"]),
        "safety_filter_active_fraction": float(col["safety_active"].mean()) if len(table) else 0.0,
        "barrier_min_est": _finite(float(col["barrier_min_est"].min())) if len(table) else None,
        "barrier_min_true": _finite(float(col["barrier_min_true"].min())) if len(table) else None,
        "fusion_position_rms_m": _rms(np.hypot(dx, dy)),
        "paths_planned": paths,
        "control_steps": len(table),
        "colreg": colreg_figures(scenario, own, targets),
        **avoidance_figures(scenario, own, targets),
    }


def planner_figures(statuses: Sequence[PlannerStatus]) -> dict[str, Any]:
    """Replans, solve times and fallbacks from every attempt's :class:`PlannerStatus`; the
    failures forced by fault injection (``control.planner.faults``) counted apart too, and
    left out of the solve times (nothing was solved)."""
    forced = [s.solver_status == FORCED_FAILURE for s in statuses]
    solve_ms = [s.solve_ms for s, f in zip(statuses, forced, strict=True) if not f]
    return {
        "replans": sum(s.usable for s in statuses),
        "planner_solve_ms_median": float(np.median(solve_ms)) if solve_ms else None,
        "planner_solve_ms_max": float(np.max(solve_ms)) if solve_ms else None,
        "planner_failures": sum(not s.usable for s in statuses),
        "planner_failures_forced": sum(forced),
        "planner_fallbacks": {
            kind: sum(s.fallback == kind for s in statuses)
            for kind in ("shorter", "kept", "soft", "static", "emergency", "hold")
        },
    }


def finite_figures(summary: dict[str, Any]) -> dict[str, Any]:
    """``summary`` with every non-finite figure (not JSON) as ``null``, and why in
    ``not_computed`` (figure -> reason)."""
    reasons: dict[str, str] = {}

    def clean(key: str, value: Any) -> Any:
        if isinstance(value, dict):
            return {k: clean(f"{key}.{k}", v) for k, v in value.items()}
        if isinstance(value, float) and not math.isfinite(value):
            reasons[key] = f"not a finite number ({value})"
            return None
        return value

    out = {k: clean(k, v) for k, v in summary.items()}
    if reasons:
        out["not_computed"] = reasons
    return out


def berth_errors(table: np.ndarray, mission: MissionPlan) -> dict[str, float]:
    """Final position, heading and speed errors against the berth, at the end of the run."""
    last = table[-1]
    bx, by = mission.waypoints_world_m[-1]
    yaw = float(last[COLUMNS.index("yaw_true_rad")])
    assert mission.berth_yaw_rad is not None
    heading_error = math.degrees(abs(wrap_angle(yaw - mission.berth_yaw_rad)))
    return {
        "final_position_error_m": math.hypot(
            last[COLUMNS.index("x_true_m")] - bx, last[COLUMNS.index("y_true_m")] - by
        ),
        "final_heading_error_deg": heading_error,
        "final_speed_mps": math.hypot(
            last[COLUMNS.index("surge_true_mps")], last[COLUMNS.index("sway_true_mps")]
        ),
    }


def target_tracks(traffic: list[tuple[float, tuple[Obstacle, ...]]]) -> dict[int, np.ndarray]:
    """Each boat's track by id from the recorder's samples: rows of t, x, y, yaw, vx, vy."""
    rows: dict[int, list[tuple[float, ...]]] = {}
    for t_s, obstacles in traffic:
        for o in obstacles:
            rows.setdefault(o.id, []).append(
                (t_s, o.x_world_m, o.y_world_m, o.yaw_rad, o.vx_world_mps, o.vy_world_mps)
            )
    return {i: np.array(r, dtype=float) for i, r in rows.items()}


def tracks_of(
    scenario: Scenario, table: np.ndarray, traffic: list[tuple[float, tuple[Obstacle, ...]]]
) -> tuple[Track, dict[int, Track]]:
    """The own vessel's true track from the table and every boat's from its samples."""
    col = {name: table[:, i] for i, name in enumerate(COLUMNS)}
    yaw, surge, sway = col["yaw_true_rad"], col["surge_true_mps"], col["sway_true_mps"]
    v = scenario.vessel
    own = Track(
        col["t_s"],
        col["x_true_m"],
        col["y_true_m"],
        yaw,
        surge * np.cos(yaw) - sway * np.sin(yaw),
        surge * np.sin(yaw) + sway * np.cos(yaw),
        v.length_m,
        v.width_m,
    )
    hulls = {o.id: (o.length_m, o.width_m) for _, obstacles in traffic for o in obstacles}
    targets = {}
    for i, track in target_tracks(traffic).items():
        t, x, y, target_yaw, vx, vy = (track[:, c] for c in range(6))
        targets[i] = Track(t, x, y, target_yaw, vx, vy, *hulls[i])
    return own, targets


def colreg_figures(scenario: Scenario, own: Track, targets: dict[int, Track]) -> dict[str, Any]:
    """The ``colreg`` section (seahelm.colreg.section) of a run from its tracks
    (:func:`tracks_of`): empty without boats."""
    th = colreg_thresholds(scenario.colreg)
    return colreg_section(evaluate(own, targets, th, scenario.mission.cruise_speed_mps))


def avoidance_figures(scenario: Scenario, own: Track, targets: dict[int, Track]) -> dict[str, Any]:
    """``collision_boats``: the obstacles (boats, moored or under way) the hull touched;
    ``unavoidable``: those of them no escape cleared (seahelm.avoidability), with why (a boat
    the vessel got clear of was avoidable, whatever the escapes say);
    ``collision_unavoidable``: the hull touched some, each of them unavoidable."""
    if len(own.t_s) < 2:
        return {"unavoidable": [], "collision_boats": [], "collision_unavoidable": False}
    hit = touched(own, targets)
    c = scenario.control
    scoring = avoidability(c.planner, c.safety, scenario.vessel, scenario.perception)
    found = unavoidable_encounters(own, {i: targets[i] for i in hit}, scoring)
    return {
        "unavoidable": [
            {
                "target": u.target,
                "threat_s": round(u.threat_s, 3),
                "best_miss_m": round(u.best_miss_m, 3),
                "reason": u.reason,
            }
            for u in found
        ],
        "collision_boats": hit,
        "collision_unavoidable": bool(hit) and len(found) == len(hit),
    }
