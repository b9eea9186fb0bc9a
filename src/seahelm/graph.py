"""The node graph of the report's Fig. 5, built from a validated scenario.

    traffic ─┐                      (simulator side: replaced by Njord's or a real vessel)
    vessel_sim ─ /sim/ground_truth ─ sensors ─ /nav/pose, /nav/twist
                                                  │
    sensor_fusion ─ /seahelm/state ─┬─ obstacle_map ─ /seahelm/obstacles ─┐
    perception ─ /seahelm/detections┘                                     │
    path_planner ─ /seahelm/path ─ path_follower ─ /seahelm/cmd_vel_nominal ─ safety_control
    safety_control ─ /seahelm/cmd_vel ─ inner_loop
                                                                  /force_control ─ vessel_sim

This module is where scenario units become internal ones: headings in degrees clockwise from
north become yaw in radians counter-clockwise from east.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from seahelm.control.berthing import BerthingParams
from seahelm.control.inner_loop import NominalModel
from seahelm.control.inner_loop_registry import make_inner_loop
from seahelm.control.path_following import PathFollowingParams
from seahelm.control.safety_filter import SafetyFilterParams
from seahelm.errors import UnknownNameError
from seahelm.estimation.ekf import FusionParams
from seahelm.geometry import GeodeticOrigin, yaw_from_heading_deg
from seahelm.interface import BoundarySigns
from seahelm.messages import Obstacle
from seahelm.nodes import CAMERA
from seahelm.nodes.camera_perception import CameraPerceptionNode
from seahelm.nodes.control import InnerLoopNode, SafetyNode
from seahelm.nodes.fusion import FusionNode
from seahelm.nodes.path_follower import PathFollowerNode
from seahelm.nodes.path_planner import PathPlannerNode
from seahelm.nodes.perception import MapNode, OraclePerceptionNode
from seahelm.nodes.simulator import (
    CameraNode,
    SensorParams,
    SensorsNode,
    TrafficNode,
    VesselSimNode,
)
from seahelm.perception.camera_model import CameraParams
from seahelm.perception.detector import OracleDetector, make_detector
from seahelm.perception.oracle import OracleParams
from seahelm.planning.keep_out import KeepOut, hull_radius_about
from seahelm.planning.mission import ArrivalParams, MissionPlan
from seahelm.planning.replanning import ReplanningParams
from seahelm.planning.spline_planner import PlannerParams, SplinePlanner
from seahelm.runtime.node import Node
from seahelm.scenario import PathFollowing, Planner, Scenario
from seahelm.sim.environment import EnvironmentParams
from seahelm.sim.vessel import VesselParams, VesselState

__all__ = ["PERCEPTION_MODES", "Graph", "build_graph", "true_obstacles"]

PERCEPTION_MODES = ("oracle", "camera")
# camera footprints are noisy: the map averages them over frames, associates a boat's new
# track ids with its entry by position, and forgets a boat not seen for a minute (a false
# detection should not block the way for long); it learns a boat's velocity from views beyond
# 30 m (nearer, the footprint drifts with the view)
CAMERA_MAP_GAIN = 0.3
CAMERA_MAP_GATE = 0.3
CAMERA_MAP_FORGET_S = 60.0
CAMERA_MAP_SHRINK_GAIN = 0.05
CAMERA_MAP_VELOCITY_MIN_RANGE_M = 30.0


@dataclass(frozen=True)
class Graph:
    """The nodes in execution order, and the parameters the metrics need."""

    nodes: tuple[Node[Any], ...]
    vessel: VesselParams
    follower: PathFollowingParams
    safety: SafetyNode
    mission: MissionPlan
    signs: BoundarySigns
    keep_out: KeepOut


def true_obstacles(scenario: Scenario) -> tuple[Obstacle, ...]:
    return tuple(
        Obstacle(
            i,
            o.east_m,
            o.north_m,
            yaw_from_heading_deg(o.heading_deg),
            o.length_m,
            o.width_m,
            o.velocity.east_mps,
            o.velocity.north_mps,
        )
        for i, o in enumerate(scenario.obstacles)
    )


def build_graph(
    scenario: Scenario, perception: str | None = None, wall_clock: bool = False
) -> Graph:
    """Every node of the closed loop for ``scenario``, simulator first.

    ``wall_clock``: the nodes step on the wall clock (running free), so a planner solve is
    bounded by ``control.planner.max_solve_s`` of wall time; in simulated time it is bounded by
    iterations only, and a run gives the same result on any machine under any load.
    """
    v = scenario.vessel
    vessel = VesselParams(
        v.model,
        v.length_m,
        v.width_m,
        v.mass_kg,
        v.yaw_inertia_kgm2,
        v.surge_drag_nspm,
        v.sway_drag_nspm,
        v.yaw_drag_nmsprad,
        v.force_limit,
    )
    start = VesselState(
        v.start.east_m, v.start.north_m, yaw_from_heading_deg(v.start.heading_deg), 0.0, 0.0, 0.0
    )
    env = scenario.environment
    env_params = EnvironmentParams(
        env.current.east_mps, env.current.north_mps, env.gusts.std_n, env.gusts.time_constant_s
    )
    o = scenario.origin
    origin = GeodeticOrigin(o.latitude_deg, o.longitude_deg, o.altitude_m)
    s = scenario.sensors
    sensors = SensorParams(
        origin=origin,
        pose_rate_hz=s.gnss.rate_hz,
        gnss_noise_std_m=s.gnss.noise_std_m,
        gnss_bias_walk_m_per_sqrt_s=s.gnss.bias_walk_m_per_sqrt_s,
        heading_noise_std_deg=s.gnss.heading_noise_std_deg,
        twist_rate_hz=s.velocity.rate_hz,
        velocity_noise_std_mps=s.velocity.noise_std_mps,
        yaw_rate_noise_std_rps=s.velocity.yaw_rate_noise_std_rps,
        drop_probability=s.drop_probability,
        dropouts=tuple((d.topic, d.start_s, d.end_s) for d in s.dropouts if not d.frozen),
        freezes=tuple((d.topic, d.start_s, d.end_s) for d in s.dropouts if d.frozen),
        signs=scenario.interface,
        faults=tuple((f.topic, f.start_s, f.end_s, f.kind, f.size) for f in s.faults),
    )
    fusion = FusionParams(
        position_std_m=max(s.gnss.noise_std_m, 0.05),
        heading_std_rad=max(math.radians(s.gnss.heading_noise_std_deg), 1e-3),
        velocity_std_mps=max(s.velocity.noise_std_mps, 0.01),
        yaw_rate_std_rps=max(s.velocity.yaw_rate_noise_std_rps, 1e-3),
        gnss_bias_walk_m_per_sqrt_s=s.gnss.bias_walk_m_per_sqrt_s,
    )
    pf = scenario.control.path_following
    follower = path_following_params(pf)
    sf = scenario.control.safety
    safety_params = SafetyFilterParams(
        alpha_per_s=sf.alpha_per_s,
        surge_min_mps=sf.surge_min_mps,
        surge_max_mps=sf.surge_max_mps,
        yaw_rate_max_rps=sf.yaw_rate_max_rps,
        disturbance_bound_mps=sf.disturbance_bound_mps,
    )
    inflation = hull_radius_about(np.array(pf.eps_m), v.length_m, v.width_m) + sf.margin_m
    keep_out = KeepOut(sf.axis_ratio, inflation)
    il = scenario.control.inner_loop
    nominal = NominalModel(
        il.nominal_mass_kg,
        il.nominal_surge_drag_nspm,
        il.nominal_yaw_inertia_kgm2,
        il.nominal_yaw_drag_nmsprad,
        v.force_limit,
    )
    p = scenario.perception
    perception = perception or p.kind
    if perception not in PERCEPTION_MODES:
        raise UnknownNameError(
            f"--perception: expected one of {', '.join(PERCEPTION_MODES)}, got {perception!r}"
        )
    camera = CameraParams(
        p.camera.width_px,
        p.camera.height_px,
        p.camera.hfov_deg,
        p.camera.rate_hz,
        p.camera.mount_m,
        p.camera.pitch_deg,
    )
    seeing: tuple[Node[Any], ...]
    if perception == "camera":
        camera_faults = [d for d in s.dropouts if d.topic == CAMERA]
        detector = (
            OracleDetector(noise_px=0.0)
            if p.detector == "oracle-boxes"
            else make_detector(p.detector, camera=camera)
        )
        seeing = (
            CameraNode(
                camera,
                tuple((d.start_s, d.end_s) for d in camera_faults if not d.frozen),
                tuple((d.start_s, d.end_s) for d in camera_faults if d.frozen),
            ),
            CameraPerceptionNode(detector, camera, search_every=p.search_every),
            MapNode(
                CAMERA_MAP_FORGET_S,
                gain=CAMERA_MAP_GAIN,
                gate_fraction=CAMERA_MAP_GATE,
                shrink_gain=CAMERA_MAP_SHRINK_GAIN,
                velocity_min_range_m=CAMERA_MAP_VELOCITY_MIN_RANGE_M,
            ),
        )
    else:
        seeing = (
            OraclePerceptionNode(
                OracleParams(p.range_m, math.radians(p.fov_deg), p.noise_std_m), p.rate_hz
            ),
            MapNode(),
        )
    mission = mission_plan(scenario)
    safety = SafetyNode(safety_params, follower, keep_out, pf.rate_hz, safe_speed=sf.safe_speed)
    pl = scenario.control.planner
    planner = SplinePlanner(planner_params(pl, wall_clock)) if pl.kind == "spline" else None
    planning = PathPlannerNode(
        mission,
        follower,
        planner,
        replanning_params(pl),
        arrival_params(pf),
        keep_out,
        pf.rate_hz,
    )
    nodes: tuple[Node[Any], ...] = (
        TrafficNode(true_obstacles(scenario)),
        VesselSimNode(vessel, env_params, start, signs=scenario.interface),
        SensorsNode(sensors),
        FusionNode(origin, fusion, pf.rate_hz, scenario.interface),
        *seeing,
        planning,
        PathFollowerNode(follower, berthing_params(pf), pf.rate_hz),
        safety,
        InnerLoopNode(make_inner_loop(il.kind, nominal), il.rate_hz, scenario.interface),
    )
    return Graph(nodes, vessel, follower, safety, mission, scenario.interface, keep_out)


def path_following_params(pf: PathFollowing) -> PathFollowingParams:
    """Eq. 8-12's control point and gains from ``control.path_following``."""
    return PathFollowingParams(pf.eps_m[0], pf.eps_m[1], pf.kp, pf.k_e)


def berthing_params(pf: PathFollowing) -> BerthingParams:
    """The turn on the spot at the berth from ``control.path_following``."""
    return BerthingParams(pf.berth_turn_gain_per_s, pf.berth_max_turn_rate_rps)


def arrival_params(pf: PathFollowing) -> ArrivalParams:
    """When the berth counts as reached, from ``control.path_following``."""
    return ArrivalParams(pf.berth_speed_mps, math.radians(pf.berth_heading_tolerance_deg))


def planner_params(pl: Planner, wall_clock: bool = False) -> PlannerParams:
    """The NLP's shape and limits from ``control.planner``; ``max_solve_s`` only on the wall
    clock (see :func:`build_graph`)."""
    return PlannerParams(
        degree=pl.degree,
        intervals=pl.intervals,
        max_speed_mps=pl.max_speed_mps,
        max_accel_mps2=pl.max_accel_mps2,
        samples_per_interval=pl.samples_per_interval,
        max_iterations=pl.max_iterations,
        tolerance=pl.tolerance,
        route_clearance_factor=pl.route_clearance_factor,
        max_solve_s=pl.max_solve_s if wall_clock else None,
    )


def replanning_params(pl: Planner) -> ReplanningParams:
    """When and how to replan, from ``control.planner``."""
    return ReplanningParams(
        horizon_m=pl.horizon_m,
        safety_distance_m=pl.safety_distance_m,
        max_obstacles=pl.max_obstacles,
        obstacle_reach_factor=pl.obstacle_reach_factor,
        moved_m=pl.moved_m,
        renew_fraction=pl.renew_fraction,
        retry_s=pl.retry_s,
        start_margin_m=pl.start_margin_m,
        goal_clearance_m=pl.goal_clearance_m,
        shorter_fraction=pl.shorter_fraction,
    )


def mission_plan(scenario: Scenario) -> MissionPlan:
    """The scenario's waypoints, and for a berth two approach points on its axis, then the berth.

    Approach points at ``approach_m`` and half that out along the berth's axis make the last
    two legs straight along it, so the vessel comes in along the berth and ends on its heading.
    """
    m = scenario.mission
    points = [(w.east_m, w.north_m) for w in m.waypoints]
    radii = [m.goal_radius_m] * len(points)
    speeds = [m.cruise_speed_mps] * len(points)
    berth_yaw = None
    if m.berth is not None:
        b = m.berth
        berth_yaw = yaw_from_heading_deg(b.heading_deg)
        ux, uy = math.cos(berth_yaw), math.sin(berth_yaw)
        for out in (b.approach_m, b.approach_m / 2.0):
            points.append((b.east_m - ux * out, b.north_m - uy * out))
            radii.append(min(m.goal_radius_m, b.approach_m / 5.0))
        speeds += [m.cruise_speed_mps, b.speed_mps]
        points.append((b.east_m, b.north_m))
        radii.append(b.goal_radius_m)
        speeds.append(b.speed_mps)
    stop_at = [False] * (len(points) - 1) + [True]
    return MissionPlan(tuple(points), tuple(stop_at), tuple(speeds), tuple(radii), berth_yaw)
