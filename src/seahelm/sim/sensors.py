"""Simulated Njord/Gemini sensors: GNSS pose in latitude/longitude, body twist, heading.

The own vessel's true ENU position plus a slow GNSS bias (a random walk of
``bias_walk_m_per_sqrt_s`` per sqrt(second) per axis) plus white noise is converted to WGS-84
latitude/longitude about the scenario origin with pymap3d, and published as Njord does on
``/nav/pose``: position.x latitude [deg], position.y longitude [deg], position.z heading
[deg clockwise from north] with white noise. ``/nav/twist`` carries the body-frame velocity
over ground with white noise, in the sign convention of the boundary (Njord's SNAME axes by
default, see :mod:`seahelm.interface`). Every draw comes from the generator passed in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from seahelm.geometry import GeodeticOrigin, heading_deg_from_yaw
from seahelm.interface import NJORD, BoundarySigns, twist_message
from seahelm.messages import Header, Point, PoseStamped, Twist, TwistStamped, Vector3
from seahelm.sim.vessel import VesselState

__all__ = [
    "SPIKE_PROBABILITY",
    "GnssBias",
    "corrupt_pose",
    "corrupt_twist",
    "measure_pose",
    "measure_twist",
    "walk_bias",
]

#: the share of messages a ``spike`` fault throws off
SPIKE_PROBABILITY = 0.2


@dataclass(frozen=True, slots=True)
class GnssBias:
    east_m: float = 0.0
    north_m: float = 0.0


def walk_bias(
    bias: GnssBias, dt_s: float, walk_m_per_sqrt_s: float, rng: np.random.Generator
) -> GnssBias:
    """One step of the GNSS bias random walk."""
    if walk_m_per_sqrt_s == 0.0:
        return bias
    de, dn = rng.normal(0.0, walk_m_per_sqrt_s * math.sqrt(dt_s), 2)
    return GnssBias(bias.east_m + float(de), bias.north_m + float(dn))


def measure_pose(
    t_s: float,
    truth: VesselState,
    bias: GnssBias,
    origin: GeodeticOrigin,
    noise_std_m: float,
    heading_noise_std_deg: float,
    rng: np.random.Generator,
) -> PoseStamped:
    """A noisy ``/nav/pose`` in Njord's convention (latitude, longitude, heading degrees)."""
    ne, nn, nh = rng.normal(0.0, 1.0, 3)
    lat, lon = origin.to_geodetic(
        truth.x_world_m + bias.east_m + noise_std_m * float(ne),
        truth.y_world_m + bias.north_m + noise_std_m * float(nn),
    )
    heading = (heading_deg_from_yaw(truth.yaw_rad) + heading_noise_std_deg * float(nh)) % 360.0
    return PoseStamped(Header(t_s, "wgs84"), Point(lat, lon, heading))


def measure_twist(
    t_s: float,
    truth: VesselState,
    noise_std_mps: float,
    yaw_rate_noise_std_rps: float,
    rng: np.random.Generator,
    signs: BoundarySigns = NJORD,
) -> TwistStamped:
    """A noisy ``/nav/twist``: body-frame velocity over ground and yaw rate, with the
    boundary's ``signs`` (see seahelm.interface)."""
    nu, nv, nr = rng.normal(0.0, 1.0, 3)
    return twist_message(
        Header(t_s, "base_link"),
        truth.surge_mps + noise_std_mps * float(nu),
        truth.sway_mps + noise_std_mps * float(nv),
        truth.yaw_rate_rps + yaw_rate_noise_std_rps * float(nr),
        signs,
    )


def _offset(kind: str, size: float, rng: np.random.Generator) -> tuple[float, float]:
    """A fault's offset (along, across): a bias along the first axis, or a spike in a random
    direction one message in five (every draw from ``rng``, whether it spikes or not)."""
    spikes, direction = rng.random() < SPIKE_PROBABILITY, rng.uniform(0.0, 2.0 * math.pi)
    if kind == "bias":
        return size, 0.0
    if kind == "spike" and spikes:
        return size * math.cos(direction), size * math.sin(direction)
    return 0.0, 0.0


def corrupt_pose(
    msg: PoseStamped, kind: str, size: float, origin: GeodeticOrigin, rng: np.random.Generator
) -> PoseStamped:
    """A faulty fix: every value NaN (``nan``), or the fix moved by ``size`` metres
    (``bias``: east; ``spike``: a random direction, one message in five)."""
    if kind == "nan":
        return PoseStamped(msg.header, Point(math.nan, math.nan, math.nan))
    de, dn = _offset(kind, size, rng)
    east, north = origin.to_enu(msg.position.x, msg.position.y)
    lat, lon = origin.to_geodetic(east + de, north + dn)
    return PoseStamped(msg.header, Point(lat, lon, msg.position.z))


def corrupt_twist(
    msg: TwistStamped, kind: str, size: float, rng: np.random.Generator
) -> TwistStamped:
    """A faulty twist: every value NaN (``nan``), or off by ``size`` m/s (``bias``: surge;
    ``spike``: surge and sway in a random direction, one message in five)."""
    t = msg.twist
    if kind == "nan":
        nan = Vector3(math.nan, math.nan, math.nan)
        return TwistStamped(msg.header, Twist(nan, nan))
    du, dv = _offset(kind, size, rng)
    linear = Vector3(t.linear.x + du, t.linear.y + dv, t.linear.z)
    return TwistStamped(msg.header, Twist(linear, t.angular))
