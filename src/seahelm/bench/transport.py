"""Transport benchmark: what a message costs between two seahelm processes on each runtime.

For each runtime an echo (another process on ROS 1 and ROS 2) sends every message it gets on
``/bench/ping/*`` back on ``/bench/pong/*``. Figures, with seahelm's message conversion
included (what a node pays):

- round-trip latency, median and p99 [ms], of a TwistStamped and of a 960x540 bgr8 Image,
  one message in flight at a time;
- messages per second: TwistStamped round trips with ``burst`` (50) messages in flight, fewer
  than the 100 that a ROS 2 topic of seahelm's keeps (see :mod:`seahelm.ros.ros2`), repeated
  ``samples / 10`` times.

``inprocess`` is the executor's delivery (a function call, no copy, no serialization). A runtime
that is not installed is reported ``{"available": false, "reason": ...}``. ROS 1 and ROS 2
each run in child processes of their own (their message packages share names), on the
loopback, with a rosmaster started when none answers.
"""

from __future__ import annotations

import json
import queue
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from seahelm.errors import SeahelmError
from seahelm.messages import Header, Image, Twist, TwistStamped, Vector3
from seahelm.ros.convert import ConversionError
from seahelm.ros.host import Transport

__all__ = ["LocalTransport", "measure", "run"]

PING = {TwistStamped: "/bench/ping/twist", Image: "/bench/ping/image"}
PONG = {TwistStamped: "/bench/pong/twist", Image: "/bench/pong/image"}
WIDTH, HEIGHT = 960, 540


class LocalTransport:
    """The executor's delivery: a publish calls the subscribers in the same thread."""

    def __init__(self) -> None:
        self._subs: dict[str, list[Callable[[Any], None]]] = {}

    def publisher(self, topic: str, kind: type) -> Callable[[Any], None]:
        subs = self._subs.setdefault(topic, [])

        def publish(msg: Any) -> None:
            for callback in subs:
                callback(msg)

        return publish

    def subscribe(
        self,
        topic: str,
        kind: type,
        callback: Callable[[Any], None],
        on_drop: Callable[[ConversionError], None] | None = None,
    ) -> None:
        self._subs.setdefault(topic, []).append(callback)  # nothing converted: nothing dropped

    def publishers(self, topic: str) -> int:
        return 1

    def publish_clock(self, t_s: float) -> None:
        pass

    def now_s(self) -> float:
        return time.monotonic()

    def ok(self) -> bool:
        return True


def echo(transport: Transport) -> None:
    """Send back every ping."""
    for kind in PING:
        transport.subscribe(PING[kind], kind, transport.publisher(PONG[kind], kind))


def _samples(rng: np.random.Generator) -> dict[type, Any]:
    return {
        TwistStamped: TwistStamped(Header(1.0, "base_link"), Twist(Vector3(1.0), Vector3(z=0.1))),
        Image: Image(
            Header(1.0, "camera_front"),
            HEIGHT,
            WIDTH,
            "bgr8",
            rng.integers(0, 256, (HEIGHT, WIDTH, 3), dtype=np.uint8),
        ),
    }


def _percentiles(seconds: list[float]) -> dict[str, float]:
    ms = 1e3 * np.array(seconds)
    return {"median_ms": float(np.median(ms)), "p99_ms": float(np.percentile(ms, 99))}


def _reply(replies: queue.Queue[Any]) -> None:
    try:
        replies.get(timeout=10.0)
    except queue.Empty:
        raise SeahelmError("bench transport: an echo did not come back in 10 s") from None


def measure(transport: Transport, samples: int, burst: int = 50) -> dict[str, Any]:
    """Round trips to an echo on ``transport`` (see the module's docstring)."""
    replies: queue.Queue[Any] = queue.Queue()
    send = {}
    for kind in PING:
        transport.subscribe(PONG[kind], kind, replies.put)
        send[kind] = transport.publisher(PING[kind], kind)
    messages = _samples(np.random.default_rng(0))
    deadline = time.monotonic() + 30.0
    for kind in PING:  # the echo is up and both ways are connected
        while True:
            if time.monotonic() > deadline:
                raise SeahelmError(f"bench transport: no echo on {PONG[kind]} in 30 s")
            send[kind](messages[kind])
            try:
                replies.get(timeout=0.5)
                break
            except queue.Empty:
                continue
    time.sleep(0.5)
    while not replies.empty():
        replies.get()
    figures: dict[str, Any] = {"available": True}
    for kind, name in ((TwistStamped, "twist"), (Image, "image_960x540")):
        seconds = []
        for _ in range(samples):
            start = time.perf_counter()
            send[kind](messages[kind])
            _reply(replies)
            seconds.append(time.perf_counter() - start)
        figures[name] = _percentiles(seconds)
    rounds = max(1, samples // 10)
    start = time.perf_counter()
    for _ in range(rounds):
        for _ in range(burst):
            send[TwistStamped](messages[TwistStamped])
        for _ in range(burst):
            _reply(replies)
    figures["twist_messages_per_s"] = round(rounds * burst / (time.perf_counter() - start), 1)
    return figures


def _inprocess(samples: int) -> dict[str, Any]:
    transport = LocalTransport()
    echo(transport)
    return measure(transport, samples)


def _child(runtime: str, role: str, samples: int) -> None:
    """``python -m seahelm.bench.transport RUNTIME echo|measure SAMPLES``."""
    if runtime == "ros1":
        from seahelm.ros.ros1 import Ros1Transport, use_debian_messages

        use_debian_messages()
        import rospy

        rospy.init_node(f"bench_{role}", disable_signals=True)
        transport: Any = Ros1Transport()
    else:
        from seahelm.ros.ros2 import Ros2Transport

        transport = Ros2Transport(f"bench_{role}")
    if role == "echo":
        echo(transport)
        while transport.ok():
            time.sleep(0.2)
        return
    print(json.dumps(measure(transport, samples)), flush=True)
    if runtime == "ros2":
        transport.close()


def _over_middleware(runtime: str, samples: int) -> dict[str, Any]:
    from seahelm.ros.launch import Processes, check_runtime, loopback_env, master_online

    try:
        check_runtime(runtime)
    except SeahelmError as exc:
        return {"available": False, "reason": str(exc)}
    env = loopback_env(runtime)
    with tempfile.TemporaryDirectory(prefix="seahelm-bench-") as logs:
        procs = Processes(Path(logs), env)
        try:
            if runtime == "ros1" and not master_online(env["ROS_MASTER_URI"]):
                procs.start_master(env["ROS_MASTER_URI"])
            argv = [sys.executable, "-m", "seahelm.bench.transport", runtime]
            procs.start("echo", [*argv, "echo", "0"])
            result = subprocess.run(
                [*argv, "measure", str(samples)],
                env=env,
                capture_output=True,
                text=True,
                timeout=600,
                check=False,
            )
        finally:
            procs.stop()
    if result.returncode != 0:
        tail = (result.stderr.strip().splitlines() or ["no output"])[-1]
        raise SeahelmError(f"bench transport {runtime}: {tail}")
    figures: dict[str, Any] = json.loads(result.stdout.strip().splitlines()[-1])
    return figures


def run(samples: int = 200) -> dict[str, Any]:
    """The figures of every runtime (see the module's docstring)."""
    return {
        "samples": samples,
        "inprocess": _inprocess(samples),
        "ros1": _over_middleware("ros1", samples),
        "ros2": _over_middleware("ros2", samples),
    }


if __name__ == "__main__":
    _child(sys.argv[1], sys.argv[2], int(sys.argv[3]))
