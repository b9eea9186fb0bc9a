"""Run a scenario's closed loop headless, record it and score it.

:func:`run_scenario` builds the graph (seahelm.graph), hosts it on the deterministic executor
and records one row per control step (10 Hz by default) of true state, estimate, commands,
forces, barrier values, clearance and path error (the columns of
:data:`seahelm.summary.COLUMNS`). The run loop (:func:`seahelm.run_loop.run_loop`, shared with
the lock-step ROS run) ends it at ``duration_s`` or 10 s after the last waypoint is reached. An
exception inside a node (a bug: every expected fault has its own fallback) ends the run early
with ``fault`` set in the summary; what was recorded until then is kept and written. A run
asked to stop (Ctrl-C, SIGTERM: `seahelm.interrupt`) ends at the end of that tick, its summary
``interrupted`` and ``interrupted_by`` the signal's name, every figure up to there.
:func:`finish` turns what the :class:`Recorder` saw into the summary (:mod:`seahelm.summary`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from seahelm.control.path_following import control_point
from seahelm.control.safety_filter import barrier
from seahelm.geometry import (
    obstacle_corners,
    polygon_iou,
    polygon_signed_distance,
    rectangle_corners,
)
from seahelm.graph import Graph, build_graph
from seahelm.interface import body_force
from seahelm.messages import (
    BSplinePath,
    FusionStatus,
    GeneralizedForce,
    MissionStatus,
    Obstacle,
    ObstacleArray,
    Odometry,
    PlannerStatus,
    SafetyStatus,
    TwistStamped,
)
from seahelm.nodes import (
    CMD_SAFE,
    DETECTIONS,
    FORCE,
    FUSION,
    GROUND_TRUTH,
    MISSION,
    OBSTACLES,
    PATH,
    PLANNER,
    POSE,
    SAFETY,
    STATE,
    TRUE_OBSTACLES,
    TWIST,
)
from seahelm.planning.keep_out import SafetyEllipse, ellipses_for
from seahelm.run_loop import run_loop
from seahelm.runtime.executor import Executor
from seahelm.scenario import Scenario
from seahelm.summary import (
    COLUMNS,
    berth_errors,
    finite_figures,
    planner_figures,
    summarize,
    target_tracks,
)

__all__ = [
    "SILENCE_FIGURES",
    "Recorder",
    "RunResult",
    "finish",
    "footprint_scores",
    "run_scenario",
]

#: the summary's figure of each sensor topic's longest silence (:meth:`Recorder.silences`)
SILENCE_FIGURES = {POSE: "pose_silence_max_s", TWIST: "twist_silence_max_s"}

EXACT_CLEARANCE_M = 50.0  # clearance is exact below this, a lower bound above


@dataclass
class RunResult:
    summary: dict[str, Any]
    table: np.ndarray  # (rows, len(COLUMNS))
    paths: list[BSplinePath]
    obstacles: tuple[Obstacle, ...]
    ellipses: tuple[SafetyEllipse, ...]
    waypoints_world_m: tuple[tuple[float, float], ...]
    vessel_size_m: tuple[float, float]  #: the own hull: length, width [m]
    #: each true boat's track by id, one row per table row: t, x, y, yaw, vx, vy (world)
    tracks: dict[int, np.ndarray] = field(default_factory=dict)


def footprint_scores(estimate: Obstacle, true: Obstacle, own: Odometry) -> tuple[float, float]:
    """IoU of an estimated obstacle's rectangle with the true one, and the error of its range
    from the own vessel in % of the true range (the perception figures of report III)."""
    r_true = math.hypot(true.x_world_m - own.x_world_m, true.y_world_m - own.y_world_m)
    r_est = math.hypot(estimate.x_world_m - own.x_world_m, estimate.y_world_m - own.y_world_m)
    iou = polygon_iou(obstacle_corners(estimate), obstacle_corners(true))
    return iou, 100.0 * abs(r_est - r_true) / max(r_true, 1e-9)


@dataclass
class Recorder:
    """Turns the messages of a run into the table and figures; fed by executor taps, or by a
    log replayed in publication order (seahelm.logs.report)."""

    graph: Graph
    latest: dict[str, Any] = field(default_factory=dict)
    rows: list[tuple[float, ...]] = field(default_factory=list)
    traffic: list[tuple[float, tuple[Obstacle, ...]]] = field(default_factory=list)  # per row
    paths: list[BSplinePath] = field(default_factory=list)
    true_reached: int = 0
    finished_at: float | None = None
    statuses: dict[str, int] = field(default_factory=dict)
    planner: list[PlannerStatus] = field(default_factory=list)
    detections: int = 0
    footprint_iou: list[float] = field(default_factory=list)
    range_error_pct: list[float] = field(default_factory=list)
    mapped: set[int] = field(default_factory=set)
    #: control steps at which the vessel side filtered no command (no state estimate yet, or
    #: none any more): scored from the simulator's truth alone, so a vessel that never
    #: localises is still scored (and its run failed)
    blind_steps: int = 0
    safe_speed_steps: int = 0  # control steps whose surge the safe-speed rule capped
    blind_clearance_m: float = math.inf
    blind_until_s: float = 0.0
    #: the longest time without a message on each of the vessel's sensor topics [s], from the
    #: run's start to its end: a dropout counted, whatever the fusion made of it
    silence_s: dict[str, float] = field(default_factory=lambda: {POSE: 0.0, TWIST: 0.0})
    _heard_s: dict[str, float] = field(default_factory=lambda: {POSE: 0.0, TWIST: 0.0})
    _due: Odometry | None = None  # the truth at the last control instant, until scored
    _row_s: float = -math.inf
    _ellipse_key: object = None
    _ellipses: tuple[SafetyEllipse, ...] = ()

    def taps(self) -> dict[str, Callable[[float, Any], None]]:
        """The callback of every topic the recorder reads."""
        taps = {
            topic: self.keep(topic) for topic in (STATE, CMD_SAFE, FORCE, TRUE_OBSTACLES, FUSION)
        }
        taps[GROUND_TRUTH] = self.on_truth
        taps[MISSION] = self.on_mission
        taps[PATH] = self.on_path
        taps[PLANNER] = self.on_planner
        taps[DETECTIONS] = self.on_detections
        taps[OBSTACLES] = self.on_obstacles
        taps[SAFETY] = self.on_safety
        return taps

    def sensor_taps(self) -> dict[str, Callable[[float, Any], None]]:
        """The callbacks that time the sensor topics (the message is not read): apart from
        :meth:`taps`, since a log keeps those topics in their ROS formats."""
        return {POSE: self.heard(POSE), TWIST: self.heard(TWIST)}

    def heard(self, topic: str) -> Callable[[float, Any], None]:
        def callback(t_s: float, msg: Any) -> None:
            self.silence_s[topic] = max(self.silence_s[topic], t_s - self._heard_s[topic])
            self._heard_s[topic] = t_s

        return callback

    def silences(self, end_s: float) -> dict[str, float]:
        """The longest silence of each sensor topic [s], counting the one still going at
        ``end_s``."""
        return {
            topic: round(max(longest, end_s - self._heard_s[topic]), 6)
            for topic, longest in self.silence_s.items()
        }

    def keep(self, topic: str) -> Callable[[float, Any], None]:
        def callback(t_s: float, msg: Any) -> None:
            self.latest[topic] = msg

        return callback

    def on_truth(self, t_s: float, msg: Odometry) -> None:
        self.score_blind()
        steps = t_s * self.graph.safety.rate_hz
        if abs(steps - round(steps)) < 1e-6:  # a control instant: a row is due by its end
            self._due = msg
        self.latest[GROUND_TRUTH] = msg
        mission = self.graph.mission
        if self.true_reached < len(mission.waypoints_world_m):
            wx, wy = mission.waypoints_world_m[self.true_reached]
            radius = mission.radii_m[self.true_reached]
            if math.hypot(msg.x_world_m - wx, msg.y_world_m - wy) <= radius:
                self.true_reached += 1

    def score_blind(self) -> None:
        """Score the last control instant from the truth if no row was recorded at it."""
        due, self._due = self._due, None
        if due is None or self._row_s == due.stamp_s:
            return
        self.blind_steps += 1
        self.blind_until_s = due.stamp_s
        obstacles: ObstacleArray | None = self.latest.get(TRUE_OBSTACLES)
        if obstacles is not None:
            clearance = self.clearance(due, obstacles.obstacles)
            self.blind_clearance_m = min(self.blind_clearance_m, clearance)

    def on_planner(self, t_s: float, msg: PlannerStatus) -> None:
        self.planner.append(msg)

    def on_detections(self, t_s: float, msg: ObstacleArray) -> None:
        """Score each detected obstacle against the nearest true one (report III figures)."""
        truth: Odometry | None = self.latest.get(GROUND_TRUTH)
        true: ObstacleArray | None = self.latest.get(TRUE_OBSTACLES)
        if truth is None or true is None or not true.obstacles:
            return
        for ob in msg.obstacles:
            self.detections += 1
            nearest = min(
                true.obstacles,
                key=lambda o: math.hypot(o.x_world_m - ob.x_world_m, o.y_world_m - ob.y_world_m),
            )
            iou, range_error_pct = footprint_scores(ob, nearest, truth)
            self.footprint_iou.append(iou)
            self.range_error_pct.append(range_error_pct)

    def on_obstacles(self, t_s: float, msg: ObstacleArray) -> None:
        self.mapped.update(o.id for o in msg.obstacles)

    def on_path(self, t_s: float, msg: BSplinePath) -> None:
        self.paths.append(msg)

    def on_mission(self, t_s: float, msg: MissionStatus) -> None:
        self.latest[MISSION] = msg
        if msg.finished and self.finished_at is None:
            self.finished_at = t_s

    def true_ellipses(self, obstacles: ObstacleArray) -> tuple[SafetyEllipse, ...]:
        if obstacles.obstacles is not self._ellipse_key:
            self._ellipse_key = obstacles.obstacles
            self._ellipses = ellipses_for(obstacles.obstacles, self.graph.keep_out)
        return self._ellipses

    def clearance(self, truth: Odometry, obstacles: tuple[Obstacle, ...]) -> float:
        v = self.graph.vessel
        own_r = 0.5 * math.hypot(v.length_m, v.width_m)
        hull = None
        best = math.inf
        for ob in obstacles:
            centre = math.hypot(ob.x_world_m - truth.x_world_m, ob.y_world_m - truth.y_world_m)
            bound = centre - own_r - 0.5 * math.hypot(ob.length_m, ob.width_m)
            if bound > EXACT_CLEARANCE_M:
                best = min(best, bound)  # far away: the circumcircles' gap, a lower bound
                continue
            if hull is None:
                hull = rectangle_corners(
                    truth.x_world_m, truth.y_world_m, truth.yaw_rad, v.length_m, v.width_m
                )
            corners = obstacle_corners(ob)
            best = min(best, polygon_signed_distance(hull, corners))
        return best

    def on_safety(self, t_s: float, status: SafetyStatus) -> None:
        truth: Odometry | None = self.latest.get(GROUND_TRUTH)
        est: Odometry | None = self.latest.get(STATE)
        cmd: TwistStamped | None = self.latest.get(CMD_SAFE)
        force: GeneralizedForce = self.latest.get(FORCE, GeneralizedForce())
        surge_force_n, _, yaw_moment_nm = body_force(force, self.graph.signs)
        mission: MissionStatus | None = self.latest.get(MISSION)
        obstacles: ObstacleArray | None = self.latest.get(TRUE_OBSTACLES)
        if truth is None or est is None or cmd is None or mission is None or obstacles is None:
            return
        x_eps = np.array(
            control_point(truth.x_world_m, truth.y_world_m, truth.yaw_rad, self.graph.follower)
        )
        h_true = min((barrier(x_eps, e) for e in self.true_ellipses(obstacles)), default=math.inf)
        self.statuses[status.solver_status] = self.statuses.get(status.solver_status, 0) + 1
        self.safe_speed_steps += status.speed_cap_mps is not None
        h_est = min(status.barrier_values, default=math.inf)
        clearance = self.clearance(truth, obstacles.obstacles)
        self._row_s = truth.stamp_s
        self.traffic.append((t_s, obstacles.obstacles))
        self.rows.append(
            (
                t_s,
                truth.x_world_m,
                truth.y_world_m,
                truth.yaw_rad,
                truth.surge_mps,
                truth.sway_mps,
                truth.yaw_rate_rps,
                est.x_world_m,
                est.y_world_m,
                est.yaw_rad,
                est.surge_mps,
                est.yaw_rate_rps,
                status.nominal_surge_mps,
                status.nominal_yaw_rate_rps,
                cmd.twist.linear.x,
                cmd.twist.angular.z,
                surge_force_n,
                yaw_moment_nm,
                float(status.active),
                h_est,
                h_true,
                clearance,
                mission.path_error_m,
                mission.gamma,
                float(mission.waypoints_reached),
            )
        )


def run_scenario(
    scenario: Scenario,
    seed: int | None = None,
    perception: str | None = None,
    progress: Callable[[float, float], None] | None = None,
    observe: Callable[[Graph, Executor], None] | None = None,
) -> RunResult:
    """Run the closed loop; ``progress(sim_time_s, duration_s)`` is called every sim second,
    ``observe(graph, executor)`` once before the first step (to add taps: seahelm.logs)."""
    seed = scenario.seed if seed is None else seed
    graph = build_graph(scenario, perception)
    executor = Executor(graph.nodes, seed)
    rec = Recorder(graph)
    for topic, callback in {**rec.taps(), **rec.sensor_taps()}.items():
        executor.tap(topic, callback)
    if observe is not None:
        observe(graph, executor)
    end = run_loop(executor, scenario.duration_s, lambda: rec.finished_at, progress)
    return finish(rec, scenario, seed, end.wall_s, end.fault, end.interrupted_by)


def finish(
    rec: Recorder,
    scenario: Scenario,
    seed: int,
    wall: float,
    fault: str | None,
    interrupted_by: str | None = None,
) -> RunResult:
    """The result of a run from what its recorder saw; ``interrupted_by``: what stopped it
    before its end (a signal's name), None: it ran to its end or to a fault."""
    graph = rec.graph
    rec.score_blind()
    table = np.array(rec.rows, dtype=float).reshape(-1, len(COLUMNS))
    summary = summarize(
        scenario, graph.mission, seed, table, rec.true_reached, wall, len(rec.paths), rec.traffic
    )
    # the truth of the steps without a row: the simulated clock and the hull's clearance
    summary.update(blind_steps=rec.blind_steps, safe_speed_steps=rec.safe_speed_steps)
    if rec.blind_until_s > summary["sim_time_s"]:
        summary["sim_time_s"] = round(rec.blind_until_s, 6)
        summary["real_time_factor"] = round(rec.blind_until_s / wall, 1) if wall > 0 else None
    recorded = summary["min_clearance_m"]
    least = min(math.inf if recorded is None else recorded, rec.blind_clearance_m)
    if least < math.inf:
        summary["min_clearance_m"] = least
        summary["collision"] = bool(least <= 0.0)
    if not len(table) and rec.blind_steps and fault is None:
        fault = "never localised: no state estimate (/seahelm/state) in the whole run"
    summary.update(detections=rec.detections, obstacles_mapped=len(rec.mapped))
    summary["footprint_iou_mean"] = float(np.mean(rec.footprint_iou)) if rec.footprint_iou else None
    summary["range_error_pct_mean"] = (
        float(np.mean(rec.range_error_pct)) if rec.range_error_pct else None
    )
    summary.update(planner_figures(rec.planner))
    if graph.mission.berth_yaw_rad is not None and len(table):
        summary.update(berth_errors(table, graph.mission))
    fusion: FusionStatus = rec.latest.get(FUSION, FusionStatus(0.0, 0, 0, 0))
    summary.update({f"fusion_{k}": getattr(fusion, k) for k in ("rejected", "resets", "stale")})
    truth: Odometry | None = rec.latest.get(GROUND_TRUTH)
    silences = rec.silences(truth.stamp_s if truth is not None else 0.0)
    summary.update({SILENCE_FIGURES[topic]: s for topic, s in silences.items()})
    summary["safety_filter_status"] = dict(sorted(rec.statuses.items()))
    summary["fault"] = fault
    summary["interrupted"] = interrupted_by is not None
    summary["interrupted_by"] = interrupted_by
    summary = finite_figures(summary)
    obstacles_msg: ObstacleArray | None = rec.latest.get(TRUE_OBSTACLES)
    obstacles = obstacles_msg.obstacles if obstacles_msg is not None else ()
    ellipses = rec.true_ellipses(obstacles_msg) if obstacles_msg is not None else ()
    tracks = target_tracks(rec.traffic)
    return RunResult(
        summary,
        table,
        rec.paths,
        obstacles,
        ellipses,
        graph.mission.waypoints_world_m,
        (graph.vessel.length_m, graph.vessel.width_m),
        tracks,
    )
