"""Algorithm 1 (Lucas-Kanade with a forward-backward check) on synthetic images.

The images are sums of Gaussian blobs evaluated at the pixel centres, so a patch moved by a
subpixel offset is rendered exactly, up to the uint8 rounding.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from numpy.typing import ArrayLike, NDArray

from seahelm.perception.boxes import box_iou
from seahelm.perception.grayscale import to_gray
from seahelm.perception.tracking import TrackerOutput, TrackerParams, TrackerState, track

H, W = 360, 640
BACKGROUND = 90.0


@dataclass(frozen=True)
class Blobs:
    centres: NDArray[np.float64]  # (n, 2) in the patch frame
    sigmas: NDArray[np.float64]
    amps: NDArray[np.float64]
    size: tuple[float, float]  # (w, h) of the patch


def make_blobs(
    rng: np.random.Generator,
    w: float,
    h: float,
    n: int = 120,
    x_range: tuple[float, float] = (0, 1),
) -> Blobs:
    sig = rng.uniform(1.5, 3.0, n)
    lo, hi = x_range
    cx = rng.uniform(lo * w + 3 * sig, hi * w - 3 * sig)
    cy = rng.uniform(3 * sig, h - 3 * sig)
    amps = rng.choice([-1.0, 1.0], n) * rng.uniform(30.0, 60.0, n)
    return Blobs(np.column_stack([cx, cy]), sig, amps, (w, h))


def merge(a: Blobs, b: Blobs) -> Blobs:
    return Blobs(
        np.vstack([a.centres, b.centres]),
        np.concatenate([a.sigmas, b.sigmas]),
        np.concatenate([a.amps, b.amps]),
        a.size,
    )


def without_x(blobs: Blobs, lo: float, hi: float) -> Blobs:
    """The blobs whose 3-sigma support lies outside lo <= x <= hi."""
    x, s = blobs.centres[:, 0], blobs.sigmas
    keep = (x + 3 * s < lo) | (x - 3 * s > hi)
    return Blobs(blobs.centres[keep], blobs.sigmas[keep], blobs.amps[keep], blobs.size)


def render(
    objects: list[tuple[Blobs, tuple[float, float]]], bgr: bool = False
) -> NDArray[np.uint8]:
    img = np.full((H, W), BACKGROUND)
    yy, xx = np.mgrid[0:H, 0:W].astype(float)
    for blobs, (ox, oy) in objects:
        x0, y0 = max(int(ox) - 2, 0), max(int(oy) - 2, 0)
        x1 = min(int(ox + blobs.size[0]) + 3, W)
        y1 = min(int(oy + blobs.size[1]) + 3, H)
        sx, sy = xx[y0:y1, x0:x1], yy[y0:y1, x0:x1]
        for (cx, cy), s, a in zip(blobs.centres, blobs.sigmas, blobs.amps, strict=True):
            img[y0:y1, x0:x1] += a * np.exp(
                -((sx - cx - ox) ** 2 + (sy - cy - oy) ** 2) / (2 * s * s)
            )
    out = np.clip(np.rint(img), 0, 255).astype(np.uint8)
    return np.repeat(out[:, :, None], 3, axis=2) if bgr else out


def det(blobs: Blobs, offset: tuple[float, float], pad: float = 4.0) -> list[float]:
    ox, oy = offset
    return [ox - pad, oy - pad, ox + blobs.size[0] + pad, oy + blobs.size[1] + pad, 0.9, 1.0]


def by_id(out: TrackerOutput) -> dict[int, int]:
    return {t.id: i for i, t in enumerate(out.state.tracks)}


PARAMS = TrackerParams()


def two_frame_errors(out: TrackerOutput, shift: tuple[float, float]) -> NDArray[np.float64]:
    """Per feature observed in both of the last two frames: |s(t) - s(t-1) - shift|."""
    t = out.state.tracks[0]
    both = t.observed[:, -1] & t.observed[:, -2]
    flow = t.features[both, -1] - t.features[both, -2]
    return np.asarray(np.linalg.norm(flow - np.array(shift), axis=1))


def test_subpixel_translation_is_tracked() -> None:
    rng = np.random.default_rng(1)
    blobs = make_blobs(rng, 120, 80)
    shift = (1.37, -0.62)
    o0, o1 = (200.0, 150.0), (200.0 + shift[0], 150.0 + shift[1])
    out0 = track(TrackerState(), render([(blobs, o0)], bgr=True), [det(blobs, o0)], PARAMS)
    assert len(out0.state.tracks) == 1 and out0.updates[0].new
    n0 = out0.state.tracks[0].features.shape[0]
    assert n0 == PARAMS.max_features
    out1 = track(out0.state, render([(blobs, o1)], bgr=True), [det(blobs, o1)], PARAMS)
    up = out1.updates[0]
    assert not up.new and up.detection_index == 0
    err = two_frame_errors(out1, shift)
    assert err.shape[0] >= 0.9 * n0
    assert err.max() < 0.2
    assert up.parallax
    assert up.sum_flow_px == pytest.approx(err.shape[0] * np.hypot(*shift), rel=0.02)
    assert up.kept_px.shape == (err.shape[0], 2)


def _outlier_scene(
    params: TrackerParams,
) -> tuple[NDArray[np.float64], TrackerOutput, tuple[float, float], float, tuple[float, float]]:
    """Frame 0 (with two injected points on flat background), frame 1 with the left half
    of the patch re-randomised; returns (frame-0 features, output of frame 1, ...)."""
    rng = np.random.default_rng(2)
    w, h = 150.0, 80.0
    blobs = make_blobs(rng, w, h, n=160)
    shift = (0.8, 0.4)
    o0, o1 = (200.0, 150.0), (200.0 + shift[0], 150.0 + shift[1])
    box0 = det(blobs, o0, pad=4.0)
    box0[2] += 40.0  # a flat, textureless stretch inside the box on the right
    out0 = track(TrackerState(), render([(blobs, o0)]), [box0], params)
    t0 = out0.state.tracks[0]
    # injected wrong points: on the flat background, where LK has nothing to lock on
    injected = np.array([[o0[0] + w + 25.0, o0[1] + 20.0], [o0[0] + w + 30.0, o0[1] + 60.0]])
    feats = np.concatenate([t0.features, injected[:, None, :]], axis=0)
    track0 = type(t0)(t0.id, t0.box, t0.frames, feats, t0.age, t0.missed, 0.9, 1)
    state0 = TrackerState((track0,), out0.state.gray, out0.state.next_id, 0)
    cut = w / 2.0
    moved = merge(without_x(blobs, 0.0, cut), make_blobs(rng, w, h, n=80, x_range=(0.0, 0.5)))
    box1 = list(np.add(box0, [shift[0], shift[1], shift[0], shift[1], 0, 0]))
    out1 = track(state0, render([(moved, o1)]), [box1], params)
    return feats[:, -1], out1, shift, cut, o0


@pytest.mark.parametrize("gate", [None, 3.0])
def test_forward_backward_rejects_changed_content_and_injected_points(gate: float | None) -> None:
    prev, out1, shift, cut, o0 = _outlier_scene(TrackerParams(flow_outlier_factor=gate))
    up, t1 = out1.updates[0], out1.state.tracks[0]
    local_x = prev[:, 0] - o0[0]
    is_injected = np.zeros(prev.shape[0], dtype=bool)
    is_injected[-2:] = True
    changed = local_x < cut - 10.0  # the whole LK window inside the re-randomised region
    intact = (local_x > cut + 10.0) & ~is_injected
    assert changed.sum() >= 10 and intact.sum() >= 10
    # the kept features are the rows of the new track seen in both frames, in input order
    both = t1.observed[:, -2] & t1.observed[:, -1]
    was = t1.features[both, -2]
    survived = (np.linalg.norm(prev[:, None, :] - was[None], axis=2) == 0.0).any(axis=1)
    assert survived.sum() == both.sum() == up.kept_px.shape[0]
    assert up.rejected_px.shape[0] == prev.shape[0] - survived.sum()
    err = np.linalg.norm(t1.features[both, -1] - was - np.array(shift), axis=1)
    assert not survived[is_injected].any()
    assert survived[intact].mean() >= 0.95
    # the forward-backward check alone rejects most features whose content changed ...
    assert survived[changed].mean() <= 0.25
    # ... and with the median-flow gate every kept feature is a correct track
    if gate is None:
        assert (err > 0.5).sum() <= 0.1 * err.shape[0]
    else:
        assert err.max() < 0.5
        assert survived[changed].mean() <= 0.05


def test_identities_kept_through_motion_and_a_missed_frame() -> None:
    rng = np.random.default_rng(3)
    a, b = make_blobs(rng, 100, 60), make_blobs(rng, 80, 70)
    va, vb = (2.3, 0.4), (-1.7, -0.3)
    params = TrackerParams(max_missed=1)
    state = TrackerState()
    ids: dict[str, int] = {}
    for f in range(7):
        oa = (100.0 + va[0] * f, 120.0 + va[1] * f)
        ob = (420.0 + vb[0] * f, 200.0 + vb[1] * f)
        dets = [det(a, oa), det(b, ob)]
        if f % 2:
            dets = dets[::-1]  # the detector's order means nothing
        if f == 3:
            dets = [det(a, oa)]  # b is not detected in this frame
        out = track(state, render([(a, oa), (b, ob)]), np.array(dets), params)
        state = out.state
        assert len(state.tracks) == 2
        boxes = {t.id: t.box for t in state.tracks}
        for name, blob, o in (("a", a, oa), ("b", b, ob)):
            truth = np.array(det(blob, o)[:4])
            best = max(boxes, key=lambda i: float(box_iou(boxes[i], truth)[0, 0]))
            assert box_iou(boxes[best], truth)[0, 0] > 0.9
            if f == 0:
                ids[name] = best
            assert best == ids[name], f"frame {f}: {name} changed identity"
        tb = state.tracks[by_id(out)[ids["b"]]]
        ub = out.updates[by_id(out)[ids["b"]]]
        if f == 3:
            assert tb.missed == 1 and ub.detection_index is None
            # the predicted box follows the median flow of b's features
            np.testing.assert_allclose(tb.box, det(b, ob)[:4], atol=0.3)
            assert ub.kept_px.shape[0] > 20
        else:
            assert tb.missed == 0 and ub.detection_index is not None
        assert state.tracks[by_id(out)[ids["a"]]].age == f
    assert state.next_id == 2
    # histories: consecutive frames, capped at max_history
    ta = state.tracks[by_id(out)[ids["a"]]]
    assert ta.frames.tolist() == list(range(7 - params.max_history, 7))[-7:]
    fr, px = ta.history(0)
    assert fr.shape[0] == px.shape[0] >= 2 and fr[-1] == 6


def test_track_dropped_after_max_missed() -> None:
    rng = np.random.default_rng(4)
    a = make_blobs(rng, 80, 60)
    img = render([(a, (300.0, 150.0))])
    params = TrackerParams(max_missed=2)
    out = track(TrackerState(), img, [det(a, (300.0, 150.0))], params)
    tid = out.state.tracks[0].id
    for missed in (1, 2):
        out = track(out.state, img, np.empty((0, 6)), params)
        assert [t.id for t in out.state.tracks] == [tid]
        assert out.state.tracks[0].missed == missed
    out = track(out.state, img, np.empty((0, 6)), params)
    assert out.state.tracks == () and out.dropped_ids == (tid,)


def test_frames_the_detector_did_not_look_at_carry_the_tracks() -> None:
    """detections None: boxes follow the flow, no miss is counted, no track starts."""
    rng = np.random.default_rng(14)
    a, b = make_blobs(rng, 90, 60), make_blobs(rng, 70, 50)
    va = (2.1, 0.3)
    params = TrackerParams(max_missed=0)  # a frame counted as missed would drop the track
    out = track(TrackerState(), render([(a, (150.0, 120.0))]), [det(a, (150.0, 120.0))], params)
    for f in range(1, 5):
        oa = (150.0 + va[0] * f, 120.0 + va[1] * f)
        # b appears in frame 1, but the detector looks only at frame 4
        dets = np.array([det(a, oa), det(b, (400.0, 200.0))]) if f == 4 else None
        out = track(out.state, render([(a, oa), (b, (400.0, 200.0))]), dets, params)
        if f < 4:
            assert len(out.state.tracks) == 1 and out.state.tracks[0].missed == 0
            assert out.updates[0].detection_index is None
            np.testing.assert_allclose(out.state.tracks[0].box, det(a, oa)[:4], atol=0.3)
    assert len(out.state.tracks) == 2 and out.state.tracks[0].age == 4
    assert [u.detection_index for u in out.updates] == [0, 1]


def test_static_pair_has_no_parallax() -> None:
    rng = np.random.default_rng(5)
    a = make_blobs(rng, 100, 70)
    img = render([(a, (250.0, 140.0))])
    out = track(TrackerState(), img, [det(a, (250.0, 140.0))], PARAMS)
    out = track(out.state, img.copy(), [det(a, (250.0, 140.0))], PARAMS)
    up = out.updates[0]
    assert up.kept_px.shape[0] >= 30
    assert up.mean_flow_px < 0.05
    assert not up.parallax


def test_lost_features_are_replaced() -> None:
    rng = np.random.default_rng(6)
    a = make_blobs(rng, 100, 70)
    o = (250.0, 140.0)
    out = track(TrackerState(), render([(a, o)]), [det(a, o)], PARAMS)
    tid = out.state.tracks[0].id
    fresh = make_blobs(rng, 100, 70)  # the whole patch changes: nothing tracks
    out = track(out.state, render([(fresh, o)]), [det(fresh, o)], PARAMS)
    up, t = out.updates[0], out.state.tracks[0]
    assert t.id == tid
    assert up.kept_px.shape[0] < PARAMS.min_features
    assert up.extracted_px.shape[0] >= PARAMS.min_features
    assert t.features.shape[0] == up.kept_px.shape[0] + up.extracted_px.shape[0]
    assert t.features.shape[0] <= PARAMS.max_features


def test_empty_detections_give_no_tracks() -> None:
    img = render([])
    empties: list[ArrayLike] = [np.empty((0, 6)), [], np.zeros((0,))]
    for empty in empties:
        out = track(TrackerState(), img, empty, PARAMS)
        assert out.state.tracks == () and out.updates == ()
        out = track(out.state, img, empty, PARAMS)
        assert out.state.tracks == () and out.state.frame_index == 1


def test_detection_filtering_keeps_input_rows() -> None:
    rng = np.random.default_rng(8)
    a = make_blobs(rng, 80, 60)
    img = render([(a, (300.0, 150.0))])
    dets = np.array(
        [
            [10.0, 10.0, 10.0, 40.0, 0.9, 0.0],  # empty box
            [700.0, 10.0, 800.0, 40.0, 0.9, 0.0],  # outside the image
            [40.0, 40.0, 90.0, 90.0, 0.1, 0.0],  # below min_confidence
            det(a, (300.0, 150.0)),
        ]
    )
    out = track(TrackerState(), img, dets, TrackerParams(min_confidence=0.5))
    assert len(out.state.tracks) == 1
    assert out.updates[0].detection_index == 3 and out.state.tracks[0].label == 1
    out = track(out.state, img, dets, TrackerParams(min_confidence=0.5))
    assert out.updates[0].detection_index == 3 and not out.updates[0].new


def test_box_iou_and_gray() -> None:
    iou = box_iou([[0, 0, 10, 10]], [[5, 0, 15, 10], [20, 20, 30, 30], [0, 0, 10, 10]])
    np.testing.assert_allclose(iou, [[1 / 3, 0.0, 1.0]])
    bgr = np.zeros((4, 5, 3), dtype=np.uint8)
    bgr[..., 2] = 255
    assert to_gray(bgr).shape == (4, 5)
    with pytest.raises(ValueError):
        to_gray(np.zeros((4, 5), dtype=np.float32))


def test_tracks_feed_eq2() -> None:
    """A fronto-parallel textured boat side seen by a camera sliding to its right.

    That motion moves the image of the plane by exactly -f b / Z, so the blob renderer is an
    exact camera here; the track's (n, h, 2) histories go straight into eq. 2.
    """
    from seahelm.perception.triangulation import camera_pose, footprint, triangulate_batch

    f_px, depth_m, step_m = 268.5, 40.0, 0.5
    K = np.array([[f_px, 0.0, 320.0], [0.0, f_px, 180.0], [0.0, 0.0, 1.0]])
    x_bc = np.array([1.0, 0.0, 2.5])
    yaw = np.pi / 2  # looking north: the camera's right is east
    rng = np.random.default_rng(7)
    side = make_blobs(rng, 120, 50, n=150)
    poses, state = {}, TrackerState()
    for f in range(5):
        o = (260.0 - f * step_m * f_px / depth_m, 160.0)
        out = track(state, render([(side, o)]), [det(side, o)], PARAMS)
        state = out.state
        poses[out.frame_index] = camera_pose([f * step_m, 0.0], yaw, x_bc)
        assert out.updates[0].parallax or f == 0
    t = state.tracks[0]
    assert t.frames.tolist() == [0, 1, 2, 3, 4]
    tri = triangulate_batch(t.features, [poses[int(j)] for j in t.frames], K)
    assert tri.valid.mean() > 0.9
    pts = tri.points_world_m[tri.valid]
    camera_y = poses[0][1][1]
    np.testing.assert_allclose(pts[:, 1], camera_y + depth_m, rtol=0.02)
    fp = footprint(pts, 25.0)  # the side is about 120 px x 40 m / f = 18 m long
    assert fp is not None and fp.inliers.all()
    assert np.all(np.abs(fp.polygon_world_m[:, 1] - camera_y - depth_m) < 1.0)
    span_px = np.ptp(t.points[tri.valid, 0])
    assert np.ptp(fp.polygon_world_m[:, 0]) == pytest.approx(span_px * depth_m / f_px, rel=0.03)
