"""Seeded boat-detection data rendered with the simulator's camera (:mod:`seahelm.sim.camera`).

Sample ``s`` is a pure function of the integer seed ``s``: a random scene (``random_scene``), a
random own pose, 0-4 boats with random appearance (``random_appearance``) at distances 15-160 m,
bearings inside the horizontal field of view, random headings and sizes (length 6-25 m, width
2-7 m, footprints at least 2 m apart), rendered at a random frame index (wave drift).

Labels are the exact ground-truth boxes [xmin, ymin, xmax, ymax] (pixels of the 640x360 image)
of the boats with ``visible_fraction >= 0.3`` and a box height of at least 4 px. Boats that are
drawn but fail those criteria are returned as *ignore* boxes: training does not penalise a
detection on them and evaluation treats them as COCO "crowd" regions.

Seed ranges (disjoint): training ``0 .. N-1`` (:data:`TRAIN_SEED0` = 0), held-out evaluation
``1_000_000 ..`` (:data:`HELDOUT_SEED0`). Training never uses a seed >= ``HELDOUT_SEED0``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from seahelm.geometry import polygon_signed_distance, rectangle_corners
from seahelm.messages import Obstacle
from seahelm.perception.camera_model import CameraParams
from seahelm.sim.boat_model import BoatAppearance, random_appearance
from seahelm.sim.camera import render
from seahelm.sim.sky_and_sea import SceneParams, random_scene

__all__ = [
    "HELDOUT_SEED0",
    "MIN_BOX_HEIGHT_PX",
    "MIN_VISIBLE_FRACTION",
    "TRAIN_SEED0",
    "Sample",
    "heldout_seeds",
    "make_sample",
    "make_samples",
    "train_seeds",
]

TRAIN_SEED0 = 0
HELDOUT_SEED0 = 1_000_000
MIN_VISIBLE_FRACTION = 0.3
MIN_BOX_HEIGHT_PX = 4.0
DISTANCE_RANGE_M = (15.0, 160.0)
LENGTH_RANGE_M = (6.0, 25.0)
WIDTH_RANGE_M = (2.0, 7.0)
MAX_BOATS = 4
_MIN_GAP_M = 2.0


@dataclass(frozen=True, eq=False)
class Sample:
    """One rendered frame: BGR image, labelled boxes (n, 4) and ignore boxes (m, 4), pixels;
    the camera that saw it."""

    seed: int
    image: NDArray[np.uint8]
    boxes: NDArray[np.float64]
    ignore: NDArray[np.float64]
    camera: CameraParams


@dataclass(frozen=True, slots=True)
class _Pose:
    x_world_m: float
    y_world_m: float
    yaw_rad: float


def train_seeds(n: int) -> range:
    """The first ``n`` training seeds."""
    if n > HELDOUT_SEED0 - TRAIN_SEED0:
        raise ValueError("too many training images: they would overlap the held-out seeds")
    return range(TRAIN_SEED0, TRAIN_SEED0 + n)


def heldout_seeds(n: int) -> range:
    """The first ``n`` held-out seeds."""
    return range(HELDOUT_SEED0, HELDOUT_SEED0 + n)


@dataclass(frozen=True, slots=True)
class BoatDraws:
    """What the boats of a frame are drawn from: distance, length and width ranges [m] (the
    width at most ``max_width_ratio`` of the length) and their appearance."""

    distance_m: tuple[float, float] = DISTANCE_RANGE_M
    length_m: tuple[float, float] = LENGTH_RANGE_M
    width_m: tuple[float, float] = WIDTH_RANGE_M
    max_width_ratio: float = 0.6
    appearance: Callable[[np.random.Generator], BoatAppearance] = random_appearance


def _boats(
    rng: np.random.Generator,
    own: _Pose,
    params: CameraParams,
    seed: int,
    draws: BoatDraws = BoatDraws(),
) -> list[tuple[Obstacle, object]]:
    n = int(rng.integers(0, MAX_BOATS + 1))
    half_fov = math.radians(params.hfov_deg) / 2.0
    boats: list[tuple[Obstacle, object]] = []
    feet: list[np.ndarray] = []
    for k in range(n):
        for _ in range(20):  # rejection sampling of non-overlapping footprints
            dist = float(rng.uniform(*draws.distance_m))
            bearing = float(rng.uniform(-half_fov, half_fov))
            length = float(rng.uniform(*draws.length_m))
            width = float(min(rng.uniform(*draws.width_m), draws.max_width_ratio * length))
            yaw = float(rng.uniform(-math.pi, math.pi))
            x = own.x_world_m + dist * math.cos(own.yaw_rad + bearing)
            y = own.y_world_m + dist * math.sin(own.yaw_rad + bearing)
            foot = rectangle_corners(x, y, yaw, length, width)
            own_foot = rectangle_corners(own.x_world_m, own.y_world_m, own.yaw_rad, 8.0, 4.0)
            if polygon_signed_distance(foot, own_foot) < _MIN_GAP_M:
                continue
            if all(polygon_signed_distance(foot, f) >= _MIN_GAP_M for f in feet):
                break
        else:
            continue
        app = draws.appearance(rng)
        feet.append(foot)
        boats.append((Obstacle(seed * 8 + k, x, y, yaw, length, width), app))
    return boats


def make_sample(seed: int, params: CameraParams | None = None) -> Sample:
    """Render the sample of ``seed`` (deterministic) with its labels and ignore boxes."""
    params = params or CameraParams()
    rng = np.random.default_rng([int(seed), 20_251])
    scene = random_scene(rng)
    own = _random_pose(rng)
    return labelled(seed, own, _boats(rng, own, params, int(seed)), params, scene, rng)


def _random_pose(rng: np.random.Generator) -> _Pose:
    return _Pose(
        float(rng.uniform(-500.0, 500.0)),
        float(rng.uniform(-500.0, 500.0)),
        float(rng.uniform(-math.pi, math.pi)),
    )


def labelled(
    seed: int,
    own: _Pose,
    boats: list[tuple[Obstacle, object]],
    params: CameraParams,
    scene: SceneParams,
    rng: np.random.Generator,
) -> Sample:
    """The frame of ``boats`` seen from ``own`` in ``scene`` (at a frame index drawn from
    ``rng``), with its labels and ignore boxes (module docstring)."""
    frame = render(own, boats, params, scene, int(rng.integers(0, 10_000)))  # type: ignore[arg-type]
    b = frame.boxes
    keep = (frame.visible_fraction >= MIN_VISIBLE_FRACTION) & (
        (b[:, 3] - b[:, 1]) >= MIN_BOX_HEIGHT_PX
    )
    return Sample(int(seed), frame.image, b[keep].copy(), b[~keep].copy(), params)


def make_samples(seeds: Iterable[int], params: CameraParams | None = None) -> list[Sample]:
    """:func:`make_sample` for every seed, in order."""
    return [make_sample(s, params) for s in seeds]
