"""Messages exchanged between nodes: small frozen dataclasses that mirror ROS message types.

The Njord/Gemini interface messages (`PoseStamped`, `TwistStamped`, `GeneralizedForce`) keep the
field layout of their ROS types so that a ROS runtime can convert them one to one. The
conventions of that interface are *not* the internal ones: on ``/nav/pose`` position.x is the
latitude in degrees, position.y the longitude in degrees and position.z the heading in degrees
clockwise from north. Convert them only in `seahelm.sim.sensors` (simulator side) and
`seahelm.estimation` (vessel side), with the helpers of `seahelm.geometry`.

seahelm's own messages carry SI units and name their frame in every field: ``*_world`` is the
local East-North-Up plane of the scenario's geodetic origin (x east, y north), ``*_body`` the
vessel's body axes (x forward, y to port), yaw is counter-clockwise from east in radians.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "BSplinePath",
    "CameraDetections",
    "CameraTruth",
    "FusionStatus",
    "GeneralizedForce",
    "Header",
    "Image",
    "MissionGoal",
    "MissionProgress",
    "MissionStatus",
    "Obstacle",
    "ObstacleArray",
    "Odometry",
    "PlannerStatus",
    "Point",
    "PoseStamped",
    "Quaternion",
    "SafetyStatus",
    "Twist",
    "TwistStamped",
    "Vector3",
]


@dataclass(frozen=True, slots=True)
class Header:
    """std_msgs/Header (without seq): stamp in seconds of simulated or ROS time."""

    stamp_s: float
    frame_id: str = ""


@dataclass(frozen=True, slots=True)
class Point:
    """geometry_msgs/Point."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0


@dataclass(frozen=True, slots=True)
class Quaternion:
    """geometry_msgs/Quaternion."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    w: float = 1.0


@dataclass(frozen=True, slots=True)
class Vector3:
    """geometry_msgs/Vector3."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0


@dataclass(frozen=True, slots=True)
class Twist:
    """geometry_msgs/Twist."""

    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass(frozen=True, slots=True)
class PoseStamped:
    """geometry_msgs/PoseStamped.

    On Njord's ``/nav/pose``: position.x latitude [deg], position.y longitude [deg],
    position.z heading [deg, clockwise from north]; orientation unused (identity).
    """

    header: Header
    position: Point
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass(frozen=True, slots=True)
class TwistStamped:
    """geometry_msgs/TwistStamped.

    On ``/nav/twist`` the body-frame velocity over ground (linear.x surge, linear.y sway,
    angular.z yaw rate) with the boundary's signs (:mod:`seahelm.interface`; Njord's default:
    SNAME, y to starboard, yaw rate positive turning to starboard). As a velocity command
    (``/seahelm/cmd_vel*``): linear.x surge speed [m/s], angular.z yaw rate [rad/s].
    """

    header: Header
    twist: Twist


@dataclass(frozen=True, slots=True)
class GeneralizedForce:
    """Njord's GeneralizedForce on ``/force_control``: forces x, y, z and moments k, m, n.

    Only x (surge force), y (sway force) and n (yaw moment) act on the vessel; the simulator
    clamps each to +-100 as Njord does. The signs are the boundary's (:mod:`seahelm.interface`;
    Njord's default: SNAME, y to starboard, a positive n turns the bow to starboard); Njord's
    message is float32, to which ROS 1 and gRPC round the values.
    """

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    k: float = 0.0
    m: float = 0.0
    n: float = 0.0


@dataclass(frozen=True, slots=True)
class Odometry:
    """The fused (or true) state of the own vessel: nav_msgs/Odometry plus acceleration.

    A ROS runtime maps it to nav_msgs/Odometry (pose and body twist) and
    geometry_msgs/AccelStamped (world acceleration).
    """

    stamp_s: float
    x_world_m: float
    y_world_m: float
    yaw_rad: float
    surge_mps: float
    sway_mps: float
    yaw_rate_rps: float
    ax_world_mps2: float = 0.0
    ay_world_mps2: float = 0.0
    position_std_m: float = 0.0


@dataclass(frozen=True, slots=True)
class Obstacle:
    """A boat as an oriented rectangle in the world frame, with a constant velocity."""

    id: int
    x_world_m: float
    y_world_m: float
    yaw_rad: float
    length_m: float
    width_m: float
    vx_world_mps: float = 0.0
    vy_world_mps: float = 0.0


@dataclass(frozen=True, slots=True)
class ObstacleArray:
    """All obstacles known at ``stamp_s`` (an empty tuple when none). On the map's output,
    ``sensed_s`` is the stamp of the last perception update it received (``None``: none yet)."""

    stamp_s: float
    obstacles: tuple[Obstacle, ...] = ()
    sensed_s: float | None = None


@dataclass(frozen=True, slots=True)
class BSplinePath:
    """A planar B-spline path x_d(gamma) = sum_i c_i B_i(gamma) (report eq. 4).

    gamma is time-like: |dx_d/dgamma| is the planned speed in m/s. ``knots`` is the full
    clamped knot vector, ``control_points_world_m`` the (n, 2) coefficients. ``id`` grows by
    one with every new path so that followers can reset gamma.
    """

    stamp_s: float
    id: int
    degree: int
    knots: tuple[float, ...]
    control_points_world_m: tuple[tuple[float, float], ...]


@dataclass(frozen=True, slots=True)
class SafetyStatus:
    """What the safety filter did in one control step (report eq. 13-15).

    ``barrier_values`` h_i, one per obstacle, may be NaN (the filter found no safe command and
    stopped the vessel) or infinite; the other fields are finite.
    """

    stamp_s: float
    active: bool
    barrier_values: tuple[float, ...]
    solver_status: str
    nominal_surge_mps: float
    nominal_yaw_rate_rps: float
    #: the safe-speed cap on the surge while perception is silent (None: none)
    speed_cap_mps: float | None = None


@dataclass(frozen=True, slots=True)
class MissionGoal:
    """A new mission: waypoints in the world frame, visited in order (replaces the current one)."""

    stamp_s: float
    waypoints_world_m: tuple[tuple[float, float], ...]


@dataclass(frozen=True, slots=True)
class MissionStatus:
    """Progress of the outer loop along the mission."""

    stamp_s: float
    waypoints_reached: int
    finished: bool
    path_error_m: float
    gamma: float


@dataclass(frozen=True, slots=True)
class MissionProgress:
    """The path planner's word to the path follower at each step (report IV-A -> IV-B).

    ``path_id``: the path on ``/seahelm/path`` to follow (-1: none; the follower holds, with a
    zero command). ``turn_to_yaw_rad``: set while the vessel, at rest on its berth, must turn on
    the spot onto the berth's heading [rad, world frame] instead of following.
    """

    stamp_s: float
    waypoints_reached: int
    finished: bool
    path_id: int
    turn_to_yaw_rad: float | None = None


@dataclass(frozen=True, slots=True)
class FusionStatus:
    """The sensor fusion's health since the start of the run, published when it changes.

    ``rejected``: measurements the filter ignored (not finite, or gated out as outliers);
    ``resets``: re-initialisations (after a run of gated fixes, or a gap in the data);
    ``stale``: messages skipped as repeats of the last one (a frozen sensor).
    """

    stamp_s: float
    rejected: int
    resets: int
    stale: int


#: ``PlannerStatus.solver_status`` of an attempt failed on purpose (``control.planner.faults``);
#: a value, not a message: left out of ``__all__``, which lists the messages
FORCED_FAILURE = "forced_failure"


@dataclass(frozen=True, slots=True)
class PlannerStatus:
    """One planning attempt of the outer loop.

    ``usable``: the solver converged and the path passed the dense-sampling check (it was
    published on ``/seahelm/path`` with id ``path_id``). ``fallback``: "none", "shorter" (the
    path was planned to a goal halfway along the route, after the horizon's problem failed),
    "kept" (the previous path is still verified safe and stays), "soft" (no path reaches the
    goal clear of the boats' predicted motion: the path ends at rest short of it,
    `seahelm.planning.soft_goal`), "static" (no path clears the
    moving boats' predicted motion, nor does holding: the path was planned around where they
    are now, the safety filter guarding it), "emergency" (the same, and a course and speed held
    passes them further off: the path is that escape, `seahelm.planning.escape`; not usable,
    but published) or "hold" (no path, and holding clears the boats: zero command).
    ``solver_status``: IPOPT's return status, or :data:`FORCED_FAILURE` for an attempt whose
    solves were failed on purpose (fault injection: the scenario's ``control.planner.faults``).
    """

    stamp_s: float
    path_id: int
    solve_ms: float
    solver_status: str
    usable: bool
    fallback: str
    warm: bool


@dataclass(frozen=True, slots=True, eq=False)
class Image:
    """sensor_msgs/Image: ``data`` is the (height, width, 3) uint8 array (encoding "bgr8").

    Njord publishes its cameras on ``/optical/{Front,Starboard,Back,Port}/image_raw``.
    """

    header: Header
    height: int
    width: int
    encoding: str
    data: NDArray[np.uint8]


@dataclass(frozen=True, slots=True, eq=False)
class CameraTruth:
    """Simulator only: the exact ground truth of one camera frame (for scoring and tests).

    ``boxes_px`` (n, 4) [xmin, ymin, xmax, ymax]; ``footprints_world_m`` (n, 4, 2) the boats'
    water-plane rectangles; ``ids`` the obstacles' ids; ``distance_m`` from the camera.
    """

    stamp_s: float
    ids: tuple[int, ...]
    boxes_px: NDArray[np.float64]
    footprints_world_m: NDArray[np.float64]
    distance_m: NDArray[np.float64]


@dataclass(frozen=True, slots=True, eq=False)
class CameraDetections:
    """What the perception node saw in one camera frame (like vision_msgs/Detection2DArray).

    ``boxes_px`` (n, 6) [xmin, ymin, xmax, ymax, confidence, label] of the detector;
    ``kept_px`` (m, 2) the features that passed Algorithm 1's forward-backward check,
    ``rejected_px`` (k, 2) those that failed (may hold NaN: a feature the tracker lost);
    ``stamp_s`` is the image's stamp.
    """

    stamp_s: float
    boxes_px: NDArray[np.float64]
    kept_px: NDArray[np.float64]
    rejected_px: NDArray[np.float64]
