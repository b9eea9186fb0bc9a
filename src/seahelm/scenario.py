"""Scenario files: YAML validated once, at load, into typed frozen objects.

A scenario is named (one of the bundled files in ``seahelm/scenarios``) or given as a path to a
YAML file. Every user-facing angle is a *heading* in degrees clockwise from north (nautical, as
Gemini's ``/nav/pose``); positions are metres east and north of the geodetic ``origin``. The
loaded objects keep those units; :mod:`seahelm.world` converts them into the internal frames.

Any invalid file raises :class:`~seahelm.errors.ScenarioError` with one line:
``<file>: <field.path>: expected <what>, got <value>``.
"""

from __future__ import annotations

import difflib
from importlib import resources
from pathlib import Path
from typing import Annotated, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator
from pydantic_core import ErrorDetails

from seahelm.errors import ScenarioError, UnknownNameError
from seahelm.interface import NJORD, BoundarySigns

__all__ = [
    "Scenario",
    "bundled_scenarios",
    "load_scenario",
    "parse_scenario",
]

PositiveFloat = Annotated[float, Field(gt=0.0)]
NonNegativeFloat = Annotated[float, Field(ge=0.0)]
Probability = Annotated[float, Field(ge=0.0, le=1.0)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Origin(_Model):
    """Geodetic origin of the local East-North-Up frame (WGS-84)."""

    latitude_deg: Annotated[float, Field(ge=-90.0, le=90.0)] = 63.4389
    longitude_deg: Annotated[float, Field(ge=-180.0, le=180.0)] = 10.3990
    altitude_m: float = 0.0


class Pose2D(_Model):
    east_m: float = 0.0
    north_m: float = 0.0
    heading_deg: float = 90.0


class Velocity2D(_Model):
    east_mps: float = 0.0
    north_mps: float = 0.0


class Vessel(_Model):
    """The own vessel: shape, true physical parameters and start pose (see sim/vessel.py)."""

    model: Literal["rigid-body-3dof", "surge-yaw"] = "rigid-body-3dof"
    length_m: PositiveFloat = 3.0
    width_m: PositiveFloat = 1.5
    mass_kg: PositiveFloat = 150.0
    yaw_inertia_kgm2: PositiveFloat = 60.0
    surge_drag_nspm: PositiveFloat = 50.0
    sway_drag_nspm: PositiveFloat = 200.0
    yaw_drag_nmsprad: PositiveFloat = 80.0
    force_limit: PositiveFloat = 100.0
    start: Pose2D = Pose2D()


class Gusts(_Model):
    """Wind gusts: an Ornstein-Uhlenbeck force on the hull in the world frame."""

    std_n: NonNegativeFloat = 0.0
    time_constant_s: PositiveFloat = 20.0


class Environment(_Model):
    current: Velocity2D = Velocity2D()
    gusts: Gusts = Gusts()


class Gnss(_Model):
    rate_hz: PositiveFloat = 5.0
    noise_std_m: NonNegativeFloat = 0.5
    bias_walk_m_per_sqrt_s: NonNegativeFloat = 0.01
    heading_noise_std_deg: NonNegativeFloat = 1.0


class VelocitySensor(_Model):
    rate_hz: PositiveFloat = 10.0
    noise_std_mps: NonNegativeFloat = 0.05
    yaw_rate_noise_std_rps: NonNegativeFloat = 0.01


class Dropout(_Model):
    """No message on ``topic`` between ``start_s`` and ``end_s`` (the GNSS fix and heading,
    the body twist, or the front camera's frames); with ``frozen`` the last message before it
    again and again instead, under new stamps (a hung receiver or driver)."""

    topic: Literal["/nav/pose", "/nav/twist", "/optical/Front/image_raw"] = "/nav/pose"
    start_s: NonNegativeFloat
    end_s: NonNegativeFloat
    frozen: bool = False

    @model_validator(mode="after")
    def _ordered(self) -> Dropout:
        if self.end_s < self.start_s:
            raise ValueError(f"expected end_s >= start_s, got {self.end_s} < {self.start_s}")
        return self


class Sensors(_Model):
    gnss: Gnss = Gnss()
    velocity: VelocitySensor = VelocitySensor()
    drop_probability: Probability = 0.0
    dropouts: tuple[Dropout, ...] = ()


class ObstacleSpec(_Model):
    """A boat: an oriented rectangle, optionally moving with a constant velocity."""

    east_m: float
    north_m: float
    heading_deg: float = 0.0
    length_m: PositiveFloat
    width_m: PositiveFloat
    velocity: Velocity2D = Velocity2D()


class Waypoint(_Model):
    east_m: float
    north_m: float


class Berth(_Model):
    """A berth: the hull centre ends here at rest, heading ``heading_deg``, having come in along
    the berth's axis from ``approach_m`` out at ``speed_mps``."""

    east_m: float
    north_m: float
    heading_deg: float
    approach_m: PositiveFloat = 25.0
    speed_mps: PositiveFloat = 0.3
    goal_radius_m: PositiveFloat = 0.5


class Mission(_Model):
    waypoints: tuple[Waypoint, ...] = ()
    cruise_speed_mps: PositiveFloat = 1.0
    goal_radius_m: PositiveFloat = 5.0
    berth: Berth | None = None

    @model_validator(mode="after")
    def _has_goal(self) -> Mission:
        if not self.waypoints and self.berth is None:
            raise ValueError("expected at least one waypoint or a berth, got neither")
        return self


class Camera(_Model):
    """Njord's front camera (100 deg, 3 frames/s); a lower resolution than its 1920x1080."""

    width_px: Annotated[int, Field(ge=64, le=4096)] = 640
    height_px: Annotated[int, Field(ge=48, le=4096)] = 360
    hfov_deg: Annotated[float, Field(gt=10.0, lt=170.0)] = 100.0
    rate_hz: PositiveFloat = 3.0
    mount_m: tuple[float, float, float] = (1.0, 0.0, 1.5)
    pitch_deg: float = 0.0


class Perception(_Model):
    """``camera`` (the default): the camera pipeline of report III on the simulated front camera,
    with ``detector`` "model" (the committed ONNX model), "oracle-boxes" (ground-truth boxes)
    or a path (relative to the scenario file) to an .onnx file with the same outputs or an
    Ultralytics export (YOLOv8/YOLO11, or the end-to-end YOLOv10/YOLO26).
    ``search_every``: while no boat is ranged (no track's estimate published, or none left in
    view), the detector looks at one camera frame in that many; the tracker carries the boxes
    through the frames between (their features' flow), which give no estimate. Once a boat is
    ranged, it looks at every frame.
    ``oracle``: ground-truth rectangles within range and field of view (``range_m``,
    ``fov_deg``, optional noise)."""

    kind: Literal["oracle", "camera"] = "camera"
    range_m: PositiveFloat = 150.0
    fov_deg: Annotated[float, Field(gt=0.0, le=360.0)] = 100.0
    rate_hz: PositiveFloat = 3.0
    noise_std_m: NonNegativeFloat = 0.0
    detector: str = "model"
    search_every: Annotated[int, Field(ge=1, le=30)] = 2
    camera: Camera = Camera()


class PathFollowing(_Model):
    """Report eq. 8-12: control point eps (body frame) and gains."""

    eps_m: tuple[float, float] = (1.0, 0.0)
    kp: PositiveFloat = 0.3
    k_e: Annotated[float, Field(ge=0.0, lt=1.0)] = 0.5
    rate_hz: PositiveFloat = 10.0

    @model_validator(mode="after")
    def _eps1(self) -> PathFollowing:
        if self.eps_m[0] == 0.0:
            raise ValueError("expected eps_m[0] != 0 (eq. 8 needs an invertible Delta), got 0")
        return self


class Safety(_Model):
    """Report eq. 13-15: ellipse axis ratio, class-K gain, margins and input bounds.

    ``margin_m`` is added to the own hull's radius about the control point when the ellipses
    are inflated. ``disturbance_bound_mps`` makes each constraint robust to an unmodelled drift
    of x_eps of that speed (current, sway, estimation error, inner-loop lag): with the default
    0.2 m/s the barrier stays positive on the true state in the bundled scenarios, where 0 lets
    it dip to about -0.1.
    """

    axis_ratio: Annotated[float, Field(gt=0.0, le=1.0)] = 0.6
    alpha_per_s: PositiveFloat = 0.3
    margin_m: NonNegativeFloat = 1.0
    disturbance_bound_mps: NonNegativeFloat = 0.2
    surge_min_mps: float = -0.3
    surge_max_mps: PositiveFloat = 2.0
    yaw_rate_max_rps: PositiveFloat = 0.6


class InnerLoop(_Model):
    """Report eq. 16-17: ``mrac`` or the fixed-gain ``pi`` baseline, tuned on the nominal model."""

    kind: Literal["mrac", "pi"] = "mrac"
    rate_hz: PositiveFloat = 20.0
    nominal_mass_kg: PositiveFloat = 150.0
    nominal_surge_drag_nspm: PositiveFloat = 50.0
    nominal_yaw_inertia_kgm2: PositiveFloat = 60.0
    nominal_yaw_drag_nmsprad: PositiveFloat = 80.0


class Planner(_Model):
    """Report IV-A: ``spline`` (B-splines and separating hyperplanes, IPOPT) or ``waypoints``
    (a plain spline through the waypoints: only the safety filter avoids obstacles)."""

    kind: Literal["spline", "waypoints"] = "spline"
    degree: Annotated[int, Field(ge=2, le=5)] = 3
    intervals: Annotated[int, Field(ge=4, le=30)] = 10
    horizon_m: PositiveFloat = 120.0
    safety_distance_m: PositiveFloat = 2.0
    max_speed_mps: PositiveFloat = 1.6
    max_accel_mps2: PositiveFloat = 0.15
    max_obstacles: Annotated[int, Field(ge=0, le=20)] = 5
    max_solve_s: PositiveFloat = 2.0


class Control(_Model):
    planner: Planner = Planner()
    path_following: PathFollowing = PathFollowing()
    safety: Safety = Safety()
    inner_loop: InnerLoop = InnerLoop()


class Scenario(_Model):
    """One validated scenario. ``source`` is the file it came from (for messages)."""

    name: str
    description: str = ""
    seed: Annotated[int, Field(ge=0)] = 0
    duration_s: PositiveFloat
    origin: Origin = Origin()
    vessel: Vessel = Vessel()
    environment: Environment = Environment()
    sensors: Sensors = Sensors()
    mission: Mission
    obstacles: tuple[ObstacleSpec, ...] = ()
    perception: Perception = Perception()
    control: Control = Control()
    #: the signs of /force_control's y, n and /nav/twist's linear.y, angular.z: "starboard"
    #: or "port", the side a positive value points to or turns the bow to (seahelm.interface)
    interface: BoundarySigns = NJORD


def _scenario_dir() -> Path:
    return Path(str(resources.files("seahelm") / "scenarios"))


def bundled_scenarios() -> dict[str, Path]:
    """Name -> file of every scenario shipped with seahelm."""
    return {p.stem: p for p in sorted(_scenario_dir().glob("*.yaml"))}


def _describe(error: ErrorDetails) -> str:
    loc = ".".join(str(part) for part in error["loc"]) or "(top level)"
    kind = error["type"]
    if kind == "missing":
        return f"{loc}: expected a value, got nothing (field is required)"
    if kind in ("extra_forbidden", "unexpected_keyword_argument"):
        return f"{loc}: expected no such field (unknown key), got {error['input']!r}"
    msg = str(error["msg"])
    msg = msg.removeprefix("Value error, ").removeprefix("Input should be ")
    if not msg.startswith("expected"):
        msg = f"expected {msg}"
    if ", got " in msg:  # a validator of ours that says what it got
        return f"{loc}: {msg}"
    return f"{loc}: {msg}, got {error['input']!r}"


def parse_scenario(data: object, source: str) -> Scenario:
    """Validate already-parsed YAML data; ``source`` names the file in the error."""
    if not isinstance(data, dict):
        raise ScenarioError(
            f"{source}: (top level): expected a mapping of fields, got {type(data).__name__}"
        )
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(f"{source}: {_describe(exc.errors()[0])}") from None


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a bundled scenario by name, or a YAML file by path."""
    path = Path(name_or_path)
    if not path.suffix:
        bundled = bundled_scenarios()
        if str(name_or_path) not in bundled:
            close = difflib.get_close_matches(str(name_or_path), bundled, n=1)
            hint = f"; did you mean {close[0]}?" if close else ""
            raise UnknownNameError(
                f"unknown scenario {str(name_or_path)!r}: expected one of "
                f"{', '.join(bundled)} or a path to a .yaml file{hint}"
            )
        path = bundled[str(name_or_path)]
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(
            f"{path}: (file): expected a readable file, got {exc.strerror}"
        ) from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise ScenarioError(
            f"{path}: (file): expected valid YAML, got a syntax error{where}"
        ) from None
    return _with_detector_file(parse_scenario(data, str(path)), path)


def _with_detector_file(scenario: Scenario, path: Path) -> Scenario:
    """``perception.detector`` as a path is relative to the scenario file and must exist."""
    detector = scenario.perception.detector
    if detector in ("model", "oracle-boxes"):
        return scenario
    model = (path.parent / Path(detector).expanduser()).resolve()  # absolute: as it is
    if model.suffix != ".onnx" or not model.is_file():
        hint = (
            " (PyTorch weights: export them, yolo export format=onnx)"
            if model.suffix == ".pt"
            else ""
        )
        raise ScenarioError(
            f"{path}: perception.detector: expected 'model', 'oracle-boxes' or an existing .onnx "
            f"file (relative to the scenario), got {detector!r}{hint}"
        )
    perception = scenario.perception.model_copy(update={"detector": str(model)})
    return scenario.model_copy(update={"perception": perception})
