"""Scenario files: YAML validated once, at load, into typed frozen objects.

A scenario is named (one of the bundled files in ``seahelm/scenarios``) or given as a path to a
YAML file. Every user-facing angle is a *heading* in degrees clockwise from north (nautical, as
Gemini's ``/nav/pose``); positions are metres east and north of the geodetic ``origin``. The
loaded objects keep those units; :mod:`seahelm.world` converts them into the internal frames.

Any invalid file raises :class:`~seahelm.errors.ScenarioError` with one line:
``<file>: <field.path>: expected <what>, got <value>`` (the value cut to
:data:`ECHO_CHARS` characters). Every number must be finite and within the bounds where a
run means something (a GNSS at 1e-300 Hz, a 1e308 m hull or a 1e6 Hz control loop do not);
the file must be UTF-8 YAML of at most :data:`MAX_FILE_BYTES`, with no key twice in a
mapping, at most :data:`MAX_ALIASES` aliases and :data:`MAX_DEPTH` levels of nesting (an
"alias bomb" of a few lines would otherwise expand to billions of values).
"""

from __future__ import annotations

import dataclasses
import difflib
import re
import reprlib
import typing
from importlib import resources
from pathlib import Path
from typing import Annotated, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator
from pydantic_core import ErrorDetails

from seahelm.control.safe_speed import SafeSpeedParams
from seahelm.errors import ScenarioError, UnknownNameError
from seahelm.interface import NJORD, BoundarySigns

__all__ = [
    "Scenario",
    "bundled_scenarios",
    "load_scenario",
    "parse_scenario",
]

MAX_FILE_BYTES = 1_000_000
MAX_ALIASES = 100
MAX_DEPTH = 20
ECHO_CHARS = 80

PositiveFloat = Annotated[float, Field(gt=0.0)]
NonNegativeFloat = Annotated[float, Field(ge=0.0)]
Probability = Annotated[float, Field(ge=0.0, le=1.0)]
#: a position east or north of the origin: within 1000 km (the local ENU plane's reach)
Coordinate = Annotated[float, Field(ge=-1e6, le=1e6)]
#: a heading in degrees: any finite angle, wrapped where used
Heading = Annotated[float, Field(ge=-1e4, le=1e4)]
#: a speed of the water or of a boat
Speed = Annotated[float, Field(ge=-50.0, le=50.0)]
#: a boat's or the vessel's length or width
Size = Annotated[float, Field(gt=0.0, le=500.0)]
#: a sensor's or a loop's rate: from one message in 100 s to 1 kHz
Rate = Annotated[float, Field(ge=0.01, le=1000.0)]
#: a physical parameter of the hull (mass, inertia, drag, force limit)
Physical = Annotated[float, Field(gt=0.0, le=1e9)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Origin(_Model):
    """Geodetic origin of the local East-North-Up frame (WGS-84)."""

    latitude_deg: Annotated[float, Field(ge=-90.0, le=90.0)] = 63.4389
    longitude_deg: Annotated[float, Field(ge=-180.0, le=180.0)] = 10.3990
    altitude_m: Annotated[float, Field(ge=-1e4, le=1e5)] = 0.0


class Pose2D(_Model):
    east_m: Coordinate = 0.0
    north_m: Coordinate = 0.0
    heading_deg: Heading = 90.0


class Velocity2D(_Model):
    east_mps: Speed = 0.0
    north_mps: Speed = 0.0


class Vessel(_Model):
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
    start: Pose2D = Pose2D()


class Gusts(_Model):
    """Wind gusts: an Ornstein-Uhlenbeck force on the hull in the world frame."""

    std_n: Annotated[float, Field(ge=0.0, le=1e6)] = 0.0
    time_constant_s: Annotated[float, Field(gt=0.0, le=1e5)] = 20.0


class Environment(_Model):
    current: Velocity2D = Velocity2D()
    gusts: Gusts = Gusts()


class Gnss(_Model):
    rate_hz: Rate = 5.0
    noise_std_m: Annotated[float, Field(ge=0.0, le=1000.0)] = 0.5
    bias_walk_m_per_sqrt_s: Annotated[float, Field(ge=0.0, le=10.0)] = 0.01
    heading_noise_std_deg: Annotated[float, Field(ge=0.0, le=180.0)] = 1.0


class VelocitySensor(_Model):
    rate_hz: Rate = 10.0
    noise_std_mps: Annotated[float, Field(ge=0.0, le=50.0)] = 0.05
    yaw_rate_noise_std_rps: Annotated[float, Field(ge=0.0, le=10.0)] = 0.01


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


class Fault(_Model):
    """Corrupted messages on ``topic`` between ``start_s`` and ``end_s``: ``nan`` (every value
    NaN), ``bias`` (every message off by ``size``: metres east on ``/nav/pose``'s fix, m/s on
    ``/nav/twist``'s surge) or ``spike`` (one message in five, drawn from the run's seed, off by
    ``size`` in a random direction: multipath outliers)."""

    topic: Literal["/nav/pose", "/nav/twist"] = "/nav/pose"
    start_s: NonNegativeFloat
    end_s: NonNegativeFloat
    kind: Literal["nan", "bias", "spike"]
    size: Annotated[float, Field(ge=0.0, le=1e5)] = 0.0

    @model_validator(mode="after")
    def _ordered(self) -> Fault:
        if self.end_s < self.start_s:
            raise ValueError(f"expected end_s >= start_s, got {self.end_s} < {self.start_s}")
        return self


class Sensors(_Model):
    gnss: Gnss = Gnss()
    velocity: VelocitySensor = VelocitySensor()
    drop_probability: Probability = 0.0
    dropouts: tuple[Dropout, ...] = ()
    faults: tuple[Fault, ...] = ()


class ObstacleSpec(_Model):
    """A boat: an oriented rectangle, optionally moving with a constant velocity."""

    east_m: Coordinate
    north_m: Coordinate
    heading_deg: Heading = 0.0
    length_m: Size
    width_m: Size
    velocity: Velocity2D = Velocity2D()


class Waypoint(_Model):
    east_m: Coordinate
    north_m: Coordinate


class Berth(_Model):
    """A berth: the hull centre ends here at rest, heading ``heading_deg``, having come in along
    the berth's axis from ``approach_m`` out at ``speed_mps``."""

    east_m: Coordinate
    north_m: Coordinate
    heading_deg: Heading
    approach_m: Annotated[float, Field(gt=0.0, le=1e4)] = 25.0
    speed_mps: Annotated[float, Field(gt=0.0, le=50.0)] = 0.3
    goal_radius_m: Annotated[float, Field(gt=0.0, le=1e4)] = 0.5


class Mission(_Model):
    waypoints: tuple[Waypoint, ...] = ()
    cruise_speed_mps: Annotated[float, Field(gt=0.0, le=50.0)] = 1.0
    goal_radius_m: Annotated[float, Field(gt=0.0, le=1e4)] = 5.0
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
    rate_hz: Annotated[float, Field(ge=0.01, le=100.0)] = 3.0
    mount_m: tuple[
        Annotated[float, Field(ge=-100.0, le=100.0)],
        Annotated[float, Field(ge=-100.0, le=100.0)],
        Annotated[float, Field(gt=0.0, le=100.0)],
    ] = (1.0, 0.0, 1.5)
    pitch_deg: Annotated[float, Field(ge=-60.0, le=60.0)] = 0.0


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
    range_m: Annotated[float, Field(gt=0.0, le=1e5)] = 150.0
    fov_deg: Annotated[float, Field(gt=0.0, le=360.0)] = 100.0
    rate_hz: Annotated[float, Field(ge=0.01, le=100.0)] = 3.0
    noise_std_m: Annotated[float, Field(ge=0.0, le=1000.0)] = 0.0
    detector: str = "model"
    search_every: Annotated[int, Field(ge=1, le=30)] = 2
    camera: Camera = Camera()


class PathFollowing(_Model):
    """Report eq. 8-12: control point eps (body frame) and gains."""

    eps_m: tuple[
        Annotated[float, Field(ge=-100.0, le=100.0)], Annotated[float, Field(ge=-100.0, le=100.0)]
    ] = (1.0, 0.0)
    kp: Annotated[float, Field(gt=0.0, le=100.0)] = 0.3
    k_e: Annotated[float, Field(ge=0.0, lt=1.0)] = 0.5
    rate_hz: Annotated[float, Field(ge=0.1, le=200.0)] = 10.0
    # berthing (seahelm.planning.mission, seahelm.control.berthing): the berth counts as
    # reached once the hull centre is within its radius, the surge at most berth_speed_mps and
    # the heading within berth_heading_tolerance_deg of the berth's; until then, at rest on the
    # berth, the vessel turns on the spot at berth_turn_gain_per_s [1/s] times the heading
    # error, at most berth_max_turn_rate_rps
    berth_speed_mps: Annotated[float, Field(gt=0.0, le=50.0)] = 0.05
    berth_heading_tolerance_deg: Annotated[float, Field(gt=0.0, le=180.0)] = 1.0
    berth_turn_gain_per_s: Annotated[float, Field(gt=0.0, le=100.0)] = 0.5
    berth_max_turn_rate_rps: Annotated[float, Field(gt=0.0, le=10.0)] = 0.2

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
    alpha_per_s: Annotated[float, Field(gt=0.0, le=100.0)] = 0.3
    margin_m: Annotated[float, Field(ge=0.0, le=1000.0)] = 1.0
    disturbance_bound_mps: Annotated[float, Field(ge=0.0, le=50.0)] = 0.2
    surge_min_mps: Annotated[float, Field(ge=-50.0, le=50.0)] = -0.3
    surge_max_mps: Annotated[float, Field(gt=0.0, le=50.0)] = 2.0
    yaw_rate_max_rps: Annotated[float, Field(gt=0.0, le=10.0)] = 0.6
    #: slow down while perception is silent (seahelm.control.safe_speed)
    safe_speed: SafeSpeedParams = SafeSpeedParams()


class InnerLoop(_Model):
    """Report eq. 16-17: ``mrac`` or the fixed-gain ``pi`` baseline, tuned on the nominal model."""

    kind: Literal["mrac", "pi"] = "mrac"
    rate_hz: Annotated[float, Field(ge=0.1, le=500.0)] = 20.0
    nominal_mass_kg: Physical = 150.0
    nominal_surge_drag_nspm: Physical = 50.0
    nominal_yaw_inertia_kgm2: Physical = 60.0
    nominal_yaw_drag_nmsprad: Physical = 80.0


class Planner(_Model):
    """Report IV-A: ``spline`` (B-splines and separating hyperplanes, IPOPT) or ``waypoints``
    (a plain spline through the waypoints: only the safety filter avoids obstacles)."""

    kind: Literal["spline", "waypoints"] = "spline"
    degree: Annotated[int, Field(ge=2, le=5)] = 3
    intervals: Annotated[int, Field(ge=4, le=30)] = 10
    horizon_m: Annotated[float, Field(gt=0.0, le=1e4)] = 120.0
    # the clearance delta [m] the path keeps from every obstacle's keep-out octagon (eq. 3-6)
    safety_distance_m: Annotated[float, Field(gt=0.0, le=1000.0)] = 2.0
    max_speed_mps: Annotated[float, Field(gt=0.0, le=50.0)] = 1.6
    max_accel_mps2: Annotated[float, Field(gt=0.0, le=50.0)] = 0.15
    max_obstacles: Annotated[int, Field(ge=0, le=20)] = 5
    # wall time [s] one solve may take when the nodes run free on the wall clock; a run in
    # simulated time is bounded by iterations only (the same result on any machine)
    max_solve_s: Annotated[float, Field(gt=0.0, le=600.0)] = 2.0
    # the NLP (seahelm.planning.spline_planner): IPOPT's iterations per solve and tolerance,
    # and the samples per knot interval of the dense check of every path
    max_iterations: Annotated[int, Field(ge=1, le=100_000)] = 200
    tolerance: Annotated[float, Field(gt=0.0, le=1.0)] = 1e-5
    samples_per_interval: Annotated[int, Field(ge=2, le=10_000)] = 100
    # margins on safety_distance_m (the NLP's clearance delta): a keep-out zone that contains
    # the start is shrunk until the start is safety_distance_m + start_margin_m clear of it; a
    # horizon goal within goal_clearance_m + safety_distance_m of an obstacle slides on until
    # it is clear (room to come round it); the route that sets T and the initial guess keeps
    # route_clearance_factor * safety_distance_m from the obstacles (room to round corners)
    start_margin_m: Annotated[float, Field(ge=0.0, le=1000.0)] = 0.5
    goal_clearance_m: Annotated[float, Field(ge=0.0, le=1e4)] = 15.0
    route_clearance_factor: Annotated[float, Field(ge=1.0, le=10.0)] = 1.5
    # replanning (seahelm.planning.replanning): the obstacles within obstacle_reach_factor
    # horizons count; a new path when one is moved_m from where the path assumed it, or when
    # renew_fraction of a horizon's path is used; after a failure, the next attempt retry_s
    # later; the second try plans to shorter_fraction of the way along the route
    obstacle_reach_factor: Annotated[float, Field(gt=0.0, le=100.0)] = 1.5
    moved_m: Annotated[float, Field(gt=0.0, le=1e4)] = 1.0
    renew_fraction: Annotated[float, Field(gt=0.0, le=1.0)] = 0.5
    retry_s: Annotated[float, Field(gt=0.0, le=3600.0)] = 1.0
    shorter_fraction: Annotated[float, Field(gt=0.0, lt=1.0)] = 0.5


class Control(_Model):
    planner: Planner = Planner()
    path_following: PathFollowing = PathFollowing()
    safety: Safety = Safety()
    inner_loop: InnerLoop = InnerLoop()


class Scenario(_Model):
    """One validated scenario. ``source`` is the file it came from (for messages)."""

    name: str
    description: str = ""
    seed: Annotated[int, Field(ge=0, lt=2**63)] = 0
    #: at most about four months of simulated time
    duration_s: Annotated[float, Field(gt=0.0, le=1e7)]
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

    @property
    def slug(self) -> str:
        """``name`` as one safe path component (the default run folder's name): letters,
        digits, ``.``, ``_`` and ``-``, at most 80 characters."""
        slug = re.sub(r"[^A-Za-z0-9._-]+", "-", self.name).strip(".-")[:80]
        return slug or "scenario"


def _scenario_dir() -> Path:
    return Path(str(resources.files("seahelm") / "scenarios"))


def bundled_scenarios() -> dict[str, Path]:
    """Name -> file of every scenario shipped with seahelm."""
    return {p.stem: p for p in sorted(_scenario_dir().glob("*.yaml"))}


_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxtuple, _REPR.maxdict = 3, 4, 4, 4
_REPR.maxstring = _REPR.maxother = ECHO_CHARS


def _echo(value: object) -> str:
    """A repr of ``value`` of at most :data:`ECHO_CHARS` characters (computed in bounded time:
    a value built of aliases may hold billions of items)."""
    text = _REPR.repr(value)
    return text if len(text) <= ECHO_CHARS else f"{text[: ECHO_CHARS - 3]}..."


_UNKNOWN = ("extra_forbidden", "unexpected_keyword_argument")


def _field_types(model: object) -> dict[str, object]:
    if isinstance(model, type) and issubclass(model, BaseModel):
        return {name: f.annotation for name, f in model.model_fields.items()}
    if dataclasses.is_dataclass(model):
        return {f.name: f.type for f in dataclasses.fields(model)}
    return {}


def _model_of(annotation: object) -> object:
    """The model in an annotation: ``X``, ``X | None`` or ``tuple[X, ...]``."""
    for a in (annotation, *typing.get_args(annotation)):
        if _field_types(a):
            return a
    return None


def _fields_at(loc: tuple[int | str, ...]) -> list[str]:
    """The field names of the model at ``loc`` (a path in the scenario), if it is one."""
    model: object = Scenario
    for part in loc:
        if isinstance(part, str):  # an int indexes a tuple whose item ``model`` already is
            model = _model_of(_field_types(model).get(part))
    return list(_field_types(model))


def _describe(error: ErrorDetails, errors: list[ErrorDetails]) -> str:
    loc = ".".join(str(part) for part in error["loc"]) or "(top level)"
    kind = error["type"]
    if kind == "missing":
        parent = error["loc"][:-1]
        typos = [e for e in errors if e["type"] in _UNKNOWN and e["loc"][:-1] == parent]
        hint = f" (and {_unknown_key(typos[0])})" if typos else ""
        return f"{loc}: expected a value, got nothing (field is required){hint}"
    if kind in _UNKNOWN:
        return f"{loc}: expected no such field ({_unknown_key(error)}), got {_echo(error['input'])}"
    msg = str(error["msg"])
    msg = msg.removeprefix("Value error, ").removeprefix("Input should be ")
    if not msg.startswith("expected"):
        msg = f"expected {msg}"
    if ", got " in msg:  # a validator of ours that says what it got
        return f"{loc}: {msg}"
    return f"{loc}: {msg}, got {_echo(error['input'])}"


def _unknown_key(error: ErrorDetails) -> str:
    """ "unknown key 'nort_m', did you mean north_m?" for an unknown key's error."""
    key = str(error["loc"][-1])
    close = difflib.get_close_matches(key, _fields_at(error["loc"][:-1]), n=1)
    return f"unknown key {key!r}" + (f", did you mean {close[0]}?" if close else "")


def parse_scenario(data: object, source: str) -> Scenario:
    """Validate already-parsed YAML data; ``source`` names the file in the error."""
    if not isinstance(data, dict):
        raise ScenarioError(
            f"{source}: (top level): expected a mapping of fields, got {type(data).__name__}"
        )
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        errors = exc.errors()
        raise ScenarioError(f"{source}: {_describe(errors[0], errors)}") from None


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader that refuses a key twice in a mapping, more than
    :data:`MAX_ALIASES` aliases and more than :data:`MAX_DEPTH` levels of nesting."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self.aliases = 0
        self.depth = 0

    def _event(self) -> yaml.Event:
        return self.peek_event()  # type: ignore[no-untyped-call,no-any-return]

    def compose_node(self, parent: yaml.Node | None, index: int) -> yaml.Node | None:
        if self.check_event(yaml.AliasEvent):
            self.aliases += 1
            if self.aliases > MAX_ALIASES:
                raise _RefusedError(f"at most {MAX_ALIASES} aliases (*name)", self._event())
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise _RefusedError(f"at most {MAX_DEPTH} levels of nesting", self._event())
        try:
            return super().compose_node(parent, index)
        finally:
            self.depth -= 1

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[object, object]:
        seen: set[object] = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if isinstance(key, str | int | float | bool) and key in seen:
                raise _RefusedError(f"each key once in a mapping, got {key!r} twice", key_node)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


class _RefusedError(Exception):
    def __init__(self, expected: str, where: yaml.Node | yaml.Event) -> None:
        super().__init__(expected)
        self.expected = expected
        self.line = where.start_mark.line + 1 if where.start_mark is not None else None


def _read_yaml(path: Path) -> object:
    """The YAML document in ``path``, or a one-line ScenarioError."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(
            f"{path}: (file): expected a readable file, got {exc.strerror}"
        ) from None
    if len(raw) > MAX_FILE_BYTES:
        raise ScenarioError(
            f"{path}: (file): expected at most {MAX_FILE_BYTES} bytes, got {len(raw)}"
        )
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            f"{path}: (file): expected UTF-8 text, got byte 0x{raw[exc.start]:02x} at offset "
            f"{exc.start}"
        ) from None
    try:
        loader = _Loader(text)
        try:
            return loader.get_single_data()
        finally:
            loader.dispose()
    except _RefusedError as exc:
        where = f" at line {exc.line}" if exc.line is not None else ""
        got = "" if ", got " in exc.expected else ", got more"
        raise ScenarioError(f"{path}: (file): expected {exc.expected}{got}{where}") from None
    except RecursionError:
        raise ScenarioError(
            f"{path}: (file): expected at most {MAX_DEPTH} levels of nesting, got more"
        ) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise ScenarioError(
            f"{path}: (file): expected valid YAML, got a syntax error{where}"
        ) from None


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
    return _with_detector_file(parse_scenario(_read_yaml(path), str(path)), path)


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
