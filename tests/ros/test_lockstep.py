"""The lock-step coordinator over an in-memory transport: the nodes it steps remotely, each
served by serve_lockstep in a thread of its own as in a process of its own, see what the
executor gives them, so the run is the in-process run message for message; a node that never
announces itself or never answers ends the run with a named error."""

from __future__ import annotations

import threading
from collections import defaultdict
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from seahelm.graph import build_graph
from seahelm.ros.convert import ConversionError
from seahelm.ros.host import LockstepError, NodeHost, node_rng
from seahelm.ros.lockstep import (
    SIMULATOR_NODES,
    SYNC_DONE,
    Coordinator,
    StepDone,
    run_coordinated,
    serve_lockstep,
)
from seahelm.runner import Recorder, run_scenario
from seahelm.scenario import Scenario, load_scenario
from seahelm.summary import WALL_CLOCK_FIGURES

READY = -1  # StepDone.tick of a node that announces itself
WALL = WALL_CLOCK_FIGURES


class Bus:
    """Topics in memory: a message goes to every subscriber at once, in the publisher's thread."""

    def __init__(self) -> None:
        self.subscribers: dict[str, list[Callable[[Any], None]]] = defaultdict(list)
        self.lock = threading.Lock()
        self.closed = False

    def publish(self, topic: str, msg: Any) -> None:
        with self.lock:
            callbacks = list(self.subscribers[topic])
        for callback in callbacks:
            callback(msg)


class BusTransport:
    """One process's transport on the bus (the Transport protocol of seahelm.ros.host)."""

    def __init__(self, bus: Bus) -> None:
        self.bus = bus
        self.clock_s = 0.0

    def publisher(self, topic: str, kind: type) -> Callable[[Any], None]:
        return lambda msg: self.bus.publish(topic, msg)

    def subscribe(
        self,
        topic: str,
        kind: type,
        callback: Callable[[Any], None],
        on_drop: Callable[[ConversionError], None] | None = None,
    ) -> None:
        with self.bus.lock:
            self.bus.subscribers[topic].append(callback)

    def publishers(self, topic: str) -> int:
        return 1

    def publish_clock(self, t_s: float) -> None:
        self.clock_s = t_s

    def now_s(self) -> float:
        return self.clock_s

    def ok(self) -> bool:
        return not self.bus.closed


def _scenario(duration_s: float) -> Scenario:
    return load_scenario("paper-single-obstacle").model_copy(update={"duration_s": duration_s})


def _serve(bus: Bus, scenario: Scenario, seed: int, name: str) -> threading.Thread:
    """A vessel-side node in a "process" of its own: its own graph, host and transport."""
    nodes = build_graph(scenario, "oracle").nodes
    i = [n.name for n in nodes].index(name)
    transport = BusTransport(bus)
    host = NodeHost(nodes[i], node_rng(seed, i, len(nodes)), transport)
    thread = threading.Thread(target=serve_lockstep, args=(host, transport, (), 30.0), daemon=True)
    thread.start()
    return thread


def test_a_lockstep_run_is_the_in_process_run() -> None:
    scenario, seed = _scenario(6.0), 2
    expected = run_scenario(scenario, seed, "oracle")
    bus = Bus()
    graph = build_graph(scenario, "oracle")
    remote = [n.name for n in graph.nodes if n.name not in SIMULATOR_NODES]
    coordinator = Coordinator(graph.nodes, seed, BusTransport(bus), remote, timeout_s=30.0)
    threads = [_serve(bus, scenario, seed, name) for name in remote]
    result = run_coordinated(coordinator, scenario, Recorder(graph), seed, scenario.duration_s)
    for thread in threads:
        thread.join(10.0)
        assert not thread.is_alive()  # told to stop at the end of the run
    assert result.summary["fault"] is None
    assert len(result.table) == 60 and np.array_equal(result.table, expected.table)
    assert {k: v for k, v in result.summary.items() if k not in WALL} == {
        k: v for k, v in expected.summary.items() if k not in WALL
    }
    assert len(result.paths) == len(expected.paths) >= 1


def test_a_node_that_never_announces_itself_is_named() -> None:
    scenario = _scenario(1.0)
    graph = build_graph(scenario, "oracle")
    coordinator = Coordinator(graph.nodes, 0, BusTransport(Bus()), ["sensor_fusion"], 0.3)
    with pytest.raises(LockstepError, match="not ready in 0 s: sensor_fusion"):
        run_coordinated(coordinator, scenario, Recorder(graph), 0, scenario.duration_s)


def test_a_node_that_never_answers_ends_the_run_with_a_fault() -> None:
    scenario = _scenario(1.0)
    graph = build_graph(scenario, "oracle")
    bus = Bus()
    coordinator = Coordinator(graph.nodes, 0, BusTransport(bus), ["sensor_fusion"], 0.3)
    bus.publish(SYNC_DONE, StepDone("sensor_fusion", READY, (), ""))  # ready, then silent
    result = run_coordinated(coordinator, scenario, Recorder(graph), 0, scenario.duration_s)
    assert result.summary["fault"] == (
        "LockstepError at t=0.00 s: sensor_fusion: no answer to step 0 in 0 s"
    )
