"""The mission and the progress along it: which waypoint is next, when one counts as reached.

Waypoint i counts as reached when the estimated hull centre comes within its radius; a berth
(the last waypoint, when the mission ends at one) also needs the surge below
``ArrivalParams.berth_speed_mps`` and the heading within ``berth_heading_tolerance_rad`` of the
berth's: until then, at rest on the berth, the vessel turns on the spot onto its heading
(seahelm.control.berthing). After the last waypoint the mission is finished.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from seahelm.geometry import wrap_angle
from seahelm.messages import Odometry

__all__ = ["ArrivalParams", "MissionPlan", "Progress", "advance", "mission_from_goal"]


@dataclass(frozen=True, slots=True)
class MissionPlan:
    """Waypoints (for the hull centre) with, per waypoint, whether to stop there, the speed of
    the leg that ends there and the radius that counts as reached. ``berth_yaw_rad`` is set when
    the last waypoint is a berth."""

    waypoints_world_m: tuple[tuple[float, float], ...]
    stop_at: tuple[bool, ...]
    speeds_mps: tuple[float, ...]
    radii_m: tuple[float, ...]
    berth_yaw_rad: float | None = None


@dataclass(frozen=True, slots=True)
class ArrivalParams:
    """When the vessel is berthed: surge at most ``berth_speed_mps``, heading within
    ``berth_heading_tolerance_rad``; built from the scenario's ``control.path_following``."""

    berth_speed_mps: float
    berth_heading_tolerance_rad: float


@dataclass(frozen=True, slots=True)
class Progress:
    """Where the mission stands after one step of :func:`advance`.

    ``advanced``: a waypoint was reached in this step. ``turn_to_yaw_rad``: set while the
    vessel, at rest on the berth, must turn on the spot onto the berth's heading.
    """

    waypoint_index: int
    finished: bool
    advanced: bool
    turn_to_yaw_rad: float | None = None


def advance(
    mission: MissionPlan, index: int, finished: bool, est: Odometry, params: ArrivalParams
) -> Progress:
    """Past every waypoint that the estimated hull centre has reached, from waypoint
    ``index`` on (``finished``: the mission was already finished)."""
    advanced = False
    while not finished:
        wx, wy = mission.waypoints_world_m[index]
        radius = mission.radii_m[index]
        close = math.hypot(est.x_world_m - wx, est.y_world_m - wy) <= radius
        is_berth = mission.berth_yaw_rad is not None and index == len(mission.waypoints_world_m) - 1
        if not close or (is_berth and abs(est.surge_mps) > params.berth_speed_mps):
            break
        if is_berth and mission.berth_yaw_rad is not None:
            heading_error = wrap_angle(mission.berth_yaw_rad - est.yaw_rad)
            if abs(heading_error) > params.berth_heading_tolerance_rad:
                return Progress(index, finished, advanced, mission.berth_yaw_rad)
        index += 1
        finished = index == len(mission.waypoints_world_m)
        advanced = True
    return Progress(index, finished, advanced)


def mission_from_goal(
    mission: MissionPlan, waypoints_world_m: tuple[tuple[float, float], ...]
) -> MissionPlan:
    """A new mission through ``waypoints_world_m`` (a goal from ``/seahelm/goal``), ending at
    rest at the last, at the current mission's last leg speed and first radius (1 m/s and 5 m
    when it has none)."""
    n = len(waypoints_world_m)
    speed = mission.speeds_mps[-1] if mission.speeds_mps else 1.0
    radius = mission.radii_m[0] if mission.radii_m else 5.0
    return MissionPlan(waypoints_world_m, (False,) * (n - 1) + (True,), (speed,) * n, (radius,) * n)
