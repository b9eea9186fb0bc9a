from __future__ import annotations

import numpy as np

from seahelm.control.path_following import PathFollowingParams
from seahelm.messages import MissionGoal, Odometry
from seahelm.nodes import CMD_NOMINAL, GOAL, MISSION, PATH, STATE
from seahelm.nodes.outer_loop import OuterLoopNode
from seahelm.runtime.node import Inputs


def _inputs(est: Odometry, goals: tuple[MissionGoal, ...] = ()) -> Inputs:
    return Inputs({STATE: (est,), GOAL: goals}, {STATE: est, GOAL: goals[-1] if goals else None})


def _at(x: float, y: float, t: float = 0.0) -> Odometry:
    return Odometry(t, x, y, 0.0, 0.0, 0.0, 0.0)


def test_new_goal_replans_and_resets_gamma() -> None:
    node = OuterLoopNode(((100.0, 0.0),), 1.0, 5.0, PathFollowingParams())
    state = node.initial_state(np.random.default_rng(0))
    step = node.step(0.0, state, _inputs(_at(0.0, 0.0)))
    assert step.outputs[PATH].id == 0
    for k in range(1, 50):
        step = node.step(k / 10, step.state, _inputs(_at(0.1 * k, 0.0, k / 10)))
        assert PATH not in step.outputs
    assert step.state.gamma > 4.0
    goal = MissionGoal(5.0, ((0.0, 80.0), (50.0, 80.0)))
    step = node.step(5.0, step.state, _inputs(_at(5.0, 0.0, 5.0), (goal,)))
    assert step.outputs[PATH].id == 1
    assert step.outputs[PATH].control_points_world_m[0] == (5.0, 0.0)  # from where it is
    assert 0.0 < step.state.gamma <= 0.1 + 1e-9  # reset to 0, then one step
    assert step.outputs[MISSION].waypoints_reached == 0


def test_goal_reached_means_stop() -> None:
    node = OuterLoopNode(((10.0, 0.0), (20.0, 0.0)), 1.0, 2.0, PathFollowingParams())
    state = node.initial_state(np.random.default_rng(0))
    step = node.step(0.0, state, _inputs(_at(0.0, 0.0)))
    assert step.outputs[CMD_NOMINAL].twist.linear.x > 0.0
    step = node.step(1.0, step.state, _inputs(_at(9.0, 0.5)))
    assert step.outputs[MISSION].waypoints_reached == 1 and not step.outputs[MISSION].finished
    step = node.step(2.0, step.state, _inputs(_at(19.5, 0.0)))
    assert step.outputs[MISSION].finished
    cmd = step.outputs[CMD_NOMINAL].twist
    assert (cmd.linear.x, cmd.angular.z) == (0.0, 0.0)
