"""The closed loop with /force_control through Gemini's gRPC force service."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
from typer.testing import CliRunner

from seahelm.cli import app
from seahelm.gemini import ForceServer, GeminiLoop, forward_forces, serve_forces
from seahelm.graph import Graph
from seahelm.nodes import FORCE
from seahelm.runner import RunResult, run_scenario
from seahelm.runtime.executor import Executor
from seahelm.scenario import Scenario, parse_scenario
from seahelm.summary import COLUMNS

# one leg of 40 m in calm water: about 50 s simulated
SHORT = {
    "name": "short",
    "duration_s": 90,
    "environment": {"current": {"east_mps": 0.0, "north_mps": 0.0}, "gusts": {"std_n": 0.0}},
    "mission": {"waypoints": [{"east_m": 0, "north_m": 40}]},
}


def _short(**update: float) -> Scenario:
    return parse_scenario({**SHORT, **update}, "short")


def _through_grpc(scenario: Scenario) -> tuple[RunResult, int, int]:
    """The run with its forces through gRPC; how many the inner loop published, and how many
    the simulator's server accepted."""
    loops: list[GeminiLoop] = []
    published: list[float] = []

    def observe(graph: Graph, executor: Executor) -> None:
        executor.tap(FORCE, lambda t, msg: published.append(t))
        loops.append(GeminiLoop(executor))

    try:
        result = run_scenario(scenario, 0, "oracle", observe=observe)
    finally:
        for loop in loops:
            loop.close()
    return result, len(published), loops[0].server.accepted


def test_the_loop_through_grpc_reaches_its_goal_and_repeats_for_a_seed() -> None:
    first, published, accepted = _through_grpc(_short())
    s = first.summary
    assert s["fault"] is None and s["all_goals_reached"] and not s["collision"]
    assert published > 500 and accepted == published  # every force went through the server
    again, _, _ = _through_grpc(_short())
    np.testing.assert_array_equal(again.table, first.table)


def _distance_from_start(result: RunResult) -> np.ndarray:
    x = result.table[:, COLUMNS.index("x_true_m")]
    y = result.table[:, COLUMNS.index("y_true_m")]
    return np.hypot(x - x[0], y - y[0])


def _run_with(attach: Callable[[Executor], list[ForceServer]], scenario: Scenario) -> RunResult:
    servers: list[ForceServer] = []

    def observe(graph: Graph, executor: Executor) -> None:
        servers.extend(attach(executor))

    try:
        return run_scenario(scenario, 0, "oracle", observe=observe)
    finally:
        for server in servers:
            server.close()


def test_served_but_not_sent_the_forces_do_not_reach_the_vessel() -> None:
    """With the simulator serving ApplyForce, the inner loop's /force_control no longer
    reaches vessel_sim inside the graph: no client, no motion."""
    result = _run_with(lambda executor: [serve_forces(executor)], _short(duration_s=20))
    assert result.summary["fault"] is None and result.summary["sim_time_s"] > 19.0
    forces = result.table[:, COLUMNS.index("surge_force_n")]
    assert np.abs(forces).max() > 10.0  # the inner loop pushes...
    assert _distance_from_start(result).max() < 1e-9  # ...and nothing arrives


def test_a_refused_force_ends_the_run_with_a_fault() -> None:
    def to_another_vessel(executor: Executor) -> list[ForceServer]:
        other = ForceServer(lambda force: None, vessel_id="Gunnerus")
        forward_forces(executor, other.address)
        return [other]

    s = _run_with(to_another_vessel, _short(duration_s=20)).summary
    assert s["fault"] is not None and "refused the force" in s["fault"]


def test_seahelm_run_gemini_port(tmp_path: Path) -> None:
    scenario = tmp_path / "short.yaml"
    scenario.write_text(json.dumps(SHORT))  # JSON is YAML
    out = tmp_path / "out"
    result = CliRunner().invoke(
        app,
        ["run", str(scenario), "--perception", "oracle", "--quiet", "--out", str(out),
         "--gemini-port", "0"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "ApplyForce served on 127.0.0.1:" in result.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["all_goals_reached"] and summary["fault"] is None
