"""What the converter refuses on the way in: anything malformed or non-finite raises its own
ConversionError, naming the field and echoing little of the value, never a raw TypeError,
ValueError, OverflowError or RecursionError; fields documented as possibly non-finite still
carry NaN and infinity."""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

import seahelm.messages as M  # noqa: N812
from seahelm.ros.convert import (
    ECHO_CHARS,
    NON_FINITE_FIELDS,
    ConversionError,
    RosbagsTypes,
    from_json,
    from_ros,
    ros_type,
    to_json,
    to_ros,
)

from .test_convert import SAMPLES

GOAL = '{"type": "MissionGoal", "stamp_s": 0.0, "waypoints_world_m": %s}'
MALFORMED_GOALS = {
    "not-json": ("{not json", "not JSON"),
    "a-number": (GOAL % "5", "waypoints_world_m"),
    "three-coordinates": (GOAL % "[[1, 2, 3]]", r"waypoints_world_m\[0\]"),
    "null-waypoint": (GOAL % "[null]", r"waypoints_world_m\[0\]"),
    "null-coordinate": (GOAL % "[[1, null]]", r"waypoints_world_m\[0\]\[1\]"),
    "a-string": (GOAL % '[["1", 2]]', r"waypoints_world_m\[0\]\[0\]"),
    "an-object": (GOAL % '{"x": 1}', "waypoints_world_m"),
    "deep-nesting": (GOAL % ("[" * 100_000 + "]" * 100_000), "nested too deep"),
    "deep-nesting-unclosed": ("[" * 100_000, "nested too deep"),
    "nan-waypoint": (GOAL % "[[NaN, 0.0]]", r"waypoints_world_m\[0\]\[0\]: expected a finite"),
    "infinite-waypoint": (GOAL % "[[0.0, -Infinity]]", r"waypoints_world_m\[0\]\[1\]"),
    "too-large-for-a-float": (GOAL % f"[[1{'0' * 400}, 0]]", r"waypoints_world_m\[0\]\[0\]"),
    "nan-stamp": (GOAL.replace("0.0", "NaN") % "[]", "MissionGoal.stamp_s"),
}


@pytest.mark.parametrize("case", list(MALFORMED_GOALS))
def test_a_malformed_goal_is_a_conversion_error_naming_the_field(case: str) -> None:
    text, where = MALFORMED_GOALS[case]
    with pytest.raises(ConversionError, match=where) as refused:
        from_json(M.MissionGoal, text)
    assert len(str(refused.value)) < 200 + ECHO_CHARS  # the error echoes little of the input


def test_a_malformed_goal_through_a_ros_string_is_a_conversion_error() -> None:
    types = RosbagsTypes(get_typestore(Stores.ROS2_KILTED))
    for text, where in MALFORMED_GOALS.values():
        with pytest.raises(ConversionError, match=where):
            from_ros(M.MissionGoal, types.get("std_msgs/String")(data=text))


ARRAYS = {
    "wrong-size": {"shape": [2, 4], "data": [1.0, 2.0]},
    "bad-shape": {"shape": "2x4", "data": []},
    "negative-shape": {"shape": [-1], "data": []},
    "strings": {"shape": [1], "data": ["a"]},
    "nested-data": {"shape": [1], "data": [[1.0]]},
    "no-data": {"shape": [0]},
    "a-list": [1.0, 2.0],
    "nan": {"shape": [1, 4], "data": [0.0, 1.0, math.nan, 2.0]},
}


@pytest.mark.parametrize("case", list(ARRAYS))
def test_a_malformed_array_is_a_conversion_error(case: str) -> None:
    obj = json.loads(to_json(SAMPLES[M.CameraTruth]))
    obj["boxes_px"] = ARRAYS[case]
    with pytest.raises(ConversionError, match=r"CameraTruth\.boxes_px"):
        from_json(M.CameraTruth, json.dumps(obj))


def _numbers(value: Any, path: tuple[Any, ...] = ()) -> Iterator[tuple[Any, ...]]:
    """The path of every number in a JSON value (bools are not numbers)."""
    if isinstance(value, dict):
        for key, v in value.items():
            yield from _numbers(v, (*path, key))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _numbers(v, (*path, i))
    elif isinstance(value, int | float) and not isinstance(value, bool):
        yield path


def _set(obj: Any, path: tuple[Any, ...], value: Any) -> Any:
    obj = json.loads(json.dumps(obj))
    inner = obj
    for key in path[:-1]:
        inner = inner[key]
    inner[path[-1]] = value
    return obj


JSON_KINDS = [k for k in SAMPLES if ros_type(k) == "std_msgs/String"]


@pytest.mark.parametrize("kind", JSON_KINDS, ids=lambda k: k.__name__)
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf], ids=["nan", "inf", "-inf"])
def test_every_number_of_a_json_message_must_be_finite_but_the_documented_ones(
    kind: type, bad: float
) -> None:
    obj = json.loads(to_json(SAMPLES[kind]))
    paths = list(_numbers(obj))
    assert paths  # every message has numbers
    for path in paths:
        text = json.dumps(_set(obj, path, bad))
        if (kind, path[0]) in NON_FINITE_FIELDS and path[-2:-1] != ("shape",):
            back = from_json(kind, text)  # documented as possibly non-finite: carried
            value = getattr(back, path[0])
            flat = np.asarray(value, dtype=float).ravel()
            assert not np.isfinite(flat).all(), path
        else:
            with pytest.raises(ConversionError, match=str(path[0])):
                from_json(kind, text)


def test_the_fields_that_may_be_non_finite_are_documented_on_their_message() -> None:
    for kind, name in NON_FINITE_FIELDS:
        assert name in {f.name for f in dataclasses.fields(kind)}
        doc = kind.__doc__ or ""
        assert name in doc and ("NaN" in doc or "infinite" in doc), (kind, name)


def test_a_stopped_safety_filters_nan_barrier_values_cross_ros() -> None:
    types = RosbagsTypes(get_typestore(Stores.ROS2_KILTED))
    stopped = M.SafetyStatus(3.0, True, (math.nan, math.inf), "stop", 1.0, 0.0)
    back = from_ros(M.SafetyStatus, to_ros(stopped, types, ros2=True))
    assert math.isnan(back.barrier_values[0]) and back.barrier_values[1] == math.inf


@pytest.mark.parametrize("kind", [M.Odometry, M.GeneralizedForce], ids=lambda k: k.__name__)
def test_a_non_finite_state_or_force_is_refused(kind: type) -> None:
    types = RosbagsTypes(get_typestore(Stores.ROS2_KILTED))
    sample = SAMPLES[kind]
    floats = [
        f.name for f in dataclasses.fields(sample) if isinstance(getattr(sample, f.name), float)
    ]
    # a ROS stamp is integers, and nav_msgs/Odometry carries no acceleration
    carried = [n for n in floats if n != "stamp_s" and not n.startswith("a")]
    assert carried
    for name in carried:
        ros = to_ros(dataclasses.replace(sample, **{name: math.nan}), types, ros2=True)
        with pytest.raises(ConversionError, match="finite"):
            from_ros(kind, ros)


def test_a_non_finite_gnss_fix_passes_to_the_fusion_which_counts_it() -> None:
    types = RosbagsTypes(get_typestore(Stores.ROS2_KILTED))
    fix = M.PoseStamped(M.Header(1.0), M.Point(math.nan, 10.4, 90.0))
    assert math.isnan(from_ros(M.PoseStamped, to_ros(fix, types, ros2=True)).position.x)
