"""Each algorithm's parameters, built from its validated scenario section: one builder each.

The scenario's sections (:mod:`seahelm.schema`) hold every default; the parameter dataclasses
of the algorithms hold none, so a value reaches an algorithm only through a builder here. This
is where scenario units become internal ones: headings and angles in degrees become radians.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from pydantic import BaseModel

from seahelm.avoidability import Avoidability
from seahelm.colreg.encounter import EntryCriteria
from seahelm.colreg.thresholds import ColregThresholds
from seahelm.control.berthing import BerthingParams
from seahelm.control.inner_loop import InnerLoopController, NominalModel
from seahelm.control.inner_loop_registry import make_inner_loop
from seahelm.control.path_following import PathFollowingParams
from seahelm.control.safety_filter import SafetyFilterParams
from seahelm.estimation.ekf import FusionParams
from seahelm.geometry import GeodeticOrigin, yaw_from_heading_deg
from seahelm.interface import CAMERA_YAW_DEG, BoundarySigns, CameraName
from seahelm.messages import Obstacle
from seahelm.nodes.simulator import SensorParams
from seahelm.perception.camera_model import CameraParams
from seahelm.perception.obstacle_map import MapParams
from seahelm.perception.oracle import OracleParams
from seahelm.planning.colreg_manoeuvres import ColregPlanning
from seahelm.planning.escape import EscapeLimits, EscapeSearch
from seahelm.planning.mission import ArrivalParams
from seahelm.planning.replanning import ReplanningParams
from seahelm.planning.spline_planner import PlannerParams
from seahelm.scenario import PathFollowing
from seahelm.schema.colreg import Colreg
from seahelm.schema.control import InnerLoop, Safety
from seahelm.schema.fusion import (
    FOLLOW_FLOOR_HEADING_RAD,
    FOLLOW_FLOOR_POSITION_M,
    FOLLOW_FLOOR_VELOCITY_MPS,
    FOLLOW_FLOOR_YAW_RATE_RPS,
    Fusion,
)
from seahelm.schema.perception import Camera, ObstacleMapTuning, Perception
from seahelm.schema.planning import Planner
from seahelm.schema.sensors import Sensors
from seahelm.schema.world import Environment, ObstacleSpec, Origin, Vessel
from seahelm.sim.environment import EnvironmentParams
from seahelm.sim.traffic import Manoeuvre, Target
from seahelm.sim.vessel import VesselParams

__all__ = [
    "arrival_params",
    "avoidability",
    "berthing_params",
    "camera_params",
    "cameras_params",
    "colreg_planning",
    "colreg_thresholds",
    "detector_misses",
    "environment_params",
    "forced_failures",
    "fusion_params",
    "geodetic_origin",
    "inner_loop_controller",
    "map_params",
    "nominal_model",
    "oracle_params",
    "path_following_params",
    "planner_params",
    "replanning_params",
    "safety_filter_params",
    "sensor_params",
    "traffic_targets",
    "vessel_params",
]


def vessel_params(v: Vessel) -> VesselParams:
    return VesselParams(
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


def environment_params(env: Environment) -> EnvironmentParams:
    return EnvironmentParams(
        env.current.east_mps, env.current.north_mps, env.gusts.std_n, env.gusts.time_constant_s
    )


def traffic_targets(obstacles: tuple[ObstacleSpec, ...]) -> tuple[Target, ...]:
    """The other boats (scenario: ``obstacles``), numbered in file order, for the traffic."""
    return tuple(
        Target(
            Obstacle(
                i,
                o.east_m,
                o.north_m,
                yaw_from_heading_deg(o.heading_deg),
                o.length_m,
                o.width_m,
                o.velocity.east_mps,
                o.velocity.north_mps,
            ),
            tuple(
                Manoeuvre(*m.window_s, yaw_from_heading_deg(m.heading_deg), m.speed_mps)
                for m in o.manoeuvres
            ),
        )
        for i, o in enumerate(obstacles)
    )


def geodetic_origin(o: Origin) -> GeodeticOrigin:
    return GeodeticOrigin(o.latitude_deg, o.longitude_deg, o.altitude_m)


def sensor_params(s: Sensors, origin: GeodeticOrigin, signs: BoundarySigns) -> SensorParams:
    """The simulated GNSS and velocity sensors; a frozen dropout repeats the last message."""
    return SensorParams(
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
        signs=signs,
        faults=tuple((f.topic, f.start_s, f.end_s, f.kind, f.size) for f in s.faults),
    )


def fusion_params(f: Fusion, sensors: Sensors) -> FusionParams:
    """The filter's noise model: each ``fusion`` field set, or the simulated sensor's figure
    (``sensors``), at least its ``FOLLOW_FLOOR_*``, where the field is left out."""
    g, v, a = sensors.gnss, sensors.velocity, f.advanced
    return FusionParams(
        position_std_m=_given(f.position_std_m, max(g.noise_std_m, FOLLOW_FLOOR_POSITION_M)),
        heading_std_rad=math.radians(f.heading_std_deg)
        if f.heading_std_deg is not None
        else max(math.radians(g.heading_noise_std_deg), FOLLOW_FLOOR_HEADING_RAD),
        velocity_std_mps=_given(
            f.velocity_std_mps, max(v.noise_std_mps, FOLLOW_FLOOR_VELOCITY_MPS)
        ),
        yaw_rate_std_rps=_given(
            f.yaw_rate_std_rps, max(v.yaw_rate_noise_std_rps, FOLLOW_FLOOR_YAW_RATE_RPS)
        ),
        jerk_std_mps3=a.jerk_std_mps3,
        yaw_accel_std_rps2=a.yaw_accel_std_rps2,
        accel_time_constant_s=a.accel_time_constant_s,
        yaw_rate_time_constant_s=a.yaw_rate_time_constant_s,
        gnss_bias_walk_m_per_sqrt_s=_given(f.gnss_bias_walk_m_per_sqrt_s, g.bias_walk_m_per_sqrt_s),
        initial_velocity_std_mps=a.initial_velocity_std_mps,
        initial_accel_std_mps2=a.initial_accel_std_mps2,
        initial_yaw_rate_std_rps=a.initial_yaw_rate_std_rps,
        gate_probability=a.gate_probability,
        max_consecutive_rejections=a.max_consecutive_rejections,
        max_gap_s=a.max_gap_s,
    )


def _given(value: float | None, otherwise: float) -> float:
    return otherwise if value is None else value


def safety_filter_params(sf: Safety) -> SafetyFilterParams:
    return SafetyFilterParams(
        alpha_per_s=sf.alpha_per_s,
        surge_min_mps=sf.surge_min_mps,
        surge_max_mps=sf.surge_max_mps,
        yaw_rate_max_rps=sf.yaw_rate_max_rps,
        disturbance_bound_mps=sf.disturbance_bound_mps,
        slack_weight=sf.advanced.slack_weight,
        active_tolerance=sf.advanced.active_tolerance,
    )


def nominal_model(il: InnerLoop, v: Vessel) -> NominalModel:
    """The hull the inner loop is tuned on; it knows the true force limit."""
    return NominalModel(
        il.nominal_mass_kg,
        il.nominal_surge_drag_nspm,
        il.nominal_yaw_inertia_kgm2,
        il.nominal_yaw_drag_nmsprad,
        v.force_limit,
    )


def inner_loop_controller(il: InnerLoop, v: Vessel) -> InnerLoopController[Any]:
    """The controller of kind ``il.kind`` with that kind's tuning (``il.mrac`` or ``il.pi``)."""
    tuning: BaseModel = getattr(il, il.kind)
    return make_inner_loop(il.kind, nominal_model(il, v), **tuning.model_dump())


def camera_params(c: Camera, name: CameraName = "Front") -> CameraParams:
    """The camera ``name`` (one of Njord's four): the section's camera with its mount turned
    about the hull centre's vertical axis by the camera's yaw (CAMERA_YAW_DEG), looking out."""
    yaw_deg = CAMERA_YAW_DEG[name]
    mount = c.mount_m
    if yaw_deg != 0.0:  # the front camera's mount as it is, to the last bit
        cy, sy = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
        mount = (cy * c.mount_m[0] - sy * c.mount_m[1], sy * c.mount_m[0] + cy * c.mount_m[1],
                 c.mount_m[2])  # fmt: skip
    return CameraParams(c.width_px, c.height_px, c.hfov_deg, c.rate_hz, mount, c.pitch_deg, yaw_deg)


def cameras_params(p: Perception) -> dict[str, CameraParams]:
    """Each chosen camera (``perception.cameras``, in that order) by name."""
    cameras: dict[str, CameraParams] = {name: camera_params(p.camera, name) for name in p.cameras}
    return cameras


def oracle_params(p: Perception) -> OracleParams:
    """Range, field of view and noise; one sector per chosen camera, about its axis."""
    axes = tuple(math.radians(CAMERA_YAW_DEG[name]) for name in p.cameras)
    return OracleParams(p.range_m, math.radians(p.fov_deg), p.noise_std_m, axes)


def detector_misses(p: Perception) -> tuple[tuple[float, float, float], ...]:
    """The detector-miss windows (start_s, end_s, probability) of ``perception.faults``."""
    return tuple((f.start_s, f.end_s, f.probability) for f in p.faults if f.kind == "miss")


def map_params(m: ObstacleMapTuning) -> MapParams:
    return MapParams(
        forget_after_s=m.forget_after_s,
        gain=m.gain,
        velocity_gain=m.velocity_gain,
        moving_min_mps=m.moving_min_mps,
        moving_min_age_s=m.moving_min_age_s,
        gate_fraction=m.gate_fraction,
        gate_min_m=m.gate_min_m,
        shrink_gain=m.shrink_gain,
        velocity_min_range_m=m.velocity_min_range_m,
    )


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


def forced_failures(pl: Planner) -> tuple[tuple[float, float], ...]:
    """The windows (start_s, end_s) of ``control.planner.faults``: every solve fails."""
    return tuple((f.start_s, f.end_s) for f in pl.faults if f.kind == "fail")


def replanning_params(
    pl: Planner, sf: Safety, v: Vessel, c: Colreg | None = None
) -> ReplanningParams:
    """When and how to replan, from ``control.planner``, the safety filter's bounds and the
    vessel (the emergency manoeuvre's limits: :func:`escape_search`); with the ``colreg``
    section, by the rules of the road (:func:`colreg_planning`) unless ``plan_by_rules`` is
    false."""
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
        escape=escape_search(pl, sf, v),
        colreg=colreg_planning(c, v, pl) if c is not None and c.plan_by_rules else None,
    )


def escape_limits(pl: Planner, sf: Safety, v: Vessel) -> EscapeLimits:
    """What the vessel can do: its top speed (the safety filter's surge bound, or the speed at
    which the hull's drag takes the whole thrust if lower), the planner's acceleration and the
    safety filter's yaw rate bound."""
    top = min(sf.surge_max_mps, v.force_limit / v.surge_drag_nspm)
    return EscapeLimits(top, pl.max_accel_mps2, sf.yaw_rate_max_rps)


def avoidability(pl: Planner, sf: Safety, v: Vessel, p: Perception) -> Avoidability:
    """The scoring of unavoidable encounters: the escapes' top speed and yaw rate, the whole
    thrust's acceleration of the hull at rest (optimistic: no added mass, no drag), the
    perception range."""
    return Avoidability(
        dataclasses.replace(escape_limits(pl, sf, v), accel_mps2=v.force_limit / v.mass_kg),
        p.range_m,
    )


def escape_search(pl: Planner, sf: Safety, v: Vessel) -> EscapeSearch:
    """The emergency manoeuvre's candidates from ``control.planner.emergency``."""
    e = pl.emergency
    return EscapeSearch(escape_limits(pl, sf, v), e.courses, e.speed_fractions, e.horizon_s)


def colreg_planning(c: Colreg, v: Vessel, pl: Planner) -> ColregPlanning:
    """Planning by the rules (seahelm.planning.colreg_manoeuvres) from the ``colreg`` section
    (the overtaking speed capped below the planner's top speed, ``max_speed_mps``)."""
    return ColregPlanning(
        thresholds=colreg_thresholds(c),
        give_way_range_m=c.give_way_range_m,
        alterations_rad=tuple(math.radians(a) for a in c.alterations_deg),
        stand_on_speed_fractions=c.stand_on_speed_fractions,
        bow_block_s=c.bow_block_s,
        engage_tcpa_s=c.engage_tcpa_s,
        own_radius_m=0.5 * math.hypot(v.length_m, v.width_m),
        overtaking_speed_factor=c.overtaking_speed_factor,
        top_speed_mps=0.95 * pl.max_speed_mps,
        ends_within_s=c.ends_within_s,
    )


def colreg_thresholds(c: Colreg) -> ColregThresholds:
    """The COLREG evaluator's thresholds from the ``colreg`` section (degrees to radians)."""
    abaft = math.radians(90.0 + c.abaft_beam_deg)
    return ColregThresholds(
        entry_range_m=c.entry_range_m,
        stage3_range_m=c.stage3_range_m,
        stage4_range_m=c.stage4_range_m,
        preferred_passing_m=c.preferred_passing_m,
        min_passing_m=c.min_passing_m,
        near_miss_m=c.near_miss_m,
        collision_m=c.collision_m,
        horizon_s=c.horizon_s,
        manoeuvre_rad=math.radians(c.manoeuvre_deg),
        apparent_course_rad=math.radians(c.apparent_course_deg),
        detectable_course_rad=math.radians(c.detectable_course_deg),
        apparent_speed_change=c.apparent_speed_change,
        detectable_speed_change=c.detectable_speed_change,
        ahead_rad=math.radians(c.ahead_deg),
        near_miss_score=c.near_miss_score,
        underway_fraction=c.underway_fraction,
        target_min_speed_mps=c.target_min_speed_mps,
        criteria=EntryCriteria(
            overtaking_rad=math.radians(c.overtaking_deg),
            head_on_rad=math.radians(c.head_on_deg),
            crossing_rad=math.radians(c.crossing_deg),
            aft_sector_rad=(abaft, 2.0 * math.pi - abaft),
        ),
    )
