"""B-spline toolkit of the motion planner (report IV-A, eq. 4-6), pure numpy.

A path is x_d(tau) = sum_i c_i B_i(tau) (eq. 4), with the basis B_i of degree p on the knots
t_1..t_{n+p+1} given by the Cox-de Boor recursion (eq. 5, 6). Everything the planner needs is a
constant matrix acting linearly on the coefficients C: the basis at given tau, the coefficients
of the derivative splines (M, dM), knot insertion/refinement (tighter convex hulls) and the Gram
matrix of a smoothness cost. Indices are 0-based: ``knots[i]`` is t_{i+1} of the report.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = [
    "basis_matrix",
    "clamped_uniform_knots",
    "derivative_matrix",
    "evaluate",
    "gram_matrix",
    "insertion_matrix",
    "interval_control_points",
    "refinement_matrix",
]


def _check(knots: np.ndarray, degree: int) -> tuple[np.ndarray, int]:
    """The knots as float64 and the number n of coefficients (eq. 4)."""
    t = np.asarray(knots, dtype=float)
    if degree < 0:
        raise ValueError("degree must be non-negative")
    if t.ndim != 1 or t.size < 2 * degree + 2:
        raise ValueError("need a 1-D knot vector with at least 2 * degree + 2 knots")
    if np.any(np.diff(t) < 0):
        raise ValueError("knots must be non-decreasing")
    n = t.size - degree - 1
    if not t[degree] < t[n]:
        raise ValueError("empty domain [knots[degree], knots[-degree-1]]")
    return t, n


def _inverse(den: np.ndarray) -> np.ndarray:
    """1 / den with 0 where den == 0 (the 0/0 := 0 convention of eq. 6)."""
    return np.asarray(np.divide(1.0, den, out=np.zeros_like(den), where=den > 0), dtype=float)


def clamped_uniform_knots(degree: int, intervals: int, end: float = 1.0) -> np.ndarray:
    """Knots t_1..t_{n+p+1} of eq. 4: p+1 zeros, uniform interior, p+1 copies of ``end``.

    The spline has ``n = intervals + degree`` coefficients and constant knot interval
    ``end / intervals`` (the report's Delta).
    """
    if degree < 0 or intervals < 1 or not end > 0:
        raise ValueError("need degree >= 0, intervals >= 1 and end > 0")
    inner = np.linspace(0.0, end, intervals + 1)
    return np.concatenate([np.zeros(degree), inner, np.full(degree, float(end))])


def basis_matrix(knots: np.ndarray, degree: int, tau: np.ndarray | float) -> np.ndarray:
    """(m, n) matrix of B_i(tau_j) by the Cox-de Boor recursion (eq. 5, 6).

    Degree 0 (eq. 5): B_i = 1 on [t_i, t_{i+1}); higher degrees (eq. 6):
    B_i^p = (tau - t_i) / (t_{i+p} - t_i) B_i^{p-1} + (t_{i+p+1} - tau) / (t_{i+p+1} - t_{i+1})
    B_{i+1}^{p-1}, with 0/0 := 0. tau is clamped to the domain [knots[p], knots[-p-1]], whose
    right end belongs to the last non-empty interval, so every row sums to 1. A scalar tau
    gives one row.
    """
    t, n = _check(knots, degree)
    x = np.clip(np.atleast_1d(np.asarray(tau, dtype=float)).ravel(), t[degree], t[n])
    last = int(np.flatnonzero(t[: n + 1][1:] > t[:n])[-1])  # last non-empty interval
    span = np.minimum(np.searchsorted(t, x, side="right") - 1, last)
    B = np.zeros((x.size, t.size - 1))
    B[np.arange(x.size), span] = 1.0
    for r in range(1, degree + 1):
        count = t.size - 1 - r
        left = (x[:, None] - t[None, :count]) * _inverse(t[r : r + count] - t[:count])
        right = (t[None, r + 1 :] - x[:, None]) * _inverse(t[r + 1 :] - t[1 : 1 + count])
        B = left * B[:, :-1] + right * B[:, 1:]
    return B


def evaluate(
    knots: np.ndarray, degree: int, coefficients: np.ndarray, tau: np.ndarray | float
) -> np.ndarray:
    """x(tau) = sum_i c_i B_i(tau) (eq. 4); coefficients (n,) or (n, d) give (m,) or (m, d)."""
    c = np.asarray(coefficients, dtype=float)
    B = basis_matrix(knots, degree, tau)
    if c.shape[0] != B.shape[1]:
        raise ValueError(f"expected {B.shape[1]} coefficients, got {c.shape[0]}")
    return np.asarray(B @ c, dtype=float)


def derivative_matrix(knots: np.ndarray, degree: int) -> np.ndarray:
    """Constant (n-1, n) matrix M with M c the coefficients of x'(tau) (derivative of eq. 4).

    The derivative is a spline of degree p-1 on ``knots[1:-1]`` with coefficients
    d_i = p (c_{i+1} - c_i) / (t_{i+p+1} - t_{i+1}); zero-length spans give zero rows.
    Apply twice (the second time with ``knots[1:-1]``, ``degree - 1``) for dM.
    """
    t, n = _check(knots, degree)
    if degree < 1:
        raise ValueError("the derivative of a degree-0 spline is not a spline of this family")
    scale = degree * _inverse(t[degree + 1 : degree + n] - t[1:n])
    M = np.zeros((n - 1, n))
    rows = np.arange(n - 1)
    M[rows, rows] = -scale
    M[rows, rows + 1] = scale
    return M


def insertion_matrix(
    knots: np.ndarray, degree: int, new_knots: Sequence[float]
) -> tuple[np.ndarray, np.ndarray]:
    """Knot insertion (Boehm's algorithm) keeping the curve of eq. 4 unchanged.

    Inserting u in [t_k, t_{k+1}) maps c to q_i = (1 - a_i) c_{i-1} + a_i c_i with a_i = 1 for
    i <= k-p, a_i = (u - t_i) / (t_{i+p} - t_i) for k-p < i <= k and a_i = 0 beyond. The knots
    are inserted one at a time (they must lie strictly inside the domain) and the steps are
    composed: returns (refined_knots, T), T of shape (n + len(new_knots), n).
    """
    t, n = _check(knots, degree)
    T = np.eye(n)
    for u in map(float, new_knots):
        m = t.size - degree - 1
        if not t[degree] < u < t[m]:
            raise ValueError(f"knot {u} is not strictly inside the domain")
        k = int(np.searchsorted(t, u, side="right")) - 1
        a = np.zeros(m + 1)
        a[: k - degree + 1] = 1.0
        i = np.arange(k - degree + 1, k + 1)
        a[i] = (u - t[i]) / (t[i + degree] - t[i])
        step = np.zeros((m + 1, m))
        step[np.arange(m), np.arange(m)] = a[:m]
        step[np.arange(1, m + 1), np.arange(m)] += 1.0 - a[1:]
        T = step @ T
        t = np.insert(t, k + 1, u)
    return t, T


def refinement_matrix(degree: int, intervals: int, splits: int) -> tuple[np.ndarray, np.ndarray]:
    """Split every interval of ``clamped_uniform_knots(degree, intervals)`` into ``splits``.

    Inserts splits-1 uniform knots per interval (splits=1 gives the identity); the refined
    coefficients T c describe the same curve of eq. 4 with a tighter convex hull. T does not
    depend on the domain length, so it also serves knots with another ``end``.
    """
    if splits < 1:
        raise ValueError("splits must be >= 1")
    knots = clamped_uniform_knots(degree, intervals)
    fine = np.arange(intervals * splits) / (intervals * splits)
    new = fine[np.arange(fine.size) % splits != 0]
    return insertion_matrix(knots, degree, new.tolist())


def interval_control_points(degree: int, intervals: int) -> list[range]:
    """Indices j..j+p of the coefficients whose basis functions (eq. 5, 6) are nonzero on
    interval j of a clamped uniform spline: there x(tau) lies in their convex hull."""
    return [range(j, j + degree + 1) for j in range(intervals)]


def gram_matrix(knots: np.ndarray, degree: int, derivative: int = 2) -> np.ndarray:
    """(n, n) Q with the integral over the domain of (x^(r)(tau))^2 equal to c^T Q c.

    x^(r) has coefficients D c with D the product of r derivative matrices (eq. 4-6), and the
    Gram matrix of its degree-(p-r) basis is exact with p-r+1 Gauss-Legendre points per
    interval. Per dimension: for (n, d) coefficients the cost is trace(C^T Q C).
    """
    t, n = _check(knots, degree)
    if derivative < 0:
        raise ValueError("derivative must be non-negative")
    if derivative > degree:
        return np.zeros((n, n))
    D = np.eye(n)
    dt, p = t, degree
    for _ in range(derivative):
        D = derivative_matrix(dt, p) @ D
        dt, p = dt[1:-1], p - 1
    nodes, weights = np.polynomial.legendre.leggauss(p + 1)
    lo, hi = t[degree : n + 1][:-1], t[degree : n + 1][1:]
    keep = hi > lo
    half = 0.5 * (hi[keep] - lo[keep])[:, None]
    x = (0.5 * (hi[keep] + lo[keep])[:, None] + half * nodes[None, :]).ravel()
    w = (half * weights[None, :]).ravel()
    B = basis_matrix(dt, p, x) @ D
    Q = B.T @ (w[:, None] * B)
    return np.asarray(0.5 * (Q + Q.T), dtype=float)
