"""`seahelm report`: the summary and plots of a run, re-created from its log.

The log is a ``run.mcap`` of `seahelm run` (seahelm.logs.mcap_log), or a bag recorded on a ROS
run: a ROS 1 bag (``rosbag record``) or a ROS 2 bag (``ros2 bag record``: a rosbag2 folder, or
its ``.mcap`` or ``.db3`` file), both read with rosbags' AnyReader. The messages of every topic
that `seahelm.runner.Recorder` reads are replayed through it in publication order (MCAP: the
file's order; a bag: its record order, at the messages' stamps), and `seahelm.runner.finish`
computes the figures as the run itself did. From a run.mcap every figure is the run's
(``wall_time_s`` and ``real_time_factor`` are read back from the log; ``planner_solve_ms_*``
are the logged solve times of that run). A bag holds no scenario: name it (``scenario``, with
the run's seed). A bag's types are the ROS runtime's (:mod:`seahelm.ros.convert`: on ROS 2
``/force_control`` is geometry_msgs/Wrench); a bag without message definitions is read with
rosbags' noetic or kilted types.

A run.mcap is read as a stream, record by record, each chunk whole and checked (CRC): a file
cut short (the run killed by SIGKILL or a power cut, so no summary section nor end record) is
read up to its last whole chunk, and the report says so: ``interrupted`` true, ``interrupted_by``
``"killed"`` and ``log_cut_at_s`` the simulated time of the last message read; every figure is
then the run's up to that time.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import msgspec

from seahelm import messages
from seahelm.errors import SeahelmError
from seahelm.graph import build_graph
from seahelm.logs.mcap_log import END_METADATA, RUN_METADATA, SCHEMA_PREFIX
from seahelm.runner import SILENCE_FIGURES, Recorder, RunResult, finish
from seahelm.scenario import Scenario

__all__ = ["KILLED", "LoggedRun", "read_bag", "read_log", "read_mcap", "replay", "stream_mcap"]

#: timed for the summary's silences, not decoded; a log without one of them: figure None
SENSOR_TOPICS = SILENCE_FIGURES
_MCAP_MAGIC = b"\x89MCAP0\r\n"
_BAG_MAGIC = b"#ROSBAG V2.0\n"
_SQLITE_MAGIC = b"SQLite format 3\x00"


@dataclass(frozen=True)
class LoggedRun:
    """What a log holds: the run's settings and its messages (t_s, topic, message) in order."""

    scenario: Scenario
    seed: int
    perception: str | None
    messages: list[tuple[float, str, Any]]
    fault: str | None = None
    wall_time_s: float | None = None
    real_time_factor: float | None = None
    #: what stopped the run before its end: a signal's name, ``"killed"`` for a cut log
    interrupted_by: str | None = None
    #: a cut log: the simulated time of its last message (None: the log is whole)
    cut_at_s: float | None = None
    #: (t_s, topic) of every message on the sensor topics (/nav/pose, /nav/twist)
    sensor_times: tuple[tuple[float, str], ...] = ()


#: ``interrupted_by`` of a log cut short: the run was killed without finishing it
KILLED = "killed"


def _nan_for_null(value: Any) -> Any:
    """JSON has no NaN: the log writes non-finite floats as null (no message field is None)."""
    if value is None:
        return math.nan
    if isinstance(value, dict):
        return {k: _nan_for_null(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_nan_for_null(v) for v in value]
    return value


def _decode(kind: type, data: bytes) -> Any:
    obj = msgspec.json.decode(data)
    try:
        return msgspec.convert(obj, kind)
    except msgspec.ValidationError:  # a non-finite float written as null
        return msgspec.convert(_nan_for_null(obj), kind)


def stream_mcap(
    path: Path,
) -> tuple[dict[str, dict[str, str]], list[tuple[int, str, str, bytes]], bool]:
    """The metadata and messages (log time, topic, schema name, data) of an MCAP file in file
    order, up to its end or to the first record that is not whole; and whether it is whole."""
    from mcap.exceptions import McapError
    from mcap.records import Channel, Footer, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader

    meta: dict[str, dict[str, str]] = {}
    found: list[tuple[int, str, str, bytes]] = []
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, str]] = {}
    with path.open("rb") as f:
        records = StreamReader(f, validate_crcs=True).records
        while True:
            try:
                record = next(records)
            except StopIteration:
                return meta, found, False  # the data ends with no footer
            except Exception as exc:  # a record cut short: its bytes parse into anything
                if not meta and not found:
                    raise McapError(str(exc) or type(exc).__name__) from None
                return meta, found, False
            if isinstance(record, Message):
                topic, schema = channels.get(record.channel_id, ("", ""))
                found.append((record.log_time, topic, schema, record.data))
            elif isinstance(record, Schema):
                schemas[record.id] = record.name
            elif isinstance(record, Channel):
                channels[record.id] = (record.topic, schemas.get(record.schema_id, ""))
            elif isinstance(record, Metadata):
                meta[record.name] = dict(record.metadata)
            elif isinstance(record, Footer):
                return meta, found, True


def read_mcap(path: Path) -> LoggedRun:
    """A run.mcap written by `seahelm.logs.mcap_log.RunLog`, whole or cut short."""
    from mcap.exceptions import McapError

    try:
        meta, found, whole = stream_mcap(path)
        if RUN_METADATA not in meta:
            raise SeahelmError(f"{path}: no {RUN_METADATA} metadata: not a seahelm run log")
        run = meta[RUN_METADATA]
        logged: list[tuple[float, str, Any]] = []
        sensed = tuple(sorted((t * 1e-9, top) for t, top, _, _ in found if top in SENSOR_TOPICS))
        for log_time, topic, schema, data in found:
            if not schema.startswith(SCHEMA_PREFIX):
                continue
            kind = getattr(messages, schema.removeprefix(SCHEMA_PREFIX))
            logged.append((log_time * 1e-9, topic, _decode(kind, data)))
        logged.sort(key=lambda m: m[0])  # stable: the publication order within a tick is kept
        end = meta.get(END_METADATA, {})
        cut_at_s = None if whole else max((m[0] for m in found), default=0) * 1e-9
        return LoggedRun(
            Scenario.model_validate_json(run["scenario"]),
            int(run["seed"]),
            run.get("perception") or None,
            logged,
            end.get("fault") or None,
            json.loads(end.get("wall_time_s", "null")),
            json.loads(end.get("real_time_factor", "null")),
            end.get("interrupted_by") or (None if whole else KILLED),
            cut_at_s,
            sensed,
        )
    except (McapError, msgspec.MsgspecError, OSError, ValueError, KeyError, AttributeError) as exc:
        detail = " ".join(str(exc).split())  # one line
        raise SeahelmError(f"{path}: not a readable seahelm run.mcap: {detail}") from None


def _stamp_s(msg: Any, previous_s: float) -> float:
    """A message's own stamp (the executor publishes each at its stamp); none: the previous."""
    stamp = getattr(msg, "stamp_s", None)
    if stamp is None and hasattr(msg, "header"):
        stamp = msg.header.stamp_s
    return previous_s if stamp is None else float(stamp)


def read_bag(path: Path, scenario: Scenario, seed: int, perception: str | None = None) -> LoggedRun:
    """A ROS 1 bag (``.bag``) or a ROS 2 bag (a rosbag2 folder, ``.mcap`` or ``.db3``) of a
    ROS run of ``scenario``: its topics in record order, each message at its own stamp
    (simulated time, whether the recorder ran on sim or wall time)."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    from seahelm.ros.convert import RosbagsTypes, from_ros

    ros1 = path.suffix == ".bag"  # as AnyReader tells them apart
    flavour = "ROS 1 bag" if ros1 else "ROS 2 bag"
    graph = build_graph(scenario, perception)
    kinds = {topic: kind for node in graph.nodes for topic, kind in node.outputs.items()}
    wanted = {topic: kinds[topic] for topic in Recorder(graph).taps() if topic in kinds}
    store = RosbagsTypes(get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_KILTED)).store
    logged: list[tuple[float, str, Any]] = []
    sensed: list[tuple[float, str]] = []
    t_s = 0.0
    try:
        with AnyReader([path], default_typestore=store) as reader:
            connections = [c for c in reader.connections if c.topic in {*wanted, *SENSOR_TOPICS}]
            for connection, _, raw in reader.messages(connections=connections):
                ros: Any = reader.deserialize(raw, connection.msgtype)
                if connection.topic in SENSOR_TOPICS:
                    stamp = ros.header.stamp
                    sensed.append((stamp.sec + stamp.nanosec * 1e-9, connection.topic))
                    continue
                msg: Any = from_ros(wanted[connection.topic], ros)
                t_s = _stamp_s(msg, t_s)
                logged.append((t_s, connection.topic, msg))
    except SeahelmError as exc:  # from_ros: a topic of another type
        raise SeahelmError(f"{path}: {exc}") from None
    except Exception as exc:  # rosbags raises its own error types for broken bags
        detail = " ".join(str(exc).split())
        raise SeahelmError(f"{path}: not a readable {flavour}: {detail}") from None
    return LoggedRun(scenario, seed, perception, logged, sensor_times=tuple(sorted(sensed)))


def _is_run_log(path: Path) -> bool:
    """Whether the MCAP file ``path`` is a seahelm run.mcap (else: a rosbag2 MCAP file)."""
    from mcap.reader import make_reader

    try:
        with path.open("rb") as f:
            return any(m.name == RUN_METADATA for m in make_reader(f).iter_metadata())
    except Exception:  # a broken file: read_mcap says what is wrong with it
        return True


def read_log(path: Path, scenario: Scenario | None = None, seed: int | None = None) -> LoggedRun:
    """A run.mcap, a ROS 1 bag or a ROS 2 bag (by its first bytes; a folder: a rosbag2 bag).
    A bag needs ``scenario`` (and the run's ``seed``, by default the scenario's); a run.mcap
    holds both."""
    if path.is_dir():
        kind = "bag"
    else:
        try:
            with path.open("rb") as f:
                head = f.read(len(_SQLITE_MAGIC))
        except OSError as exc:
            raise SeahelmError(f"{path}: cannot read the log: {exc.strerror}") from None
        if head.startswith(_MCAP_MAGIC):
            kind = "run" if _is_run_log(path) else "bag"
        elif head.startswith(_BAG_MAGIC) or head == _SQLITE_MAGIC:
            kind = "bag"
        else:
            raise SeahelmError(f"{path}: expected an MCAP file or a ROS bag, got neither")
    if kind == "run":
        if scenario is not None or seed is not None:
            raise SeahelmError(f"{path}: a run.mcap holds its scenario and seed: drop them")
        return read_mcap(path)
    if scenario is None:
        raise SeahelmError(f"{path}: a ROS bag holds no scenario: pass --scenario")
    return read_bag(path, scenario, scenario.seed if seed is None else seed)


def replay(run: LoggedRun) -> RunResult:
    """The run's result from its logged messages, through the run's own recorder."""
    rec = Recorder(build_graph(run.scenario, run.perception))
    taps = rec.taps()
    for t_s, topic, msg in run.messages:
        callback = taps.get(topic)
        if callback is not None:
            callback(t_s, msg)
    sensors = rec.sensor_taps()
    for t_s, topic in run.sensor_times:
        sensors[topic](t_s, None)
    unlogged = set(SENSOR_TOPICS) - {topic for _, topic in run.sensor_times}
    result = finish(rec, run.scenario, run.seed, 0.0, run.fault, run.interrupted_by)
    for topic in unlogged:  # the log holds no message of it: how long it was silent is unknown
        result.summary[SENSOR_TOPICS[topic]] = None
    result.summary["wall_time_s"] = run.wall_time_s  # the run's, as logged (None: unknown)
    result.summary["real_time_factor"] = run.real_time_factor
    if run.cut_at_s is not None:
        result.summary["log_cut_at_s"] = round(run.cut_at_s, 6)
    return result
