"""The simulator's onboard RGB camera: pinhole model of report eq. 1 and a fast box-world renderer.

Frames: world ENU (x east, y north, z up, water plane z = 0); body (x forward, y port, z up,
origin at the hull centre on the water plane); camera (z forward, x right, y down). Eq. 1:
R_C = R_B(psi) R^B_C and x_C = R_B(psi) x^B_C + x_B. Pixels follow OpenCV: x right, y down, the
centre of pixel (column i, row j) at (i, j), so the image spans [-0.5, W - 0.5] and the principal
point ((W - 1) / 2, (H - 1) / 2) is its exact centre; features from cv2 match ``K`` directly.

Boats are stacks of textured boxes (hull, superstructure, mast) drawn with cv2.fillConvexPoly:
back faces culled, boats ordered by a separating axis of their footprints, boxes of one boat
ordered towards the camera height, so the occlusion of these convex solids is exact. Sky and
sea come from a per-scene cache; per frame the sea texture is re-sampled on the water plane
(world-fixed, drifting with the waves) by one cv2.remap. Every random draw is seeded.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import cv2
import numpy as np
from numpy.typing import NDArray

from seahelm.geometry import obstacle_corners
from seahelm.messages import Obstacle
from seahelm.perception.triangulation import R_BC_FORWARD, project_with_depth
from seahelm.perception.triangulation import camera_pose as eq1_camera_pose

__all__ = [
    "BOAT_KINDS",
    "R_BC",
    "BoatAppearance",
    "CameraParams",
    "Frame",
    "PlanarPose",
    "SceneParams",
    "back_project",
    "camera_pose",
    "horizon_row",
    "intrinsics",
    "project",
    "random_appearance",
    "random_scene",
    "render",
]

FloatArray = NDArray[np.float64]
F32 = NDArray[np.float32]
BGR = tuple[int, int, int]
BOAT_KINDS = ("workboat", "sailboat", "ferry")
_NEAR_M = 0.1  # near plane: faces are clipped to z_cam >= 0.1 m
_SHIFT = 4  # sub-pixel bits for cv2.fillConvexPoly
_TILE, _TEXEL_M, _SEA_CAP_M = 512, 0.25, 600.0  # sea texture: texels, metres per texel, range


@dataclass(frozen=True, slots=True)
class CameraParams:
    """Pinhole camera and its mount (x^B_C: forward, port, up from the hull centre; eq. 1)."""

    width_px: int = 640
    height_px: int = 360
    hfov_deg: float = 100.0
    rate_hz: float = 3.0
    x_body_m: tuple[float, float, float] = (1.0, 0.0, 1.5)
    pitch_deg: float = 0.0  # positive: pitched down


@dataclass(frozen=True, slots=True)
class SceneParams:
    """Sky, sea and light. Sun azimuth counter-clockwise from east like yaw."""

    seed: int = 0
    sea_state: float = 0.5  # 0 calm .. 1 rough: texture contrast, whitecaps, wave speed
    sun_elevation_deg: float = 35.0
    sun_azimuth_deg: float = 120.0
    haze_distance_m: float = 1500.0  # e-folding distance of the blend towards the horizon colour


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


@dataclass(frozen=True, eq=False)
class Frame:
    """One image with the camera pose used and exact ground truth per visible boat.

    ``R_WC`` (camera axes -> world) and ``x_WC`` (camera centre, world) are eq. 1 at the frame.
    Rows follow the order of the ``boats`` given to :func:`render`, visible boats only.
    ``boxes`` (n, 4) [xmin, ymin, xmax, ymax] of the visible part, clipped to [0, W-1] x [0, H-1];
    ``visible_fraction`` visible pixels / in-image pixels of the unoccluded projection;
    ``vertices_world_m`` (n, 8, 3) hull box: the footprint corners at z = 0, then at the
    freeboard; ``footprints_world_m`` (n, 4, 2) the obstacle rectangle (geometry.obstacle_corners
    order); ``distance_m`` horizontal distance from the camera centre to the obstacle centre.
    """

    image: NDArray[np.uint8]
    stamp_index: int
    R_WC: FloatArray
    x_WC: FloatArray  # noqa: N815 (the report's name)
    K: FloatArray
    boxes: FloatArray
    ids: NDArray[np.int64]
    visible_fraction: FloatArray
    vertices_world_m: FloatArray
    footprints_world_m: FloatArray
    distance_m: FloatArray


class PlanarPose(Protocol):
    """Anything with a planar pose, e.g. :class:`seahelm.sim.vessel.VesselState`."""

    @property
    def x_world_m(self) -> float: ...
    @property
    def y_world_m(self) -> float: ...
    @property
    def yaw_rad(self) -> float: ...


def intrinsics(params: CameraParams) -> FloatArray:
    """Calibration matrix K: square pixels, hfov over the full width, centred principal point."""
    f = params.width_px / 2.0 / math.tan(math.radians(params.hfov_deg) / 2.0)
    cx, cy = (params.width_px - 1) / 2.0, (params.height_px - 1) / 2.0
    return np.array([[f, 0.0, cx], [0.0, f, cy], [0.0, 0.0, 1.0]])


def R_BC(params: CameraParams) -> FloatArray:  # noqa: N802 (the report's name)
    """R^B_C of eq. 1: the forward camera's axes (z = body x, x = body -y, y = body -z),
    pitched down by ``pitch_deg``."""
    c, s = math.cos(math.radians(params.pitch_deg)), math.sin(math.radians(params.pitch_deg))
    pitch = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])  # about body y, nose down
    return np.asarray(pitch @ R_BC_FORWARD, dtype=np.float64)


def _rz(yaw_rad: float) -> FloatArray:
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def camera_pose(
    x_world_m: float, y_world_m: float, yaw_rad: float, params: CameraParams
) -> tuple[FloatArray, FloatArray]:
    """Eq. 1 for this camera (seahelm.perception.triangulation.camera_pose, the one
    implementation that the vessel side uses too)."""
    return eq1_camera_pose((x_world_m, y_world_m), yaw_rad, params.x_body_m, R_BC(params))


def project(
    points_world: FloatArray, R_WC: FloatArray, x_WC: FloatArray, K: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """World points (m, 3) -> pixels (m, 2) and depths z_cam (m,); NaN pixels where depth <= 0
    (seahelm.perception.triangulation.project_with_depth, the one implementation)."""
    return project_with_depth(points_world, (R_WC, x_WC), K)


def back_project(
    pixels: FloatArray, depth: FloatArray, R_WC: FloatArray, x_WC: FloatArray, K: FloatArray
) -> FloatArray:
    """Inverse of :func:`project`: p = z R_WC K^-1 [u, v, 1] + x_WC (report III-C)."""
    s = np.column_stack([np.asarray(pixels, dtype=np.float64).reshape(-1, 2), np.ones(len(depth))])
    return np.asarray((s @ np.linalg.inv(K).T) * np.asarray(depth)[:, None] @ R_WC.T + x_WC)


def horizon_row(params: CameraParams) -> float:
    """Image row of the horizon of a flat sea (no roll): c_y - f tan(pitch) (height: no effect)."""
    return sea_row(params, math.inf)


def sea_row(params: CameraParams, forward_m: float) -> float:
    """Image row of the flat sea ``forward_m`` ahead of the camera, on its axis (no roll):
    c_y + f tan(atan2(height, forward_m) - pitch)."""
    k = intrinsics(params)
    below_rad = math.atan2(params.x_body_m[2], forward_m) - math.radians(params.pitch_deg)
    return float(k[1, 2] + k[0, 0] * math.tan(below_rad))


def random_scene(rng: np.random.Generator) -> SceneParams:
    """A random scene: seed, sea state, sun and haze."""
    return SceneParams(
        seed=int(rng.integers(2**31)),
        sea_state=float(rng.uniform(0.1, 1.0)),
        sun_elevation_deg=float(rng.uniform(8.0, 70.0)),
        sun_azimuth_deg=float(rng.uniform(0.0, 360.0)),
        haze_distance_m=float(rng.uniform(400.0, 4000.0)),
    )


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
class _Model:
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
def _model(obstacle_id: int, length: float, width: float, app: BoatAppearance) -> _Model:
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
    return _Model(
        np.vstack(quads), tuple(boxes), np.array(o_), np.array(n_), np.array(c_), spans, pcols
    )


@dataclass(frozen=True, eq=False)
class _Background:
    sky: NDArray[np.uint8]  # (H, W, 3) sky gradient
    row0: int  # first sea row
    gx: F32  # water-plane point of each sea pixel, body frame [m] (range capped)
    gy: F32
    fade: F32  # texture amplitude per sea pixel (grey levels, fades with distance)
    base: F32  # (Hs, W, 3) sea colour without texture
    tile: F32  # periodic wave texture on the water plane, _TEXEL_M per texel
    haze: FloatArray  # horizon colour: boats blend towards it with distance
    drift_mps: tuple[float, float]  # wave pattern velocity (east, north)


def _sea_tile(rng: np.random.Generator, sea_state: float, wind: float) -> F32:
    """Periodic anisotropic wave noise (crests across the wind) with whitecaps, about [-1, 1]."""
    f = np.fft.fftfreq(_TILE)
    fx, fy = f[None, :], f[:, None]
    k = np.hypot(fx, fy) + 1e-9
    kc = -fx * math.sin(wind) + fy * math.cos(wind)
    kp = _TEXEL_M / (3.0 + 5.0 * sea_state)
    spec = np.exp(-(((k - kp) / (0.5 * kp)) ** 2) - (kc / (0.35 * k)) ** 2)
    spec += 0.35 * np.exp(-(((k - 4 * kp) / (2 * kp)) ** 2))
    field = np.real(np.fft.ifft2(np.fft.fft2(rng.standard_normal((_TILE, _TILE))) * spec))
    field /= field.std()
    tile = np.clip(field / 2.5, -1.0, 1.0)
    tile[field > 3.3 - 1.3 * sea_state] = 2.0  # whitecaps
    return tile.astype(np.float32)


@functools.lru_cache(maxsize=16)
def _background(scene: SceneParams, params: CameraParams) -> _Background:
    """Sky, sea colour and water-plane geometry of every pixel, once per scene and camera."""
    rng = np.random.default_rng([scene.seed % 2**32, 4242])
    h, w = params.height_px, params.width_px
    k = intrinsics(params)
    haze_w = math.exp(-scene.haze_distance_m / 1500.0)
    horizon = (np.array([225.0, 212.0, 198.0]) + rng.integers(-20, 21, 3)) * (1 - 0.4 * haze_w)
    horizon += 0.4 * haze_w * 235.0
    zenith = np.array([190.0, 130.0, 75.0]) + rng.integers(-25, 26, 3)
    sea = np.array([95.0, 72.0, 38.0]) + rng.integers(-25, 26, 3)
    light = 0.8 + 0.2 * math.sin(math.radians(scene.sun_elevation_deg))
    u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    rays = np.stack([(u - k[0, 2]) / k[0, 0], (v - k[1, 2]) / k[1, 1], np.ones_like(u)], -1)
    rays = rays @ R_BC(params).T  # body frame
    elev = np.arcsin(rays[..., 2] / np.linalg.norm(rays, axis=-1))
    wsky = 1.0 - np.exp(-np.maximum(elev, 0.0) / 0.35)
    sky = (horizon + wsky[..., None] * (zenith - horizon)) * light
    row0 = int(min(h, max(0, math.floor(horizon_row(params)) + 1)))
    dep = np.maximum(-elev[row0:], 1e-6)
    dist = params.x_body_m[2] / np.tan(dep)
    horiz = rays[row0:, :, :2] / np.linalg.norm(rays[row0:, :, :2], axis=-1, keepdims=True)
    ground = np.asarray(params.x_body_m[:2]) + np.minimum(dist, _SEA_CAP_M)[..., None] * horiz
    refl = np.exp(-dep / 0.12)[..., None]
    hz = (1.0 - np.exp(-dist / scene.haze_distance_m))[..., None]
    base = ((sea + refl * (0.85 * horizon - sea)) * (1 - hz) + hz * 0.97 * horizon) * light
    fade = np.exp(-dist / min(250.0, scene.haze_distance_m)) * (0.3 + 0.7 * scene.sea_state)
    wind = float(rng.uniform(0.0, 2.0 * math.pi))
    speed = 0.5 + 1.5 * scene.sea_state
    return _Background(
        sky=np.clip(sky, 0, 255).astype(np.uint8),
        row0=row0,
        gx=ground[..., 0].astype(np.float32),
        gy=ground[..., 1].astype(np.float32),
        fade=(fade * 45.0 * light).astype(np.float32),
        base=base.astype(np.float32),
        tile=_sea_tile(rng, scene.sea_state, wind),
        haze=np.asarray(horizon * light, dtype=np.float64),
        drift_mps=(speed * math.cos(wind), speed * math.sin(wind)),
    )


def _sky_and_sea(bg: _Background, x: float, y: float, yaw: float, t_s: float) -> NDArray[np.uint8]:
    """The background of one frame: the wave texture is fixed to the water and drifts."""
    img = bg.sky.copy()
    if bg.row0 < img.shape[0]:
        c, s, period = math.cos(yaw), math.sin(yaw), _TILE * _TEXEL_M
        ox = (x - bg.drift_mps[0] * t_s) % period / _TEXEL_M
        oy = (y - bg.drift_mps[1] * t_s) % period / _TEXEL_M
        mx = cv2.addWeighted(bg.gx, c / _TEXEL_M, bg.gy, -s / _TEXEL_M, ox)
        my = cv2.addWeighted(bg.gx, s / _TEXEL_M, bg.gy, c / _TEXEL_M, oy)
        tex = cv2.remap(bg.tile, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)
        tex = cv2.cvtColor(cv2.multiply(tex, bg.fade), cv2.COLOR_GRAY2BGR)
        img[bg.row0 :] = cv2.add(bg.base, tex, dtype=cv2.CV_8U)
    return img


def _clip_near(q: FloatArray) -> FloatArray:
    """Sutherland-Hodgman clip of a polygon (camera frame, (n, 3)) to z >= _NEAR_M."""
    out = []
    for a, b in zip(q, np.roll(q, -1, axis=0), strict=True):
        if a[2] >= _NEAR_M:
            out.append(a)
        if (a[2] >= _NEAR_M) != (b[2] >= _NEAR_M):
            out.append(a + (b - a) * (_NEAR_M - a[2]) / (b[2] - a[2]))
    return np.array(out).reshape(-1, 3)


def _in_front(p: FloatArray, q: FloatArray, cam: FloatArray, dp: float, dq: float) -> int:
    """+1 if footprint p may hide q from cam, -1 for the reverse, 0 if neither (2-D SAT)."""
    for poly in (p, q):
        for e in (poly[1] - poly[0], poly[2] - poly[1]):
            n = np.array([-e[1], e[0]])
            pp, qq, c = p @ n, q @ n, float(cam @ n)
            for sign, lo, hi in ((1, pp, qq), (-1, qq, pp)):
                if lo.max() < hi.min():  # lo below hi along n, gap between
                    return sign if c <= lo.max() else (-sign if c >= hi.min() else 0)
    return 1 if dp < dq else -1  # overlapping footprints: nearer centre in front


def _draw_order(feet: list[FloatArray], dist: list[float], cam: FloatArray) -> list[int]:
    """Painter's order (far to near) consistent with every pairwise occlusion."""
    n = len(feet)
    before: list[set[int]] = [set() for _ in range(n)]  # drawn before i: the boats i may hide
    for i in range(n):
        for j in range(i + 1, n):
            r = _in_front(feet[i], feet[j], cam, dist[i], dist[j])
            if r:
                before[i if r > 0 else j].add(j if r > 0 else i)
    order: list[int] = []
    left = set(range(n))
    while left:
        ready = [i for i in left if not before[i] & left] or list(left)
        order.append(max(ready, key=lambda i: dist[i]))
        left.discard(order[-1])
    return order


def _draw_boat(
    img: NDArray[np.uint8],
    ids: NDArray[np.uint8],
    label: int,
    ob: Obstacle,
    app: BoatAppearance,
    cam: tuple[FloatArray, FloatArray, FloatArray],
    light: FloatArray,
    haze: tuple[FloatArray, float],
) -> list[NDArray[np.int32]]:
    """Draw one boat (faces, texture) and its label into ids; return its face polygons."""
    r_wc, x_wc, k = cam
    m = _model(ob.id, ob.length_m, ob.width_m, app)
    rz, centre = _rz(ob.yaw_rad), np.array([ob.x_world_m, ob.y_world_m, 0.0])
    pc = (m.vertices @ rz.T + (centre - x_wc)) @ r_wc
    if pc[:, 2].max() < _NEAR_M:
        return []
    cam_local = rz.T @ (x_wc - centre)
    front = np.einsum("ij,ij->i", cam_local - m.origins, m.normals) > 1e-9
    shade = 0.45 + 0.55 * np.maximum(0.0, m.normals @ (rz.T @ light))
    hz = 1.0 - math.exp(-math.hypot(*cam_local[:2]) / haze[1])
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        uv = (pc @ k.T)[:, :2] / pc[:, 2:3]
    scale, polys = float(1 << _SHIFT), []
    h = cam_local[2]
    for _, _, faces in sorted(
        m.boxes, key=lambda b: (0, b[0]) if b[1] <= h else ((1, -b[0]) if b[0] >= h else (2, 0.0))
    ):
        for fi in faces:
            if not front[fi]:
                continue
            a, e = m.spans[fi]
            quv = uv[a : a + 4]
            if pc[a : a + 4, 2].min() < _NEAR_M:
                q = _clip_near(pc[a : a + 4])
                if len(q) < 3:
                    continue
                quv = (q @ k.T)[:, :2] / q[:, 2:3]
            pts = np.round(quv * scale).astype(np.int32)
            col = (1 - hz) * shade[fi] * m.colours[fi] + hz * haze[0]
            cv2.fillConvexPoly(img, pts, col.tolist(), cv2.LINE_AA, _SHIFT)
            cv2.fillConvexPoly(ids, pts, (label,), cv2.LINE_8, _SHIFT)
            polys.append(pts)
            if e == a + 4 or np.ptp(quv, axis=0).min() < 4.0:
                continue  # no texture on faces a few pixels across
            ok = pc[a + 4 : e, 2].reshape(-1, 4).min(axis=1) >= _NEAR_M
            ppts = np.round(uv[a + 4 : e].reshape(-1, 4, 2)[ok] * scale).astype(np.int32)
            pcol = (1 - hz) * shade[fi] * m.patch_colours[fi][ok] + hz * haze[0]
            for p, c in zip(ppts, pcol.tolist(), strict=True):
                cv2.fillConvexPoly(img, p, c, cv2.LINE_AA, _SHIFT)
    return polys


def render(
    own: PlanarPose,
    boats: Sequence[tuple[Obstacle, BoatAppearance]],
    params: CameraParams,
    scene: SceneParams,
    frame_index: int,
) -> Frame:
    """Render the camera image of the own vessel at ``own`` (eq. 1) with ground truth."""
    r_wc, x_wc = camera_pose(own.x_world_m, own.y_world_m, own.yaw_rad, params)
    k = intrinsics(params)
    bg = _background(scene, params)
    img = _sky_and_sea(bg, own.x_world_m, own.y_world_m, own.yaw_rad, frame_index / params.rate_hz)
    h, w = params.height_px, params.width_px
    ids = np.zeros((h, w), np.uint8 if len(boats) < 255 else np.uint16)
    el, az = math.radians(scene.sun_elevation_deg), math.radians(scene.sun_azimuth_deg)
    light = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    feet = [obstacle_corners(o) for o, _ in boats]
    dist = [math.hypot(o.x_world_m - x_wc[0], o.y_world_m - x_wc[1]) for o, _ in boats]
    order = _draw_order(feet, dist, x_wc[:2])
    drawn: list[tuple[int, list[NDArray[np.int32]], FloatArray, bool]] = []
    for i in order:
        polys = _draw_boat(
            img, ids, i + 1, *boats[i], (r_wc, x_wc, k), light, (bg.haze, scene.haze_distance_m)
        )
        if polys:
            xy = np.vstack(polys) / float(1 << _SHIFT)
            lo, hi = xy.min(0), xy.max(0)
            box = np.concatenate([np.maximum(lo, 0.0), np.minimum(hi, [w - 1, h - 1])])
            if box[0] <= box[2] and box[1] <= box[3]:
                drawn.append((i, polys, box, bool(lo.min() < 0 or hi[0] > w - 1 or hi[1] > h - 1)))
    rows: list[tuple[int, FloatArray, float]] = []
    for rank, (i, polys, box, cut) in enumerate(drawn):
        c0, r0 = int(max(0, math.floor(box[0]) - 1)), int(max(0, math.floor(box[1]) - 1))
        c1, r1 = int(min(w, math.ceil(box[2]) + 2)), int(min(h, math.ceil(box[3]) + 2))
        vis = ids[r0:r1, c0:c1] == i + 1
        n_vis = n_all = int(np.count_nonzero(vis))
        if n_vis == 0:
            continue
        if any(b[0] <= box[2] and box[0] <= b[2] and b[1] <= box[3] and box[1] <= b[3]
               for _, _, b, _ in drawn[rank + 1 :]):  # fmt: skip
            mask = np.zeros_like(vis, dtype=np.uint8)
            off = np.array([c0, r0], dtype=np.int32) << _SHIFT
            for p in polys:
                cv2.fillConvexPoly(mask, p - off, (1,), cv2.LINE_8, _SHIFT)
            n_all = max(n_vis, int(np.count_nonzero(mask)))
        if n_vis < n_all or cut:  # occluded or cut by the image border: from the id buffer
            cols, rws = np.flatnonzero(vis.any(0)) + c0, np.flatnonzero(vis.any(1)) + r0
            lo = np.maximum(box[:2], [cols[0] - 0.5, rws[0] - 0.5])
            box = np.concatenate([lo, np.minimum(box[2:], [cols[-1] + 0.5, rws[-1] + 0.5])])
        rows.append((i, box, n_vis / n_all))
    rows.sort(key=lambda r: r[0])
    sel = [r[0] for r in rows]
    fp = np.array([feet[i] for i in sel]).reshape(-1, 4, 2)
    fb = np.array([boats[i][1].freeboard_m for i in sel])
    verts = np.concatenate(
        [
            np.dstack([fp, np.zeros((len(sel), 4))]),
            np.dstack([fp, np.repeat(fb[:, None], 4, axis=1)]),
        ],
        axis=1,
    )
    return Frame(
        image=img,
        stamp_index=frame_index,
        R_WC=r_wc,
        x_WC=x_wc,
        K=k,
        boxes=np.array([r[1] for r in rows]).reshape(-1, 4),
        ids=np.array([boats[i][0].id for i in sel], dtype=np.int64),
        visible_fraction=np.array([r[2] for r in rows], dtype=np.float64),
        vertices_world_m=verts.reshape(-1, 8, 3),
        footprints_world_m=fp,
        distance_m=np.array([dist[i] for i in sel], dtype=np.float64),
    )
