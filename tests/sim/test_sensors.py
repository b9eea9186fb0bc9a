from __future__ import annotations

import math

import numpy as np
import pytest

from seahelm.geometry import GeodeticOrigin, heading_deg_from_yaw, yaw_from_heading_deg
from seahelm.sim.sensors import GnssBias, measure_pose, measure_twist, walk_bias
from seahelm.sim.vessel import VesselState

ORIGIN = GeodeticOrigin(63.4389, 10.3990)


def test_geodetic_round_trip_and_direction() -> None:
    lat, lon = ORIGIN.to_geodetic(100.0, 200.0)
    assert lat > ORIGIN.latitude_deg and lon > ORIGIN.longitude_deg
    e, n = ORIGIN.to_enu(lat, lon)
    assert (e, n) == pytest.approx((100.0, 200.0), abs=1e-6)
    far = ORIGIN.to_enu(*ORIGIN.to_geodetic(30_000.0, -20_000.0))
    assert far == pytest.approx((30_000.0, -20_000.0), abs=1e-5)
    # one degree of latitude is about 111 km
    lat1, _ = ORIGIN.to_geodetic(0.0, 1000.0)
    assert (lat1 - ORIGIN.latitude_deg) * 111_000 == pytest.approx(1000.0, rel=0.01)


@pytest.mark.parametrize(
    ("heading", "yaw"), [(0.0, math.pi / 2), (90.0, 0.0), (180.0, -math.pi / 2), (270.0, -math.pi)]
)
def test_heading_convention(heading: float, yaw: float) -> None:
    assert math.isclose(math.cos(yaw_from_heading_deg(heading)), math.cos(yaw), abs_tol=1e-12)
    assert math.isclose(math.sin(yaw_from_heading_deg(heading)), math.sin(yaw), abs_tol=1e-12)
    assert heading_deg_from_yaw(yaw) == pytest.approx(heading % 360.0)


def test_pose_in_njord_convention_with_noise() -> None:
    truth = VesselState(50.0, -20.0, 0.0, 1.0, 0.0, 0.0)  # heading east
    rng = np.random.default_rng(1)
    errors, headings = [], []
    for _ in range(2000):
        pose = measure_pose(0.0, truth, GnssBias(), ORIGIN, 0.5, 1.0, rng)
        errors.append(np.subtract(ORIGIN.to_enu(pose.position.x, pose.position.y), (50.0, -20.0)))
        headings.append(pose.position.z)
    err = np.array(errors)
    assert np.std(err, axis=0) == pytest.approx([0.5, 0.5], rel=0.1)
    assert np.mean(headings) == pytest.approx(90.0, abs=0.1)
    assert np.std(headings) == pytest.approx(1.0, rel=0.1)


def test_bias_walk_rate_and_seed() -> None:
    def walk(seed: int) -> GnssBias:
        rng = np.random.default_rng(seed)
        b = GnssBias()
        for _ in range(1000):
            b = walk_bias(b, 1.0, 0.1, rng)
        return b

    assert walk(3) == walk(3)
    finals = np.array([[walk(s).east_m, walk(s).north_m] for s in range(200)])
    assert np.std(finals) == pytest.approx(0.1 * math.sqrt(1000), rel=0.15)


def test_twist_is_body_frame_on_snames_axes() -> None:
    """Drifting to port and turning counter-clockwise: negative y and r on SNAME's axes (y to
    starboard, r about the downward axis), Njord's default."""
    truth = VesselState(0.0, 0.0, 1.0, 1.2, 0.1, 0.05)
    tw = measure_twist(0.0, truth, 0.0, 0.0, np.random.default_rng(0))
    assert (tw.twist.linear.x, tw.twist.linear.y, tw.twist.angular.z) == (1.2, -0.1, -0.05)
