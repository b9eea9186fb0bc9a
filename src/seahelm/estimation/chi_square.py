"""Chi-square quantiles for the filter's innovation gates (1 to 3 degrees of freedom)."""

from __future__ import annotations

import math
from functools import lru_cache

__all__ = ["chi2_quantile"]


@lru_cache(maxsize=32)
def chi2_quantile(probability: float, dof: int) -> float:
    """The chi-square quantile for 1 to 3 degrees of freedom (``inf`` for probability 1).

    Pure Python (bisection on the closed-form survival function), so the hot path needs no
    scipy; accurate to about 1e-12 relative.
    """
    if probability >= 1.0:
        return math.inf
    tail = 1.0 - probability

    def survival(x: float) -> float:
        if dof == 1:
            return math.erfc(math.sqrt(x / 2.0))
        if dof == 2:
            return math.exp(-x / 2.0)
        if dof == 3:
            return math.erfc(math.sqrt(x / 2.0)) + math.sqrt(2.0 * x / math.pi) * math.exp(-x / 2)
        raise ValueError(f"chi2_quantile: dof must be 1, 2 or 3, got {dof}")

    lo, hi = 0.0, 1.0
    while survival(hi) > tail:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if survival(mid) > tail:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-13 * hi:
            break
    return 0.5 * (lo + hi)
