"""The camera pipeline on rendered frames with ground-truth boxes (the detector stands aside)."""

from __future__ import annotations

import numpy as np
import pytest

from seahelm.messages import Obstacle
from seahelm.perception.camera_model import CameraParams, camera_pose, intrinsics
from seahelm.perception.camera_pipeline import (
    BoatEstimate,
    CameraPipelineParams,
    CameraPipelineState,
    PerceptionOutput,
    _extrude,
    perceive,
)
from seahelm.sim.boat_model import random_appearance
from seahelm.sim.camera import render
from seahelm.sim.sky_and_sea import random_scene
from seahelm.sim.vessel import VesselState


def _run(boats: list[Obstacle], frames: int = 30) -> list[tuple[float, float]]:
    rng = np.random.default_rng(1)
    params, scene = CameraParams(), random_scene(rng)
    K = intrinsics(params)
    looks = [(o, random_appearance(rng)) for o in boats]
    state, pp, out = CameraPipelineState(), CameraPipelineParams(), []
    for k in range(frames):
        x = k / 3.0  # 1 m/s, 3 frames/s
        frame = render(VesselState(x, 0.0, 0.0, 1.0, 0.0, 0.0), looks, params, scene, k)
        boxes = np.column_stack(
            [frame.boxes, np.ones(len(frame.boxes)), np.zeros(len(frame.boxes))]
        )
        pose = camera_pose(x, 0.0, 0.0, params)
        result = perceive(state, frame.image, pose, boxes.reshape(-1, 6), K, pp, k / 3.0)
        state = result.state
        for e in result.estimates:
            ob = boats[0]
            true = float(np.hypot(ob.x_world_m - pose[1][0], ob.y_world_m - pose[1][1]))
            out.append((e.range_m, true))
    return out


def test_a_boat_off_the_bow_is_ranged_by_triangulation() -> None:
    boat = Obstacle(3, 50.0 * np.cos(0.3), 50.0 * np.sin(0.3), 0.8, 12.0, 4.0)
    ranges = _run([boat])
    assert len(ranges) >= 15  # a footprint in most frames once the tracks have parallax
    errors = [abs(r - t) / t for r, t in ranges[-10:]]
    assert float(np.median(errors)) < 0.10


def test_a_frame_with_no_boats_yields_no_obstacles() -> None:
    assert _run([], frames=8) == []


def test_waterline_bounds_the_range_from_below() -> None:
    from seahelm.perception.camera_pipeline import waterline_range

    params = CameraParams()
    K = intrinsics(params)
    pose = camera_pose(0.0, 0.0, 0.0, params)
    boat = Obstacle(1, 80.0, 0.0, 0.0, 10.0, 3.0)
    frame = render(
        VesselState(0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        [(boat, random_appearance(np.random.default_rng(0)))],
        params,
        random_scene(np.random.default_rng(0)),
        0,
    )
    near = waterline_range(frame.boxes[0], pose, K, 2.0)
    nearest_hull_m = 80.0 - 5.0 - params.x_body_m[0]
    assert 0.5 * nearest_hull_m < near < nearest_hull_m
    sky_box = np.array([300.0, 10.0, 340.0, 60.0])  # entirely above the horizon
    assert waterline_range(sky_box, pose, K, 2.0) == 0.0


def test_a_boat_dead_ahead_is_ranged_by_its_waterline() -> None:
    """Head-on there is next to no parallax: the waterline gives the range, within its std."""
    boat = Obstacle(2, 60.0, 0.0, 0.5 * np.pi, 10.0, 3.0)  # bow-on, its near face 55 m off
    ranges = _run([boat], frames=12)
    assert len(ranges) >= 10  # one footprint per detected frame, from the first
    errors = [abs(r - t) / t for r, t in ranges]
    assert max(errors) < 0.08


def test_waterline_range_std_grows_with_range_squared() -> None:
    from seahelm.perception.camera_pipeline import waterline

    params = CameraParams()
    K = intrinsics(params)
    pose = camera_pose(0.0, 0.0, 0.0, params)
    v0 = K[1, 2]
    near = waterline(np.array([300.0, v0, 340.0, v0 + 8.0]), pose, K, 1.0)
    far = waterline(np.array([300.0, v0, 340.0, v0 + 2.0]), pose, K, 1.0)
    assert near is not None and far is not None
    assert far.range_m > 3.5 * near.range_m
    ratio = far.range_std_m / near.range_std_m
    assert 0.9 * (far.range_m / near.range_m) ** 2 < ratio < 1.1 * (far.range_m / near.range_m) ** 2
    assert waterline(np.array([300.0, 10.0, 340.0, v0 - 1.0]), pose, K, 1.0) is None


def test_a_far_boat_on_its_waterline_alone_is_not_published() -> None:
    """At 250 m one pixel of box bottom is ~150 m of range: no estimate is better than that."""
    boat = Obstacle(2, 250.0, 0.0, 0.5 * np.pi, 10.0, 3.0)
    assert _run([boat], frames=6) == []


def test_the_near_face_of_a_box_off_the_bow_lies_across_the_line_of_sight() -> None:
    """Far off the optical axis the water below a box's bottom corners lies at different ranges
    (a plane at one depth in front of the camera); the near face is at the range of the box's
    middle, between the bearings of its edges."""
    from seahelm.perception.camera_pipeline import waterline

    params = CameraParams()
    K = intrinsics(params)
    pose = camera_pose(0.0, 0.0, 0.0, params)
    wl = waterline(np.array([560.0, 180.0, 620.0, 200.0]), pose, K, 1.0)  # 40-47 deg to starboard
    assert wl is not None
    camera = pose[1][:2]
    ranges = np.hypot(*(wl.face_world_m - camera).T)
    assert np.allclose(ranges, wl.range_m)
    bearings = np.arctan2(*(wl.face_world_m - camera)[:, ::-1].T)
    rays = np.linalg.inv(K) @ np.array([[560.0, 620.0], [200.0, 200.0], [1.0, 1.0]])
    expected = np.arctan2(-rays[0], rays[2])  # camera x to starboard, world y to port
    assert np.allclose(bearings, expected, atol=1e-9)


def _first_frame(
    boat: Obstacle,
    state: CameraPipelineState,
    confirm_frames: int = 1,
    detected: bool = True,
    looked: bool = True,
) -> tuple[PerceptionOutput, float]:
    """``perceive`` on one rendered frame of ``boat`` from the origin, with its true box (none
    unless ``detected``; None, the detector not run, unless ``looked``); a new track is
    published from its first frame by default."""
    rng = np.random.default_rng(2)
    params, scene = CameraParams(), random_scene(rng)
    frame = render(
        VesselState(0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        [(boat, random_appearance(rng))],
        params,
        scene,
        0,
    )
    boxes = np.column_stack([frame.boxes, np.ones(len(frame.boxes)), np.zeros(len(frame.boxes))])
    pose = camera_pose(0.0, 0.0, 0.0, params)
    pp = CameraPipelineParams(confirm_frames=confirm_frames)
    dets = (boxes if detected else boxes[:0]) if looked else None
    out = perceive(state, frame.image, pose, dets, intrinsics(params), pp, 0.0)
    return out, float(np.hypot(boat.x_world_m, boat.y_world_m))


def test_a_new_track_is_published_once_it_passed_the_gate_in_frames_in_a_row() -> None:
    """One frame's estimate within the gate is not enough (one box 3 px low puts a far boat
    near, within the gate): the track is published from its second frame in a row, and a frame
    it is missed in starts the row again."""
    boat = Obstacle(1, 40.0, 0.0, 0.5 * np.pi, 10.0, 3.0)
    first, _ = _first_frame(boat, CameraPipelineState(), confirm_frames=2)
    assert first.estimates == () and list(first.state.passes.values()) == [1]
    second, r_true = _first_frame(boat, first.state, confirm_frames=2)
    (estimate,) = second.estimates
    assert estimate.range_m == pytest.approx(r_true, rel=0.1)
    assert second.state.published == {estimate.track_id} and second.state.passes == {}
    missed, _ = _first_frame(boat, first.state, confirm_frames=2, detected=False)
    assert missed.estimates == () and missed.state.passes == {}
    again, _ = _first_frame(boat, missed.state, confirm_frames=2)
    assert again.estimates == ()  # the row starts again
    # a frame the detector did not look at gives no estimate and leaves the row as it was
    carried, _ = _first_frame(boat, first.state, confirm_frames=2, looked=False)
    assert carried.estimates == () and carried.state.passes == first.state.passes
    (later,) = _first_frame(boat, carried.state, confirm_frames=2)[0].estimates
    assert later.track_id == estimate.track_id


def test_a_boat_seen_by_its_waterline_alone_is_as_deep_as_it_is_wide() -> None:
    """One frame: no parallax, so the footprint is the near face between the box's edges,
    swept away from the camera by ``hidden_depth_ratio`` (1) of its width."""
    boat = Obstacle(1, 40.0, 0.0, 0.5 * np.pi, 10.0, 3.0)  # broadside, dead ahead
    out, _ = _first_frame(boat, CameraPipelineState())
    (estimate,) = out.estimates
    poly = estimate.polygon_world_m
    depth, width = np.ptp(poly[:, 0]), np.ptp(poly[:, 1])
    assert width == pytest.approx(10.0, rel=0.15)  # the box spans the boat's length
    assert depth == pytest.approx(width, rel=1e-6)
    assert np.min(poly[:, 0]) == pytest.approx(40.0 - 1.5, rel=0.08)  # the near face


def test_a_published_track_stays_published_up_to_the_confirmed_gate() -> None:
    """At about 100 m the waterline's deviation is 0.2-0.3 of the range: a new track is not
    published, one published before is (a gate on the estimate alone passes the short ones)."""
    boat = Obstacle(1, 100.0, 0.0, 0.5 * np.pi, 10.0, 3.0)
    fresh, _ = _first_frame(boat, CameraPipelineState())
    assert fresh.estimates == ()
    (track,) = fresh.state.tracker.tracks
    confirmed = CameraPipelineState(published=frozenset({track.id}))
    out, r_true = _first_frame(boat, confirmed)
    (estimate,) = out.estimates
    assert estimate.range_m == pytest.approx(r_true, rel=0.1)
    assert out.state.published == frozenset({track.id})


def test_a_footprint_is_as_deep_as_wide_and_as_deep_as_the_shortest_boat() -> None:
    """The far side is hidden: a near face 10 m across, 40 m ahead, is swept 10 m away (depth
    ratio 1); one 3 m across (a boat seen end on) 6 m, the shortest of the known boat sizes."""
    camera = np.array([0.0, 0.0])
    for across, depth in ((10.0, 10.0), (3.0, 6.0)):
        face = np.array([[40.0, -across / 2], [40.0, across / 2]])
        poly = _extrude(face, camera, 1.0, 6.0)
        assert np.ptp(poly[:, 0]) == pytest.approx(depth)
        assert poly[:, 0].min() == pytest.approx(40.0)  # the near face stays where it was
        assert np.ptp(poly[:, 1]) == pytest.approx(across)


def _closing(boat_xy: tuple[float, float], boat_vx: float, frames: int = 60) -> list[BoatEstimate]:
    """The estimates of a boat 12 x 4 m heading west at ``boat_vx`` (east), seen from a vessel
    going east at 1 m/s, 3 frames/s, with its true boxes."""
    rng = np.random.default_rng(3)
    params, scene = CameraParams(), random_scene(rng)
    K, look, pp = intrinsics(params), random_appearance(rng), CameraPipelineParams()
    state = CameraPipelineState()
    out: list[BoatEstimate] = []
    for k in range(frames):
        t = k / 3.0
        boat = Obstacle(1, boat_xy[0] + boat_vx * t, boat_xy[1], np.pi, 12.0, 4.0)
        frame = render(VesselState(t, 0.0, 0.0, 1.0, 0.0, 0.0), [(boat, look)], params, scene, k)
        boxes = np.column_stack(
            [frame.boxes, np.ones(len(frame.boxes)), np.zeros(len(frame.boxes))]
        )
        result = perceive(state, frame.image, camera_pose(t, 0.0, 0.0, params), boxes, K, pp, t)
        state = result.state
        out += result.estimates
    return out


def test_a_boat_coming_head_on_is_measured_closing_and_a_static_one_is_not() -> None:
    head_on = [e.closing_world_mps for e in _closing((90.0, 5.0), -1.0)]
    measured = [v for v in head_on if v is not None]
    assert len(measured) >= 10  # once 9 s of its estimates are in the window
    assert all(abs(vx - -1.0) < 0.15 and abs(vy) < 0.15 for vx, vy in measured)
    static = [e.closing_world_mps for e in _closing((60.0, 8.0), 0.0)]
    assert len(static) >= 30 and all(v is None for v in static)


def test_a_boat_measured_closing_is_outlined_without_triangulated_points() -> None:
    # it passes 5 m off the bow: at the end its features have the parallax to triangulate
    estimates = _closing((110.0, 5.0), -1.0, frames=150)
    closing = [e for e in estimates if e.closing_world_mps is not None]
    assert len(closing) >= 50
    assert all(len(e.points_world_m) == 0 for e in closing)
    static = _closing((60.0, 8.0), 0.0)
    assert any(len(e.points_world_m) > 0 for e in static)
