"""The boats the simulator's camera draws: their appearance and their geometry as textured boxes.

A boat is a stack of boxes (hull, superstructure, mast) in its own frame (x forward, y port,
z up, origin at the footprint's centre on the water plane); each face carries texture patches
(windows, hatches, a stripe). Every random draw is seeded: the appearance from the caller's
generator, the texture from the obstacle id.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["BOAT_KINDS", "BoatAppearance", "BoatModel", "boat_model", "random_appearance"]

FloatArray = NDArray[np.float64]
BGR = tuple[int, int, int]
BOAT_KINDS = ("workboat", "sailboat", "ferry")


@dataclass(frozen=True, slots=True)
class BoatAppearance:
    """Colours (BGR) and proportions of a boat; its size comes from its :class:`Obstacle`."""

    kind: str = "workboat"  # one of BOAT_KINDS
    hull_bgr: BGR = (40, 40, 150)
    superstructure_bgr: BGR = (225, 225, 225)
    stripe_bgr: BGR = (30, 30, 30)
    freeboard_m: float = 1.0
    super_length_frac: float = 0.35  # of the hull length
    super_width_frac: float = 0.8  # of the hull width
    super_height_m: float = 1.6


def random_appearance(rng: np.random.Generator) -> BoatAppearance:
    """A random boat kind, colours and proportions."""
    kind = BOAT_KINDS[int(rng.integers(len(BOAT_KINDS)))]
    palette = [(40, 40, 160), (150, 60, 20), (230, 230, 230), (30, 30, 30), (40, 140, 200)]
    hull = np.clip(
        np.array(palette[int(rng.integers(len(palette)))]) + rng.integers(-25, 26, 3), 0, 255
    )
    sup = np.clip(rng.choice([220, 200, 170]) + rng.integers(-20, 21, 3), 0, 255)
    stripe = np.clip(255 - hull + rng.integers(-40, 41, 3), 0, 255)
    frac = {"workboat": (0.25, 0.45), "sailboat": (0.25, 0.4), "ferry": (0.7, 0.85)}[kind]
    height = {"workboat": (1.2, 2.2), "sailboat": (0.5, 0.9), "ferry": (2.0, 4.0)}[kind]
    return BoatAppearance(
        kind=kind,
        hull_bgr=(int(hull[0]), int(hull[1]), int(hull[2])),
        superstructure_bgr=(int(sup[0]), int(sup[1]), int(sup[2])),
        stripe_bgr=(int(stripe[0]), int(stripe[1]), int(stripe[2])),
        freeboard_m=float(rng.uniform(1.5, 3.0) if kind == "ferry" else rng.uniform(0.6, 1.3)),
        super_length_frac=float(rng.uniform(*frac)),
        super_width_frac=float(rng.uniform(0.6, 0.9)),
        super_height_m=float(rng.uniform(*height)),
    )


@dataclass(frozen=True, eq=False)
class BoatModel:
    """A boat in its own frame: face/patch corners (4 rows each) and per-face data."""

    vertices: FloatArray  # (N, 3)
    boxes: tuple[tuple[float, float, tuple[int, ...]], ...]  # (z0, z1, face indices) per box
    origins: FloatArray  # (F, 3) a point of each face
    normals: FloatArray  # (F, 3)
    colours: FloatArray  # (F, 3)
    spans: tuple[tuple[int, int], ...]  # vertex rows per face: 4 corners, then its patches
    patch_colours: tuple[FloatArray, ...]


def _stack(length: float, width: float, app: BoatAppearance) -> list[tuple[float, ...]]:
    """Boxes (x0, x1, y0, y1, z0, z1, role) from the bottom up; role 0 hull, 1 super, 2 mast."""
    lh, wh, fb, sh = length / 2, width / 2, app.freeboard_m, app.super_height_m
    sl, sw = app.super_length_frac * length, app.super_width_frac * wh
    boxes: list[tuple[float, ...]] = [(-lh, lh, -wh, wh, 0.0, fb, 0.0)]
    if app.kind == "ferry":
        x0 = -0.42 * length
        boxes.append((x0, x0 + sl, -sw, sw, fb, fb + sh, 1.0))
        x1 = x0 + 0.95 * sl
        boxes.append((x1 - 0.3 * sl, x1, -0.8 * sw, 0.8 * sw, fb + sh, fb + 1.7 * sh, 1.0))
    else:
        x0 = -lh + 0.08 * length if app.kind == "workboat" else -0.1 * length - sl / 2
        boxes.append((x0, x0 + sl, -sw, sw, fb, fb + sh, 1.0))
        if app.kind == "sailboat":
            xm, m = x0 + 0.8 * sl, max(0.1, 0.012 * length)
            boxes.append((xm - m, xm + m, -m, m, fb + sh, fb + sh + 1.1 * length, 2.0))
    return boxes


def _patches(
    role: int, face: int, a_m: float, b_m: float, base: FloatArray, rng: np.random.Generator
) -> tuple[list[tuple[float, float, float, float]], list[FloatArray]]:
    """Texture rectangles (s0, s1, t0, t1) in face coordinates (s along A, t along B), colours."""
    rects: list[tuple[float, float, float, float]] = []
    cols: list[FloatArray] = []
    dark, bright = base * 0.35, np.minimum(255.0, base * 1.3 + 70.0)
    if role == 0 and face in (2, 3):  # hull sides: patches and a name board near the bow
        rects.append((0.72, 0.88, 0.3, 0.5))
        cols.append(bright)
        for _ in range(3 + int(a_m / 1.5)):
            s0, t0 = rng.uniform(0.03, 0.9), rng.uniform(0.08, 0.45)
            w, h = rng.uniform(0.2, 1.0) / a_m, rng.uniform(0.1, 0.35)
            rects.append((s0, min(s0 + w, 0.98), t0, t0 + h))
            cols.append(dark if rng.random() < 0.6 else bright)
    elif role == 0 or (role == 1 and face == 4):  # hull ends, tops: a few hatches or fittings
        for _ in range(int(rng.integers(1, 4))):
            s0, t0 = rng.uniform(0.1, 0.7), rng.uniform(0.1, 0.6)
            rects.append((s0, s0 + rng.uniform(0.1, 0.25), t0, t0 + rng.uniform(0.15, 0.3)))
            cols.append(dark)
    elif role == 1:  # superstructure walls: rows of windows
        glass = np.array([70.0, 45.0, 30.0]) + rng.uniform(-15.0, 15.0, 3)
        n, rows = max(1, int(a_m / 1.3)), max(1, int(b_m / 1.4))
        for i in range(n * rows):
            t0 = (i % rows + 0.35) / rows
            rects.append(((i // rows + 0.2) / n, (i // rows + 0.8) / n, t0, t0 + 0.4 / rows))
            cols.append(glass)
    return rects, cols


@functools.lru_cache(maxsize=512)
def boat_model(obstacle_id: int, length: float, width: float, app: BoatAppearance) -> BoatModel:
    """Geometry and texture of a boat; the texture is seeded by the obstacle id only."""
    rng = np.random.default_rng([obstacle_id % 2**32, 1729])
    deck = np.array([150.0, 160.0, 165.0]) + rng.uniform(-30.0, 30.0, 3)
    quads: list[FloatArray] = []
    faces: list[tuple[FloatArray, FloatArray, FloatArray, tuple[int, int], FloatArray]] = []
    boxes: list[tuple[float, float, tuple[int, ...]]] = []
    for x0, x1, y0, y1, z0, z1, role in _stack(length, width, app):
        ex, ey, ez = np.diag([x1 - x0, y1 - y0, z1 - z0])
        sides = [  # origin, A, B, outward normal: front, back, port, starboard, top
            ((x1, y0, z0), ey, ez, (1, 0, 0)),
            ((x0, y1, z0), -ey, ez, (-1, 0, 0)),
            ((x0, y1, z0), ex, ez, (0, 1, 0)),
            ((x0, y0, z0), ex, ez, (0, -1, 0)),
            ((x0, y0, z1), ex, ey, (0, 0, 1)),
        ]
        colour = (app.hull_bgr, app.superstructure_bgr, (200, 200, 200))[int(role)]
        for k, (o, a, b, n) in enumerate(sides):
            base = deck if role == 0 and k == 4 else np.array(colour, dtype=np.float64)
            rects, cols = _patches(
                int(role), k, float(np.abs(a).sum()), float(np.abs(b).sum()), base, rng
            )
            if role == 0 and k in (2, 3):  # the hull stripe
                rects.append((0.01, 0.99, 0.62, 0.78))
                cols.append(np.array(app.stripe_bgr, dtype=np.float64))
            st = np.array([(0.0, 1.0, 0.0, 1.0), *rects])[:, [[0, 2], [1, 2], [1, 3], [0, 3]]]
            quads.append((np.array(o) + st[..., :1] * a + st[..., 1:] * b).reshape(-1, 3))
            start = sum(len(q) for q in quads[:-1])
            span = (start, start + len(quads[-1]))
            faces.append((np.array(o, float), np.array(n, float), base, span, np.array(cols)))
        boxes.append((z0, z1, tuple(range(len(faces) - 5, len(faces)))))
    o_, n_, c_, spans, pcols = zip(*faces, strict=True)
    return BoatModel(
        np.vstack(quads), tuple(boxes), np.array(o_), np.array(n_), np.array(c_), spans, pcols
    )
