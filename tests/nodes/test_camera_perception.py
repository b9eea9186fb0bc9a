"""The camera perception node between its topics: one output per frame, none for a frame it
has no pose for or has seen already, the detector on one frame in ``search_every`` until a
boat is ranged."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from seahelm.messages import CameraTruth, Header, Image, Obstacle, ObstacleArray, Odometry
from seahelm.nodes import (
    CAMERA,
    CAMERA_DETECTIONS,
    CAMERA_TRUTH,
    DETECTIONS,
    GROUND_TRUTH,
    STATE,
    TRUE_OBSTACLES,
    camera_topic,
    camera_truth_topic,
)
from seahelm.nodes.camera_perception import CameraPerceptionNode
from seahelm.nodes.simulator import CameraNode
from seahelm.parameters import cameras_params
from seahelm.perception.camera_model import CameraParams, camera_pose
from seahelm.perception.detector import OracleDetector, make_detector
from seahelm.runtime.node import Inputs
from seahelm.schema.perception import Perception
from seahelm.sim.boat_model import random_appearance
from seahelm.sim.camera import render
from seahelm.sim.sky_and_sea import random_scene
from seahelm.sim.vessel import VesselState


class _Drive:
    """Frames of a boat 40 m ahead, rendered from a vessel moving east at 1 m/s, into a node."""

    def __init__(self, node: CameraPerceptionNode) -> None:
        rng = np.random.default_rng(0)
        self.params, self.scene = CameraParams(), random_scene(rng)
        self.boat = (Obstacle(1, 40.0, 0.0, 0.5 * math.pi, 10.0, 3.0), random_appearance(rng))
        self.node, self.state = node, node.initial_state(rng)
        self.image: Image | None = None

    def step(self, k: int, x_world_m: float, again: bool = False) -> dict[str, object]:
        """Frame ``k`` (or, ``again``, the last frame's pixels under frame ``k``'s stamp)."""
        t = k / self.params.rate_hz
        frame = render(VesselState(t, 0.0, 0.0, 1.0, 0.0, 0.0), [self.boat], self.params,
                       self.scene, k)  # fmt: skip
        pixels = self.image.data if again and self.image is not None else frame.image
        self.image = Image(Header(t, "camera_front"), self.params.height_px,
                           self.params.width_px, "bgr8", pixels.copy())  # fmt: skip
        truth = CameraTruth(t, (1,), frame.boxes, frame.footprints_world_m, frame.distance_m)
        est = Odometry(t, x_world_m, 0.0, 0.0, 1.0, 0.0, 0.0)
        latest = {CAMERA: self.image, STATE: est, CAMERA_TRUTH: truth}
        result = self.node.step(t, self.state, Inputs({CAMERA: (self.image,)}, latest))
        self.state = result.state
        return dict(result.outputs)

    def three_frames(self) -> None:
        """Frames 0-2 from the true poses, each one published."""
        for k in range(3):
            assert DETECTIONS in self.step(k, k / self.params.rate_hz)


def test_a_frame_without_a_finite_pose_is_skipped_and_the_tracks_wait() -> None:
    drive = _Drive(CameraPerceptionNode(OracleDetector(noise_px=0.0), CameraParams()))
    rate = drive.params.rate_hz
    drive.three_frames()
    before = drive.state.views["Front"].pipeline
    assert drive.step(3, math.nan) == {}  # nothing published, the pipeline as it was
    assert drive.state.views["Front"].pipeline is before
    out = drive.step(4, 4 / rate)
    assert CAMERA_DETECTIONS in out
    (seen,) = out[DETECTIONS].obstacles  # type: ignore[attr-defined]
    assert math.isfinite(seen.x_world_m) and abs(seen.y_world_m) < 5.0


def test_a_frame_with_the_last_frames_pixels_is_skipped() -> None:
    """A frozen driver: the vessel moved on, the image did not; nothing is published."""
    drive = _Drive(CameraPerceptionNode(OracleDetector(noise_px=0.0), CameraParams()))
    rate = drive.params.rate_hz
    drive.three_frames()
    before = drive.state.views["Front"].pipeline
    for k in (3, 4):
        assert drive.step(k, k / rate, again=True) == {}
    assert drive.state.views["Front"].pipeline is before
    assert DETECTIONS in drive.step(5, 5 / rate)


class _Counting(OracleDetector):
    """The true boxes, counting the frames it is asked to look at."""

    calls = 0

    def detect_truth(self, boxes, image_shape=None):  # type: ignore[no-untyped-def]
        self.calls += 1
        return super().detect_truth(boxes, image_shape)


def test_searching_the_detector_looks_at_one_frame_in_n_then_at_all_once_ranging() -> None:
    detector = _Counting(noise_px=0.0)
    drive = _Drive(CameraPerceptionNode(detector, CameraParams(), search_every=3))
    boxes, published = [], []
    for k in range(8):
        out = drive.step(k, k / drive.params.rate_hz)
        boxes.append(len(out[CAMERA_DETECTIONS].boxes_px))  # type: ignore[attr-defined]
        published.append(len(out[DETECTIONS].obstacles))  # type: ignore[attr-defined]
    # the boat's track is confirmed at its second detected frame (k = 3), no estimate from the
    # frames skipped before; from then on the detector looks at every frame
    assert boxes == [1, 0, 0, 1, 1, 1, 1, 1] and detector.calls == 6
    assert published == [0, 0, 0, 1, 1, 1, 1, 1]
    assert len(drive.state.views["Front"].pipeline.tracker.tracks) == 1


def test_in_a_miss_window_the_detectors_boxes_are_lost_before_tracking() -> None:
    """``perception.faults`` [1, 3) s with probability 1: frames 3-8 (stamps 1.0-2.67 s)
    track with no box and give no estimate; the boat is ranged again after the window."""
    detector = OracleDetector(noise_px=0.0)
    node = CameraPerceptionNode(detector, CameraParams(), misses=((1.0, 3.0, 1.0),))
    drive = _Drive(node)
    boxes, published = [], []
    for k in range(12):
        out = drive.step(k, k / drive.params.rate_hz)
        boxes.append(len(out[CAMERA_DETECTIONS].boxes_px))  # type: ignore[attr-defined]
        published.append(len(out[DETECTIONS].obstacles))  # type: ignore[attr-defined]
    assert boxes == [1, 1, 1, 0, 0, 0, 0, 0, 0, 1, 1, 1]
    assert published == [0, 1, 1, 0, 0, 0, 0, 0, 0, 0, 1, 1]


NJORD = CameraParams(width_px=1920, height_px=1080)  # Njord's cameras: 1920x1080, 100 deg


def _ranges(
    configured: CameraParams, rendered: CameraParams, boat: Obstacle, frames: int
) -> list[tuple[float, float]]:
    """(estimated, true) range of the boat's centre from the camera, one per published frame,
    of a node configured with ``configured`` that sees frames rendered by ``rendered`` from a
    vessel moving east at 1 m/s (true boxes)."""
    rng = np.random.default_rng(1)
    scene, looks = random_scene(rng), [(boat, random_appearance(rng))]
    node = CameraPerceptionNode(OracleDetector(noise_px=0.0), configured)
    state, out = node.initial_state(rng), []
    for k in range(frames):
        t = k / rendered.rate_hz
        frame = render(VesselState(t, 0.0, 0.0, 1.0, 0.0, 0.0), looks, rendered, scene, k)
        h, w = frame.image.shape[:2]
        image = Image(Header(t, "camera_front"), h, w, "bgr8", frame.image)
        truth = CameraTruth(t, (boat.id,), frame.boxes, frame.footprints_world_m, frame.distance_m)
        est = Odometry(t, t, 0.0, 0.0, 1.0, 0.0, 0.0)  # the true pose
        latest = {CAMERA: image, STATE: est, CAMERA_TRUTH: truth}
        result = node.step(t, state, Inputs({CAMERA: (image,)}, latest))
        state = result.state
        for ob in result.outputs[DETECTIONS].obstacles:  # type: ignore[attr-defined]
            x_c = frame.x_WC[:2]
            est = float(np.hypot(ob.x_world_m - x_c[0], ob.y_world_m - x_c[1]))
            out.append((est, float(np.hypot(boat.x_world_m - x_c[0], boat.y_world_m - x_c[1]))))
    return out


@pytest.mark.parametrize("configured", [NJORD, CameraParams()], ids=["1920x1080", "640x360"])
def test_a_1920x1080_frame_is_ranged_by_its_own_camera_matrix(configured: CameraParams) -> None:
    """A boat dead ahead, 60 m off, in Njord's 1920x1080 frames: ranged by its waterline within
    the tolerance of the 640x360 pipeline test (tests/perception/test_camera_pipeline.py), both
    by a node configured for that size and by one configured for 640x360 (the image's size, not
    the configured one, gives K)."""
    ranges = _ranges(configured, NJORD, Obstacle(2, 60.0, 0.0, 0.5 * math.pi, 10.0, 3.0), 12)
    assert len(ranges) >= 10  # one footprint per frame once the track is confirmed
    assert max(abs(r - t) / t for r, t in ranges) < 0.08


def test_a_boat_off_the_bow_in_frames_larger_than_configured_is_ranged() -> None:
    """Triangulation across frames (off the bow, parallax) with the image's K: the tolerance of
    the 640x360 pipeline test, for 1920x1080 frames into a node configured for 640x360."""
    boat = Obstacle(3, 50.0 * math.cos(0.3), 50.0 * math.sin(0.3), 0.8, 12.0, 4.0)
    ranges = _ranges(CameraParams(), NJORD, boat, 30)
    assert len(ranges) >= 15
    assert float(np.median([abs(r - t) / t for r, t in ranges[-10:]])) < 0.10


def _approach(camera: CameraParams, seed: int) -> list[tuple[float, float]]:
    """(estimated, true) range of a boat's centre from the camera per published frame: the
    committed detector on frames of ``camera``, the vessel going east at 1 m/s (the true pose)
    towards a boat lying 105 m ahead, 5-15 m to one side (seeded scene, boat and look), until
    it is 30 m off."""
    rng = np.random.default_rng(seed)
    scene, length = random_scene(rng), rng.uniform(8.0, 16.0)
    boat = Obstacle(1, 105.0, rng.choice([-1.0, 1.0]) * rng.uniform(5.0, 15.0),
                    rng.uniform(0.0, 2.0 * math.pi), length, 0.3 * length)  # fmt: skip
    looks = [(boat, random_appearance(rng))]
    node = CameraPerceptionNode(make_detector("model", camera=camera), camera)
    state, out = node.initial_state(rng), []
    for k in range(int(75 * camera.rate_hz)):
        t = k / camera.rate_hz
        frame = render(VesselState(t, 0.0, 0.0, 1.0, 0.0, 0.0), looks, camera, scene, k)
        image = Image(Header(t, "camera_front"), camera.height_px, camera.width_px, "bgr8",
                      frame.image)  # fmt: skip
        est = Odometry(t, t, 0.0, 0.0, 1.0, 0.0, 0.0)
        result = node.step(t, state, Inputs({CAMERA: (image,)}, {CAMERA: image, STATE: est}))
        state = result.state
        x_c = frame.x_WC[:2]
        true = float(np.hypot(boat.x_world_m - x_c[0], boat.y_world_m - x_c[1]))
        for ob in result.outputs[DETECTIONS].obstacles:  # type: ignore[attr-defined]
            out.append((float(np.hypot(ob.x_world_m - x_c[0], ob.y_world_m - x_c[1])), true))
    return out


FULL = os.environ.get("SEAHELM_ACCEPTANCE") == "full"  # `make acceptance`: seeds 0-2, else 0


@pytest.mark.acceptance
@pytest.mark.parametrize("seed", [0, 1, 2] if FULL else [0])
@pytest.mark.parametrize("camera", [NJORD, CameraParams()], ids=["1920x1080", "640x360"])
def test_the_detectors_boat_approached_from_100_m_is_ranged_at_any_frame_size(
    camera: CameraParams, seed: int
) -> None:
    """Njord's 1920x1080 frames are tracked and ranged in the pipeline's 640-wide working frame
    (its pixel thresholds are that frame's): the boat is published in most frames from 75 m
    to 30 m and its ranges are within the 15 % of the 640x360 closed-loop camera tests
    (tests/test_camera_loop.py)."""
    ranges = _approach(camera, seed)
    near = [(r, t) for r, t in ranges if t < 75.0]
    assert len(near) >= 0.5 * 45.0 * camera.rate_hz  # about 45 s inside 75 m
    assert float(np.mean([abs(r - t) / t for r, t in ranges])) < 0.15


def test_a_boat_seen_by_the_starboard_camera_alone_is_mapped_where_it_is() -> None:
    """Njord's four cameras, rendered by the simulator's camera node, into the node (exact
    boxes, the true pose). The vessel goes east at 1 m/s for 15 s past a boat lying 45 m to
    starboard and 20 m ahead (12 x 4 m, heading north-east): it stays 66-84 deg to starboard,
    outside the front and back cameras' views, inside the starboard one's. Every footprint is
    the starboard camera's track (id 1 mod 4), its centre on the boat's bearing within 3 deg,
    its range within the 10 % of the off-the-bow test above (median), never 20 % off."""
    cameras = cameras_params(Perception(cameras=("Front", "Starboard", "Back", "Port")))
    sim, node = CameraNode(cameras), CameraPerceptionNode(OracleDetector(noise_px=0.0), cameras)
    rng = np.random.default_rng(3)
    sim_state, state = sim.initial_state(rng), node.initial_state(rng)
    boat = Obstacle(5, 20.0, -45.0, math.radians(45.0), 12.0, 4.0)
    boat_xy = np.array([boat.x_world_m, boat.y_world_m])
    errors, bearings, ids = [], [], set()
    for k in range(45):  # 15 s
        t = k / 3.0
        own = Odometry(t, t, 0.0, 0.0, 1.0, 0.0, 0.0)
        latest = {GROUND_TRUTH: own, TRUE_OBSTACLES: ObstacleArray(t, (boat,))}
        frames = sim.step(t, sim_state, Inputs({}, latest))
        sim_state = frames.state
        for name in ("Front", "Back", "Port"):
            assert frames.outputs[camera_truth_topic(name)].ids == ()  # type: ignore[attr-defined]
        new = {camera_topic(name): (frames.outputs[camera_topic(name)],) for name in cameras}
        result = node.step(t, state, Inputs(new, {**frames.outputs, STATE: own}))
        state = result.state
        for ob in result.outputs[DETECTIONS].obstacles:  # type: ignore[attr-defined]
            x_c = camera_pose(t, 0.0, 0.0, cameras["Starboard"])[1][:2]
            true, seen = boat_xy - x_c, np.array([ob.x_world_m, ob.y_world_m]) - x_c
            errors.append(abs(np.hypot(*seen) - np.hypot(*true)) / np.hypot(*true))
            off = math.atan2(seen[1], seen[0]) - math.atan2(true[1], true[0])
            bearings.append(abs(math.remainder(off, math.tau)))
            ids.add(ob.id % 4)
    assert len(errors) >= 40 and ids == {1}  # one per frame once the track is confirmed
    assert float(np.median(errors)) < 0.10 and max(errors) < 0.20
    assert max(bearings) < math.radians(3.0)
