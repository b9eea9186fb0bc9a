"""The closing speed along the line of sight from a boat's image growth."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from seahelm.perception.closing_speed import ClosingParams, ScaleSample, update_closing


def _samples(
    boat_xy: tuple[float, float],
    boat_v: tuple[float, float],
    seconds: float = 15.0,
    scale_noise: float = 0.02,
    seed: int = 0,
    jump_after_s: float | None = None,
) -> list[ScaleSample]:
    """A camera going east at 1 m/s, 3 frames/s; the boat's scale exact but for seeded noise
    (and a 30 % jump, as of a box merged with a boat behind, after ``jump_after_s``); its range
    biased short by a bias that grows with the range (-8 % at 100 m, -2 % at 25 m), with 5 %
    noise."""
    rng = np.random.default_rng(seed)
    range_noise = 0.05
    out = []
    for k in range(int(seconds * 3) + 1):
        t = k / 3.0
        cam = np.array([t, 0.0])
        boat = np.array(boat_xy) + t * np.array(boat_v)
        d = boat - cam
        r = float(np.hypot(*d))
        scale = 1000.0 / r * (1.0 + scale_noise * rng.standard_normal())
        if jump_after_s is not None and t > jump_after_s:
            scale *= 1.3
        out.append(
            ScaleSample(
                t,
                scale,
                r * (1.0 - 0.0008 * r) * (1.0 + range_noise * rng.standard_normal()),
                math.atan2(d[1], d[0]),
                tuple(cam),
            )
        )
    return out


def _v(samples: list[ScaleSample]) -> float | None:
    closing = update_closing(samples, None)
    return None if closing is None else closing.v_los_mps


def test_a_boat_coming_head_on_is_measured_closing_at_its_speed() -> None:
    samples = _samples((100.0, 5.0), (-1.0, 0.0))
    v = _v(samples)
    assert v is not None and abs(v - -1.0) < 0.1
    # the biased ranges alone would have said about -0.84 m/s
    t = np.array([s.stamp_s for s in samples])
    along = np.array([s.camera_world_m[0] + s.range_m for s in samples])
    assert np.polyfit(t, along, 1)[0] > -0.9


def test_a_static_boat_passed_by_the_vessel_is_not_closing() -> None:
    for seed in range(5):
        assert _v(_samples((60.0, 20.0), (0.0, 0.0), seed=seed)) is None


def test_a_far_box_growing_by_two_pixels_too_many_is_not_a_boat_closing() -> None:
    # a static boat 85-72 m out, its box 12-16 px tall and smooth from frame to frame, that
    # grows by 1 % a second more than the boat is approached (2 px over the window, as the
    # view changes), its ranges falling as much faster
    samples = [
        replace(
            s,
            scale_px=s.scale_px * (1.0 + 0.01 * s.stamp_s),
            range_m=s.range_m * (1.0 - 0.01 * s.stamp_s),
        )
        for s in _samples((80.0, 30.0), (0.0, 0.0), scale_noise=0.005)
    ]
    fitted = update_closing(samples, None, ClosingParams(box_drift_px=0.0))
    assert fitted is not None and fitted.v_los_mps < -0.5  # by least squares alone: closing
    assert update_closing(samples, None) is None
    # a boat coming head on from there at 1 m/s is still reported
    assert update_closing(_samples((80.0, 30.0), (-1.0, 0.0), scale_noise=0.005), None)


def test_a_box_that_does_not_grow_as_the_ranges_close_is_not_believed() -> None:
    # a static boat whose box merges with one behind it: the scale jumps, the ranges do not
    assert _v(_samples((60.0, 20.0), (0.0, 0.0), jump_after_s=8.0)) is None


def test_slow_closing_and_short_windows_are_not_reported() -> None:
    assert _v(_samples((100.0, 5.0), (0.7, 0.0))) is None  # closing at 0.3 m/s
    assert _v(_samples((100.0, 5.0), (-1.0, 0.0), seconds=6.0)) is None
    assert _v([]) is None


def test_the_last_measurement_is_held_while_nothing_is_measured() -> None:
    samples = _samples((100.0, 5.0), (-1.0, 0.0), seconds=22.0)
    first = update_closing(samples[:46], None)  # the first 15 s
    assert first is not None and first.stamp_s == 15.0
    # then the box stops growing (cut by the image) while the ranges close: nothing measured
    cut = [*samples[:46], *(replace(s, scale_px=samples[45].scale_px) for s in samples[46:])]
    assert update_closing(cut, first) == first  # 7 s later: still the last measurement
    assert update_closing(cut, replace(first, stamp_s=first.stamp_s - 10.0)) is None  # 17 s
    # a window that measures the boat not closing ends it at once
    assert update_closing(_samples((60.0, 20.0), (0.0, 0.0)), first) is None
