"""The built-in simulator as nodes behind the Njord/Gemini topics.

``VesselSimNode`` integrates the hull under ``/force_control`` (clamped to +-100 as Njord),
the current and the gusts, and publishes the truth on ``/sim/ground_truth``. ``SensorsNode``
turns the truth into ``/nav/pose`` (latitude, longitude, heading in degrees clockwise from
north) and ``/nav/twist`` with noise, bias, dropouts and freezes. ``TrafficNode`` moves the
other boats. A real vessel or the Njord simulator replaces these three nodes and nothing else.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from seahelm.geometry import GeodeticOrigin
from seahelm.interface import NJORD, BoundarySigns, body_force
from seahelm.messages import (
    CameraTruth,
    GeneralizedForce,
    Header,
    Image,
    Obstacle,
    ObstacleArray,
    Odometry,
    PoseStamped,
    TwistStamped,
)
from seahelm.nodes import (
    FORCE,
    GROUND_TRUTH,
    POSE,
    TRUE_OBSTACLES,
    TWIST,
    camera_topic,
    camera_truth_topic,
)
from seahelm.perception.camera_model import CameraParams
from seahelm.runtime.node import Inputs, Node, Step
from seahelm.sim.boat_model import BoatAppearance, random_appearance
from seahelm.sim.camera import render
from seahelm.sim.environment import EnvironmentParams, GustState, step_gusts
from seahelm.sim.sensors import (
    GnssBias,
    corrupt_pose,
    corrupt_twist,
    measure_pose,
    measure_twist,
    walk_bias,
)
from seahelm.sim.sky_and_sea import SceneParams, random_scene
from seahelm.sim.traffic import Leg, Target, draw_times, is_static, legs, obstacle_at
from seahelm.sim.vessel import VesselParams, VesselState, clamp_force, step_vessel

__all__ = ["CameraNode", "SensorParams", "SensorsNode", "TrafficNode", "VesselSimNode"]


def _odometry(t_s: float, s: VesselState, ax: float = 0.0, ay: float = 0.0) -> Odometry:
    return Odometry(
        t_s, s.x_world_m, s.y_world_m, s.yaw_rad, s.surge_mps, s.sway_mps, s.yaw_rate_rps, ax, ay
    )


@dataclass(slots=True)
class _VesselSimState:
    vessel: VesselState
    gust: GustState
    rng: np.random.Generator


class VesselSimNode(Node[_VesselSimState]):
    """Rigid-body physics of the own vessel (see seahelm.sim.vessel)."""

    def __init__(
        self,
        params: VesselParams,
        env: EnvironmentParams,
        start: VesselState,
        rate_hz: float = 20.0,
        signs: BoundarySigns = NJORD,
    ) -> None:
        self.name = "vessel_sim"
        self.signs = signs
        self.rate_hz = rate_hz
        self.inputs = {FORCE: GeneralizedForce}
        self.optional_inputs = frozenset({FORCE})
        self.outputs = {GROUND_TRUTH: Odometry}
        self.params, self.env, self.start = params, env, start

    def initial_state(self, rng: np.random.Generator) -> _VesselSimState:
        return _VesselSimState(self.start, GustState(), rng)

    def step(self, t_s: float, state: _VesselSimState, inputs: Inputs) -> Step[_VesselSimState]:
        dt = 1.0 / self.rate_hz
        if t_s == 0.0:  # publish the initial pose before moving
            return Step(state, {GROUND_TRUTH: _odometry(t_s, state.vessel)})
        cmd: GeneralizedForce | None = inputs.last(FORCE)
        limit = self.params.force_limit
        surge, sway, yaw = body_force(cmd, self.signs) if cmd else (0.0, 0.0, 0.0)
        fx, fy, fn = (clamp_force(f, limit) for f in (surge, sway, yaw))
        s = state.vessel
        c, sn = math.cos(s.yaw_rad), math.sin(s.yaw_rad)
        g = state.gust
        gx, gy = c * g.east_n + sn * g.north_n, -sn * g.east_n + c * g.north_n
        new = step_vessel(
            s,
            fx + gx,
            fy + gy,
            fn,
            dt,
            self.params,
            self.env.current_east_mps,
            self.env.current_north_mps,
        )
        ax = (
            math.cos(new.yaw_rad) * new.surge_mps
            - math.sin(new.yaw_rad) * new.sway_mps
            - (c * s.surge_mps - sn * s.sway_mps)
        ) / dt
        ay = (
            math.sin(new.yaw_rad) * new.surge_mps
            + math.cos(new.yaw_rad) * new.sway_mps
            - (sn * s.surge_mps + c * s.sway_mps)
        ) / dt
        state.vessel = new
        state.gust = step_gusts(g, dt, self.env, state.rng)
        return Step(state, {GROUND_TRUTH: _odometry(t_s, new, ax, ay)})


@dataclass(frozen=True, slots=True)
class SensorParams:
    """The simulated sensors (scenario: ``sensors``): rates [Hz], noise, dropout windows
    (topic, start_s, end_s), freezes (the last message again under new stamps), faults
    (topic, start_s, end_s, kind, size) and the signs of ``/nav/twist``."""

    origin: GeodeticOrigin
    pose_rate_hz: float
    gnss_noise_std_m: float
    gnss_bias_walk_m_per_sqrt_s: float
    heading_noise_std_deg: float
    twist_rate_hz: float
    velocity_noise_std_mps: float
    yaw_rate_noise_std_rps: float
    drop_probability: float
    dropouts: tuple[tuple[str, float, float], ...]
    freezes: tuple[tuple[str, float, float], ...]
    signs: BoundarySigns
    faults: tuple[tuple[str, float, float, str, float], ...]


def _within(windows: tuple[tuple[str, float, float], ...], topic: str, t_s: float) -> bool:
    """Whether ``t_s`` lies in one of the (topic, start_s, end_s) ``windows`` of ``topic``."""
    return any(tp == topic and t0 <= t_s < t1 for tp, t0, t1 in windows)


@dataclass(slots=True)
class _SensorsState:
    bias: GnssBias
    next_pose_s: float
    next_twist_s: float
    rng: np.random.Generator
    last: dict[str, PoseStamped | TwistStamped] = field(default_factory=dict)  # what freezes


class SensorsNode(Node[_SensorsState]):
    """GNSS/heading on ``/nav/pose`` and body twist on ``/nav/twist``, as Gemini publishes."""

    def __init__(self, params: SensorParams, rate_hz: float = 20.0) -> None:
        self.name = "sensors"
        self.rate_hz = rate_hz
        self.inputs = {GROUND_TRUTH: Odometry}
        self.outputs = {POSE: PoseStamped, TWIST: TwistStamped}
        self.params = params

    def initial_state(self, rng: np.random.Generator) -> _SensorsState:
        return _SensorsState(GnssBias(), 0.0, 0.0, rng)

    def _dropped(self, topic: str, t_s: float, rng: np.random.Generator) -> bool:
        if _within(self.params.dropouts, topic, t_s):
            return True
        return self.params.drop_probability > 0.0 and rng.random() < self.params.drop_probability

    def _fault(self, topic: str, t_s: float) -> tuple[str, float] | None:
        """The (kind, size) of the fault injected on ``topic`` at ``t_s``, if any."""
        for tp, t0, t1, kind, size in self.params.faults:
            if tp == topic and t0 <= t_s < t1:
                return kind, size
        return None

    def _publish(
        self, topic: str, msg: PoseStamped | TwistStamped, t_s: float, state: _SensorsState
    ) -> PoseStamped | TwistStamped | None:
        """What goes out on ``topic``: ``msg``, nothing (a dropout), or inside a freeze the
        last message sent before it under the new stamp (a receiver that hangs on its last fix)."""
        last = state.last.get(topic)
        if last is not None and _within(self.params.freezes, topic, t_s):
            msg = replace(last, header=msg.header)
        if self._dropped(topic, t_s, state.rng):
            return None
        state.last[topic] = msg
        return msg

    def step(self, t_s: float, state: _SensorsState, inputs: Inputs) -> Step[_SensorsState]:
        p = self.params
        truth_msg: Odometry | None = inputs.last(GROUND_TRUTH)
        if truth_msg is None:
            return Step(state)
        truth = VesselState(
            truth_msg.x_world_m,
            truth_msg.y_world_m,
            truth_msg.yaw_rad,
            truth_msg.surge_mps,
            truth_msg.sway_mps,
            truth_msg.yaw_rate_rps,
        )
        rng = state.rng
        out: dict[str, object] = {}
        eps = 1e-9
        if t_s + eps >= state.next_pose_s:
            state.next_pose_s += 1.0 / p.pose_rate_hz
            state.bias = walk_bias(
                state.bias, 1.0 / p.pose_rate_hz, p.gnss_bias_walk_m_per_sqrt_s, rng
            )
            pose = measure_pose(
                t_s, truth, state.bias, p.origin, p.gnss_noise_std_m, p.heading_noise_std_deg, rng
            )
            if (fault := self._fault(POSE, t_s)) is not None:
                pose = corrupt_pose(pose, *fault, p.origin, rng)
            if (sent := self._publish(POSE, pose, t_s, state)) is not None:
                out[POSE] = sent
        if t_s + eps >= state.next_twist_s:
            state.next_twist_s += 1.0 / p.twist_rate_hz
            twist = measure_twist(
                t_s, truth, p.velocity_noise_std_mps, p.yaw_rate_noise_std_rps, rng, p.signs
            )
            if (fault := self._fault(TWIST, t_s)) is not None:
                twist = corrupt_twist(twist, *fault, rng)
            if (sent := self._publish(TWIST, twist, t_s, state)) is not None:
                out[TWIST] = sent
        return Step(state, out)


class TrafficNode(Node[tuple[tuple[Leg, ...], ...]]):
    """The other boats, on straight legs changed by their manoeuvres (seahelm.sim.traffic);
    publishes the true rectangles with their current velocity and yaw. The state is each
    boat's legs, its manoeuvre times drawn from the node's generator."""

    def __init__(self, targets: tuple[Target, ...], rate_hz: float = 10.0) -> None:
        self.name = "traffic"
        self.rate_hz = rate_hz
        self.inputs = {}
        self.outputs = {TRUE_OBSTACLES: ObstacleArray}
        self.targets = targets
        self.obstacles = tuple(t.start for t in targets)
        self.static = all(is_static(t) for t in targets)

    def initial_state(self, rng: np.random.Generator) -> tuple[tuple[Leg, ...], ...]:
        return tuple(legs(t, draw_times(t, rng)) for t in self.targets)

    def step(
        self, t_s: float, state: tuple[tuple[Leg, ...], ...], inputs: Inputs
    ) -> Step[tuple[tuple[Leg, ...], ...]]:
        if self.static:
            # the same tuple every time: subscribers may cache what they derive from it
            return Step(state, {TRUE_OBSTACLES: ObstacleArray(t_s, self.obstacles)})
        moved = tuple(obstacle_at(boat, t_s) for boat in state)
        return Step(state, {TRUE_OBSTACLES: ObstacleArray(t_s, moved)})


@dataclass(slots=True)
class _CameraState:
    scene: SceneParams
    rng: np.random.Generator
    appearances: dict[int, BoatAppearance]
    frame_index: int = 0
    #: per camera, the frame a frozen driver repeats
    last: dict[str, tuple[Image, CameraTruth]] = field(default_factory=dict)


class CameraNode(Node[_CameraState]):
    """Njord's cameras (``cameras``: name -> camera, seahelm.interface.CAMERA_NAMES): renders
    each one's view of the true scene from the true pose (seahelm.sim.camera) on
    ``/optical/NAME/image_raw``, with its truth (seahelm.nodes.camera_truth_topic). One
    world: the cameras share the sky, the sea and each boat's look, and take their frames
    together.

    ``dropouts``: (topic, start_s, end_s) windows without frames on a camera's image topic (a
    camera or its driver gone quiet); ``freezes``: windows in which that camera's last frame
    before is sent again, pixels and truth, under new stamps (a hung driver). The frame count
    goes on, so the sea moves on as in the frames that were not rendered.
    """

    def __init__(
        self,
        cameras: Mapping[str, CameraParams],
        dropouts: tuple[tuple[str, float, float], ...] = (),
        freezes: tuple[tuple[str, float, float], ...] = (),
    ) -> None:
        rates = {p.rate_hz for p in cameras.values()}
        if len(rates) != 1:
            raise ValueError(f"expected one or more cameras at one rate, got rates {rates}")
        self.name = "camera"
        self.rate_hz = rates.pop()
        self.inputs = {GROUND_TRUTH: Odometry, TRUE_OBSTACLES: ObstacleArray}
        self.outputs = {}
        for name in cameras:
            self.outputs[camera_topic(name)] = Image
            self.outputs[camera_truth_topic(name)] = CameraTruth
        self.cameras = dict(cameras)
        self.dropouts = dropouts
        self.freezes = freezes

    def initial_state(self, rng: np.random.Generator) -> _CameraState:
        return _CameraState(random_scene(rng), rng, {})

    def step(self, t_s: float, state: _CameraState, inputs: Inputs) -> Step[_CameraState]:
        own: Odometry | None = inputs.last(GROUND_TRUTH)
        truth: ObstacleArray | None = inputs.last(TRUE_OBSTACLES)
        if own is None or truth is None:
            return Step(state)
        for o in truth.obstacles:  # each boat keeps the look it was first given
            if o.id not in state.appearances:
                state.appearances[o.id] = random_appearance(state.rng)
        boats = [(o, state.appearances[o.id]) for o in truth.obstacles]
        out: dict[str, object] = {}
        for name in self.cameras:
            topic = camera_topic(name)
            if _within(self.dropouts, topic, t_s):
                continue
            last = state.last.get(name)
            if last is not None and _within(self.freezes, topic, t_s):
                image, gt = last
                header = replace(image.header, stamp_s=t_s)
                out[topic] = replace(image, header=header)
                out[camera_truth_topic(name)] = replace(gt, stamp_s=t_s)
                continue
            image, gt = self._frame(t_s, name, own, boats, state)
            state.last[name] = (image, gt)
            out[topic], out[camera_truth_topic(name)] = image, gt
        state.frame_index += 1
        return Step(state, out)

    def _frame(
        self,
        t_s: float,
        name: str,
        own: Odometry,
        boats: list[tuple[Obstacle, BoatAppearance]],
        state: _CameraState,
    ) -> tuple[Image, CameraTruth]:
        """The camera ``name``'s frame at ``t_s`` and its truth."""
        frame = render(own, boats, self.cameras[name], state.scene, state.frame_index)
        h, w = frame.image.shape[:2]
        image = Image(Header(t_s, f"camera_{name.lower()}"), h, w, "bgr8", frame.image)
        gt = CameraTruth(
            t_s,
            tuple(int(i) for i in frame.ids),
            frame.boxes,
            frame.footprints_world_m,
            frame.distance_m,
        )
        return image, gt
