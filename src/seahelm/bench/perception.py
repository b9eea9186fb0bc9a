"""Camera perception figures (report III): stage timings, detector mAP, range and footprint errors.

Episodes: the own vessel (the bundled ``paper-single-obstacle`` vessel, sensors, fusion and
controllers) starts at rest, heading east on its way to a waypoint 1500 m ahead, and passes one
boat lying ``start_m`` (330 m) down the route at a seeded lateral offset of 15-40 m to either
side, with a seeded heading and size (length 8-16 m, width 0.25-0.4 of it), as the report's
scenarios meet their boats: seen first far ahead, then from a camera under way. The whole
closed loop runs with camera perception and the committed detector for ``duration_s`` (360 s:
until the boat leaves the front camera's view), on the scenario's cameras (``cameras``: the
front one alone by default, as these figures were first measured); every obstacle the map
publishes while the true boat is inside a chosen camera's horizontal field of view is scored
against it, binned by the true range at that time: ``"50"`` 25-75 m, ``"100"`` 75-150 m,
``"200"`` 150-300 m.

- ``range_error_pct``: mean |r_est - r_true| / r_true of the mapped obstacle's centre (ranges
  from the true own position), per bin;
- ``footprint_iou``: mean IoU of the mapped rectangle with the true one over all scored
  outputs, and ``footprint_iou_by_range`` per bin;
- ``render_ms``, ``detector_ms``, ``tracker_ms`` (the frame's resize to the pipeline's working
  width included, `seahelm.perception.working_frame`), ``estimation_ms`` (triangulation,
  footprints, everything of :func:`perceive` after tracking), ``perception_step_ms`` (the
  perception node's whole step: detector and pipeline, over every step with frames, those the
  detector skips while it searches included, all the cameras' frames of the step together):
  medians (the stage times per frame, over one in four of the first episode's frames of the
  first camera with a boat being tracked; ``render_ms`` per step, every camera's frame);
  ``perception_step_p95_ms``, the 95th percentile of the whole step, is that of the frames
  the detector looks at. The process is pinned to one core (``os.sched_setaffinity``),
  onnxruntime and OpenCV use one thread;
- ``real_time_factor``: simulated seconds per wall second of the whole closed loop (every node,
  the camera's rendering included) over all episodes, on the one core;
- ``camera``: the frames' size (``width_px x height_px``, default the scenario's 640x360; Njord's
  cameras publish 1920x1080);
- ``map50``, ``map50_95``: :func:`seahelm.training.detector_eval.evaluate` on the first
  ``heldout_images`` held-out frames at the camera's size (``seahelm detector eval`` uses 500);
- ``footprint_iou_bound``: what a footprint without the boat's heading can reach: the mean IoU,
  over the episodes' boat shapes at uniform headings, of the rectangle aligned with the line of
  sight that has the true boat's exact extents along and across it (:func:`iou_bound`);
- ``footprint_iou_range_bound`` (and ``..._by_range``): what a footprint that knows the boat's
  heading and size could reach at the map's range: the mean IoU with the true rectangle of the
  same rectangle moved so that its near edge along the line of sight and its middle across it
  are the mapped obstacle's (:func:`true_shape_at_estimate`).
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any
from unittest.mock import patch

import cv2
import numpy as np

from seahelm.geometry import obstacle_corners, polygon_iou, rectangle_corners
from seahelm.graph import build_graph
from seahelm.messages import Image, Obstacle, ObstacleArray, Odometry
from seahelm.nodes import GROUND_TRUTH, OBSTACLES, STATE, TRUE_OBSTACLES, camera_topic
from seahelm.nodes.camera_perception import CameraPerceptionNode, camera_matrix
from seahelm.nodes.simulator import CameraNode
from seahelm.parameters import camera_params
from seahelm.perception import camera_pipeline
from seahelm.perception.camera_model import CameraParams
from seahelm.perception.camera_pipeline import CameraPipelineState, perceive
from seahelm.perception.detector import Detector
from seahelm.perception.tracking import TrackerOutput, track
from seahelm.perception.triangulation import CameraPose
from seahelm.perception.working_frame import working_frame
from seahelm.runner import footprint_scores
from seahelm.runtime.executor import Executor
from seahelm.runtime.node import Inputs, Node, Step
from seahelm.scenario import Scenario, load_scenario
from seahelm.training.detector_eval import evaluate

__all__ = ["BINS", "iou_bound", "one_core", "run", "true_shape_at_estimate"]

BINS = {"50": (25.0, 75.0), "100": (75.0, 150.0), "200": (150.0, 300.0)}
LENGTH_M, ASPECT = (8.0, 16.0), (0.25, 0.4)  # the episodes' boats: length, width / length


def iou_bound(samples: int = 4000, seed: int = 0) -> float:
    """Mean IoU of the exact bounding rectangle aligned with the line of sight, for boats of
    the episodes' shapes at uniform headings: the best a footprint that knows the boat's
    extents but not its heading can do."""
    rng = np.random.default_rng(seed)
    ious = []
    for _ in range(samples):
        length = rng.uniform(*LENGTH_M)
        boat = rectangle_corners(0.0, 0.0, rng.uniform(0.0, math.pi), length,
                                 length * rng.uniform(*ASPECT))  # fmt: skip
        (x0, y0), (x1, y1) = boat.min(axis=0), boat.max(axis=0)  # line of sight along x
        ious.append(polygon_iou(np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]]), boat))
    return float(np.mean(ious))


def true_shape_at_estimate(estimate: Obstacle, true: Obstacle, own: Odometry) -> float:
    """IoU with the true rectangle of itself moved to the estimate's range and bearing: its
    near edge along the line of sight from ``own`` and its middle across it made the
    estimate's. Only the position's error is left (heading and size are exact)."""
    own_xy = np.array([own.x_world_m, own.y_world_m])
    est, tru = obstacle_corners(estimate) - own_xy, obstacle_corners(true) - own_xy
    los = np.array([true.x_world_m, true.y_world_m]) - own_xy
    los /= max(float(np.hypot(*los)), 1e-9)
    across = np.array([-los[1], los[0]])
    shift = (np.min(est @ los) - np.min(tru @ los)) * los
    shift += (np.mean(est @ across) - np.mean(tru @ across)) * across
    return polygon_iou(tru + shift, tru)


def one_core() -> None:
    """Pin this process to its first allowed core and OpenCV to one thread."""
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    cv2.setNumThreads(1)


def _episode_scenario(
    base: Scenario,
    start_m: float,
    rng: np.random.Generator,
    search_every: int = 2,
    camera_px: tuple[int, int] | None = None,
    cameras: tuple[str, ...] = ("Front",),
) -> Scenario:
    offset = rng.uniform(15.0, 40.0) * rng.choice([-1.0, 1.0])
    length = rng.uniform(*LENGTH_M)
    data = base.model_dump()
    data["obstacles"] = [
        {
            "east_m": start_m,
            "north_m": offset,
            "heading_deg": rng.uniform(0.0, 360.0),
            "length_m": length,
            "width_m": length * rng.uniform(*ASPECT),
        }
    ]
    data["vessel"]["start"] = {"east_m": 0.0, "north_m": 0.0, "heading_deg": 90.0}
    data["mission"]["waypoints"] = [{"east_m": 1500.0, "north_m": 0.0}]
    data["perception"].update(kind="camera", search_every=search_every, cameras=cameras)
    if camera_px is not None:
        data["perception"]["camera"].update(width_px=camera_px[0], height_px=camera_px[1])
    return Scenario.model_validate(data)


def _timed(node: Node[Any], times_ms: list[float]) -> None:
    """Replace ``node.step`` by one that appends its wall time per call that published."""
    step = node.step

    def timed(t_s: float, state: Any, inputs: Inputs) -> Step[Any]:
        t0 = time.perf_counter()
        out = step(t_s, state, inputs)
        if out.outputs:
            times_ms.append(1e3 * (time.perf_counter() - t0))
        return out

    node.step = timed  # type: ignore[method-assign]


def _median(values: list[float]) -> float | None:
    return round(float(np.median(values)), 3) if values else None


def _mean(values: list[float]) -> float | None:
    return round(float(np.mean(values)), 3) if values else None


def run(
    seed: int = 0,
    episodes: int = 8,
    duration_s: float = 360.0,
    heldout_images: int = 200,
    start_m: float = 330.0,
    progress: Callable[[str], None] | None = None,
    search_every: int = 2,
    camera_px: tuple[int, int] | None = None,
    cameras: tuple[str, ...] = ("Front",),
) -> dict[str, Any]:
    """The figures of the module docstring, as a JSON-ready dict; ``search_every`` is the
    scenario's ``perception.search_every``, ``camera_px`` its camera's (width, height),
    ``cameras`` its ``perception.cameras``."""
    base = load_scenario("paper-single-obstacle")
    rng = np.random.default_rng(seed)
    render_ms: list[float] = []
    step_ms: list[float] = []
    detector_ms: list[float] = []
    tracker_ms: list[float] = []
    estimation_ms: list[float] = []
    errors: dict[str, list[float]] = {k: [] for k in BINS}
    ious: dict[str, list[float]] = {k: [] for k in BINS}
    bounds: dict[str, list[float]] = {k: [] for k in BINS}
    detector = None
    loop_s = 0.0  # wall time of the closed loops
    camera = CameraParams()
    for e in range(episodes):
        scenario = _episode_scenario(base, start_m, rng, search_every, camera_px, cameras)
        camera = camera_params(scenario.perception.camera)  # the front camera's, for the mAP
        frames: list[_Frame] | None = [] if e == 0 else None  # stage timings: the first's
        t0 = time.perf_counter()
        seeing = _episode(
            scenario, seed * 1000 + e, duration_s, render_ms, step_ms, errors, ious, bounds, frames
        )
        loop_s += time.perf_counter() - t0
        detector = seeing.detector
        if frames is not None:  # replay the first episode's frames stage by stage
            _stage_times(seeing, frames, detector_ms, tracker_ms, estimation_ms)
        if progress is not None:
            progress(f"episode {e + 1}/{episodes}")
    return {
        "render_ms": _median(render_ms),
        "detector_ms": _median(detector_ms),
        "tracker_ms": _median(tracker_ms),
        "estimation_ms": _median(estimation_ms),
        "perception_step_ms": _median(step_ms),
        "perception_step_p95_ms": round(float(np.percentile(step_ms, 95)), 3) if step_ms else None,
        "real_time_factor": round(episodes * duration_s / max(loop_s, 1e-9), 2),
        "camera": f"{camera.width_px}x{camera.height_px}",
        "cameras": list(cameras),
        **_map_figures(detector, heldout_images, camera),
        **_scores(errors, ious, bounds),
        "episodes": episodes,
        "duration_s": duration_s,
        "start_m": start_m,
        "heldout_images": heldout_images,
        "seed": seed,
        "search_every": search_every,
    }


def _map_figures(
    detector: Detector | None, heldout_images: int, camera: CameraParams
) -> dict[str, float]:
    """The detector's COCO mAP on held-out frames rendered by ``camera``."""
    assert detector is not None
    heldout = evaluate(detector, n_images=heldout_images, latency_images=0, camera=camera)
    return {
        "map50": round(float(heldout["map50"]), 4),
        "map50_95": round(float(heldout["map50_95"]), 4),
    }


def _scores(
    errors: dict[str, list[float]], ious: dict[str, list[float]], bounds: dict[str, list[float]]
) -> dict[str, Any]:
    """Range errors and footprint IoUs, overall and by range bin, and their bounds."""
    all_ious = [v for vs in ious.values() for v in vs]
    return {
        "range_error_pct": {k: _mean(v) for k, v in errors.items()},
        "footprint_iou": _mean(all_ious),
        "footprint_iou_by_range": {k: _mean(v) for k, v in ious.items()},
        "footprint_iou_bound": round(iou_bound(), 3),
        "footprint_iou_range_bound": _mean([v for vs in bounds.values() for v in vs]),
        "footprint_iou_range_bound_by_range": {k: _mean(v) for k, v in bounds.items()},
        "scored_outputs": {k: len(v) for k, v in errors.items()},
    }


_Frame = tuple[CameraPipelineState, Image, CameraPose]


def _episode(
    scenario: Scenario,
    seed: int,
    duration_s: float,
    render_ms: list[float],
    step_ms: list[float],
    errors: dict[str, list[float]],
    ious: dict[str, list[float]],
    bounds: dict[str, list[float]],
    frames: list[_Frame] | None = None,
) -> CameraPerceptionNode:
    """Run one episode; score the map's output; record its frames into ``frames`` (when
    given, :func:`_record`)."""
    graph = build_graph(scenario, "camera")
    camera = next(n for n in graph.nodes if isinstance(n, CameraNode))
    seeing = next(n for n in graph.nodes if isinstance(n, CameraPerceptionNode))
    _timed(camera, render_ms)
    _timed(seeing, step_ms)
    if frames is not None:
        _record(seeing, frames)
    executor = Executor(graph.nodes, seed)
    latest: dict[str, Any] = {}
    executor.tap(GROUND_TRUTH, lambda t, m: latest.__setitem__("own", m))
    executor.tap(TRUE_OBSTACLES, lambda t, m: latest.__setitem__("true", m))

    half_fov = math.radians(scenario.perception.camera.hfov_deg) / 2.0
    axes = [math.radians(p.yaw_deg) for p in seeing.cameras.values()]

    def score(t_s: float, msg: ObstacleArray) -> None:
        own: Odometry | None = latest.get("own")
        true: ObstacleArray | None = latest.get("true")
        if own is None or true is None or not msg.obstacles:
            return
        b = true.obstacles[0]
        dx, dy = b.x_world_m - own.x_world_m, b.y_world_m - own.y_world_m
        bearing = math.atan2(dy, dx) - own.yaw_rad
        if all(abs(math.remainder(bearing - axis, math.tau)) > half_fov for axis in axes):
            return
        r_true = math.hypot(dx, dy)
        iou, range_error_pct = footprint_scores(msg.obstacles[0], b, own)
        for key, (lo, hi) in BINS.items():
            if lo <= r_true < hi:
                errors[key].append(range_error_pct)
                ious[key].append(iou)
                bounds[key].append(true_shape_at_estimate(msg.obstacles[0], b, own))

    executor.tap(OBSTACLES, score)
    executor.run(duration_s)
    # the wrappers hold their node (a reference cycle): drop them, or every episode's graph
    # (about 1 GB with the frames) waits for the cyclic garbage collector
    del camera.step, seeing.step
    return seeing


def _record(node: CameraPerceptionNode, frames: list[_Frame], every: int = 4) -> None:
    """Append one frame in ``every`` (about 1 MB each) of the node's first camera with its
    pipeline state and camera pose, as ``node`` sees them, to ``frames`` (Inputs.latest is the
    runtime's, it changes later)."""
    inner = node.step
    seen = 0
    name = next(iter(node.cameras))
    topic = camera_topic(name)

    def keep(t_s: float, state: Any, inputs: Inputs) -> Step[Any]:
        nonlocal seen
        est: Odometry | None = inputs.last(STATE)
        if inputs.new.get(topic) and est is not None:
            image: Image = inputs.new[topic][-1]
            if seen % every == 0:
                pose = node.camera_pose_for(image.header.stamp_s, est, name)
                frames.append((state.views[name].pipeline, image, pose))
            seen += 1
        return inner(t_s, state, inputs)

    node.step = keep  # type: ignore[method-assign]


def _stage_times(
    node: CameraPerceptionNode,
    frames: list[_Frame],
    detector_ms: list[float],
    tracker_ms: list[float],
    estimation_ms: list[float],
) -> None:
    """Time the detector, the tracker and the rest of the pipeline on recorded frames."""
    p = node.params
    for pipeline, image, pose in frames:
        if not pipeline.tracker.tracks:  # no boat in sight: nothing to time past the detector
            continue
        t0 = time.perf_counter()
        detections = node.detector.detect(image.data)
        t1 = time.perf_counter()
        work = working_frame(image.data, camera_matrix(node.camera, image), p.working_width_px)
        boxes = work.boxes(detections)
        tracked = track(pipeline.tracker, work.image, boxes, p.tracker)
        t2 = time.perf_counter()
        with _tracking_done(tracked):  # perceive past its tracking step: the estimation alone
            t3 = time.perf_counter()
            perceive(pipeline, work.image, pose, boxes, work.K, p, image.header.stamp_s)
            t4 = time.perf_counter()
        detector_ms.append(1e3 * (t1 - t0))
        tracker_ms.append(1e3 * (t2 - t1))  # the working frame's resize included
        estimation_ms.append(1e3 * (t4 - t3))


@contextmanager
def _tracking_done(tracked: TrackerOutput) -> Iterator[None]:
    """While inside, :func:`perceive`'s tracking step returns ``tracked``: the step's result on
    the same frame, boxes and tracker state (``track`` is a pure function), already timed."""
    with patch.object(camera_pipeline, "track", lambda *args: tracked):
        yield
