"""Eq. 2 (depth from k views by SVD), its validity checks, and the boat footprint."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from numpy.typing import NDArray

from seahelm.perception.triangulation import (
    R_BC_FORWARD,
    CameraPose,
    FootprintParams,
    TriangulationParams,
    camera_pose,
    footprint,
    project,
    triangulate,
    triangulate_batch,
)

FloatArray = NDArray[np.float64]

# 640 x 360 camera with a 100 deg horizontal field of view (Njord's cameras, scaled down)
F_PX = 320.0 / math.tan(math.radians(50.0))
K = np.array([[F_PX, 0.0, 320.0], [0.0, F_PX, 180.0], [0.0, 0.0, 1.0]])
X_BC = np.array([1.0, 0.0, 2.5])  # camera 1 m ahead of the centre of mass, 2.5 m up


def rz(psi: float) -> FloatArray:
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def r_bc() -> FloatArray:
    """Camera axes (x right, y down, z forward) in the body frame (x fwd, y left, z up)."""
    x_right = np.array([0.0, -1.0, 0.0])
    y_down = np.array([0.0, 0.0, -1.0])
    z_fwd = np.array([1.0, 0.0, 0.0])
    return np.column_stack([x_right, y_down, z_fwd])


def pose_eq1(x_b: FloatArray, psi: float) -> CameraPose:
    """Eq. 1: R_WC = R_z(psi) R_BC, x_WC = R_z(psi) x_BC + x_B."""
    return rz(psi) @ r_bc(), rz(psi) @ X_BC + x_b


def pixel(point: FloatArray, pose: CameraPose) -> FloatArray:
    r_wc, x_wc = pose
    cam = r_wc.T @ (point - x_wc)
    assert cam[2] > 0.0
    s = K @ cam
    return np.asarray(s[:2] / s[2])


def line_poses(k: int, baseline_m: float, target: FloatArray) -> list[CameraPose]:
    """k poses along the x axis over ``baseline_m``, yawing to keep ``target`` roughly ahead."""
    poses = []
    for j, x in enumerate(np.linspace(0.0, baseline_m, k)):
        x_b = np.array([x, 0.0, 0.0])
        psi = math.atan2(target[1], target[0] - x) + 0.04 * math.sin(j)
        poses.append(pose_eq1(x_b, psi))
    return poses


TARGET = np.array([40.0, 92.0, 1.5])  # about 100 m away, 66 deg left of the track


def test_r_bc_and_eq1_helper() -> None:
    np.testing.assert_array_equal(R_BC_FORWARD, r_bc())
    r, x = camera_pose([3.0, -2.0], 0.7, X_BC)
    r_ref, x_ref = pose_eq1(np.array([3.0, -2.0, 0.0]), 0.7)
    np.testing.assert_allclose(r, r_ref)
    np.testing.assert_allclose(x, x_ref)
    # a point straight ahead of the bow lands on the principal point
    pose = camera_pose([0.0, 0.0], 0.0, [0.0, 0.0, 2.5])
    np.testing.assert_allclose(project([[50.0, 0.0, 2.5]], pose, K), [[320.0, 180.0]])
    # up in the world is up in the image (smaller y); left (+y world) is smaller x
    up_left = project([[50.0, 5.0, 7.5]], pose, K)[0]
    assert up_left[0] < 320.0 and up_left[1] < 180.0
    assert np.isnan(project([[-50.0, 0.0, 2.5]], pose, K)).all()


@pytest.mark.parametrize("k", [2, 3, 4, 6])
def test_noise_free_point_recovered(k: int) -> None:
    poses = line_poses(k, 10.0, TARGET)
    pix = np.array([pixel(TARGET, p) for p in poses])
    tri = triangulate(pix, poses, K)
    assert tri.valid and tri.reason == "ok"
    assert np.linalg.norm(tri.point_world_m - TARGET) < 1e-6 * np.linalg.norm(TARGET)
    depths = [(p[0].T @ (TARGET - p[1]))[2] for p in poses]
    np.testing.assert_allclose(tri.depths_m, depths, rtol=1e-8)
    assert tri.reprojection_error_px < 1e-6
    assert 0.08 < tri.parallax_rad < 0.1  # about 10 m x sin(66 deg) / 100 m


def test_a_boat_closing_at_the_vessels_speed_triangulates_at_half_its_range() -> None:
    """Eq. 2 holds for static points: a point coming at the camera as fast as the camera goes
    changes its bearing as a static one at half the range would (why the camera pipeline does
    not triangulate a boat measured closing)."""
    ts = np.arange(24) / 3.0  # 8 s at 3 frames/s, the vessel at 1 m/s along x
    poses = [pose_eq1(np.array([t, 0.0, 0.0]), 0.0) for t in ts]
    for speed, expected in ((0.0, 1.0), (-1.0, 0.5)):
        pix = [
            pixel(np.array([35.0 + speed * (t - ts[-1]), 5.0, 1.0]), p)
            for t, p in zip(ts, poses, strict=True)
        ]
        tri = triangulate(np.array(pix), poses, K)
        assert tri.valid
        ratio = np.hypot(*(tri.point_world_m - poses[-1][1])[:2]) / np.hypot(
            35.0 - poses[-1][1][0], 5.0
        )
        assert ratio == pytest.approx(expected, rel=1e-3)


def test_far_from_the_map_origin() -> None:
    offset = np.array([25_000.0, -40_000.0, 0.0])
    poses = [(r, x + offset) for r, x in line_poses(4, 10.0, TARGET)]
    pix = np.array([pixel(TARGET + offset, p) for p in poses])
    tri = triangulate(pix, poses, K)
    assert tri.valid
    assert np.linalg.norm(tri.point_world_m - TARGET - offset) < 1e-5


def test_noise_grows_gracefully() -> None:
    poses = line_poses(4, 10.0, TARGET)
    clean = np.array([pixel(TARGET, p) for p in poses])
    rng = np.random.default_rng(0)
    trials = 400
    levels = [0.0, 0.25, 0.5, 1.0, 2.0]
    mean_rel = []
    for sigma in levels:
        noisy = clean[None] + rng.normal(0.0, sigma, (trials, *clean.shape))
        batch = triangulate_batch(noisy, poses, K, TriangulationParams(min_parallax_rad=0.0))
        err = np.linalg.norm(batch.points_world_m - TARGET, axis=1) / np.linalg.norm(TARGET)
        mean_rel.append(float(err.mean()))
    print("mean relative error vs pixel noise:", dict(zip(levels, mean_rel, strict=True)))
    assert mean_rel[0] < 1e-9
    for a, b in itertools.pairwise(mean_rel):
        assert b > 0.8 * a  # monotone, up to sampling noise
    assert mean_rel[2] < 0.05  # 0.5 px at ~105 m with a 10 m baseline
    # roughly linear in the noise while small
    assert mean_rel[3] == pytest.approx(2.0 * mean_rel[2], rel=0.3)


def test_batch_matches_single_and_handles_missing_views() -> None:
    rng = np.random.default_rng(1)
    poses = line_poses(5, 12.0, TARGET)
    pts = TARGET + rng.uniform(-4.0, 4.0, (50, 3))
    pix = np.stack([project(pts, p, K) for p in poses], axis=1)  # (50, 5, 2)
    pix += rng.normal(0.0, 0.3, pix.shape)
    observed = np.ones((50, 5), dtype=bool)
    observed[:20, :2] = False  # extracted later: seen in the last three frames only
    observed[20:30, 4] = False
    batch = triangulate_batch(pix, poses, K, observed=observed)
    assert len(batch) == 50
    for i in (0, 25, 40):
        views = np.flatnonzero(observed[i])
        single = triangulate(pix[i, views], [poses[j] for j in views], K)
        np.testing.assert_allclose(batch.points_world_m[i], single.point_world_m, rtol=1e-9)
        np.testing.assert_allclose(batch.depths_m[i, views], single.depths_m, rtol=1e-9)
        assert batch.item(i).valid == single.valid
        assert np.isnan(batch.depths_m[i, ~observed[i]]).all()
    err = np.linalg.norm(batch.points_world_m - pts, axis=1)
    assert np.median(err[batch.valid]) < 2.0
    # NaN pixels count as unobserved, one view is too few
    one = pix[:1].copy()
    one[0, 1:] = np.nan
    res = triangulate_batch(one, poses, K)
    assert not res.valid[0] and res.reasons[0] == "too few views"


def test_point_behind_the_camera_is_invalid() -> None:
    poses = line_poses(3, 10.0, TARGET)
    behind = np.array([-60.0, -20.0, 4.0])
    pix = []
    for r_wc, x_wc in poses:
        cam = r_wc.T @ (behind - x_wc)
        assert cam[2] < 0.0
        s = K @ cam
        pix.append(s[:2] / s[2])
    tri = triangulate(np.array(pix), poses, K)
    assert not tri.valid and tri.reason == "behind camera"
    assert np.all(tri.depths_m < 0.0)
    np.testing.assert_allclose(tri.point_world_m, behind, rtol=1e-6)


def test_pure_rotation_has_no_parallax() -> None:
    # the vessel turns on the spot about the camera centre
    x_c = np.array([5.0, 5.0, 2.5])
    poses = [(rz(psi) @ r_bc(), x_c) for psi in (1.1, 1.3)]
    pix = np.array([pixel(TARGET, p) for p in poses])
    assert np.linalg.norm(pix[0] - pix[1]) > 20.0  # a large optical flow, yet no baseline
    tri = triangulate(pix, poses, K)
    assert not tri.valid and tri.reason == "low parallax"
    assert tri.parallax_rad < 1e-6


def test_huge_reprojection_error_is_invalid() -> None:
    poses = line_poses(3, 10.0, TARGET)
    pix = np.array([pixel(TARGET, p) for p in poses])
    pix[1, 1] += 60.0  # the middle view sees something else
    tri = triangulate(pix, poses, K)
    assert not tri.valid and tri.reason == "reprojection error"
    assert tri.reprojection_error_px > 10.0
    loose = triangulate(pix, poses, K, TriangulationParams(max_reprojection_error_px=1e3))
    assert loose.valid


def box_points(rng: np.random.Generator, n: int) -> tuple[FloatArray, FloatArray]:
    """Points on a 10 m x 4 m x 2 m box (a boat) with its corners; and its footprint."""
    length, width, height, yaw, centre = 10.0, 4.0, 2.0, 0.4, np.array([60.0, 25.0])
    half = np.array([length / 2, width / 2])
    local = rng.uniform(-1.0, 1.0, (n, 2)) * half
    face = rng.integers(0, 2, n)  # push each point onto a side face
    local[np.arange(n), face] = np.sign(local[np.arange(n), face]) * half[face]
    corners = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * half
    local = np.vstack([local, corners, corners])
    z = np.concatenate([rng.uniform(0.0, height, n), np.zeros(4), np.full(4, height)])
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s], [s, c]])
    xy = local @ rot.T + centre
    return np.column_stack([xy, z]), corners @ rot.T + centre


def shoelace(poly: FloatArray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return float(0.5 * (x * np.roll(y, -1) - np.roll(x, -1) * y).sum())


def test_footprint_recovers_a_box() -> None:
    pts, rect = box_points(np.random.default_rng(3), 300)
    fp = footprint(pts, 10.0)
    assert fp is not None
    assert fp.inliers.all()
    assert shoelace(fp.polygon_world_m) == pytest.approx(40.0, rel=1e-9)  # counter-clockwise
    # the hull's vertices are the rectangle's corners
    d = np.linalg.norm(fp.polygon_world_m[:, None] - rect[None], axis=2)
    assert fp.polygon_world_m.shape == (4, 2)
    assert d.min(axis=1).max() < 1e-9
    np.testing.assert_allclose(fp.centre_world_m, [60.0, 25.0], atol=1e-9)


def test_footprint_drops_far_outliers() -> None:
    rng = np.random.default_rng(4)
    pts, _ = box_points(rng, 200)
    far = np.column_stack(
        [rng.uniform(80.0, 200.0, 12), rng.uniform(-100.0, 100.0, 12), rng.uniform(-5, 5, 12)]
    )
    cloud = np.vstack([pts, far, [[np.nan, 0.0, 0.0]]])
    fp = footprint(cloud, 10.0)
    assert fp is not None
    assert fp.inliers[: pts.shape[0]].all() and not fp.inliers[pts.shape[0] :].any()
    assert shoelace(fp.polygon_world_m) == pytest.approx(40.0, rel=1e-9)
    # unknown length: the default radius applies
    fp2 = footprint(cloud, None, FootprintParams(default_radius_m=8.0))
    assert fp2 is not None and fp2.inliers[: pts.shape[0]].all()


def test_footprint_too_few_points_and_collinear() -> None:
    assert footprint(np.empty((0, 3)), 10.0) is None
    assert footprint([[1.0, 2.0, 0.0], [2.0, 2.0, 1.0]], 10.0) is None
    # three points, one far away: two inliers are too few
    assert footprint([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [50.0, 0.0, 0.0]], 4.0) is None
    # points on one side of a hull (all in a vertical plane): a thin rectangle
    side = np.column_stack([np.linspace(0, 8, 20), np.full(20, 3.0), np.linspace(0, 2, 20)])
    fp = footprint(side, 10.0, FootprintParams(min_width_m=0.5))
    assert fp is not None
    assert shoelace(fp.polygon_world_m) == pytest.approx(8.0 * 0.5, rel=1e-6)
