"""Evaluation of planned paths: the B-spline x_d(gamma) of a `BSplinePath` message (eq. 4)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BSpline

from seahelm.messages import BSplinePath

__all__ = ["PathEvaluator"]


@dataclass(frozen=True)
class PathEvaluator:
    """x_d(gamma) and dx_d/dgamma of a path; gamma is clamped to the path's domain."""

    spline: BSpline
    derivative: BSpline
    gamma_start: float
    gamma_end: float

    @classmethod
    def from_message(cls, path: BSplinePath) -> PathEvaluator:
        knots = np.asarray(path.knots, dtype=float)
        coefficients = np.asarray(path.control_points_world_m, dtype=float)
        spline = BSpline(knots, coefficients, path.degree, extrapolate=False)
        return cls(
            spline, spline.derivative(), float(knots[path.degree]), float(knots[-path.degree - 1])
        )

    def position(self, gamma: float) -> np.ndarray:
        g = min(max(gamma, self.gamma_start), self.gamma_end)
        return np.asarray(self.spline(g), dtype=float)

    def tangent(self, gamma: float) -> np.ndarray:
        """dx_d/dgamma; zero past the end of the path (the target stands still there)."""
        if gamma >= self.gamma_end:
            return np.zeros(2)
        g = max(gamma, self.gamma_start)
        return np.asarray(self.derivative(g), dtype=float)

    def sample(self, count: int = 400) -> np.ndarray:
        """``count`` points along the whole path, (count, 2)."""
        return np.asarray(
            self.spline(np.linspace(self.gamma_start, self.gamma_end, count)), dtype=float
        )
