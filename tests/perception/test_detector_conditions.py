"""The detector's test split: disjoint seeds, and conditions that render what they say (the light
of dusk darker, overcast greyer, the sun's glare where the sun is, Otters small, cameras
moved), with a daylight scene unchanged by the new light."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest

from seahelm.perception.camera_model import CameraParams, horizon_row
from seahelm.sim.camera import render
from seahelm.sim.sky_and_sea import SceneParams, background
from seahelm.training.detector_conditions import (
    CONDITIONS,
    TEST_SEED0,
    condition_sample,
    condition_seeds,
)
from seahelm.training.detector_data import HELDOUT_SEED0, make_sample, train_seeds

NAMES = [c.name for c in CONDITIONS]


class _Pose:
    x_world_m, y_world_m, yaw_rad = 0.0, 0.0, 0.0


def _frame(scene: SceneParams) -> np.ndarray:
    return render(_Pose(), [], CameraParams(), scene, 7).image.astype(float)


def test_the_three_splits_are_disjoint() -> None:
    train, validation = train_seeds(999_999), range(HELDOUT_SEED0, TEST_SEED0)
    test = [condition_seeds(name, 100_000) for name in NAMES]
    assert train[-1] < validation[0] and validation[-1] < TEST_SEED0 == test[0][0]
    assert all(a[-1] < b[0] for a, b in itertools.pairwise(test))
    with pytest.raises(ValueError):
        condition_seeds("standard", 100_001)


def test_the_standard_condition_is_the_training_frames_distribution() -> None:
    seed = condition_seeds("standard", 1)[0]
    a, b = condition_sample(seed, CONDITIONS[0]), make_sample(seed)
    assert np.array_equal(a.image, b.image) and np.array_equal(a.boxes, b.boxes)


def test_daylight_scenes_light_the_boats_as_they_are() -> None:
    for elevation in (8.0, 35.0, 70.0):
        bg = background(SceneParams(seed=3, sun_elevation_deg=elevation), CameraParams())
        assert np.array_equal(bg.boat_light, np.ones(3)) and bg.glare is None


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_dusk_is_darker_and_overcast_greyer_than_daylight(seed: int) -> None:
    day = SceneParams(seed=seed, sun_elevation_deg=30.0)
    noon, dusk = _frame(day), _frame(replace(day, sun_elevation_deg=-5.0))
    grey = _frame(replace(day, overcast=1.0))
    assert dusk.mean() < 0.5 * noon.mean()

    def saturation(img: np.ndarray) -> float:
        return float((img.max(axis=2) - img.min(axis=2)).mean())

    assert saturation(grey) < 0.5 * saturation(noon)
    assert background(replace(day, sun_elevation_deg=-5.0), CameraParams()).boat_light.max() < 0.5


@pytest.mark.parametrize("off_deg", [-30.0, 0.0, 25.0])
def test_the_glare_is_below_the_sun(off_deg: float) -> None:
    """The sun ``off_deg`` counter-clockwise of the bow (left of the image centre for
    positive): the brightest column of the sea near the horizon is under it."""
    camera = CameraParams()
    scene = SceneParams(seed=5, sun_elevation_deg=10.0, sun_azimuth_deg=off_deg, sea_state=0.2)
    lit, dark = _frame(replace(scene, glare=1.0)), _frame(scene)
    row0 = int(horizon_row(camera)) + 3
    gain = np.convolve((lit - dark)[row0 : row0 + 30].sum(axis=(0, 2)), np.ones(31), "same")
    fx = 0.5 * camera.width_px / math.tan(math.radians(camera.hfov_deg) / 2.0)
    expected = 0.5 * (camera.width_px - 1) - fx * math.tan(math.radians(off_deg))
    assert abs(int(np.argmax(gain)) - expected) < 0.03 * camera.width_px  # the path: 2-4 % of it
    assert gain.max() > 20.0 * 30 * 3 * 31  # tens of grey levels on each channel


def test_otters_are_small_and_the_camera_condition_moves_the_camera() -> None:
    def heights(name: str) -> list[float]:
        kind = CONDITIONS[NAMES.index(name)]
        return [
            float(b[3] - b[1])
            for s in condition_seeds(name, 40)
            for b in condition_sample(s, kind).boxes
        ]

    otters, boats = heights("otter"), heights("standard")
    assert otters and np.median(otters) < 0.5 * np.median(boats)
    moved = CONDITIONS[NAMES.index("camera")]
    cameras = [condition_sample(s, moved).camera for s in condition_seeds("camera", 10)]
    assert all(1.0 <= c.x_body_m[2] <= 4.0 and -3.0 <= c.pitch_deg <= 5.0 for c in cameras)
    assert len({c.x_body_m[2] for c in cameras}) == 10
