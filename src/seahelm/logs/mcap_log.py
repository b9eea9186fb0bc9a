"""The log of a run: ``run.mcap`` for Foxglove, and the same channels live over WebSocket.

A :class:`RunLog` taps the executor (``observe`` of `seahelm.runner.run_scenario`) and logs
through one foxglove-sdk context to an MCAP file and, with ``live_port``, to a Foxglove
WebSocket server on 127.0.0.1. Two kinds of channels (docs/architecture.md lists them):

* every topic that `seahelm.runner.Recorder` reads, each message lossless under the topic's own
  name: JSON (msgspec) with a JSON Schema named ``seahelm.<MessageType>``. `seahelm report`
  replays them through the recorder. They are also the Foxglove plots of the commands, forces
  and barrier values (``/seahelm/cmd_vel``, ``/force_control``, ``/seahelm/safety``). JSON has
  no NaN nor infinity: such floats are written as null and read back as NaN.
* Njord's topics that the vessel side reads, as ROS 2 messages under their own names
  (:mod:`seahelm.logs.ros_channels`), for ``ros2 bag play`` into a team's own nodes:
  ``/nav/pose`` and ``/nav/twist`` as published, and the camera's frames at ``CAMERA_VIEW_HZ``
  (the frames of the Foxglove view) at full size as image_transport's ``compressed`` stream of
  each camera's topic: sensor_msgs/CompressedImage, JPEG, on ``/optical/Front/image_raw/compressed``
  (and ``/optical/NAME/image_raw/compressed`` for each other camera chosen).
* views in Foxglove's own schemas under ``/viz/...``: true and estimated pose, the GNSS fix,
  the planned path, the obstacles (true, estimated, safety ellipses), the true tracks of the
  vessel and of every boat (:mod:`seahelm.logs.track_view`), decimated in simulated time,
  and with cameras their frames as JPEG at ``CAMERA_VIEW_HZ``, half size, with the true boxes
  and the detector's drawn on them (seahelm.logs.camera_view).

Log times are simulated time in nanoseconds (Foxglove shows them as from 1970-01-01). The
metadata record ``seahelm.run`` holds the scenario (JSON), seed and perception mode;
``seahelm.end`` the fault (empty: none), the signal that stopped the run before its end
(``interrupted_by``, empty: none) and the wall-clock time of the run. A run killed outright
(SIGKILL, a power cut) leaves the file cut: no end record, no summary section; `seahelm report`
reads it up to the cut (seahelm.logs.report).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from pathlib import Path
from types import TracebackType
from typing import Any, Protocol

import foxglove
import msgspec
import numpy as np
from foxglove.channels import (
    LocationFixChannel,
    PoseInFrameChannel,
    SceneUpdateChannel,
)
from foxglove.mcap import MCAPCompression, MCAPWriteOptions
from foxglove.messages import (
    Color,
    LinePrimitive,
    LinePrimitiveLineType,
    LocationFix,
    Point3,
    PoseInFrame,
    SceneEntity,
    SceneUpdate,
)
from foxglove.websocket import WebSocketServer

from seahelm.errors import SeahelmError
from seahelm.geometry import obstacle_corners
from seahelm.graph import Graph
from seahelm.logs.camera_view import CAMERA_VIEW_HZ, CameraView
from seahelm.logs.foxglove_marks import (
    ESTIMATE_COLOUR,
    TRUE_COLOUR,
    WORLD,
    log_ns,
    loop_line,
    planar_pose,
    timestamp,
)
from seahelm.logs.ros_channels import Ros2Channels
from seahelm.logs.track_view import TRACK_RATE_HZ, TrackView
from seahelm.messages import (
    BSplinePath,
    ObstacleArray,
    Odometry,
    PoseStamped,
)
from seahelm.nodes import GROUND_TRUTH, OBSTACLES, PATH, POSE, STATE, TRUE_OBSTACLES, TWIST
from seahelm.nodes.simulator import CameraNode
from seahelm.planning.keep_out import ellipses_for
from seahelm.planning.path import PathEvaluator
from seahelm.runner import Recorder
from seahelm.scenario import Scenario

__all__ = [
    "CAMERA_VIEW_HZ",
    "END_METADATA",
    "RUN_METADATA",
    "SCHEMA_PREFIX",
    "VIEW_RATE_HZ",
    "RunLog",
    "Taps",
    "json_schema",
]

VIEW_RATE_HZ = 5.0  # the /viz/ poses, per simulated second
SCENE_RATE_HZ = 1.0  # the /viz/obstacles scene
BATCH = 4096  # messages held back and written together: a tight loop, in the CPU's caches
CHECKPOINT_S = 1.0  # wall time between two chunks written out: what a killed run can lose
PATH_SAMPLES = 200
ELLIPSE_SAMPLES = 36
RUN_METADATA = "seahelm.run"
END_METADATA = "seahelm.end"
SCHEMA_PREFIX = "seahelm."

_ELLIPSE_COLOUR = Color(r=0.6, g=0.2, b=0.8, a=1.0)
_PATH_COLOUR = Color(r=0.5, g=0.5, b=0.5, a=1.0)
_THETA = np.linspace(0.0, 2.0 * math.pi, ELLIPSE_SAMPLES, endpoint=False)
_CIRCLE = np.column_stack([np.cos(_THETA), np.sin(_THETA)])


def json_schema(kind: type) -> bytes:
    """The JSON Schema of a message dataclass, with the object at the top as Foxglove needs."""
    schema = msgspec.json.schema(kind)
    defs = schema["$defs"]
    return json.dumps({**defs[kind.__name__], "$defs": defs}).encode()


def _plain(value: Any) -> Any:
    """numpy scalars in messages (msgspec encodes Python's own numbers only)."""
    if isinstance(value, np.generic):
        return value.item()
    raise NotImplementedError(f"cannot log a {type(value).__name__}")


class Taps(Protocol):
    """What a runtime offers to watch its topics (`seahelm.runtime.executor.Executor.tap`)."""

    def tap(self, topic: str, callback: Callable[[float, Any], None]) -> None: ...


class RunLog:
    """Writes ``path`` (an MCAP file); with ``live_port`` also serves the Foxglove WebSocket
    protocol on 127.0.0.1 and paces the run to ``live_rate`` simulated seconds per second.

    Messages are held back and written ``BATCH`` at a time (cheaper than one by one between the
    nodes' steps); closing writes the rest. Use as a context manager around the run: the file
    is then complete, closed and valid whatever happens, a fault in a node included. Every
    ``CHECKPOINT_S`` of wall time (at a ground-truth message) what is held back is written and
    the chunk ended, so a run killed outright leaves a file readable up to then.
    """

    def __init__(
        self,
        path: Path,
        scenario: Scenario,
        seed: int,
        perception: str | None = None,
        live_port: int | None = None,
        live_rate: float = 1.0,
    ) -> None:
        if live_rate <= 0.0:
            raise SeahelmError(f"--live-rate: expected a positive factor, got {live_rate}")
        self.context = foxglove.Context()
        self._closed = False
        try:
            self.writer = foxglove.open_mcap(
                path,
                allow_overwrite=True,
                context=self.context,
                writer_options=MCAPWriteOptions(compression=MCAPCompression.Lz4),  # the fastest
            )
        except Exception as exc:  # foxglove raises its own error types
            raise SeahelmError(f"{path}: cannot write the run's log: {exc}") from None
        self.writer.write_metadata(
            RUN_METADATA,
            {
                "scenario": scenario.model_dump_json(),
                "seed": str(seed),
                "perception": perception or scenario.perception.kind,
            },
        )
        self.server: WebSocketServer | None = None
        if live_port is not None:
            try:
                self.server = foxglove.start_server(
                    name="seahelm", host="127.0.0.1", port=live_port, context=self.context
                )
            except Exception as exc:
                self.writer.close()
                where = f"127.0.0.1:{live_port}"
                raise SeahelmError(f"--live: cannot serve on {where}: {exc}") from None
        self.live_rate = live_rate
        self._wall0: float | None = None
        self._latest: dict[str, Any] = {}
        self._pending: list[tuple[Callable[[float, Any], None], float, Any]] = []
        self._checkpoint_due = time.perf_counter() + CHECKPOINT_S
        self._graph: Graph | None = None

    def __enter__(self) -> RunLog:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    @property
    def live_port(self) -> int | None:
        """The port the live server listens on (None: not live)."""
        return None if self.server is None else self.server.port

    def close(self) -> None:
        """Stop the live server and finish the file (its summary and footer); idempotent."""
        if self.server is not None:
            self.server.stop()
            self.server = None
        if not self._closed:
            self._flush()
            self.writer.close()
            self._closed = True

    def finish(self, summary: dict[str, Any]) -> None:
        """Record what the messages do not say: the fault, the interruption and the
        wall-clock time."""
        self.writer.write_metadata(
            END_METADATA,
            {
                "fault": summary.get("fault") or "",
                "interrupted_by": summary.get("interrupted_by") or "",
                "wall_time_s": json.dumps(summary.get("wall_time_s")),
                "real_time_factor": json.dumps(summary.get("real_time_factor")),
            },
        )

    def attach(self, graph: Graph, executor: Taps) -> None:
        """Tap ``executor``: the ``observe`` hook of `seahelm.runner.run_scenario` (any
        runtime with the executor's ``tap`` will do)."""
        self._graph = graph
        self._true_pose = PoseInFrameChannel("/viz/vessel/true", context=self.context)
        self._est_pose = PoseInFrameChannel("/viz/vessel/estimate", context=self.context)
        self._gnss = LocationFixChannel("/viz/gnss", context=self.context)
        self._path = SceneUpdateChannel("/viz/path", context=self.context)
        self._obstacles = SceneUpdateChannel("/viz/obstacles", context=self.context)
        views: dict[str, tuple[float, Callable[[float, Any], None]]] = {
            GROUND_TRUTH: (VIEW_RATE_HZ, self._on_truth),
            STATE: (VIEW_RATE_HZ, self._on_estimate),
            OBSTACLES: (SCENE_RATE_HZ, self._on_obstacles),
            PATH: (math.inf, self._on_path),
            TRUE_OBSTACLES: (TRACK_RATE_HZ, TrackView(self.context, self._latest).on_traffic),
        }
        types = {topic: kind for node in graph.nodes for topic, kind in node.outputs.items()}
        for topic in dict.fromkeys([*Recorder(graph).taps(), *views]):  # one callback each
            if topic in types:
                executor.tap(topic, self._lossless(topic, types[topic], *views.get(topic, ())))
        executor.tap(POSE, self._batched(self._on_fix))
        ros = Ros2Channels(self.context)
        for topic in (POSE, TWIST):
            if topic in types:
                executor.tap(topic, self._batched(ros.channel(topic, types[topic])))
        if self.server is not None:
            executor.tap(GROUND_TRUTH, self._pace)
        executor.tap(GROUND_TRUTH, self._checkpoint)
        for camera in (n for n in graph.nodes if isinstance(n, CameraNode)):
            for name in camera.cameras:
                CameraView(self.context, ros, executor, name)

    def _lossless(
        self,
        topic: str,
        kind: type,
        view_rate_hz: float = 0.0,
        view: Callable[[float, Any], None] | None = None,
    ) -> Callable[[float, Any], None]:
        """Log ``topic`` lossless, keep its latest message, call ``view`` at ``view_rate_hz``:
        the hot path (every message of the run), so one plain closure."""
        schema = foxglove.Schema(
            name=SCHEMA_PREFIX + kind.__name__, encoding="jsonschema", data=json_schema(kind)
        )
        channel = foxglove.Channel(
            topic, schema=schema, message_encoding="json", context=self.context
        )
        encode = msgspec.json.Encoder(enc_hook=_plain).encode
        log = channel.base.log  # bytes straight to the sinks
        latest = self._latest
        period_s = 1.0 / view_rate_hz - 1e-6 if view_rate_hz > 0.0 else math.inf
        due_s = [0.0]

        def write(t_s: float, msg: Any) -> None:
            log(encode(msg), round(t_s * 1e9), None)
            latest[topic] = msg
            if view is not None and t_s >= due_s[0]:
                due_s[0] = t_s + period_s
                view(t_s, msg)

        return self._batched(write)

    def _batched(self, write: Callable[[float, Any], None]) -> Callable[[float, Any], None]:
        """A tap that holds ``(write, t_s, msg)`` back until ``BATCH`` messages are pending."""
        pending = self._pending
        append = pending.append

        def callback(t_s: float, msg: Any) -> None:
            append((write, t_s, msg))
            if len(pending) >= BATCH:
                self._flush()

        return callback

    def _flush(self) -> None:
        """Write the messages held back, in publication order (frozen messages: unchanged)."""
        for write, t_s, msg in self._pending:
            write(t_s, msg)
        self._pending.clear()

    def _checkpoint(self, t_s: float, msg: Odometry) -> None:
        """Every ``CHECKPOINT_S`` of wall time: the messages held back and the open chunk out to
        the file."""
        now = time.perf_counter()
        if now >= self._checkpoint_due:
            self._checkpoint_due = now + CHECKPOINT_S
            self._flush()
            self.writer.flush()

    def _pace(self, t_s: float, msg: Odometry) -> None:
        """Live: hold the run back to ``live_rate`` simulated seconds per wall-clock second."""
        self._flush()
        now = time.perf_counter()
        if self._wall0 is None:
            self._wall0 = now - t_s / self.live_rate
        ahead = self._wall0 + t_s / self.live_rate - now
        if ahead > 0.0:
            time.sleep(ahead)

    def _on_truth(self, t_s: float, msg: Odometry) -> None:
        pose = planar_pose(msg.x_world_m, msg.y_world_m, msg.yaw_rad)
        self._true_pose.log(
            PoseInFrame(timestamp=timestamp(t_s), frame_id=WORLD, pose=pose), log_time=log_ns(t_s)
        )

    def _on_estimate(self, t_s: float, msg: Odometry) -> None:
        pose = planar_pose(msg.x_world_m, msg.y_world_m, msg.yaw_rad)
        self._est_pose.log(
            PoseInFrame(timestamp=timestamp(t_s), frame_id=WORLD, pose=pose), log_time=log_ns(t_s)
        )

    def _on_fix(self, t_s: float, msg: PoseStamped) -> None:
        # Njord's /nav/pose: position.x latitude, position.y longitude [deg]
        fix = LocationFix(
            timestamp=timestamp(msg.header.stamp_s),
            frame_id="gnss",
            latitude=msg.position.x,
            longitude=msg.position.y,
        )
        self._gnss.log(fix, log_time=log_ns(t_s))

    def _on_path(self, t_s: float, msg: BSplinePath) -> None:
        points = PathEvaluator.from_message(msg).sample(PATH_SAMPLES)
        line = LinePrimitive(
            type=LinePrimitiveLineType.LineStrip,
            thickness=2.0,
            scale_invariant=True,
            points=[Point3(x=float(x), y=float(y), z=0.0) for x, y in points],
            color=_PATH_COLOUR,
        )
        entity = SceneEntity(timestamp=timestamp(t_s), frame_id=WORLD, id="path", lines=[line])
        self._path.log(SceneUpdate(entities=[entity]), log_time=log_ns(t_s))

    def _on_obstacles(self, t_s: float, msg: ObstacleArray) -> None:
        if self._graph is None:
            return
        true: ObstacleArray | None = self._latest.get(TRUE_OBSTACLES)
        true_obstacles = true.obstacles if true is not None else ()
        stamp = timestamp(t_s)
        ellipses = ellipses_for(msg.obstacles, self._graph.keep_out)
        ellipse_lines = []
        for e in ellipses:
            c, s = math.cos(e.yaw_rad), math.sin(e.yaw_rad)
            a, b = e.semi_major_m * _CIRCLE[:, 0], e.semi_minor_m * _CIRCLE[:, 1]
            xy = np.column_stack(
                [e.center_world_m[0] + c * a - s * b, e.center_world_m[1] + s * a + c * b]
            )
            ellipse_lines.append(loop_line(xy, _ELLIPSE_COLOUR))
        entities = [
            SceneEntity(
                timestamp=stamp,
                frame_id=WORLD,
                id="true",
                lines=[loop_line(obstacle_corners(o), TRUE_COLOUR) for o in true_obstacles],
            ),
            SceneEntity(
                timestamp=stamp,
                frame_id=WORLD,
                id="estimated",
                lines=[loop_line(obstacle_corners(o), ESTIMATE_COLOUR) for o in msg.obstacles],
            ),
            SceneEntity(timestamp=stamp, frame_id=WORLD, id="ellipses", lines=ellipse_lines),
        ]
        self._obstacles.log(SceneUpdate(entities=entities), log_time=log_ns(t_s))
