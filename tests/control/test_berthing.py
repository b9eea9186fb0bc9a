"""The turn on the spot onto the berth's heading."""

from __future__ import annotations

import math

import pytest

from seahelm.control.berthing import BerthingParams, turn_rate_rps

PARAMS = BerthingParams(heading_gain_per_s=0.5, max_turn_rate_rps=0.2)


def test_the_turn_is_proportional_to_the_heading_error_and_clipped() -> None:
    assert turn_rate_rps(0.1, 0.0, PARAMS) == pytest.approx(0.05)
    assert turn_rate_rps(0.0, 0.1, PARAMS) == pytest.approx(-0.05)
    assert turn_rate_rps(2.0, 0.0, PARAMS) == 0.2
    assert turn_rate_rps(-2.0, 0.0, PARAMS) == -0.2


def test_the_turn_takes_the_short_way_round() -> None:
    """From 170 deg to -170 deg is 20 deg counter-clockwise, not 340 deg clockwise."""
    rate = turn_rate_rps(math.radians(-170.0), math.radians(170.0), PARAMS)
    assert rate == pytest.approx(0.5 * math.radians(20.0))
