"""Hosting seahelm nodes on a middleware, and the lock-step that makes a ROS run equal the
in-process one.

A :class:`NodeHost` holds one unchanged :class:`~seahelm.runtime.node.Node`: it subscribes the
node's inputs and publishes its outputs through a :class:`Transport` (rospy or rclpy), and
steps it when told to. It can run two ways:

- **free** (against Njord's simulator or a vessel): :func:`run_free` steps the node at its
  ``rate_hz`` on the middleware's clock (ROS time: ``/clock`` under use_sim_time) with whatever
  arrived.
- **lock-step** (against seahelm's simulator): the simulator process runs the
  :class:`Coordinator`. For every tick of the in-process executor it publishes ``/clock`` and
  then asks each node due at that tick, in the executor's order, to step
  (:class:`StepRequest` on ``/seahelm/sync/step``) and waits for its answer (:class:`StepDone`
  on ``/seahelm/sync/done``, which lists the topics it published). A request carries, for every
  input of the node, how many messages have been published on it so far; the node waits until
  it has received them all before stepping. Each node therefore sees exactly the messages it
  would see in the executor, and the run is the in-process run up to the rounding of header
  stamps to nanoseconds and of yaw through a quaternion.

Every node draws from the same child generator as in the executor (one per node, spawned from
the run's seed in graph order).

A message that cannot be read (:mod:`seahelm.ros.drops`) is dropped, counted and logged, and
counts as received: the lock step goes on, and the node steps without it.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from seahelm.errors import SeahelmError
from seahelm.ros.convert import ConversionError
from seahelm.ros.drops import DROPPED, DropCounter, DroppedMessages
from seahelm.runner import SETTLE_S, Recorder, RunResult, finish
from seahelm.runtime.executor import Executor
from seahelm.runtime.node import Inputs, Node
from seahelm.scenario import Scenario

__all__ = [
    "SIMULATOR_NODES",
    "SYNC_DONE",
    "SYNC_STEP",
    "Coordinator",
    "NodeHost",
    "StepDone",
    "StepRequest",
    "Transport",
    "node_rng",
    "run_free",
    "serve_lockstep",
]

SYNC_STEP = "/seahelm/sync/step"
SYNC_DONE = "/seahelm/sync/done"
#: the nodes of the graph that the simulator process hosts (Njord's simulator replaces them)
SIMULATOR_NODES = frozenset({"traffic", "vessel_sim", "sensors", "camera"})
READY = -1  # StepDone.tick of "subscribed and connected, waiting for the first step"
_DROPPED = object()  # in a tapped topic's queue: a message that came but could not be read
STOP = -1  # StepRequest.tick that ends a node


class LockstepError(SeahelmError):
    """A node of a ROS run did not answer, or failed."""


@dataclass(frozen=True, slots=True)
class StepRequest:
    """Step ``node`` at ``t_s`` once ``expect`` (topic, messages published so far) arrived."""

    node: str
    tick: int
    t_s: float
    expect: tuple[tuple[str, int], ...]


@dataclass(frozen=True, slots=True)
class StepDone:
    """``node`` stepped at ``tick`` and published ``published`` in this order (or failed)."""

    node: str
    tick: int
    published: tuple[str, ...]
    fault: str


class Transport(Protocol):
    """What a runtime (rospy, rclpy) offers the hosts: seahelm messages in and out."""

    def publisher(self, topic: str, kind: type) -> Callable[[Any], None]: ...

    def subscribe(
        self,
        topic: str,
        kind: type,
        callback: Callable[[Any], None],
        on_drop: Callable[[ConversionError], None] | None = None,
    ) -> None:
        """``callback(message)`` for each message on ``topic``; ``on_drop(error)`` instead for
        one that cannot be converted to ``kind`` (:func:`seahelm.ros.drops.receiver`)."""
        ...

    def publishers(self, topic: str) -> int:
        """How many publishers this process's subscription of ``topic`` is connected to."""
        ...

    def publish_clock(self, t_s: float) -> None: ...

    def now_s(self) -> float:
        """The middleware's clock (ROS time)."""
        ...

    def ok(self) -> bool: ...


def node_rng(seed: int, index: int, count: int) -> np.random.Generator:
    """The generator the executor gives node ``index`` of ``count`` for ``seed``."""
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(count)[index])


class NodeHost:
    """One node, its state and its ports on a transport.

    Inputs in ``local`` are delivered by the caller (:meth:`deliver`) instead of subscribed.
    A message that cannot be read is counted in ``drops`` and as received; the totals go out
    on :data:`~seahelm.ros.drops.DROPPED` at the next step after they changed.
    """

    def __init__(
        self,
        node: Node[Any],
        rng: np.random.Generator,
        transport: Transport,
        local: Iterable[str] = (),
    ) -> None:
        self.node = node
        self.state = node.initial_state(rng)
        self._cond = threading.Condition()
        self.received = {topic: 0 for topic in node.inputs}
        self._pending: dict[str, list[Any]] = {topic: [] for topic in node.inputs}
        self._latest: dict[str, Any] = {topic: None for topic in node.inputs}
        self.drops = DropCounter(node.name)
        local = set(local)
        for topic, kind in node.inputs.items():
            if topic not in local:
                transport.subscribe(topic, kind, self._callback(topic), self._on_drop(topic))
        self._publish = {
            topic: transport.publisher(topic, kind) for topic, kind in node.outputs.items()
        }
        self._publish_drops = transport.publisher(DROPPED, DroppedMessages)

    def _callback(self, topic: str) -> Callable[[Any], None]:
        return lambda msg: self.deliver(topic, msg)

    def _on_drop(self, topic: str) -> Callable[[ConversionError], None]:
        return lambda error: self.dropped(topic, error)

    def dropped(self, topic: str, error: ConversionError) -> None:
        """A message on ``topic`` that could not be read: counted, logged, and received."""
        self.drops.drop(topic, error)
        with self._cond:
            self.received[topic] += 1
            self._cond.notify_all()

    def send(self, topic: str, send: Callable[[Any], None]) -> None:
        """Hand what the node publishes on ``topic`` to ``send`` instead of the transport."""
        self._publish[topic] = send

    def deliver(self, topic: str, msg: Any) -> None:
        with self._cond:
            self._pending[topic].append(msg)
            self._latest[topic] = msg
            self.received[topic] += 1
            self._cond.notify_all()

    def step(
        self, t_s: float, expect: Mapping[str, int] | None = None, timeout_s: float = 60.0
    ) -> dict[str, Any]:
        """Step once ``expect`` arrived; publish and return the outputs (topic -> message)."""
        with self._cond:
            if expect and not self._cond.wait_for(
                lambda: all(self.received[t] >= n for t, n in expect.items()), timeout_s
            ):
                missing = {t: (self.received[t], n) for t, n in expect.items()}
                raise LockstepError(
                    f"{self.node.name}: inputs did not arrive in {timeout_s:.0f} s "
                    f"(received, expected): {missing}"
                )
            new = {topic: tuple(msgs) for topic, msgs in self._pending.items()}
            for msgs in self._pending.values():
                msgs.clear()
            latest = dict(self._latest)
        if (status := self.drops.status(t_s)) is not None:
            self._publish_drops(status)
        result = self.node.step(t_s, self.state, Inputs(new, latest))
        self.state = result.state
        for topic, msg in result.outputs.items():
            self._publish[topic](msg)
        return dict(result.outputs)


def run_free(host: NodeHost, transport: Transport, inputs_published: Iterable[str] = ()) -> None:
    """Step ``host`` at its rate on the transport's clock until the transport shuts down.

    Announces itself as :func:`serve_lockstep` does (nobody need listen), so that a paced
    simulator can wait for it.
    """
    done = transport.publisher(SYNC_DONE, StepDone)
    wanted = list(inputs_published)

    def announce() -> None:
        while transport.ok():
            if all(transport.publishers(t) > 0 for t in wanted):
                done(StepDone(host.node.name, READY, (), ""))
            time.sleep(0.5)

    threading.Thread(target=announce, daemon=True).start()
    period = 1.0 / host.node.rate_hz
    next_s = transport.now_s()
    while transport.ok():
        now = transport.now_s()
        if now + 1e-9 < next_s:
            time.sleep(min(period / 10.0, 0.005))  # ROS time may jump or stand still
            continue
        host.step(now)
        next_s = max(next_s + period, now)


def serve_lockstep(
    host: NodeHost, transport: Transport, inputs_published: Iterable[str], timeout_s: float
) -> None:
    """Answer the coordinator's step requests for ``host`` until it says stop.

    Announces itself (a :class:`StepDone` with tick ``READY``) every 0.2 s once every input in
    ``inputs_published`` and the request topic have a publisher, until the first request.
    """
    name = host.node.name
    requests: queue.Queue[StepRequest] = queue.Queue()
    transport.subscribe(
        SYNC_STEP,
        StepRequest,
        lambda r: requests.put(r) if r.node in (name, "*") else None,
        lambda error: host.drops.drop(SYNC_STEP, error),
    )
    done = transport.publisher(SYNC_DONE, StepDone)
    wanted = [*inputs_published, SYNC_STEP]
    deadline = time.monotonic() + timeout_s
    request = None
    while request is None:
        if time.monotonic() > deadline or not transport.ok():
            raise LockstepError(f"{name}: no step request from the simulator in {timeout_s:.0f} s")
        if all(transport.publishers(t) > 0 for t in wanted):
            done(StepDone(name, READY, (), ""))
        try:
            request = requests.get(timeout=0.2)
        except queue.Empty:
            continue
    while request.tick != STOP:
        try:
            published = tuple(host.step(request.t_s, dict(request.expect), timeout_s))
            done(StepDone(name, request.tick, published, ""))
        except Exception as exc:  # reported to the coordinator, which ends the run
            done(StepDone(name, request.tick, (), f"{type(exc).__name__}: {exc}"))
            raise
        request = None
        while request is None:
            try:
                request = requests.get(timeout=0.5)
            except queue.Empty:
                if not transport.ok():
                    return


class Coordinator:
    """The lock-step driver: hosts the simulator nodes, steps the others through the transport.

    ``remote``: the names of the nodes that run in other processes. With ``pace`` (a real-time
    factor) the remote nodes run free instead, as against Njord's simulator: the coordinator
    only publishes ``/clock`` at that pace, steps its own nodes and records what arrives.
    """

    def __init__(
        self,
        nodes: Sequence[Node[Any]],
        seed: int,
        transport: Transport,
        remote: Iterable[str],
        timeout_s: float = 60.0,
        pace: float | None = None,
    ) -> None:
        self.pace = pace
        self.executor = Executor(nodes, seed)  # checks the graph; its tick and periods
        self.nodes = list(nodes)
        self.transport = transport
        self.timeout_s = timeout_s
        self.remote = set(remote)
        self.published: dict[str, int] = {t: 0 for n in nodes for t in n.outputs}
        local_outputs = {t for n in nodes if n.name not in self.remote for t in n.outputs}
        self._local_outputs = local_outputs
        self.hosts: dict[int, NodeHost] = {
            i: NodeHost(n, node_rng(seed, i, len(nodes)), transport, local_outputs)
            for i, n in enumerate(nodes)
            if n.name not in self.remote
        }
        self._readers: dict[str, list[NodeHost]] = {}
        for host in self.hosts.values():
            for topic in host.node.inputs:
                if topic in local_outputs:
                    self._readers.setdefault(topic, []).append(host)
        self._taps: dict[str, list[Callable[[float, Any], None]]] = {}
        self._tapped: dict[str, queue.Queue[Any]] = {}  # remote topics the taps read
        self._done: queue.Queue[StepDone] = queue.Queue()
        #: what this process dropped outside its nodes' inputs (answers, tapped topics)
        self.drops = DropCounter("simulator")
        self._publish_drops = transport.publisher(DROPPED, DroppedMessages)
        transport.subscribe(
            SYNC_DONE, StepDone, self._done.put, lambda error: self.drops.drop(SYNC_DONE, error)
        )
        self._request = transport.publisher(SYNC_STEP, StepRequest)
        transport.publish_clock(0.0)  # the /clock publisher exists while the nodes connect
        self.tick = 0

    @property
    def time_s(self) -> float:
        return self.tick * self.executor.tick_s

    def tap(self, topic: str, callback: Callable[[float, Any], None]) -> None:
        """Call ``callback(t_s, message)`` for every message on ``topic``, in the graph's order."""
        self._taps.setdefault(topic, []).append(callback)
        if (
            topic not in self._local_outputs
            and topic in self.published
            and topic not in self._tapped
        ):
            tapped = self._tapped[topic] = queue.Queue()
            kind = next(n.outputs[topic] for n in self.nodes if topic in n.outputs)

            def drop(error: ConversionError, topic: str = topic) -> None:
                self.drops.drop(topic, error)
                tapped.put(_DROPPED)  # it was published: the count of messages goes on

            self.transport.subscribe(topic, kind, tapped.put, drop)

    def wait_ready(self) -> None:
        """Wait until every remote node announced itself and this process's subscriptions of
        remote topics (the taps, the simulator's inputs) are connected."""
        wanted = {*self._tapped, SYNC_DONE}
        wanted |= {
            t for h in self.hosts.values() for t in h.node.inputs if t in self.published
        } - self._local_outputs
        deadline = time.monotonic() + self.timeout_s
        ready: set[str] = set()
        while ready != self.remote or not all(self.transport.publishers(t) > 0 for t in wanted):
            left = deadline - time.monotonic()
            if left <= 0:
                late = sorted(self.remote - ready) or [
                    t for t in sorted(wanted) if self.transport.publishers(t) == 0
                ]
                raise LockstepError(f"not ready in {self.timeout_s:.0f} s: {', '.join(late)}")
            try:
                msg = self._done.get(timeout=min(left, 0.2))
            except queue.Empty:
                continue
            if msg.tick == READY:
                ready.add(msg.node)

    def _expect(self, node: Node[Any]) -> dict[str, int]:
        return {t: self.published[t] for t in node.inputs if t in self.published}

    def _record(self, t_s: float, topic: str, msg: Any) -> None:
        if msg is _DROPPED:
            return
        for callback in self._taps.get(topic, ()):
            callback(t_s, msg)

    def spin_once(self) -> None:
        """One tick: ``/clock``, then every due node in the executor's order."""
        t = self.time_s
        self.transport.publish_clock(t)
        if (status := self.drops.status(t)) is not None:
            self._publish_drops(status)
        if self.pace is not None:
            for topic, arrived in self._tapped.items():  # what arrived, in arrival order
                while not arrived.empty():
                    self._record(t, topic, arrived.get())
        for i, node in enumerate(self.nodes):
            if self.tick % self.executor.periods[i]:
                continue
            host = self.hosts.get(i)
            if host is not None:
                outputs = host.step(t, self._expect(node), self.timeout_s)
                for topic, msg in outputs.items():
                    self.published[topic] += 1
                    for reader in self._readers.get(topic, ()):
                        reader.deliver(topic, msg)
                    self._record(t, topic, msg)
                continue
            if self.pace is not None:
                continue
            self._request(StepRequest(node.name, self.tick, t, tuple(self._expect(node).items())))
            done = self._wait_done(node.name)
            for topic in done.published:
                self.published[topic] += 1
                tapped = self._tapped.get(topic)
                if tapped is not None:
                    try:
                        msg = tapped.get(timeout=self.timeout_s)
                    except queue.Empty:
                        raise LockstepError(f"{topic}: no message from {node.name}") from None
                    self._record(t, topic, msg)
        self.tick += 1

    def _wait_done(self, name: str) -> StepDone:
        deadline = time.monotonic() + self.timeout_s
        while True:
            try:
                done = self._done.get(timeout=max(0.0, deadline - time.monotonic()))
            except queue.Empty:
                raise LockstepError(
                    f"{name}: no answer to step {self.tick} in {self.timeout_s:.0f} s"
                ) from None
            if done.node == name and done.tick == self.tick:
                if done.fault:
                    raise LockstepError(f"{name}: {done.fault}")
                return done

    def stop_nodes(self) -> None:
        for _ in range(3):
            self._request(StepRequest("*", STOP, self.time_s, ()))


def run_coordinated(
    coordinator: Coordinator,
    scenario: Scenario,
    graph_recorder: Recorder,
    seed: int,
    duration_s: float,
    progress: Callable[[float, float], None] | None = None,
) -> RunResult:
    """Drive the run like :func:`seahelm.runner.run_scenario` and score it the same way."""
    rec = graph_recorder
    for topic, callback in rec.taps().items():
        coordinator.tap(topic, callback)
    coordinator.wait_ready()
    end = round(duration_s / coordinator.executor.tick_s)
    ticks_per_second = round(1.0 / coordinator.executor.tick_s)
    start = time.perf_counter()
    fault = None
    try:
        while coordinator.tick < end:
            if coordinator.pace is not None:
                time.sleep(
                    max(0.0, start + coordinator.time_s / coordinator.pace - time.perf_counter())
                )
            coordinator.spin_once()
            if progress is not None and coordinator.tick % ticks_per_second == 0:
                progress(coordinator.time_s, duration_s)
            if rec.finished_at is not None and coordinator.time_s >= rec.finished_at + SETTLE_S:
                break
    except Exception as exc:  # a failed or silent node: keep what was recorded, as in-process
        fault = f"{type(exc).__name__} at t={coordinator.time_s:.2f} s: {exc}"
    finally:
        coordinator.stop_nodes()
    wall = time.perf_counter() - start
    return finish(rec, scenario, seed, wall, fault)
