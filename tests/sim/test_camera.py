from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from seahelm.geometry import rectangle_corners
from seahelm.interface import CAMERA_YAW_DEG
from seahelm.messages import Obstacle
from seahelm.parameters import camera_params
from seahelm.perception.camera_model import (
    R_BC,
    CameraParams,
    back_project,
    camera_pose,
    horizon_row,
    intrinsics,
    project,
    sea_row,
)
from seahelm.schema.perception import Camera
from seahelm.sim.boat_model import BOAT_KINDS, BoatAppearance, boat_model, random_appearance
from seahelm.sim.camera import render
from seahelm.sim.sky_and_sea import SceneParams, background, random_scene
from seahelm.sim.vessel import VesselState

PARAMS = CameraParams()
SCENE = SceneParams(seed=11)
ORIGIN = VesselState(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
RED = BoatAppearance(hull_bgr=(40, 40, 200), superstructure_bgr=(60, 60, 220))
GREEN = BoatAppearance(
    hull_bgr=(0, 220, 0), superstructure_bgr=(30, 250, 30), stripe_bgr=(0, 160, 0)
)


def _boat(
    i: int, x: float, y: float, yaw: float, length: float = 10.0, width: float = 3.0
) -> Obstacle:
    return Obstacle(i, x, y, yaw, length, width)


def test_intrinsics_and_mount_rotation() -> None:
    k = intrinsics(PARAMS)
    f = 320.0 / math.tan(math.radians(50.0))
    assert k == pytest.approx(np.array([[f, 0, 319.5], [0, f, 179.5], [0, 0, 1]]))
    r = R_BC(PARAMS)
    assert r @ np.array([0.0, 0.0, 1.0]) == pytest.approx([1.0, 0.0, 0.0])  # optical axis: bow
    assert r @ np.array([1.0, 0.0, 0.0]) == pytest.approx([0.0, -1.0, 0.0])  # right: starboard
    assert r @ np.array([0.0, 1.0, 0.0]) == pytest.approx([0.0, 0.0, -1.0])  # down
    down = R_BC(CameraParams(pitch_deg=10.0)) @ np.array([0.0, 0.0, 1.0])
    assert down == pytest.approx([math.cos(0.1745329), 0.0, -math.sin(0.1745329)], abs=1e-6)


def test_camera_pose_eq1() -> None:
    yaw = 0.7
    r_wc, x_wc = camera_pose(10.0, -5.0, yaw, PARAMS)
    fwd, left = (
        np.array([math.cos(yaw), math.sin(yaw), 0.0]),
        np.array([-math.sin(yaw), math.cos(yaw), 0]),
    )
    assert x_wc == pytest.approx(np.array([10.0, -5.0, 1.5]) + fwd)
    assert r_wc @ r_wc.T == pytest.approx(np.eye(3)) and np.linalg.det(r_wc) == pytest.approx(1.0)
    k = intrinsics(PARAMS)
    pts = np.array([x_wc + 50 * fwd, x_wc + 50 * fwd + 10 * left, x_wc + 50 * fwd - 10 * left])
    uv, depth = project(pts, r_wc, x_wc, k)
    assert uv[0] == pytest.approx(k[:2, 2], abs=1e-9) and depth[0] == pytest.approx(50.0)
    assert uv[1, 0] < k[0, 2] - 10 and uv[2, 0] > k[0, 2] + 10  # port left, starboard right
    uv_up, _ = project(x_wc + 50 * fwd + [0, 0, 2.0], r_wc, x_wc, k)
    assert uv_up[0, 1] < k[1, 2] - 5  # up is up in the image
    behind, d = project(x_wc - 5 * fwd, r_wc, x_wc, k)
    assert d[0] < 0 and np.isnan(behind).all()


def test_horizon_row_with_pitch() -> None:
    k = intrinsics(PARAMS)
    assert horizon_row(PARAMS) == pytest.approx(k[1, 2])
    pitched = CameraParams(pitch_deg=5.0)
    assert horizon_row(pitched) == pytest.approx(k[1, 2] - k[0, 0] * math.tan(math.radians(5)))
    assert horizon_row(pitched) < k[1, 2] - 20  # pitched down: the horizon moves up
    for params in (PARAMS, pitched):
        r_wc, x_wc = camera_pose(3.0, 4.0, -2.0, params)
        far = x_wc + 1e5 * np.array([math.cos(-2.0), math.sin(-2.0), 0.0])
        far[2] = 0.0  # on the water, far away
        uv, _ = project(far, r_wc, x_wc, intrinsics(params))
        assert uv[0, 1] == pytest.approx(horizon_row(params), abs=0.01)
    image = render(ORIGIN, [], pitched, SCENE, 0).image.astype(float)
    row = math.floor(horizon_row(pitched))
    sky_rows, sea_rows = image[row - 30 : row + 1], image[row + 20 : row + 60]
    assert sky_rows.std(axis=1).mean() < 3.0 < sea_rows.std(axis=1).mean()  # smooth sky


def test_sea_row_is_where_the_water_ahead_projects() -> None:
    for params in (PARAMS, CameraParams(pitch_deg=5.0), CameraParams(x_body_m=(1.0, 0.0, 4.0))):
        r_wc, x_wc = camera_pose(3.0, 4.0, -2.0, params)
        for forward_m in (6.0, 20.0):
            p = x_wc + forward_m * np.array([math.cos(-2.0), math.sin(-2.0), 0.0])
            p[2] = 0.0
            uv, _ = project(p, r_wc, x_wc, intrinsics(params))
            assert uv[0, 1] == pytest.approx(sea_row(params, forward_m), abs=0.01)
    assert sea_row(PARAMS, 6.0) > sea_row(PARAMS, 20.0) > horizon_row(PARAMS)


def test_projection_round_trip() -> None:
    rng = np.random.default_rng(3)
    r_wc, x_wc = camera_pose(-20.0, 7.0, 2.5, CameraParams(pitch_deg=3.0))
    k = intrinsics(PARAMS)
    pts = x_wc + (rng.uniform(-1, 1, (50, 3)) * [5, 5, 2] + [0, 0, 0]) @ r_wc.T
    pts += (r_wc @ np.array([0.0, 0.0, 1.0])) * rng.uniform(5, 200, (50, 1))
    uv, depth = project(pts, r_wc, x_wc, k)
    assert (depth > 0).all()
    assert back_project(uv, depth, r_wc, x_wc, k) == pytest.approx(pts, abs=1e-9)


def test_broadside_boat_ahead_box_size_and_ground_truth() -> None:
    ob = _boat(4, 100.0, 0.0, math.pi / 2, 10.0, 3.0)
    frame = render(ORIGIN, [(ob, RED)], PARAMS, SCENE, 0)
    k = frame.K
    assert frame.ids.tolist() == [4] and frame.visible_fraction == pytest.approx([1.0])
    x0, y0, x1, y1 = frame.boxes[0]
    near_face_m = 100.0 - 1.0 - 1.5  # camera 1 m forward of the hull centre, half the beam
    assert x1 - x0 == pytest.approx(k[0, 0] * 10.0 / near_face_m, rel=0.03)
    assert (x0 + x1) / 2 == pytest.approx(k[0, 2], abs=0.5)
    assert y0 < k[1, 2] < y1  # the camera height (1.5 m) lies within the boat's height
    assert frame.distance_m == pytest.approx([99.0])
    assert frame.footprints_world_m[0] == pytest.approx(
        rectangle_corners(100, 0, math.pi / 2, 10, 3)
    )
    v = frame.vertices_world_m[0]
    assert v[:4, :2] == pytest.approx(frame.footprints_world_m[0]) and v[4:, :2] == pytest.approx(
        v[:4, :2]
    )
    assert v[:4, 2] == pytest.approx(0.0) and v[4:, 2] == pytest.approx(RED.freeboard_m)
    # the hull box projects inside the reported box
    uv, _ = project(v, frame.R_WC, frame.x_WC, k)
    assert (uv[:, 0] >= x0 - 0.07).all() and (uv[:, 0] <= x1 + 0.07).all()  # 1/16 px grid


def test_occlusion_visible_fraction_and_colours() -> None:
    far, near = _boat(1, 120.0, 0.0, math.pi / 2, 24.0, 6.0), _boat(2, 50.0, 1.0, math.pi / 2, 8.0)
    alone = render(ORIGIN, [(far, RED)], PARAMS, SCENE, 0)
    both = render(ORIGIN, [(far, RED), (near, GREEN)], PARAMS, SCENE, 0)
    swapped = render(ORIGIN, [(near, GREEN), (far, RED)], PARAMS, SCENE, 0)
    assert np.array_equal(
        both.image, swapped.image
    )  # the draw order does not depend on input order
    assert both.ids.tolist() == [1, 2]
    assert alone.visible_fraction[0] == pytest.approx(1.0)
    assert 0.2 < both.visible_fraction[0] < 0.9 and both.visible_fraction[1] == pytest.approx(1.0)
    assert both.boxes[0] == pytest.approx(alone.boxes[0], abs=0.6)  # keeps its visible extent
    x0, y0, x1, y1 = np.round(both.boxes[1]).astype(int)
    patch = both.image[y0 : y1 + 1, x0 : x1 + 1].astype(int)
    green = patch[..., 1] > np.maximum(patch[..., 0], patch[..., 2]) + 30
    assert green.mean() > 0.5
    before = alone.image[y0 : y1 + 1, x0 : x1 + 1].astype(int)
    assert (before[..., 1] > np.maximum(before[..., 0], before[..., 2]) + 30).mean() < 0.05


def test_boats_behind_or_outside_the_view_are_not_listed() -> None:
    empty = render(ORIGIN, [], PARAMS, SCENE, 0)
    hidden = [(_boat(1, -40.0, 0.0, 0.3), RED), (_boat(2, 10.0, 60.0, 0.0), RED)]
    frame = render(ORIGIN, hidden, PARAMS, SCENE, 0)
    assert len(frame.ids) == 0 and frame.boxes.shape == (0, 4)
    assert frame.vertices_world_m.shape == (0, 8, 3) and frame.footprints_world_m.shape == (0, 4, 2)
    assert np.array_equal(frame.image, empty.image)
    # at the left edge of the view: listed, box clipped to the image
    edge = render(ORIGIN, [(_boat(3, 40.0, 47.0, 0.0), RED)], PARAMS, SCENE, 0)
    assert edge.ids.tolist() == [3] and edge.boxes[0, 0] == 0.0 and edge.boxes[0, 2] > 5
    # a long boat alongside, partly behind the camera: clipped at the near plane
    side = render(ORIGIN, [(_boat(5, 0.0, 8.0, 0.0, 40.0, 4.0), RED)], PARAMS, SCENE, 0)
    assert side.ids.tolist() == [5] and side.boxes[0, 0] == 0.0 and side.boxes[0, 2] < 319.5
    # its lowest visible point: the waterline of the near side (y = 6 m) at the left image edge
    f = side.K[0, 0]
    depth = 6.0 / side.K[0, 2] * f  # the ray through column 0 meets y = 6 m at this depth
    assert side.boxes[0, 3] == pytest.approx(side.K[1, 2] + f * 1.5 / depth, abs=1.0)


def test_same_seed_same_image() -> None:
    boats = [(_boat(1, 60.0, -5.0, 1.0), RED), (_boat(2, 90.0, 20.0, 2.0), GREEN)]
    own = VesselState(12.0, -3.0, 0.2, 1.0, 0.0, 0.0)
    a = render(own, boats, PARAMS, SCENE, 5)
    background.cache_clear()
    boat_model.cache_clear()
    b = render(own, boats, PARAMS, SceneParams(seed=11), 5)
    assert np.array_equal(a.image, b.image) and np.array_equal(a.boxes, b.boxes)
    other = render(own, boats, PARAMS, SceneParams(seed=12), 5)
    assert not np.array_equal(a.image, other.image)
    later = render(own, boats, PARAMS, SCENE, 6)  # the sea moves a little, the sky does not
    row = math.floor(horizon_row(PARAMS))
    assert np.array_equal(a.image[: row - 10], later.image[: row - 10])
    assert 0.0 < np.abs(a.image[row + 20 :].astype(int) - later.image[row + 20 :]).mean() < 20.0
    assert random_scene(np.random.default_rng(4)) == random_scene(np.random.default_rng(4))


@pytest.mark.parametrize("kind", BOAT_KINDS)
def test_every_kind_renders(kind: str) -> None:
    rng = np.random.default_rng(1)
    apps = [random_appearance(rng) for _ in range(30)]
    assert {a.kind for a in apps} == set(BOAT_KINDS)
    app = next(a for a in apps if a.kind == kind)
    frame = render(
        ORIGIN, [(_boat(8, 40.0, 3.0, 2.2, 15.0, 5.0), app)], PARAMS, random_scene(rng), 0
    )
    assert frame.ids.tolist() == [8] and frame.visible_fraction == pytest.approx([1.0])


def test_texture_corners_track_between_nearby_poses() -> None:
    ob = _boat(21, 35.0, 2.0, 0.5, 12.0, 4.0)
    app = BoatAppearance(kind="workboat")
    own0, own1 = ORIGIN, VesselState(1.0, 0.3, 0.02, 0.0, 0.0, 0.0)
    f0, f1 = (render(o, [(ob, app)], PARAMS, SCENE, i) for i, o in enumerate((own0, own1)))
    g0, g1 = (cv2.cvtColor(f.image, cv2.COLOR_BGR2GRAY) for f in (f0, f1))
    x0, y0, x1, y1 = f0.boxes[0].astype(int)
    mask = np.zeros_like(g0)
    mask[y0 : y1 + 1, x0 : x1 + 1] = 255
    pts = cv2.goodFeaturesToTrack(g0, 60, 0.01, 3, mask=mask)
    assert pts is not None and len(pts) >= 20
    fwd, st, _ = cv2.calcOpticalFlowPyrLK(g0, g1, pts, None)
    back, st2, _ = cv2.calcOpticalFlowPyrLK(g1, g0, fwd, None)
    keep = (
        (st.ravel() == 1) & (st2.ravel() == 1) & (np.linalg.norm(back - pts, axis=2).ravel() < 0.5)
    )
    assert keep.mean() > 0.7
    # the kept features move like the boat: compare with the projected hull centre
    centre = np.array([[ob.x_world_m, ob.y_world_m, 1.0]])
    c0, _ = project(centre, f0.R_WC, f0.x_WC, f0.K)
    c1, _ = project(centre, f1.R_WC, f1.x_WC, f1.K)
    flow = np.median((fwd - pts)[keep, 0], axis=0)
    assert np.linalg.norm(c1[0] - c0[0]) > 3.0
    assert flow == pytest.approx(c1[0] - c0[0], abs=1.5)


@pytest.mark.parametrize("name", ["Front", "Starboard", "Back", "Port"])
def test_each_camera_sees_a_boat_in_its_sector_and_not_one_outside_it(name: str) -> None:
    """The vessel heads north-east. One boat 60 m off, 20 deg to port of the camera's axis
    (inside its 100 deg), one 75 deg to starboard of it (outside; 10 m boats span 5 deg there):
    the first is boxed wholly inside the image, left of the centre by f tan(20 deg) (port is
    left), the second not at all."""
    params = camera_params(Camera(), name)  # type: ignore[arg-type]
    own = VesselState(5.0, -3.0, math.radians(45.0), 0.0, 0.0, 0.0)
    axis = own.yaw_rad + math.radians(CAMERA_YAW_DEG[name])  # type: ignore[index]
    x_c = camera_pose(own.x_world_m, own.y_world_m, own.yaw_rad, params)[1]

    def at(bearing: float, i: int) -> Obstacle:
        return _boat(i, x_c[0] + 60.0 * math.cos(bearing), x_c[1] + 60.0 * math.sin(bearing),
                     bearing + 0.5 * math.pi)  # fmt: skip

    inside, outside = at(axis + math.radians(20.0), 1), at(axis - math.radians(75.0), 2)
    frame = render(own, [(inside, RED), (outside, GREEN)], params, SCENE, 0)
    assert frame.ids.tolist() == [1]
    (x0, y0, x1, y1), k = frame.boxes[0], intrinsics(params)
    assert 0.0 < x0 < x1 < params.width_px - 1 and 0.0 < y0 < y1 < params.height_px - 1
    assert 0.5 * (x0 + x1) == pytest.approx(k[0, 2] - k[0, 0] * math.tan(math.radians(20.0)),
                                            abs=3.0)  # fmt: skip
