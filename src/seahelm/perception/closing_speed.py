"""A boat's speed along the line of sight from the growth of its image (time to contact).

Beyond the report. A monocular camera ranges a boat by its waterline (or by triangulation),
and that range's error changes as the boat is approached (the waterline's grows like range^2),
so the rate of the range is biased: a boat coming head on at 1 m/s had its map velocity at
-0.6 to -0.8 m/s along the line of sight, and static boats passed beside the vessel drifted by
+-0.5 m/s, which is why the map publishes no velocity along the line of sight of its own
(`seahelm.perception.obstacle_map`). The image size of a boat needs no range: a vertical extent
of H metres at depth Z spans f H / Z pixels, so the box's height times cos(beta) (beta the
bearing off the optical axis; Z = r cos(beta)) is C / r for a constant C, and its ratio over
time is that of the ranges, exactly, whatever the range's bias. C is taken as the median over
the window of range x scale (a bias of b in the ranges puts the speed off by the same fraction
b, where the bias's drift over the approach put the ranges' own rate off by 20-40 %). The
boat's world positions camera + (C / scale) x bearing are fitted by a line over the last
``window_s``; its slope along the current line of sight is the estimate, and its deviation
is the least-squares standard error of the log-scale's slope, times the range, together with
that of a drift of ``box_drift_px`` in the box's height over the window (below).

A box's height is also the first thing to go wrong: a boat behind a nearer one makes their
boxes one (seen: a box 7 px taller than the boat's, of a static boat, read as 2 m/s), and a
box cut by the image's edge or the searched rows stops growing. So the scale's log-slope must
agree with the ranges' log-slope within ``k_sigma`` of their combined error (the ranges are
biased, but not by the 20-40 % per 15 s of a merged box), and only a boat measured closing,
by at least ``min_closing_mps`` and by ``k_sigma`` deviations, is reported: the map follows
the others by their positions alone. A window that measures nothing (too short, or its
box and ranges disagree: inside 20-30 m the near ranges fall faster than the box grows) keeps
the last measurement for ``hold_s``, so a boat coming head on is reported until it passes; a
window that measures the boat not closing ends it at once.

The least-squares deviation takes the errors as independent from frame to frame; they are
not (a box's extent changes with the view over seconds): over 1061 windows of static boats in
12 of the bench's episodes the estimate's 1st / 5th / 95th / 99th percentiles were -0.91 /
-0.35 / +0.72 / +1.44 m/s with a median least-squares deviation of 0.03 m/s. Hence ``k_sigma``
4, and the drift term: a box of h pixels whose height drifts by d pixels over a window of
span s reads as r d / (h s) m/s, 0.24-0.27 m/s for half a pixel at 74 m (h 9-10 px, 15 s),
where the false reports of the bench's episodes 5 and 8 left by ``k_sigma`` alone were, and
0.09 m/s at 45 m (16.5 px); a boat coming head on at 1 m/s is reported from 64 m (11.5 px,
the drift's 0.26 m/s of a deviation of 0.29; docs/perception.md, Map).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["Closing", "ClosingParams", "ScaleSample", "update_closing"]


@dataclass(frozen=True, slots=True)
class ScaleSample:
    """One detected frame of a boat: ``scale_px`` the box's height times cos(bearing off the
    optical axis), ``range_m`` the estimate's range, ``bearing_rad`` the world bearing of the
    box's centre from ``camera_world_m`` (x, y)."""

    stamp_s: float
    scale_px: float
    range_m: float
    bearing_rad: float
    camera_world_m: tuple[float, float]


@dataclass(frozen=True, slots=True)
class ClosingParams:
    """``window_s``: the samples fitted; ``min_span_s`` and ``min_samples``: the least the
    window must hold; ``k_sigma``: the consistency and significance tests' width;
    ``min_closing_mps``: the slowest closing speed reported; ``hold_s``: how long the last
    measurement is kept while the window measures nothing; ``box_drift_px``: the drift of the
    box's height over a window that its frame-to-frame scatter does not show."""

    window_s: float = 15.0
    min_span_s: float = 9.0
    min_samples: int = 10
    k_sigma: float = 4.0
    min_closing_mps: float = 0.5
    hold_s: float = 15.0
    box_drift_px: float = 0.5


@dataclass(frozen=True, slots=True)
class Closing:
    """A boat measured closing: its world velocity along the line of sight (m/s, negative)
    at ``stamp_s``."""

    v_los_mps: float
    stamp_s: float


def _slope(t: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Least-squares slope of y(t) and its standard error."""
    tc = t - t.mean()
    slope = float(tc @ (y - y.mean()) / (tc @ tc))
    residual = y - y.mean() - slope * tc
    std = math.sqrt(float(residual @ residual) / max(len(t) - 2, 1))
    return slope, std / math.sqrt(float(tc @ tc))


def _measure(samples: Sequence[ScaleSample], params: ClosingParams) -> tuple[float, float] | None:
    """The velocity along the last line of sight and its deviation, from the last
    ``window_s``; None when the window is too short or its scale and ranges disagree."""
    recent = [s for s in samples if samples[-1].stamp_s - s.stamp_s <= params.window_s]
    t = np.array([s.stamp_s for s in recent])
    if len(recent) < params.min_samples or float(np.ptp(t)) < params.min_span_s:
        return None
    scale = np.array([s.scale_px for s in recent])
    ranges = np.array([s.range_m for s in recent])
    if not (np.all(scale > 0.0) and np.all(ranges > 0.0)):
        return None
    log_scale = np.log(scale)
    scale_slope, scale_se = _slope(t, -log_scale)
    range_slope, range_se = _slope(t, np.log(ranges))
    if abs(scale_slope - range_slope) > params.k_sigma * math.hypot(scale_se, range_se):
        return None  # the box does not grow as the boat nears: a merged or cut box
    c = float(np.median(ranges * scale))
    bearing = np.array([s.bearing_rad for s in recent])
    camera = np.array([s.camera_world_m for s in recent])
    points = camera + (c / scale)[:, None] * np.column_stack([np.cos(bearing), np.sin(bearing)])
    tc = t - t.mean()
    velocity = tc @ (points - points.mean(axis=0)) / (tc @ tc)
    v_los = float(velocity @ np.array([math.cos(bearing[-1]), math.sin(bearing[-1])]))
    mean_scale = float(np.exp(np.mean(log_scale)))
    range_m = c / mean_scale
    drift = range_m * params.box_drift_px / (mean_scale * float(np.ptp(t)))
    return v_los, math.hypot(scale_se * range_m, drift)


def update_closing(
    samples: Sequence[ScaleSample], last: Closing | None, params: ClosingParams = ClosingParams()
) -> Closing | None:
    """The boat's closing velocity as of the last sample (see the module docstring): a new
    measurement when the window measures it closing; None when it measures it not closing; and
    while the window measures nothing (too short, or its box and ranges disagree: near the
    vessel the ranges fall faster than the box grows), ``last`` for ``hold_s``."""
    if not samples:
        return None
    now = samples[-1].stamp_s
    measured = _measure(samples, params)
    if measured is None:
        return last if last is not None and now - last.stamp_s <= params.hold_s else None
    v_los, std = measured
    if v_los > -params.min_closing_mps or v_los + params.k_sigma * std >= 0.0:
        return None
    return Closing(v_los, now)
