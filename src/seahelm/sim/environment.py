"""Environment acting on the hull: a constant current and seeded wind gusts.

Gusts are a first-order Gauss-Markov (Ornstein-Uhlenbeck) force per world axis with standard
deviation ``std_n`` and correlation time ``time_constant_s``, discretised exactly:
F[k+1] = a F[k] + std sqrt(1 - a^2) w[k], a = exp(-dt / T), w ~ N(0, 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["EnvironmentParams", "GustState", "step_gusts"]


@dataclass(frozen=True, slots=True)
class EnvironmentParams:
    """Current [m/s, world frame] and the gusts' standard deviation [N] and correlation time
    [s] (scenario: ``environment``)."""

    current_east_mps: float
    current_north_mps: float
    gust_std_n: float
    gust_time_constant_s: float


@dataclass(frozen=True, slots=True)
class GustState:
    east_n: float = 0.0
    north_n: float = 0.0


def step_gusts(
    gust: GustState, dt_s: float, params: EnvironmentParams, rng: np.random.Generator
) -> GustState:
    """Advance the gust force by ``dt_s``; no draw at all when gusts are off."""
    if params.gust_std_n == 0.0:
        return gust
    a = math.exp(-dt_s / params.gust_time_constant_s)
    we, wn = rng.normal(0.0, 1.0, 2)
    scale = params.gust_std_n * math.sqrt(1.0 - a * a)
    return GustState(a * gust.east_n + scale * float(we), a * gust.north_n + scale * float(wn))
