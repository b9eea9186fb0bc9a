"""The node graph of the report's Fig. 5, built from a validated scenario.

    traffic ─┐                      (simulator side: replaced by Njord's or a real vessel)
    vessel_sim ─ /sim/ground_truth ─ sensors ─ /nav/pose, /nav/twist
                                                  │
    sensor_fusion ─ /seahelm/state ─┬─ obstacle_map ─ /seahelm/obstacles ─┐
    perception ─ /seahelm/detections┘                                     │
    path_planner ─ /seahelm/path ─ path_follower ─ /seahelm/cmd_vel_nominal ─ safety_control
    safety_control ─ /seahelm/cmd_vel ─ inner_loop
                                                                  /force_control ─ vessel_sim

The algorithms' parameters come from :mod:`seahelm.parameters` (one builder each), where
scenario units become internal ones; headings in degrees clockwise from north become yaw in
radians counter-clockwise from east here and there.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from seahelm.control.path_following import PathFollowingParams
from seahelm.errors import lookup
from seahelm.geometry import yaw_from_heading_deg
from seahelm.interface import BoundarySigns
from seahelm.messages import Obstacle
from seahelm.nodes import camera_topic
from seahelm.nodes.camera_perception import CameraPerceptionNode
from seahelm.nodes.control import InnerLoopNode, SafetyNode
from seahelm.nodes.fusion import FusionNode
from seahelm.nodes.path_follower import PathFollowerNode
from seahelm.nodes.path_planner import PathPlannerNode
from seahelm.nodes.perception import MapNode, OraclePerceptionNode
from seahelm.nodes.simulator import CameraNode, SensorsNode, TrafficNode, VesselSimNode
from seahelm.parameters import (
    arrival_params,
    berthing_params,
    cameras_params,
    detector_misses,
    environment_params,
    forced_failures,
    fusion_params,
    geodetic_origin,
    inner_loop_controller,
    map_params,
    oracle_params,
    path_following_params,
    planner_params,
    replanning_params,
    safety_filter_params,
    sensor_params,
    traffic_targets,
    vessel_params,
)
from seahelm.perception.detector import make_detector
from seahelm.planning.keep_out import KeepOut, hull_radius_about
from seahelm.planning.mission import MissionPlan
from seahelm.planning.spline_planner import SplinePlanner
from seahelm.runtime.node import Node
from seahelm.scenario import Scenario
from seahelm.sim.vessel import VesselParams, VesselState

__all__ = ["PERCEPTION", "Graph", "build_graph", "true_obstacles"]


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
    """The other boats at t = 0."""
    return tuple(t.start for t in traffic_targets(scenario.obstacles))


def build_graph(
    scenario: Scenario, perception: str | None = None, wall_clock: bool = False
) -> Graph:
    """Every node of the closed loop for ``scenario``, simulator first.

    ``wall_clock``: the nodes step on the wall clock (running free), so a planner solve is
    bounded by ``control.planner.max_solve_s`` of wall time; in simulated time it is bounded by
    iterations only, and a run gives the same result on any machine under any load.
    """
    v = scenario.vessel
    vessel = vessel_params(v)
    yaw = yaw_from_heading_deg(v.start.heading_deg)
    start = VesselState(v.start.east_m, v.start.north_m, yaw, v.start.surge_mps, 0.0, 0.0)
    origin = geodetic_origin(scenario.origin)
    s = scenario.sensors
    pf = scenario.control.path_following
    follower = path_following_params(pf)
    sf = scenario.control.safety
    inflation = hull_radius_about(np.array(pf.eps_m), v.length_m, v.width_m) + sf.margin_m
    keep_out = KeepOut(sf.axis_ratio, inflation)
    il = scenario.control.inner_loop
    seeing = lookup(PERCEPTION, perception or scenario.perception.kind, "--perception")(scenario)
    mission = mission_plan(scenario)
    safety = SafetyNode(
        safety_filter_params(sf), follower, keep_out, pf.rate_hz, safe_speed=sf.safe_speed
    )
    pl = scenario.control.planner
    planner = SplinePlanner(planner_params(pl, wall_clock)) if pl.kind == "spline" else None
    planning = PathPlannerNode(
        mission,
        follower,
        planner,
        replanning_params(pl, sf, v, scenario.colreg),
        arrival_params(pf),
        keep_out,
        pf.rate_hz,
        forced_failures=forced_failures(pl),
    )
    nodes: tuple[Node[Any], ...] = (
        TrafficNode(traffic_targets(scenario.obstacles)),
        VesselSimNode(
            vessel, environment_params(scenario.environment), start, signs=scenario.interface
        ),
        SensorsNode(sensor_params(s, origin, scenario.interface)),
        FusionNode(origin, fusion_params(scenario.fusion, s), pf.rate_hz, scenario.interface),
        *seeing,
        planning,
        PathFollowerNode(follower, berthing_params(pf), pf.rate_hz),
        safety,
        InnerLoopNode(inner_loop_controller(il, v), il.rate_hz, scenario.interface),
    )
    return Graph(nodes, vessel, follower, safety, mission, scenario.interface, keep_out)


def _oracle_perception(scenario: Scenario) -> tuple[Node[Any], ...]:
    """Ground-truth rectangles within range and field of view, and their map."""
    p = scenario.perception
    return (
        OraclePerceptionNode(oracle_params(p), p.rate_hz, detector_misses(p)),
        MapNode(map_params(p.advanced.oracle_map), p.advanced.oracle_map.rate_hz),
    )


def _camera_perception(scenario: Scenario) -> tuple[Node[Any], ...]:
    """The simulated cameras, the camera pipeline (report III) on each and their map."""
    p = scenario.perception
    cameras = cameras_params(p)
    topics = {camera_topic(name) for name in cameras}
    camera_faults = [d for d in scenario.sensors.dropouts if d.topic in topics]
    # the cameras differ in their yaw only: one detector searches the same rows in each
    detector = make_detector(p.detector, camera=next(iter(cameras.values())))
    return (
        CameraNode(
            cameras,
            tuple((d.topic, d.start_s, d.end_s) for d in camera_faults if not d.frozen),
            tuple((d.topic, d.start_s, d.end_s) for d in camera_faults if d.frozen),
        ),
        CameraPerceptionNode(
            detector, cameras, search_every=p.search_every, misses=detector_misses(p)
        ),
        MapNode(map_params(p.advanced.camera_map), p.advanced.camera_map.rate_hz),
    )


#: how each perception kind (schema.perception.PerceptionKind) sees: its nodes, from the
#: camera or the truth to /seahelm/obstacles
PERCEPTION: dict[str, Callable[[Scenario], tuple[Node[Any], ...]]] = {
    "oracle": _oracle_perception,
    "camera": _camera_perception,
}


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
