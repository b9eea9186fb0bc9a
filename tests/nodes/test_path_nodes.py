"""The path planner and the path follower nodes (report IV-A, IV-B), stepped together as the
executor steps them: the planner first, the follower's /seahelm/mission back to it."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from seahelm.messages import (
    FORCED_FAILURE,
    MissionGoal,
    MissionProgress,
    Obstacle,
    ObstacleArray,
    Odometry,
)
from seahelm.nodes import CMD_NOMINAL, GOAL, MISSION, OBSTACLES, PATH, PLANNER, PROGRESS, STATE
from seahelm.nodes.path_follower import PathFollowerNode
from seahelm.nodes.path_planner import PathPlannerNode
from seahelm.parameters import (
    arrival_params,
    berthing_params,
    path_following_params,
    planner_params,
    replanning_params,
)
from seahelm.planning.keep_out import KeepOut
from seahelm.planning.mission import MissionPlan
from seahelm.planning.spline_planner import SplinePlanner
from seahelm.runtime.node import Inputs
from seahelm.scenario import PathFollowing
from seahelm.schema.control import Safety
from seahelm.schema.planning import Planner
from seahelm.schema.world import Vessel

PF = PathFollowing()


class _Loop:
    """Both nodes at 10 Hz, fed by hand; ``step`` returns what both published."""

    def __init__(
        self,
        mission: MissionPlan,
        spline: bool = True,
        forced_failures: tuple[tuple[float, float], ...] = (),
    ) -> None:
        follower = path_following_params(PF)
        planner = SplinePlanner(planner_params(Planner())) if spline else None
        self.planner = PathPlannerNode(
            mission,
            follower,
            planner,
            replanning_params(Planner(), Safety(), Vessel()),
            arrival_params(PF),
            KeepOut(0.6, 3.6),
            10.0,
            forced_failures,
        )
        self.follower = PathFollowerNode(follower, berthing_params(PF), 10.0)
        rng = np.random.default_rng(0)
        self.states = [self.planner.initial_state(rng), self.follower.initial_state(rng)]
        self.latest: dict[str, Any] = {}

    def step(
        self,
        t: float,
        est: Odometry,
        goals: tuple[MissionGoal, ...] = (),
        obstacles: ObstacleArray | None = None,
    ) -> dict[str, Any]:
        new: dict[str, tuple[Any, ...]] = {STATE: (est,), GOAL: goals}
        new[OBSTACLES] = (obstacles,) if obstacles is not None else ()
        self.latest.update({STATE: est, GOAL: goals[-1] if goals else None})
        self.latest[OBSTACLES] = obstacles
        new[MISSION] = (self.latest[MISSION],) if MISSION in self.latest else ()
        planned = self.planner.step(t, self.states[0], Inputs(new, dict(self.latest)))
        self.states[0] = planned.state
        self.latest.update(planned.outputs)
        new = {STATE: (est,), PATH: (planned.outputs[PATH],) if PATH in planned.outputs else ()}
        new[PROGRESS] = (planned.outputs[PROGRESS],) if PROGRESS in planned.outputs else ()
        followed = self.follower.step(t, self.states[1], Inputs(new, dict(self.latest)))
        self.states[1] = followed.state
        self.latest.update(followed.outputs)
        return {**planned.outputs, **followed.outputs}


def _mission(*waypoints: tuple[float, float]) -> MissionPlan:
    n = len(waypoints)
    return MissionPlan(waypoints, (False,) * (n - 1) + (True,), (1.0,) * n, (2.0,) * n)


def _at(x: float, y: float, t: float = 0.0, surge: float = 0.0, yaw: float = 0.0) -> Odometry:
    return Odometry(t, x, y, yaw, surge, 0.0, 0.0)


@pytest.mark.parametrize("spline", [True, False])
def test_a_new_goal_replans_and_the_follower_resets_gamma(spline: bool) -> None:
    loop = _Loop(_mission((100.0, 0.0)), spline)
    out = loop.step(0.0, _at(0.0, 0.0))
    assert out[PATH].id == 0 and out[PROGRESS].path_id == 0
    for k in range(1, 50):
        out = loop.step(k / 10, _at(0.1 * k, 0.0, k / 10, 1.0))
        assert PATH not in out
    assert out[MISSION].gamma > 4.0
    goal = MissionGoal(5.0, ((0.0, 80.0), (50.0, 80.0)))
    out = loop.step(5.0, _at(5.0, 0.0, 5.0), (goal,))
    assert out[PATH].id == 1 and out[PROGRESS].path_id == 1
    assert 0.0 < out[MISSION].gamma <= 0.1 + 1e-9  # reset to 0, then one step
    assert out[MISSION].waypoints_reached == 0
    assert (PLANNER in out) == spline


def test_the_goal_reached_means_stop() -> None:
    loop = _Loop(_mission((10.0, 0.0), (20.0, 0.0)))
    loop.step(0.0, _at(0.0, 0.0))
    out = loop.step(0.1, _at(0.0, 0.0))
    assert out[CMD_NOMINAL].twist.linear.x > 0.0
    out = loop.step(1.0, _at(9.0, 0.5))
    assert out[MISSION].waypoints_reached == 1 and not out[MISSION].finished
    out = loop.step(2.0, _at(19.5, 0.0))
    assert out[MISSION].finished and out[PROGRESS].finished
    cmd = out[CMD_NOMINAL].twist
    assert (cmd.linear.x, cmd.angular.z) == (0.0, 0.0)


def test_a_new_obstacle_triggers_a_replan_around_it_once() -> None:
    loop = _Loop(_mission((100.0, 0.0)))
    loop.step(0.0, _at(0.0, 0.0))
    boat = ObstacleArray(1.0, (Obstacle(7, 50.0, 0.0, 0.3, 10.0, 4.0),))
    out = loop.step(1.0, _at(1.0, 0.0, 1.0, 1.0), obstacles=boat)
    assert out[PATH].id == 1 and out[PLANNER].usable and out[PLANNER].fallback == "none"
    out = loop.step(1.1, _at(1.1, 0.0, 1.1, 1.0), obstacles=boat)
    assert PATH not in out and PLANNER not in out


def test_forced_failures_hold_then_plan_once_the_window_is_over() -> None:
    """``control.planner.faults`` from the start: every attempt in the window fails as forced
    (no path, hold, a retry every ``retry_s``); the first after it plans as usual."""
    loop = _Loop(_mission((100.0, 0.0)), forced_failures=((0.0, 2.5),))
    statuses, paths = {}, {}
    for k in range(40):
        out = loop.step(k / 10, _at(0.0, 0.0, k / 10))
        if PLANNER in out:
            statuses[round(k / 10, 6)] = out[PLANNER]
        if PATH in out:
            paths[round(k / 10, 6)] = out[PATH]
    assert sorted(statuses) == [0.0, 1.0, 2.0, 3.0] and list(paths) == [3.0]
    for t in (0.0, 1.0, 2.0):
        s = statuses[t]
        assert (s.solver_status, s.usable, s.fallback) == (FORCED_FAILURE, False, "hold")
    assert statuses[3.0].usable and statuses[3.0].solver_status != FORCED_FAILURE


def test_a_forced_failure_keeps_a_path_that_is_still_safe() -> None:
    """A boat appears off the path inside the window: each replan fails as forced and the
    path is kept (still verified safe); after the window the replan succeeds."""
    loop = _Loop(_mission((100.0, 0.0)), forced_failures=((0.5, 3.5),))
    assert loop.step(0.0, _at(0.0, 0.0))[PLANNER].usable
    boat = ObstacleArray(1.0, (Obstacle(7, 50.0, 40.0, 0.0, 10.0, 4.0),))
    statuses = {}
    for k in range(10, 50):
        t = k / 10
        out = loop.step(t, _at(0.1 * k, 0.0, t, 1.0), obstacles=boat)
        assert (PATH in out) == (t == 4.0)
        if PLANNER in out:
            statuses[round(t, 6)] = out[PLANNER]
    assert sorted(statuses) == [1.0, 2.0, 3.0, 4.0]
    for t in (1.0, 2.0, 3.0):
        s = statuses[t]
        assert (s.solver_status, s.usable, s.fallback) == (FORCED_FAILURE, False, "kept")
    assert statuses[4.0].usable and statuses[4.0].fallback == "none"


def test_an_obstacle_that_covers_the_start_does_not_stop_the_vessel() -> None:
    """A footprint next to the vessel (its keep-out zone contains the start): the planner plans
    with the clearance it has, away from the obstacle, instead of holding."""
    loop = _Loop(_mission((100.0, 0.0)))
    loop.step(0.0, _at(0.0, 0.0))
    boat = ObstacleArray(1.0, (Obstacle(7, 5.0, 6.0, 0.0, 10.0, 4.0),))  # 6 m to port
    out = loop.step(1.0, _at(1.0, 0.0, 1.0, 1.0), obstacles=boat)
    assert out[PLANNER].usable and out[PLANNER].fallback == "none"
    points = np.asarray(out[PATH].control_points_world_m)
    assert points[-1, 0] > 20.0  # it goes on towards the waypoint
    assert np.all(points[:, 1] < 6.0)  # not through the boat


def test_on_the_berth_the_vessel_turns_on_the_spot_then_finishes() -> None:
    berth = MissionPlan(((0.0, 0.0),), (True,), (0.3,), (0.5,), berth_yaw_rad=math.pi / 2)
    loop = _Loop(berth)
    out = loop.step(0.0, _at(0.1, 0.0))  # at rest on the berth, heading east: 90 deg off
    assert out[PROGRESS].turn_to_yaw_rad == math.pi / 2 and PATH not in out
    cmd = out[CMD_NOMINAL].twist
    assert cmd.linear.x == 0.0 and cmd.angular.z == PF.berth_max_turn_rate_rps  # clipped
    assert not out[MISSION].finished
    out = loop.step(0.1, _at(0.1, 0.0, 0.1, 0.2))  # not at rest yet: follows, no turn
    assert out[PROGRESS].turn_to_yaw_rad is None
    out = loop.step(0.2, _at(0.1, 0.0, 0.2, yaw=math.pi / 2 - math.radians(0.5)))
    assert out[MISSION].finished  # within the heading tolerance


def test_the_follower_follows_only_the_path_the_planner_names() -> None:
    loop = _Loop(_mission((100.0, 0.0)))
    loop.step(0.0, _at(0.0, 0.0))
    est = _at(0.0, 0.0, 0.1)
    held = MissionProgress(0.1, 0, False, -1)  # holding: no path
    inputs = Inputs({STATE: (est,), PROGRESS: (held,), PATH: ()}, {STATE: est, PROGRESS: held})
    out = loop.follower.step(0.1, loop.states[1], inputs).outputs
    cmd = out[CMD_NOMINAL].twist
    assert (cmd.linear.x, cmd.angular.z) == (0.0, 0.0) and out[MISSION].path_error_m == 0.0
