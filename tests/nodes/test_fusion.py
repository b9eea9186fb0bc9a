"""The sensor-fusion node between its topics: its health on ``/seahelm/fusion`` when it changes."""

from __future__ import annotations

import math

import numpy as np

from seahelm.geometry import GeodeticOrigin
from seahelm.messages import FusionStatus, Header, Point, PoseStamped, Twist, TwistStamped, Vector3
from seahelm.nodes import FUSION, POSE, STATE, TWIST
from seahelm.nodes.fusion import FusionNode
from seahelm.parameters import fusion_params
from seahelm.runtime.node import Inputs
from seahelm.schema.fusion import Fusion
from seahelm.schema.sensors import Sensors

ORIGIN = GeodeticOrigin(59.9, 10.7)


def _fix(t_s: float, east_m: float, heading_deg: float = 90.0) -> PoseStamped:
    lat, lon = ORIGIN.to_geodetic(east_m, 0.0)
    return PoseStamped(Header(t_s, "world"), Point(lat, lon, heading_deg))


def _twist(t_s: float, surge_mps: float) -> TwistStamped:
    return TwistStamped(Header(t_s, "base_link"), Twist(Vector3(surge_mps, 0.0, 0.0), Vector3()))


def test_counts_go_out_when_they_change() -> None:
    """A vessel going east at 1 m/s: good fixes publish no status; a fix 1 km off is rejected,
    a NaN heading too, a repeated twist is stale; each change goes out once, with the totals."""
    node = FusionNode(ORIGIN, fusion_params(Fusion(), Sensors()))
    state = node.initial_state(np.random.default_rng(0))
    statuses: dict[int, FusionStatus] = {}
    for k in range(60):
        t = k / 10
        fix = _fix(t, t)
        if k == 30:
            fix = _fix(t, t + 1000.0)  # an outlier
        if k == 40:
            fix = _fix(t, t, heading_deg=math.nan)
        twist = _twist(t, 1.0 + 1e-4 * (k if k != 51 else 50))  # 51 repeats 50's
        step = node.step(t, state, Inputs({POSE: (fix,), TWIST: (twist,)}, {}))
        state = step.state
        assert STATE in step.outputs
        if FUSION in step.outputs:
            statuses[k] = step.outputs[FUSION]
    assert sorted(statuses) == [30, 40, 51]
    assert [(s.rejected, s.resets, s.stale) for s in statuses.values()] == [
        (1, 0, 0),
        (2, 0, 0),
        (2, 0, 1),
    ]
    assert statuses[51].stamp_s == 5.1
