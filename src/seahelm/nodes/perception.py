"""Perception and mapping nodes (report III and II)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from seahelm.messages import ObstacleArray, Odometry
from seahelm.nodes import DETECTIONS, GROUND_TRUTH, OBSTACLES, STATE, TRUE_OBSTACLES
from seahelm.perception.obstacle_map import MapEntry, MapParams, predict_obstacles, update_map
from seahelm.perception.oracle import OracleParams, visible_obstacles
from seahelm.runtime.node import Inputs, Node, Step

__all__ = ["MapNode", "Misses", "OraclePerceptionNode"]


#: a detector-miss window: (start_s, end_s, probability per update), on for start <= t < end
Miss = tuple[float, float, float]


@dataclass(slots=True)
class Misses:
    """Detector misses (the scenario's ``perception.faults``), drawn from a generator of their
    own, spawned from the node's: the other draws (the oracle's noise) stay those of a run
    without misses."""

    windows: tuple[Miss, ...]
    rng: np.random.Generator

    @classmethod
    def spawned(cls, windows: tuple[Miss, ...], rng: np.random.Generator) -> Misses:
        return cls(windows, rng.spawn(1)[0])  # spawning leaves ``rng``'s stream as it was

    def missed(self, t_s: float) -> bool:
        """Whether the update at ``t_s`` loses its detections (one draw per update in a
        window)."""
        for t0, t1, probability in self.windows:
            if t0 <= t_s < t1:
                return bool(self.rng.random() < probability)
        return False


@dataclass(slots=True)
class _OracleState:
    rng: np.random.Generator  # the oracle's noise
    misses: Misses


class OraclePerceptionNode(Node[_OracleState]):
    """Ground-truth boats within range and field of view of the true own pose; in a
    detector-miss window (``misses``) an update may see none."""

    def __init__(self, params: OracleParams, rate_hz: float, misses: tuple[Miss, ...] = ()) -> None:
        self.name = "perception"
        self.rate_hz = rate_hz
        self.inputs = {GROUND_TRUTH: Odometry, TRUE_OBSTACLES: ObstacleArray}
        self.outputs = {DETECTIONS: ObstacleArray}
        self.params = params
        self.misses = misses

    def initial_state(self, rng: np.random.Generator) -> _OracleState:
        return _OracleState(rng, Misses.spawned(self.misses, rng))

    def step(self, t_s: float, state: _OracleState, inputs: Inputs) -> Step[_OracleState]:
        own: Odometry | None = inputs.last(GROUND_TRUTH)
        truth: ObstacleArray | None = inputs.last(TRUE_OBSTACLES)
        if own is None or truth is None:
            return Step(state)
        seen = visible_obstacles(
            own.x_world_m, own.y_world_m, own.yaw_rad, truth.obstacles, self.params, state.rng
        )
        if state.misses.missed(t_s):  # seen, then lost: the noise of later updates is kept
            seen = ()
        return Step(state, {DETECTIONS: ObstacleArray(t_s, seen)})


@dataclass(slots=True)
class _MapState:
    entries: dict[int, MapEntry]
    published_ids: tuple[int, ...] = ()
    sensed_s: float | None = None  # the last perception update's stamp


class MapNode(Node[_MapState]):
    """Keeps every obstacle perception found; publishes them all, closest first."""

    def __init__(self, params: MapParams, rate_hz: float) -> None:
        self.name = "obstacle_map"
        self.rate_hz = rate_hz
        self.inputs = {DETECTIONS: ObstacleArray, STATE: Odometry}
        self.outputs = {OBSTACLES: ObstacleArray}
        self.params = params

    def initial_state(self, rng: np.random.Generator) -> _MapState:
        return _MapState({})

    def step(self, t_s: float, state: _MapState, inputs: Inputs) -> Step[_MapState]:
        own: Odometry | None = inputs.last(STATE)
        x, y = (own.x_world_m, own.y_world_m) if own is not None else (0.0, 0.0)
        for msg in inputs.new[DETECTIONS]:
            state.sensed_s = msg.stamp_s
            state.entries = update_map(
                state.entries, msg.obstacles, msg.stamp_s, self.params, own_xy=(x, y)
            )
        state.entries = update_map(state.entries, (), t_s, self.params)
        obstacles = predict_obstacles(state.entries, t_s, x, y)
        return Step(state, {OBSTACLES: ObstacleArray(t_s, obstacles, state.sensed_s)})
