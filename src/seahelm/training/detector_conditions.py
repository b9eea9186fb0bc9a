"""The conditions a vessel's camera meets, as rendered frames: the detector's test split.

Each condition changes one thing against ``standard`` (the training frames' distribution:
:func:`~seahelm.training.detector_data.make_sample`): the light (a low sun, dusk, overcast,
glare on the water), the sea (rough, whitecaps), the boats (Njord's Otter, 2 x 1.08 m, at
15-80 m; ships of 25-30 m; hull colours off the training palette) or the camera (1-4 m high,
pitched -3 to +5 deg). The frames of a condition are drawn as the training frames are (an own
pose, 0-4 boats in the field of view at 15-160 m, random headings), with the condition's own
draws in place of the standard ones, and labelled alike.

Seeds: the three splits are disjoint: training ``0 ..`` (below 1,000,000), validation
``1,000,000 ..`` (the frames models and thresholds were chosen on: ``standard`` only) and test
``2,000,000 + 100,000 k ..`` for the k-th condition of :data:`CONDITIONS`, used only for the
figures reported (``seahelm detector eval --split test``).

Varied training (``seahelm detector train``, :func:`varied_sample`) renders half its frames as
``standard`` and half under one of :data:`TRAINING_CONDITIONS` (its own seeds, below
1,000,000); glare, hull colours off the palette and the moved camera stay unseen in training,
left to the photometric jitter of the frames (docs/detector.md).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from seahelm.perception.camera_model import CameraParams
from seahelm.sim.boat_model import BoatAppearance, random_appearance
from seahelm.sim.sky_and_sea import SceneParams, random_scene
from seahelm.training.detector_data import (
    BoatDraws,
    Sample,
    _boats,
    _random_pose,
    labelled,
    make_sample,
)

__all__ = [
    "CONDITIONS",
    "TEST_SEED0",
    "TRAINING_CONDITIONS",
    "Condition",
    "condition_sample",
    "condition_seeds",
    "varied_sample",
]

TEST_SEED0 = 2_000_000
#: seeds per condition in the test split
PER_CONDITION = 100_000


def _scene(**fixed: tuple[float, float]) -> Callable[[np.random.Generator], SceneParams]:
    """A random scene (``random_scene``) with the fields of ``fixed`` drawn from their ranges."""

    def draw(rng: np.random.Generator) -> SceneParams:
        scene = random_scene(rng)
        drawn = {k: float(rng.uniform(*r)) for k, r in fixed.items()}
        return replace(scene, **drawn)  # type: ignore[arg-type]

    return draw


def _otter(rng: np.random.Generator) -> BoatAppearance:
    """Njord's Otter: a small, low work catamaran, its deck a few decimetres above the water."""
    app = random_appearance(rng)
    return replace(app, kind="workboat", freeboard_m=float(rng.uniform(0.3, 0.5)),
                   super_height_m=float(rng.uniform(0.3, 0.6)))  # fmt: skip


def _any_hull(rng: np.random.Generator) -> BoatAppearance:
    """Hull and superstructure of any colour, not the training palette's."""
    app = random_appearance(rng)
    hull = tuple(int(c) for c in rng.integers(0, 256, 3))
    sup = tuple(int(c) for c in rng.integers(0, 256, 3))
    return replace(app, hull_bgr=hull, superstructure_bgr=sup)  # type: ignore[arg-type]


def _camera(rng: np.random.Generator, base: CameraParams) -> CameraParams:
    x, y, _ = base.x_body_m
    return replace(base, x_body_m=(x, y, float(rng.uniform(1.0, 4.0))),
                   pitch_deg=float(rng.uniform(-3.0, 5.0)))  # fmt: skip


@dataclass(frozen=True, slots=True)
class Condition:
    """One condition of the test split: how its scene, boats and camera are drawn."""

    name: str
    description: str
    scene: Callable[[np.random.Generator], SceneParams] = random_scene
    boats: BoatDraws = field(default_factory=BoatDraws)
    camera: Callable[[np.random.Generator, CameraParams], CameraParams] | None = None
    sun_ahead: bool = False  # the sun within 40 deg of the camera's axis


CONDITIONS: tuple[Condition, ...] = (
    Condition("standard", "the training frames' distribution"),
    Condition("low-sun", "sun 1-8 deg high: warm light", _scene(sun_elevation_deg=(1.0, 8.0))),
    Condition("dusk", "sun 6 deg below to 1 deg above the horizon",
              _scene(sun_elevation_deg=(-6.0, 1.0))),
    Condition("overcast", "a grey sky, flat light", _scene(overcast=(0.6, 1.0))),
    Condition("glare", "the sun 4-20 deg high within 40 deg of the bow, its path on the water",
              _scene(sun_elevation_deg=(4.0, 20.0), glare=(0.6, 1.0)), sun_ahead=True),
    Condition("rough-sea", "sea state 1.0-1.5: whitecaps", _scene(sea_state=(1.0, 1.5))),
    Condition("otter", "Njord's Otter, 2 x 1.08 m, at 15-80 m",
              boats=BoatDraws((15.0, 80.0), (2.0, 2.0), (1.08, 1.08), 1.0, _otter)),
    Condition("large", "ships of 25-30 m by 5-8 m",
              boats=BoatDraws(length_m=(25.0, 30.0), width_m=(5.0, 8.0), max_width_ratio=0.35)),
    Condition("hull-colours", "hulls and superstructures of any colour",
              boats=BoatDraws(appearance=_any_hull)),
    Condition("camera", "the camera 1-4 m high, pitched -3 to +5 deg", camera=_camera),
)  # fmt: skip


#: each condition's place in CONDITIONS, by name
_PLACE = {c.name: k for k, c in enumerate(CONDITIONS)}


def condition_seeds(condition: str, n: int) -> range:
    """The first ``n`` seeds of ``condition`` in the test split (a name of :data:`CONDITIONS`)."""
    k = _PLACE[condition]
    if n > PER_CONDITION:
        raise ValueError(f"at most {PER_CONDITION} test frames per condition, got {n}")
    return range(TEST_SEED0 + PER_CONDITION * k, TEST_SEED0 + PER_CONDITION * k + n)


def condition_sample(seed: int, condition: Condition, params: CameraParams | None = None) -> Sample:
    """The frame of ``seed`` under ``condition`` (deterministic), labelled; ``standard`` is
    :func:`make_sample`'s frame."""
    base = params or CameraParams()
    if condition.name == "standard":
        return make_sample(seed, base)
    rng = np.random.default_rng([int(seed), 20_261])
    camera = condition.camera(rng, base) if condition.camera is not None else base
    own = _random_pose(rng)
    scene = condition.scene(rng)
    if condition.sun_ahead:  # the sun's azimuth (counter-clockwise) near the camera's axis
        ahead = math.degrees(own.yaw_rad) + camera.yaw_deg + float(rng.uniform(-40.0, 40.0))
        scene = replace(scene, sun_azimuth_deg=ahead % 360.0)
    boats = _boats(rng, own, camera, int(seed), condition.boats)
    return labelled(seed, own, boats, camera, scene, rng)


#: the conditions varied training renders besides ``standard``; the others stay unseen
TRAINING_CONDITIONS = ("low-sun", "dusk", "overcast", "rough-sea", "otter", "large")


def varied_sample(seed: int, params: CameraParams | None = None) -> Sample:
    """Training frame ``seed`` of varied training: ``standard`` or, as often, one of
    :data:`TRAINING_CONDITIONS`, chosen from the seed."""
    if not 0 <= seed < TEST_SEED0 // 2:
        raise ValueError(f"a training seed is below 1,000,000, got {seed}")
    rng = np.random.default_rng([int(seed), 20_281])
    if rng.random() < 0.5:
        return make_sample(seed, params)
    name = TRAINING_CONDITIONS[int(rng.integers(len(TRAINING_CONDITIONS)))]
    return condition_sample(seed, CONDITIONS[_PLACE[name]], params)
