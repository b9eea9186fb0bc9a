"""trajectory.png: every boat's track, both hulls at each closest approach, the verdicts."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.text import Text

from seahelm.geometry import (
    closest_approach,
    closest_points,
    polygon_signed_distance,
    pose_corners,
)
from seahelm.messages import Obstacle
from seahelm.plots import approaches, trajectory_figure
from seahelm.runner import RunResult
from seahelm.summary import COLUMNS

OWN_SIZE = (3.0, 1.5)
BOAT_SIZE = (12.0, 4.0)
DT_S = 0.5
T_S = np.arange(0.0, 400.0 + DT_S / 2, DT_S)


def _straight(x0: float, y0: float, vx: float, vy: float) -> np.ndarray:
    """A track at constant velocity: rows t, x, y, yaw, vx, vy."""
    yaw = math.atan2(vy, vx) if vx or vy else 0.0
    n = len(T_S)
    return np.column_stack(
        [T_S, x0 + vx * T_S, y0 + vy * T_S, np.full(n, yaw), np.full(n, vx), np.full(n, vy)]
    )


def _own() -> np.ndarray:
    return _straight(0.0, 0.0, 1.0, 0.0)  # east along y = 0 at 1 m/s


def test_closest_approach_of_parallel_tracks_is_the_offset_less_both_half_widths() -> None:
    own = _own()
    for offset in (6.0, 17.5, 40.0):
        boat = _straight(400.0, offset, -1.0, 0.0)  # head-on, parallel, ``offset`` to port
        row, d = closest_approach(own[:, 1:4], OWN_SIZE, boat[:, 1:4], BOAT_SIZE)
        assert d == pytest.approx(offset - OWN_SIZE[1] / 2 - BOAT_SIZE[1] / 2)
        # at that row the hulls lie side by side: their extents along the track overlap
        gap_along = abs(boat[row, 1] - own[row, 1])
        assert gap_along <= (OWN_SIZE[0] + BOAT_SIZE[0]) / 2


def _box_gap(own: np.ndarray, boat: np.ndarray) -> float:
    """The distance of the vessel's hull (heading east) and a boat's (heading north) at one
    row: two boxes aligned with the axes, the gaps along x and y combined."""
    own_half = np.array(OWN_SIZE) / 2  # along x, along y
    boat_half = np.array(BOAT_SIZE[::-1]) / 2  # its length along y
    gaps = np.abs(boat[1:3] - own[1:3]) - own_half - boat_half
    return float(np.hypot(*np.maximum(gaps, 0.0)))


def test_closest_approach_of_a_crossing_and_a_collision() -> None:
    own = _own()
    # a boat heading north along x = 200 at 1 m/s, 30 m ahead of the vessel's bow line when
    # the vessel reaches x = 200: it crosses ahead
    boat = _straight(200.0, 30.0 - 200.0, 0.0, 1.0)
    row, d = closest_approach(own[:, 1:4], OWN_SIZE, boat[:, 1:4], BOAT_SIZE)
    expected = [_box_gap(own[k], boat[k]) for k in range(len(T_S))]
    assert d == pytest.approx(min(expected)) and expected[row] == pytest.approx(d)
    # in continuous time: the vessel's bow corner (t + 1.5, 0.75) and the boat's stern corner
    # (198, t - 176) are nearest when both gaps are equal, 9.875 m each
    assert d == pytest.approx(9.875 * math.sqrt(2.0), abs=0.01)
    # a boat on the vessel's own line, coming head on: the hulls overlap, at the deepest by
    # their half widths together (the SAT depth: the least overlap over the axes)
    ram = _straight(400.0, 0.0, -1.0, 0.0)
    row, d = closest_approach(own[:, 1:4], OWN_SIZE, ram[:, 1:4], BOAT_SIZE)
    assert d == pytest.approx(-(OWN_SIZE[1] + BOAT_SIZE[1]) / 2)
    assert abs(ram[row, 1] - own[row, 1]) <= (BOAT_SIZE[0] - OWN_SIZE[0]) / 2 + 1.0


def test_closest_approach_is_the_least_distance_over_every_row() -> None:
    """Random straight tracks aimed to pass within a few metres of the vessel, many of them
    through it: the pruned search finds what measuring every row finds."""
    rng = np.random.default_rng(0)
    t_s = np.arange(100) * 0.5
    overlaps = 0
    for _ in range(40):
        own = np.column_stack(
            [t_s * rng.uniform(0.5, 1.5), rng.normal(0.0, 0.3) * t_s, np.full(100, 0.1)]
        )
        meet = int(rng.integers(10, 90))
        velocity = rng.uniform(-2.0, 2.0, 2)
        start = own[meet, :2] + rng.uniform(-6.0, 6.0, 2) - velocity * t_s[meet]
        other = np.column_stack(
            [start[0] + velocity[0] * t_s, start[1] + velocity[1] * t_s, np.full(100, 1.0)]
        )
        size = (float(rng.uniform(4.0, 15.0)), float(rng.uniform(1.5, 5.0)))
        every = [
            polygon_signed_distance(pose_corners(own[k], OWN_SIZE), pose_corners(other[k], size))
            for k in range(len(t_s))
        ]
        row, d = closest_approach(own, OWN_SIZE, other, size)
        assert d == pytest.approx(min(every)) and every[row] == pytest.approx(d)
        overlaps += d < 0.0
    assert 5 <= overlaps <= 35  # both branches of the search were taken


def test_closest_points_are_as_far_apart_as_the_distance() -> None:
    rng = np.random.default_rng(0)
    for _ in range(30):
        a = pose_corners(rng.uniform([-5, -5, -3], [5, 5, 3]), (4.0, 2.0))
        b = pose_corners(rng.uniform([-30, -30, -3], [30, 30, 3]), (12.0, 4.0))
        d = polygon_signed_distance(a, b)
        if d <= 0.0:
            continue
        p, q = closest_points(a, b)
        assert float(np.hypot(*(q - p))) == pytest.approx(d)


def _result(tracks: dict[int, np.ndarray], summary: dict[str, Any]) -> RunResult:
    own = _own()
    table = np.zeros((len(T_S), len(COLUMNS)))
    for name, column in (("t_s", 0), ("x_true_m", 1), ("y_true_m", 2), ("yaw_true_rad", 3)):
        table[:, COLUMNS.index(name)] = own[:, column]
    table[:, COLUMNS.index("x_est_m")] = own[:, 1]
    table[:, COLUMNS.index("y_est_m")] = own[:, 2]
    last = tuple(
        Obstacle(i, tr[-1, 1], tr[-1, 2], tr[-1, 3], *BOAT_SIZE, tr[-1, 4], tr[-1, 5])
        for i, tr in sorted(tracks.items())
    )
    return RunResult(
        {"scenario": "hand-made", "seed": 0, **summary},
        table,
        [],
        last,
        (),
        ((400.0, 0.0),),
        OWN_SIZE,
        tracks,
    )


#: a head-on boat 10 m to port, a crossing one from starboard, one overtaking from behind
#: 8 m to starboard, and a static one 50 m to port of the track
OFFSETS = {1: 10.0, 3: -8.0}
TRACKS = {
    1: _straight(400.0, OFFSETS[1], -1.0, 0.0),
    2: _straight(250.0, -250.0, 0.0, 1.0),
    3: _straight(-200.0, OFFSETS[3], 1.8, 0.0),
    4: _straight(150.0, 50.0, 0.0, 0.0),
}
TYPES = {1: "head-on", 2: "crossing-give-way", 3: "overtaking-stand-on"}


def _colreg(failed: dict[int, list[str]]) -> dict[str, Any]:
    def rules(target: int) -> dict[str, Any]:
        return {
            r: {
                "score": 0.0 if r in failed.get(target, []) else 1.0,
                "pass": r not in failed.get(target, []),
                "why": "hand-made",
            }
            for r in ("8", "14", "15", "16")
        }

    encounters = [
        {
            "target": t,
            "type": kind,
            "role": "give-way",
            "entered_s": 10.0,
            "cpa_s": 200.0,
            "cpa_m": 10.0,
            "passing_side": "port",
            "crossed_ahead": None,
            "rules": rules(t),
            "pass": not failed.get(t),
        }
        for t, kind in TYPES.items()
    ]
    return {"encounters": encounters, "rules": {}, "types": {}}


def _texts(fig: Any) -> list[str]:
    found = [t.get_text() for t in fig.findobj(Text)]
    return [t for t in found if t]


def test_approaches_of_a_hand_made_run() -> None:
    found = {a.target: a for a in approaches(_result(TRACKS, {}))}
    assert set(found) == set(TRACKS)
    for target, offset in OFFSETS.items():  # parallel tracks: the offset less the half widths
        assert found[target].distance_m == pytest.approx(
            abs(offset) - OWN_SIZE[1] / 2 - BOAT_SIZE[1] / 2
        )
        assert found[target].moving
    assert not found[4].moving
    # the static boat, broadside-on east-west at (150, 50): its south side at 50 - 2 m
    assert found[4].distance_m == pytest.approx(50.0 - BOAT_SIZE[1] / 2 - OWN_SIZE[1] / 2)
    assert found[4].t_s == pytest.approx(150.0, abs=(OWN_SIZE[0] + BOAT_SIZE[0]) / 2)


def test_three_boats_with_a_colreg_section_are_each_labelled(tmp_path: Path) -> None:
    result = _result(TRACKS, {"colreg": _colreg({2: ["15", "16"]})})
    fig = trajectory_figure(result)
    try:
        texts = _texts(fig)
        joined = "\n".join(texts)
        assert "boat 1: head-on, COLREG pass" in joined
        assert "boat 2: crossing-give-way, COLREG fail (rules 15, 16)" in joined
        assert "boat 3: overtaking-stand-on, COLREG pass" in joined
        assert "boat 4 (static)" in joined  # its panel; no encounter, no verdict
        for target, offset in OFFSETS.items():  # each gap drawn and labelled, in metres
            gap = abs(offset) - OWN_SIZE[1] / 2 - BOAT_SIZE[1] / 2
            assert f"{gap:.1f} m" in texts, target
        # the static boat has no track line: it is in no legend entry
        legends = [*fig.legends, *(g for ax in fig.axes if (g := ax.get_legend()) is not None)]
        (legend,) = legends
        names = [t.get_text() for t in legend.get_texts()]
        assert [n for n in names if n.startswith("boat ")] == [
            "boat 1: head-on, COLREG pass",
            "boat 2: crossing-give-way, COLREG fail (rules 15, 16)",
            "boat 3: overtaking-stand-on, COLREG pass",
            "boat (last seen)",
        ]
        assert len(fig.axes) == 1 + 4  # the map and a panel per boat
        fig.savefig(tmp_path / "trajectory.png", dpi=30)  # it renders
    finally:
        plt.close(fig)


def test_without_a_colreg_section_the_boats_are_named_only_and_a_collision_shows() -> None:
    ram = _straight(400.0, 0.0, -1.0, 0.0)  # on the vessel's own line, head on
    tracks = {1: TRACKS[1], 4: TRACKS[4], 5: ram}
    result = _result(tracks, {})
    assert {a.target: a.distance_m < 0.0 for a in approaches(result)} == {
        1: False,
        4: False,
        5: True,
    }
    fig = trajectory_figure(result)
    try:
        texts = _texts(fig)
        assert not [t for t in texts if "COLREG" in t]
        for target in tracks:
            assert any(t.startswith(f"boat {target}") for t in texts), target
        assert any(t.startswith("collision (overlap") for t in texts)
    finally:
        plt.close(fig)
