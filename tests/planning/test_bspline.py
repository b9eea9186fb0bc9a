from __future__ import annotations

from collections.abc import Callable
from itertools import pairwise

import numpy as np
import pytest
from scipy.integrate import simpson
from scipy.interpolate import BSpline, insert

from seahelm.planning.bspline import (
    basis_matrix,
    clamped_uniform_knots,
    derivative_matrix,
    evaluate,
    gram_matrix,
    insertion_matrix,
    interval_control_points,
    refinement_matrix,
)

DEGREES = [1, 2, 3, 4, 5]


def random_clamped_knots(rng: np.random.Generator, degree: int, intervals: int) -> np.ndarray:
    """Clamped knots on [0, end] with random, well separated interior knots."""
    end = rng.uniform(2.0, 20.0)
    widths = rng.uniform(0.3, 1.0, intervals)
    inner = np.concatenate([[0.0], np.cumsum(widths)]) * end / widths.sum()
    inner[-1] = end
    return np.concatenate([np.zeros(degree), inner, np.full(degree, end)])


def sample_points(rng: np.random.Generator, knots: np.ndarray, degree: int) -> np.ndarray:
    a, b = knots[degree], knots[-degree - 1]
    return np.concatenate([rng.uniform(a, b, 200), np.unique(knots), [a, b]])


def test_clamped_uniform_knots() -> None:
    t = clamped_uniform_knots(3, 4, end=8.0)
    assert t.dtype == np.float64
    np.testing.assert_allclose(t, [0, 0, 0, 0, 2, 4, 6, 8, 8, 8, 8])
    n = 4 + 3
    assert t.size == n + 3 + 1
    assert basis_matrix(t, 3, 1.0).shape == (1, n)


@pytest.mark.parametrize("degree", DEGREES)
@pytest.mark.parametrize("uniform", [True, False])
def test_basis_and_evaluate_match_scipy(degree: int, uniform: bool) -> None:
    rng = np.random.default_rng(10 + degree)
    intervals = 6
    if uniform:
        t = clamped_uniform_knots(degree, intervals, end=rng.uniform(1.0, 50.0))
    else:
        t = random_clamped_knots(rng, degree, intervals)
    n = intervals + degree
    tau = sample_points(rng, t, degree)
    B = basis_matrix(t, degree, tau)
    assert B.shape == (tau.size, n)
    reference = BSpline.design_matrix(tau, t, degree).toarray()
    np.testing.assert_allclose(B, reference, atol=1e-9)
    # partition of unity and non-negativity, the end points included
    np.testing.assert_allclose(B.sum(axis=1), 1.0, atol=1e-12)
    assert B.min() >= -1e-15
    for c in (rng.normal(size=n), rng.normal(size=(n, 2))):
        x = evaluate(t, degree, c, tau)
        assert x.shape == (tau.size, *c.shape[1:])
        np.testing.assert_allclose(x, BSpline(t, c, degree)(tau), atol=1e-9)


def test_repeated_interior_knot_and_unclamped_domain() -> None:
    rng = np.random.default_rng(3)
    # a double interior knot
    t = np.array([0, 0, 0, 0, 1, 2, 2, 3, 4, 4, 4, 4], dtype=float)
    tau = sample_points(rng, t, 3)
    np.testing.assert_allclose(
        basis_matrix(t, 3, tau), BSpline.design_matrix(tau, t, 3).toarray(), atol=1e-9
    )
    # unclamped knots: the domain is [t[p], t[-p-1]] and its right end still sums to 1
    t = np.arange(10.0)
    tau = np.array([2.0, 2.5, 4.0, 7.0])
    np.testing.assert_allclose(
        basis_matrix(t, 2, tau), BSpline.design_matrix(tau, t, 2).toarray(), atol=1e-9
    )
    np.testing.assert_allclose(basis_matrix(t, 2, 7.0).sum(), 1.0)


def test_tau_outside_domain_is_clamped_and_scalar_gives_one_row() -> None:
    t = clamped_uniform_knots(3, 5, end=10.0)
    c = np.random.default_rng(0).normal(size=(8, 2))
    np.testing.assert_allclose(evaluate(t, 3, c, -4.0), c[:1])
    np.testing.assert_allclose(evaluate(t, 3, c, 12.0), c[-1:])
    np.testing.assert_allclose(evaluate(t, 3, c, [-1.0, 0.0]), evaluate(t, 3, c, [0.0, 0.0]))
    with pytest.raises(ValueError):
        evaluate(t, 3, c[:-1], 1.0)


@pytest.mark.parametrize("degree", DEGREES)
def test_derivative_matrix_matches_scipy(degree: int) -> None:
    rng = np.random.default_rng(20 + degree)
    t = random_clamped_knots(rng, degree, 5)
    n = t.size - degree - 1
    c = rng.normal(size=(n, 2))
    tau = sample_points(rng, t, degree)
    spline = BSpline(t, c, degree)
    M = derivative_matrix(t, degree)
    assert M.shape == (n - 1, n)
    first = spline.derivative()
    np.testing.assert_allclose(first.t, t[1:-1])
    np.testing.assert_allclose(M @ c, first.c[: n - 1], atol=1e-9)  # scipy pads with zeros
    # evaluate at interior points: the derivative of a degree-1 spline jumps at knots
    inside = rng.uniform(t[degree], t[-degree - 1], 200)
    np.testing.assert_allclose(
        evaluate(t[1:-1], degree - 1, M @ c, inside), first(inside), atol=1e-9
    )
    if degree >= 2:
        dM = derivative_matrix(t[1:-1], degree - 1) @ M
        second = spline.derivative(2)
        np.testing.assert_allclose(dM @ c, second.c[: n - 2], atol=1e-9)
        np.testing.assert_allclose(
            evaluate(t[2:-2], degree - 2, dM @ c, tau), second(tau), atol=1e-9
        )


def test_derivative_matrix_zero_span_rows() -> None:
    t = np.array([0, 0, 0, 1, 1, 1], dtype=float)  # degree 2, a Bezier segment
    M = derivative_matrix(t, 2)
    np.testing.assert_allclose(M, [[-2, 2, 0], [0, -2, 2]])
    t = np.array([0, 0, 1, 1, 2, 2], dtype=float)  # degree 1, doubled knot at 1
    M = derivative_matrix(t, 1)
    np.testing.assert_allclose(M[1], 0.0)  # the span t[2]..t[2] has zero length
    with pytest.raises(ValueError):
        derivative_matrix(t, 0)


def greville_gap(knots: np.ndarray, degree: int, c: np.ndarray) -> float:
    """Largest distance of a control point from the curve at its Greville abscissa."""
    n = c.shape[0]
    xi = np.array([knots[i + 1 : i + degree + 1].mean() for i in range(n)])
    return float(np.linalg.norm(c - evaluate(knots, degree, c, xi), axis=1).max())


@pytest.mark.parametrize("degree", DEGREES)
def test_insertion_keeps_curve_and_tightens_polygon(degree: int) -> None:
    rng = np.random.default_rng(30 + degree)
    t = random_clamped_knots(rng, degree, 4)
    n = t.size - degree - 1
    c = rng.normal(size=(n, 2))
    new = [*rng.uniform(t[degree], t[-degree - 1], 5), float(t[degree + 2])]  # one repeats
    refined, T = insertion_matrix(t, degree, new)
    assert T.shape == (n + len(new), n)
    np.testing.assert_allclose(refined, np.sort(np.concatenate([t, new])))
    tau = sample_points(rng, refined, degree)
    np.testing.assert_allclose(
        evaluate(refined, degree, T @ c, tau), evaluate(t, degree, c, tau), atol=1e-9
    )
    np.testing.assert_allclose(T.sum(axis=1), 1.0)  # affine: rows are convex combinations
    assert T.min() >= 0.0
    # one knot at a time agrees with FITPACK's insert
    tck = insert(new[0], (t, c[:, 0], degree))
    one = insertion_matrix(t, degree, new[:1])[1] @ c[:, 0]
    np.testing.assert_allclose(one, tck[1][: n + 1], atol=1e-12)
    # halving every interval twice brings the control polygon closer to the curve
    gaps = [greville_gap(t, degree, c)]
    knots, coefficients = t, c
    for _ in range(2):
        breaks = np.unique(knots)
        knots, T = insertion_matrix(knots, degree, 0.5 * (breaks[1:] + breaks[:-1]))
        coefficients = T @ coefficients
        gaps.append(greville_gap(knots, degree, coefficients))
    if degree > 1:
        assert gaps[2] < gaps[1] < gaps[0]
    for bad in (t[degree], t[-1], t[-1] + 1.0):
        with pytest.raises(ValueError):
            insertion_matrix(t, degree, [bad])


@pytest.mark.parametrize("degree", DEGREES)
def test_refinement_matrix(degree: int) -> None:
    rng = np.random.default_rng(40 + degree)
    intervals = 5
    n = intervals + degree
    c = rng.normal(size=(n, 2))
    t = clamped_uniform_knots(degree, intervals)
    knots1, T1 = refinement_matrix(degree, intervals, 1)
    np.testing.assert_allclose(knots1, t)
    np.testing.assert_allclose(T1, np.eye(n))
    gaps = [greville_gap(t, degree, c)]
    tau = np.linspace(0.0, 1.0, 301)
    for splits in (2, 4, 8):
        fine, T = refinement_matrix(degree, intervals, splits)
        np.testing.assert_allclose(fine, clamped_uniform_knots(degree, intervals * splits))
        assert T.shape == (intervals * splits + degree, n)
        np.testing.assert_allclose(
            evaluate(fine, degree, T @ c, tau), evaluate(t, degree, c, tau), atol=1e-9
        )
        gaps.append(greville_gap(fine, degree, T @ c))
    if degree == 1:
        np.testing.assert_allclose(gaps, 0.0, atol=1e-12)  # the polygon is the curve
    else:
        assert all(b < a for a, b in pairwise(gaps))
        assert gaps[-1] < 0.1 * gaps[0]
    # the same T serves a longer domain
    fine, T = refinement_matrix(degree, intervals, 3)
    long_t, long_fine = 7.0 * t, 7.0 * fine
    np.testing.assert_allclose(
        evaluate(long_fine, degree, T @ c, 7.0 * tau), evaluate(long_t, degree, c, 7.0 * tau)
    )


@pytest.mark.parametrize("degree", DEGREES)
def test_interval_control_points_support(degree: int) -> None:
    rng = np.random.default_rng(50 + degree)
    intervals = 6
    t = clamped_uniform_knots(degree, intervals, end=3.0)
    groups = interval_control_points(degree, intervals)
    assert len(groups) == intervals
    for j, group in enumerate(groups):
        assert list(group) == list(range(j, j + degree + 1))
        lo, hi = t[degree + j], t[degree + j + 1]
        tau = rng.uniform(lo, hi, 50)[1:]
        B = basis_matrix(t, degree, tau)
        nonzero = np.flatnonzero(np.abs(B).max(axis=0) > 0)
        assert list(nonzero) == list(group)
        assert np.all(B[:, list(group)] > 0)


def per_interval_simpson(
    knots: np.ndarray, degree: int, integrand: Callable[[np.ndarray], np.ndarray]
) -> np.ndarray:
    """Simpson's rule on a fine grid inside every interval, where the integrand is smooth."""
    n = knots.size - degree - 1
    total: np.ndarray = np.zeros(())
    for lo, hi in zip(knots[degree:n], knots[degree + 1 : n + 1], strict=True):
        if hi > lo:
            eps = 1e-12 * (hi - lo)
            x = np.concatenate([[lo + eps], np.linspace(lo, hi, 401)[1:-1], [hi - eps]])
            total = total + simpson(integrand(x), x=x, axis=0)
    return total


@pytest.mark.parametrize("degree", [3, 4, 5])
@pytest.mark.parametrize("r", [1, 2, 3])
def test_gram_matrix_matches_dense_integral(degree: int, r: int) -> None:
    rng = np.random.default_rng(60 + 10 * degree + r)
    t = random_clamped_knots(rng, degree, 5)
    n = t.size - degree - 1
    Q = gram_matrix(t, degree, derivative=r)
    assert Q.shape == (n, n)
    basis = BSpline(t, np.eye(n), degree).derivative(r)

    def products(x: np.ndarray) -> np.ndarray:
        D = basis(x)
        return D[:, :, None] * D[:, None, :]

    reference = per_interval_simpson(t, degree, products)
    scale = np.abs(reference).max()
    np.testing.assert_allclose(Q, reference, atol=1e-6 * scale, rtol=1e-6)
    np.testing.assert_allclose(Q, Q.T)
    assert np.linalg.eigvalsh(Q).min() > -1e-9 * scale
    # the cost of a 2-D curve, per column
    c = rng.normal(size=(n, 2))
    curve = BSpline(t, c, degree).derivative(r)
    dense = per_interval_simpson(t, degree, lambda x: np.sum(curve(x) ** 2, axis=1))
    assert np.trace(c.T @ Q @ c) == pytest.approx(float(dense), rel=1e-6)


def test_gram_matrix_special_cases() -> None:
    t = clamped_uniform_knots(2, 3, end=6.0)
    assert np.all(gram_matrix(t, 2, derivative=3) == 0.0)
    # derivative 0 of a partition of unity: 1^T Q 1 is the domain length
    Q = gram_matrix(t, 2, derivative=0)
    assert np.ones(5) @ Q @ np.ones(5) == pytest.approx(6.0)
    # a straight line at unit speed: the first-derivative cost is its length
    # the identity as a spline: coefficients at the Greville abscissae
    xi = np.array([t[i + 1 : i + 3].mean() for i in range(5)])
    np.testing.assert_allclose(evaluate(t, 2, xi, t[2:5]), t[2:5])
    assert xi @ gram_matrix(t, 2, derivative=1) @ xi == pytest.approx(6.0)
    assert xi @ gram_matrix(t, 2, derivative=2) @ xi == pytest.approx(0.0, abs=1e-12)
