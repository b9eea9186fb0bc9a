"""The simulator's onboard RGB camera: a fast box-world renderer of report eq. 1's camera.

The camera model (intrinsics, mount, projection) is the vessel side's
(:mod:`seahelm.perception.camera_model`). Boats (:mod:`seahelm.sim.boat_model`) are stacks of
textured boxes drawn with cv2.fillConvexPoly: back faces culled, boats ordered by a separating
axis of their footprints, boxes of one boat ordered towards the camera height, so the occlusion
of these convex solids is exact. Sky and sea come from :mod:`seahelm.sim.sky_and_sea`. Every
random draw is seeded.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from seahelm.geometry import obstacle_corners
from seahelm.messages import Obstacle
from seahelm.perception.camera_model import CameraParams, PlanarPose, camera_pose, intrinsics
from seahelm.sim.boat_model import BoatAppearance, BoatModel, boat_model
from seahelm.sim.sky_and_sea import SceneParams, background, sky_and_sea

__all__ = ["Frame", "render"]

FloatArray = NDArray[np.float64]
_NEAR_M = 0.1  # near plane: faces are clipped to z_cam >= 0.1 m
_SHIFT = 4  # sub-pixel bits for cv2.fillConvexPoly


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


def _rz(yaw_rad: float) -> FloatArray:
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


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


@functools.lru_cache(maxsize=512)
def _sphere(m: BoatModel) -> tuple[float, float]:
    """The height of the centre and the radius of a sphere about the boat's vertical axis that
    holds every vertex of the boat (its own frame)."""
    z = m.vertices[:, 2]
    mid = 0.5 * (float(z.min()) + float(z.max()))
    return mid, float(np.sqrt(((m.vertices - [0.0, 0.0, mid]) ** 2).sum(axis=1)).max())


def _beside(
    m: BoatModel, centre: FloatArray, r_wc: FloatArray, x_wc: FloatArray, k: FloatArray, w: int
) -> bool:
    """Whether the boat lies wholly outside the camera's horizontal field of view (behind it
    included), so that it would draw no pixel: its bounding sphere beyond one of the two side
    planes of the view, widened by 2 pixels for the anti-aliased edges. A camera looking
    elsewhere (a side or back camera) skips the boats it cannot see."""
    mid, radius = _sphere(m)
    c = (centre + np.array([0.0, 0.0, mid]) - x_wc) @ r_wc  # the sphere centre, camera frame
    half = math.atan((0.5 * w + 2.0) / float(k[0, 0]))
    ca, sa = math.cos(half), math.sin(half)
    return bool(c[0] * ca - c[2] * sa > radius or -c[0] * ca - c[2] * sa > radius)


def _draw_boat(
    img: NDArray[np.uint8],
    ids: NDArray[np.uint8],
    label: int,
    ob: Obstacle,
    app: BoatAppearance,
    cam: tuple[FloatArray, FloatArray, FloatArray],
    light: FloatArray,
    haze: tuple[FloatArray, float],
    ambient: FloatArray,
) -> list[NDArray[np.int32]]:
    """Draw one boat (faces, texture) and its label into ids; return its face polygons.
    ``light``: the sun's direction; ``ambient``: the light's BGR gains (ones by day)."""
    r_wc, x_wc, k = cam
    m = boat_model(ob.id, ob.length_m, ob.width_m, app)
    rz, centre = _rz(ob.yaw_rad), np.array([ob.x_world_m, ob.y_world_m, 0.0])
    if _beside(m, centre, r_wc, x_wc, k, img.shape[1]):
        return []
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
            col = (1 - hz) * shade[fi] * (m.colours[fi] * ambient) + hz * haze[0]
            cv2.fillConvexPoly(img, pts, col.tolist(), cv2.LINE_AA, _SHIFT)
            cv2.fillConvexPoly(ids, pts, (label,), cv2.LINE_8, _SHIFT)
            polys.append(pts)
            if e == a + 4 or np.ptp(quv, axis=0).min() < 4.0:
                continue  # no texture on faces a few pixels across
            ok = pc[a + 4 : e, 2].reshape(-1, 4).min(axis=1) >= _NEAR_M
            ppts = np.round(uv[a + 4 : e].reshape(-1, 4, 2)[ok] * scale).astype(np.int32)
            pcol = (1 - hz) * shade[fi] * (m.patch_colours[fi][ok] * ambient) + hz * haze[0]
            for p, c in zip(ppts, pcol.tolist(), strict=True):
                cv2.fillConvexPoly(img, p, c, cv2.LINE_AA, _SHIFT)
    return polys


def _visible_boxes(
    ids: NDArray[np.uint8],
    drawn: list[tuple[int, list[NDArray[np.int32]], FloatArray, bool]],
    w: int,
    h: int,
) -> list[tuple[int, FloatArray, float]]:
    """(boat, box of its visible part, visible fraction) of each drawn boat seen at all: the box
    from the id buffer where the boat is occluded or cut by the image border."""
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
    return rows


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
    bg = background(scene, params)
    img = sky_and_sea(bg, own.x_world_m, own.y_world_m, own.yaw_rad, frame_index / params.rate_hz)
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
            img, ids, i + 1, *boats[i], (r_wc, x_wc, k), light,
            (bg.haze, scene.haze_distance_m), bg.boat_light,
        )  # fmt: skip
        if polys:
            xy = np.vstack(polys) / float(1 << _SHIFT)
            lo, hi = xy.min(0), xy.max(0)
            box = np.concatenate([np.maximum(lo, 0.0), np.minimum(hi, [w - 1, h - 1])])
            if box[0] <= box[2] and box[1] <= box[3]:
                drawn.append((i, polys, box, bool(lo.min() < 0 or hi[0] > w - 1 or hi[1] > h - 1)))
    rows = _visible_boxes(ids, drawn, w, h)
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
