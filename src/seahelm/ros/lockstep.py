"""The lock-step that makes a ROS run equal the in-process one, and free-running nodes.

A node's :class:`~seahelm.ros.host.NodeHost` can run two ways:

- **free** (against Njord's simulator or a vessel): :func:`run_free` steps the node at its
  ``rate_hz`` on the middleware's clock (ROS time: ``/clock`` under use_sim_time) with whatever
  arrived.
- **lock-step** (against seahelm's simulator): the simulator process runs the
  :class:`Coordinator`. For every tick of the in-process executor it publishes ``/clock`` and
  then asks each node due at that tick, in the executor's order, to step
  (:class:`StepRequest` on ``/seahelm/sync/step``) and waits for its answer (:class:`StepDone`
  on ``/seahelm/sync/done``, which lists the topics it published); :func:`serve_lockstep` is
  the node's side. A request carries, for every input of the node, how many messages have been
  published on it so far; the node waits until it has received them all before stepping. Each
  node therefore sees exactly the messages it would see in the executor, and the run is the
  in-process run up to the rounding of header stamps to nanoseconds and of yaw through a
  quaternion. :func:`run_coordinated` drives the coordinator with the run loop of in-process
  runs (:func:`seahelm.run_loop.run_loop`) and scores it the same way.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from seahelm.ros.convert import ConversionError
from seahelm.ros.drops import DROPPED, DropCounter, DroppedMessages
from seahelm.ros.host import LockstepError, NodeHost, Transport, node_rng
from seahelm.run_loop import run_loop
from seahelm.runner import Recorder, RunResult, finish
from seahelm.runtime.executor import Executor
from seahelm.runtime.node import Node
from seahelm.scenario import Scenario

__all__ = [
    "SIMULATOR_NODES",
    "SYNC_DONE",
    "SYNC_STEP",
    "Coordinator",
    "StepDone",
    "StepRequest",
    "run_coordinated",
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
    def tick_s(self) -> float:
        return self.executor.tick_s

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
    recorder: Recorder,
    seed: int,
    duration_s: float,
    progress: Callable[[float, float], None] | None = None,
) -> RunResult:
    """Drive the run with the in-process run loop and score it the same way; the remote nodes
    are told to stop whatever happens."""
    for topic, callback in recorder.taps().items():
        coordinator.tap(topic, callback)
    coordinator.wait_ready()
    try:
        end = run_loop(
            coordinator, duration_s, lambda: recorder.finished_at, progress, coordinator.pace
        )
    finally:
        coordinator.stop_nodes()
    return finish(recorder, scenario, seed, end.wall_s, end.fault, end.interrupted_by)
