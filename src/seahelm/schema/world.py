"""The world of a scenario: geodetic origin, own vessel, environment, other boats, mission.

Headings are degrees clockwise from north; positions metres east and north of the origin.
"""

from __future__ import annotations

import math
import reprlib
from typing import Annotated, Literal

from pydantic import Field, field_validator, model_validator

from seahelm.schema.base import (
    Coordinate,
    Heading,
    Physical,
    Section,
    Size,
    Speed,
)

__all__ = [
    "Berth",
    "Environment",
    "Gusts",
    "Manoeuvre",
    "Mission",
    "ObstacleSpec",
    "Origin",
    "Pose2D",
    "Start",
    "Velocity2D",
    "Vessel",
    "Waypoint",
]


class Origin(Section):
    """Geodetic origin of the local East-North-Up frame (WGS-84)."""

    latitude_deg: Annotated[float, Field(ge=-90.0, le=90.0)] = 63.4389
    longitude_deg: Annotated[float, Field(ge=-180.0, le=180.0)] = 10.3990
    altitude_m: Annotated[float, Field(ge=-1e4, le=1e5)] = 0.0


class Pose2D(Section):
    east_m: Coordinate = 0.0
    north_m: Coordinate = 0.0
    heading_deg: Heading = 90.0


class Start(Pose2D):
    """Where the vessel starts, and its speed over ground along its heading then
    (``surge_mps``; 0: at rest). A generated encounter starts at the cruise speed, as the
    field's encounter sets and Njord's tasks ("own set speed 2 kn, reached immediately") do."""

    surge_mps: Annotated[float, Field(ge=0.0, le=50.0)] = 0.0


class Velocity2D(Section):
    east_mps: Speed = 0.0
    north_mps: Speed = 0.0


class Vessel(Section):
    """The own vessel: shape, true physical parameters and start pose (see sim/vessel.py)."""

    model: Literal["rigid-body-3dof", "surge-yaw"] = "rigid-body-3dof"
    length_m: Size = 3.0
    width_m: Size = 1.5
    mass_kg: Physical = 150.0
    yaw_inertia_kgm2: Physical = 60.0
    surge_drag_nspm: Physical = 50.0
    sway_drag_nspm: Physical = 200.0
    yaw_drag_nmsprad: Physical = 80.0
    force_limit: Physical = 100.0
    start: Start = Start()


class Gusts(Section):
    """Wind gusts: an Ornstein-Uhlenbeck force on the hull in the world frame."""

    std_n: Annotated[float, Field(ge=0.0, le=1e6)] = 0.0
    time_constant_s: Annotated[float, Field(gt=0.0, le=1e5)] = 20.0


class Environment(Section):
    current: Velocity2D = Velocity2D()
    gusts: Gusts = Gusts()


#: the latest time [s] a manoeuvre may be set at (the longest run, Scenario.duration_s)
MAX_MANOEUVRE_S = 1e7


class Manoeuvre(Section):
    """From ``at_s`` on, the boat sails course ``heading_deg`` at ``speed_mps``, its rectangle
    turned onto the course (seahelm.sim.traffic). ``at_s``: a time [s], or a window
    ``[earliest, latest]`` in which the time is drawn uniformly from the run's seed."""

    at_s: float | tuple[float, float]
    heading_deg: Heading
    speed_mps: Annotated[float, Field(ge=0.0, le=50.0)]

    @field_validator("at_s", mode="before")
    @classmethod
    def _time_or_window(cls, value: object) -> float | tuple[float, float]:
        window = isinstance(value, list | tuple)
        items = list(value) if isinstance(value, list | tuple) else [value]
        numbers = [v for v in items if isinstance(v, int | float) and not isinstance(v, bool)]
        if len(numbers) != len(items) or len(items) not in ((2,) if window else (1,)):
            raise ValueError(
                f"expected a time [s] or a window [earliest, latest], got {reprlib.repr(value)}"
            )
        for v in numbers:
            if not (math.isfinite(v) and 0.0 <= v <= MAX_MANOEUVRE_S):
                bounds = f"0-{MAX_MANOEUVRE_S:g} s"
                raise ValueError(
                    f"expected finite times within {bounds}, got {reprlib.repr(value)}"
                )
        if not window:
            return float(numbers[0])
        if numbers[1] < numbers[0]:
            raise ValueError(
                f"expected a window [earliest, latest] with earliest <= latest, got {list(numbers)}"
            )
        return float(numbers[0]), float(numbers[1])

    @property
    def window_s(self) -> tuple[float, float]:
        """``(earliest, latest)``: a given time twice."""
        return self.at_s if isinstance(self.at_s, tuple) else (self.at_s, self.at_s)


class ObstacleSpec(Section):
    """A boat: an oriented rectangle moving with a constant velocity (none: moored) until its
    first manoeuvre, then as its manoeuvres say, each one's time (or window) after the one
    before's."""

    east_m: Coordinate
    north_m: Coordinate
    heading_deg: Heading = 0.0
    length_m: Size
    width_m: Size
    velocity: Velocity2D = Velocity2D()
    manoeuvres: Annotated[tuple[Manoeuvre, ...], Field(max_length=100)] = ()

    @model_validator(mode="after")
    def _in_time_order(self) -> ObstacleSpec:
        for i in range(1, len(self.manoeuvres)):
            before, after = self.manoeuvres[i - 1].window_s[1], self.manoeuvres[i].window_s[0]
            if after <= before:
                raise ValueError(
                    f"expected manoeuvres in time order (each at_s after the one before's), "
                    f"got manoeuvres.{i}.at_s {self.manoeuvres[i].at_s} after {before:g}"
                )
        return self


class Waypoint(Section):
    east_m: Coordinate
    north_m: Coordinate


class Berth(Section):
    """A berth: the hull centre ends here at rest, heading ``heading_deg``, having come in along
    the berth's axis from ``approach_m`` out at ``speed_mps``."""

    east_m: Coordinate
    north_m: Coordinate
    heading_deg: Heading
    approach_m: Annotated[float, Field(gt=0.0, le=1e4)] = 25.0
    speed_mps: Annotated[float, Field(gt=0.0, le=50.0)] = 0.3
    goal_radius_m: Annotated[float, Field(gt=0.0, le=1e4)] = 0.5


class Mission(Section):
    waypoints: tuple[Waypoint, ...] = ()
    cruise_speed_mps: Annotated[float, Field(gt=0.0, le=50.0)] = 1.0
    goal_radius_m: Annotated[float, Field(gt=0.0, le=1e4)] = 5.0
    berth: Berth | None = None

    @model_validator(mode="after")
    def _has_goal(self) -> Mission:
        if not self.waypoints and self.berth is None:
            raise ValueError("expected at least one waypoint or a berth, got neither")
        return self
