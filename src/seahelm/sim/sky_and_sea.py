"""The simulator camera's background: sky gradient and a textured sea that drifts with the waves.

Per scene and camera, a cache holds the sky, the sea colour and the water-plane point of every
sea pixel; per frame the wave texture (world-fixed, drifting) is re-sampled on the water plane
by one cv2.remap. Every random draw is seeded by the scene's seed.

The light follows the sun and the sky: below 8 deg of sun elevation the sky, the sea and the
light on the boats turn warm (orange at the horizon), below 2 deg they darken towards dusk (the
sun 6 deg below the horizon: civil dusk); ``overcast`` greys the sky and the sea and flattens
the light and the waves; ``glare`` lays the sun's glitter path on the water below it, where it
is in view, and a halo on the horizon. A scene with the sun at 8 deg or higher, no overcast and
no glare (every scene of :func:`random_scene`) is drawn as before these existed, pixel for
pixel.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from seahelm.perception.camera_model import R_BC, CameraParams, horizon_row, intrinsics

__all__ = ["Background", "SceneParams", "background", "random_scene", "sky_and_sea"]

FloatArray = NDArray[np.float64]
F32 = NDArray[np.float32]
_TILE, _TEXEL_M, _SEA_CAP_M = 512, 0.25, 600.0  # sea texture: texels, metres per texel, range


@dataclass(frozen=True, slots=True)
class SceneParams:
    """Sky, sea and light. Sun azimuth counter-clockwise from east like yaw."""

    seed: int = 0
    sea_state: float = 0.5  # 0 calm .. 1 rough: texture contrast, whitecaps, wave speed
    sun_elevation_deg: float = 35.0
    sun_azimuth_deg: float = 120.0
    haze_distance_m: float = 1500.0  # e-folding distance of the blend towards the horizon colour
    overcast: float = 0.0  # 0 clear .. 1 a grey sky, flat light
    glare: float = 0.0  # 0 none .. 1 a bright glitter path below the sun


def random_scene(rng: np.random.Generator) -> SceneParams:
    """A random scene: seed, sea state, sun and haze."""
    return SceneParams(
        seed=int(rng.integers(2**31)),
        sea_state=float(rng.uniform(0.1, 1.0)),
        sun_elevation_deg=float(rng.uniform(8.0, 70.0)),
        sun_azimuth_deg=float(rng.uniform(0.0, 360.0)),
        haze_distance_m=float(rng.uniform(400.0, 4000.0)),
    )


@dataclass(frozen=True, eq=False)
class Background:
    sky: NDArray[np.uint8]  # (H, W, 3) sky gradient
    row0: int  # first sea row
    gx: F32  # water-plane point of each sea pixel, body frame [m] (range capped)
    gy: F32
    fade: F32  # texture amplitude per sea pixel (grey levels, fades with distance)
    base: F32  # (Hs, W, 3) sea colour without texture
    tile: F32  # periodic wave texture on the water plane, _TEXEL_M per texel
    haze: FloatArray  # horizon colour: boats blend towards it with distance
    drift_mps: tuple[float, float]  # wave pattern velocity (east, north)
    boat_light: FloatArray  # (3,) BGR gains of the light on the boats: ones in daylight
    glare: F32 | None  # (H, 3 W) glare of the sun straight ahead, a frame to either side
    glare_shift_px: float  # columns the glare moves per radian the sun is off the camera axis
    sun_azimuth_rad: float  # world, counter-clockwise from east
    camera_yaw_rad: float  # the camera's axis off the bow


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
def background(scene: SceneParams, params: CameraParams) -> Background:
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
    horizon, zenith, sea, boat_light, light = _sky_light(scene, horizon, zenith, sea, light)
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
    if scene.overcast > 0.0:  # flat light: the waves show less
        fade = fade * (1.0 - 0.5 * scene.overcast)
    wind = float(rng.uniform(0.0, 2.0 * math.pi))
    speed = 0.5 + 1.5 * scene.sea_state
    return Background(
        sky=np.clip(sky, 0, 255).astype(np.uint8),
        row0=row0,
        gx=ground[..., 0].astype(np.float32),
        gy=ground[..., 1].astype(np.float32),
        fade=(fade * 45.0 * light).astype(np.float32),
        base=base.astype(np.float32),
        tile=_sea_tile(rng, scene.sea_state, wind),
        haze=np.asarray(horizon * light, dtype=np.float64),
        drift_mps=(speed * math.cos(wind), speed * math.sin(wind)),
        boat_light=boat_light,
        glare=_glare(scene, params, elev, row0) if scene.glare > 0.0 else None,
        glare_shift_px=float(k[0, 0]),
        sun_azimuth_rad=math.radians(scene.sun_azimuth_deg),
        camera_yaw_rad=math.radians(params.yaw_deg),
    )


#: the warm light of a low sun and the light of dusk (BGR): horizon, zenith, sea, on the boats
_WARM = (np.array([80.0, 150.0, 235.0]), np.array([150.0, 95.0, 90.0]),
         np.array([70.0, 60.0, 62.0]), np.array([0.80, 0.92, 1.10]))  # fmt: skip
#: an overcast sky and sea (BGR)
_GREY = (np.array([200.0, 200.0, 198.0]), np.array([172.0, 170.0, 168.0]),
         np.array([100.0, 98.0, 88.0]))  # fmt: skip


def _sky_light(
    scene: SceneParams, horizon: FloatArray, zenith: FloatArray, sea: FloatArray, light: float
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, float]:
    """The colours of the horizon, zenith and sea, the light's gains on the boats and the
    scene's light level, for the sun's elevation and the overcast (module docstring)."""
    elev = scene.sun_elevation_deg
    warm = min(max((8.0 - elev) / 10.0, 0.0), 1.0)  # 0 from 8 deg up, 1 at -2 deg
    dark = min(max((2.0 - elev) / 8.0, 0.0), 1.0)  # 0 from 2 deg up, 1 at -6 deg
    boat = np.ones(3)
    if warm > 0.0:
        horizon = horizon + warm * (_WARM[0] - horizon)
        zenith = (zenith + warm * (_WARM[1] - zenith)) * (1.0 - 0.55 * dark)
        sea = sea + warm * (_WARM[2] - sea)
        boat = boat + warm * (_WARM[3] - boat)
        light *= 1.0 - 0.72 * dark
        boat = boat * light / (0.8 + 0.2 * math.sin(math.radians(8.0)))
    if scene.overcast > 0.0:
        o = scene.overcast
        horizon = horizon + o * (_GREY[0] - horizon)
        zenith = zenith + o * (_GREY[1] - zenith)
        sea = sea + o * (_GREY[2] - sea)
        light *= 1.0 - 0.3 * o
        boat = boat * (1.0 - 0.3 * o)
    return horizon, zenith, sea, boat, light


def _glare(scene: SceneParams, params: CameraParams, elev: FloatArray, row0: int) -> F32:
    """The glare of the sun on the optical axis (grey levels, the frame's height and three
    times its width, centred on the frame): a halo on the horizon and a glitter path down the
    sea, narrow far off, wide near; shifted per frame to where the sun is
    (:func:`sky_and_sea`)."""
    h, w = params.height_px, params.width_px
    cols = np.arange(3 * w, dtype=np.float64) - 0.5 * (3 * w - 1)  # a frame to either side
    rows = np.arange(h, dtype=np.float64)
    sun_row = float(horizon_row(params)) - math.radians(scene.sun_elevation_deg) * float(
        intrinsics(params)[1, 1]
    )
    halo = np.exp(-(cols[None, :] ** 2 + (rows[:, None] - sun_row) ** 2) / (2.0 * (0.06 * w) ** 2))
    out = 120.0 * halo
    if row0 < h:
        below = np.maximum(-elev[row0:, :1], 1e-4)  # depression of each sea row [rad]
        width = 0.02 * w + 1.5 * below * w  # the path widens towards the vessel
        path = np.exp(-(cols[None, :] ** 2) / (2.0 * width**2)) * np.exp(-below / 0.25)
        out[row0:] += 160.0 * path
    return (scene.glare * out).astype(np.float32)


def sky_and_sea(bg: Background, x: float, y: float, yaw: float, t_s: float) -> NDArray[np.uint8]:
    """The background of one frame: the wave texture is fixed to the water and drifts."""
    img = bg.sky.copy()
    if bg.row0 < img.shape[0]:
        c, s, period = math.cos(yaw), math.sin(yaw), _TILE * _TEXEL_M
        ox = (x - bg.drift_mps[0] * t_s) % period / _TEXEL_M
        oy = (y - bg.drift_mps[1] * t_s) % period / _TEXEL_M
        mx = cv2.addWeighted(bg.gx, c / _TEXEL_M, bg.gy, -s / _TEXEL_M, ox)
        my = cv2.addWeighted(bg.gx, s / _TEXEL_M, bg.gy, c / _TEXEL_M, oy)
        tex = cv2.remap(bg.tile, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)
        tex = cv2.multiply(tex, bg.fade)
        if bg.glare is not None:  # glitter: the path lit where the waves face the sun
            tex = tex + _shifted(bg, yaw)[bg.row0 :] * (0.6 + np.clip(tex / 20.0, -0.6, 1.4))
        tex = cv2.cvtColor(tex, cv2.COLOR_GRAY2BGR)
        img[bg.row0 :] = cv2.add(bg.base, tex, dtype=cv2.CV_8U)
    if bg.glare is not None:
        sky = cv2.cvtColor(_shifted(bg, yaw)[: bg.row0], cv2.COLOR_GRAY2BGR)
        img[: bg.row0] = cv2.add(img[: bg.row0].astype(np.float32), sky, dtype=cv2.CV_8U)
    return img


def _shifted(bg: Background, yaw: float) -> F32:
    """The glare where the sun is: its bearing off the camera's axis (counter-clockwise) puts
    it left of the centre; nothing when it is behind the camera."""
    assert bg.glare is not None
    off = math.remainder(bg.sun_azimuth_rad - yaw - bg.camera_yaw_rad, 2.0 * math.pi)
    if abs(off) >= 0.5 * math.pi - 0.05:
        return np.zeros_like(bg.glare[:, : bg.glare.shape[1] // 3])
    w = bg.glare.shape[1] // 3
    shift = round(-bg.glare_shift_px * math.tan(off))  # whole columns: a window of the three
    if abs(shift) >= w:
        return np.zeros_like(bg.glare[:, :w])
    return bg.glare[:, w - shift : 2 * w - shift]
