"""Fixtures shared across the test folders."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

from seahelm.nodes.fusion import FusionNode
from seahelm.runtime.node import Inputs, Step


@pytest.fixture
def fusion_fails_at(monkeypatch: pytest.MonkeyPatch) -> Callable[[float], None]:
    """``fusion_fails_at(t)``: from ``t`` seconds on the sensor-fusion node raises
    RuntimeError("simulated bug"), a bug in a node in the middle of a run."""

    def patch(t_fault_s: float) -> None:
        original = FusionNode.step

        def crashing(self: FusionNode, t_s: float, state: Any, inputs: Inputs) -> Step[Any]:
            if t_s >= t_fault_s:
                raise RuntimeError("simulated bug")
            return original(self, t_s, state, inputs)

        monkeypatch.setattr(FusionNode, "step", crashing)

    return patch
