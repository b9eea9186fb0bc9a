"""The filter's measurement update: Joseph form, innovation gate, re-initialisation (report II)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from seahelm.estimation.state_vector import EYE, TWO_PI, YAW, FusionState, N

__all__ = ["correct", "selector", "with_reset"]

FloatArray = NDArray[np.float64]


def selector(*idx: int) -> FloatArray:
    H = np.zeros((len(idx), N))
    for row, i in enumerate(idx):
        H[row, i] = 1.0
    H.flags.writeable = False
    return H


def inverse(S: FloatArray) -> FloatArray | None:
    """Inverse of a small (1 to 3) symmetric positive definite matrix; None if it is not."""
    n = S.shape[0]
    if n == 1:
        s = float(S[0, 0])
        return np.array([[1.0 / s]]) if s > 0.0 and math.isfinite(s) else None
    if n == 2:
        (a, b), (_, d) = S.tolist()
        det = a * d - b * b
        if not (det > 0.0 and a > 0.0 and math.isfinite(det)):
            return None
        return np.array([[d / det, -b / det], [-b / det, a / det]])
    (a, b, c), (_, e, f), (_, _, i) = S.tolist()
    A, B, C = e * i - f * f, c * f - b * i, b * f - c * e
    det = a * A + b * B + c * C
    if not (det > 0.0 and a > 0.0 and math.isfinite(det)):
        return None
    E, F, I = a * i - c * c, b * c - a * f, a * e - b * b
    inv: FloatArray = np.array([[A, B, C], [B, E, F], [C, F, I]]) / det
    return inv


def correct(
    state: FusionState,
    nu: FloatArray,
    H: FloatArray,
    r: FloatArray,
    R: FloatArray,
    gate: float,
) -> tuple[FloatArray, FloatArray] | None:
    """Joseph-form EKF update with innovation ``nu`` and noise ``R = diag(r)``.

    None when the normalised innovation squared exceeds ``gate`` or the numbers are not
    finite / positive definite.
    """
    P = state.P
    PHt = P @ H.T
    S_inv = inverse(H @ PHt + R)
    if S_inv is None:
        return None
    d2 = float(nu @ S_inv @ nu)
    if not d2 <= gate:  # also catches NaN
        return None
    K = PHt @ S_inv
    x = state.x + K @ nu
    A = EYE - K @ H
    P_new = A @ P @ A.T + (K * r) @ K.T
    P_new = 0.5 * (P_new + P_new.T)
    if not math.isfinite(float(x.sum()) + float(P_new.sum())):
        return None
    x[YAW] = (x[YAW] + math.pi) % TWO_PI - math.pi
    return x, P_new


def with_reset(P: FloatArray, idx: tuple[int, ...], var: tuple[float, ...]) -> FloatArray:
    """P with the rows and columns of ``idx`` cleared and their variances set to ``var``."""
    P = P.copy()
    for i, v in zip(idx, var, strict=True):
        P[i, :] = 0.0
        P[:, i] = 0.0
        P[i, i] = v
    return P
