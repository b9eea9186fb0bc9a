"""The ``colreg`` section: NTNU's ship figures scaled by the ratio of speeds, checked for order."""

from __future__ import annotations

import pytest

from seahelm.colreg.thresholds import safety_score
from seahelm.errors import ScenarioError
from seahelm.parameters import colreg_thresholds
from seahelm.scenario import parse_scenario
from seahelm.schema.colreg import Colreg

SHIP_FIGURES_M = {  # NTNU's colav-simulator evaluator, ships of 100-200 m at 5-10 m/s
    "entry_range_m": 2500.0,
    "stage3_range_m": 1100.0,
    "stage4_range_m": 200.0,
    "preferred_passing_m": 190.0,
    "min_passing_m": 100.0,
    "near_miss_m": 50.0,
    "collision_m": 30.0,
}


@pytest.mark.parametrize(("field", "ship_m"), SHIP_FIGURES_M.items())
def test_each_range_is_the_ships_figure_times_1_over_7_5(field: str, ship_m: float) -> None:
    assert getattr(Colreg(), field) == pytest.approx(ship_m * 1.0 / 7.5, abs=0.05)


def test_the_safety_score_is_1_at_the_minimum_0_6_at_a_near_miss_0_at_a_collision() -> None:
    th = colreg_thresholds(Colreg())
    assert safety_score(th.min_passing_m, th) == 1.0
    assert safety_score(th.near_miss_m, th) == pytest.approx(0.6)
    assert safety_score(th.collision_m, th) == 0.0
    halfway = 0.5 * (th.near_miss_m + th.min_passing_m)
    assert safety_score(halfway, th) == pytest.approx(0.8)


def test_passing_distances_out_of_order_are_a_one_line_error() -> None:
    data = {
        "name": "bad",
        "duration_s": 10.0,
        "mission": {"waypoints": [{"east_m": 10.0, "north_m": 0.0}]},
        "colreg": {"near_miss_m": 20.0},  # above the minimum passing distance of 13.3 m
    }
    with pytest.raises(ScenarioError) as error:
        parse_scenario(data, "bad.yaml")
    message = str(error.value)
    assert "\n" not in message and message.startswith("bad.yaml: colreg: expected collision_m")
