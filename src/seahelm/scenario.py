"""Scenario files: YAML validated once, at load, into typed frozen objects.

A scenario is named (one of the bundled files in ``seahelm/scenarios``) or given as a path to a
YAML file. Every user-facing angle is a *heading* in degrees clockwise from north (nautical, as
Gemini's ``/nav/pose``); positions are metres east and north of the geodetic ``origin``. The
loaded objects keep those units; :mod:`seahelm.graph` converts them into the internal frames.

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
from typing import Annotated

import yaml
from pydantic import BaseModel, Field, ValidationError, model_validator
from pydantic_core import ErrorDetails

from seahelm.errors import ScenarioError, UnknownNameError, did_you_mean
from seahelm.interface import NJORD, BoundarySigns
from seahelm.schema.base import Section
from seahelm.schema.colreg import Colreg
from seahelm.schema.control import InnerLoop, Safety
from seahelm.schema.fusion import Fusion
from seahelm.schema.perception import DetectorName, Perception
from seahelm.schema.planning import Planner
from seahelm.schema.sensors import Sensors
from seahelm.schema.world import Environment, Mission, ObstacleSpec, Origin, Vessel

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


class PathFollowing(Section):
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


class Control(Section):
    planner: Planner = Planner()
    path_following: PathFollowing = PathFollowing()
    safety: Safety = Safety()
    inner_loop: InnerLoop = InnerLoop()


class Scenario(Section):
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
    #: the vessel's sensor fusion; left out, it follows the simulated ``sensors``
    fusion: Fusion = Fusion()
    control: Control = Control()
    #: the COLREG evaluator's thresholds (seahelm.colreg.evaluator; docs/colreg.md)
    colreg: Colreg = Colreg()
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
    hint = ""
    if kind == "literal_error" and isinstance(error["input"], str):  # a name: the closest one
        options = re.findall(r"'([^']*)'", str(error.get("ctx", {}).get("expected", "")))
        hint = did_you_mean(error["input"], options)
    return f"{loc}: {msg}, got {_echo(error['input'])}{hint}"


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

    def compose_node(self, parent: yaml.Node | None, index: yaml.Node | int | None) -> yaml.Node:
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
            hint = did_you_mean(str(name_or_path), bundled)
            raise UnknownNameError(
                f"unknown scenario {str(name_or_path)!r}: expected one of "
                f"{', '.join(bundled)} or a path to a .yaml file{hint}"
            )
        path = bundled[str(name_or_path)]
    return _with_detector_file(parse_scenario(_read_yaml(path), str(path)), path)


def _with_detector_file(scenario: Scenario, path: Path) -> Scenario:
    """``perception.detector`` as a path is relative to the scenario file and must exist."""
    detector = scenario.perception.detector
    if detector in typing.get_args(DetectorName):
        return scenario
    model = (path.parent / Path(detector).expanduser()).resolve()  # absolute: as it is
    if not model.suffix:  # a name, not a file
        raise ScenarioError(
            f"{path}: perception.detector: expected one of "
            f"{', '.join(typing.get_args(DetectorName))} or a path to an .onnx file, got "
            f"{detector!r}{did_you_mean(detector, typing.get_args(DetectorName))}"
        )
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
