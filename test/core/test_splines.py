"""splines.py: the uniform cubic B-spline against scipy's B-splines on the integer knots.

Truth: ``scipy.interpolate.BSpline`` (de Boor's recursion) - the cardinal cubic B(x) is the basis element on
the knots -2..2, and a spline with coefficients c_j on the integer knots is ``BSpline(arange(-2, n + 2), c, 3)``
(its j-th basis function has support [j - 2, j + 2], i.e. B(u - j)).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.interpolate import BSpline

from evtol_wind_planner.splines import (bspline_basis, fit_operator, to_truncated_power, truncated_power_basis,
                                        uniform_cubic_weights)

RNG = np.random.default_rng(20240518)


def _cardinal(x):
    """B(x) by scipy (0 outside its support)."""
    return np.nan_to_num(BSpline.basis_element(np.arange(-2.0, 3.0), extrapolate=False)(x), nan=0.0)


def _scipy_spline(c):
    """The cubic spline sum_j c_j B(u - j) on the integer knots."""
    n = len(c)
    return BSpline(np.arange(-2.0, n + 2.0), np.asarray(c, float), 3, extrapolate=False)


def test_bspline_basis_is_the_cardinal_cubic_on_integer_knots_numpy_and_casadi():
    n = 7
    u = np.concatenate([np.linspace(-3.0, n + 2.0, 241), [0.0, 1.0, 2.0, 3.5]])   # knots, off knots, outside
    want = np.stack([_cardinal(u - j) for j in range(n)], axis=1)
    got = bspline_basis(u, n)
    assert got.shape == (u.size, n)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-14)   # measured 2.2e-15 (truncated powers cancel near u = j + 2)
    assert bspline_basis(np.array([0.0]), 1)[0, 0] == pytest.approx(2.0 / 3.0, abs=1e-15)   # B(0) = 2/3
    # the CasADi form: the same values, and its derivative that of scipy's spline (C2, exact AD)
    s = ca.SX.sym("u")
    f = ca.Function("b", [s], [ca.vertcat(*bspline_basis(s, n))])
    df = ca.Function("db", [s], [ca.jacobian(ca.vertcat(*bspline_basis(s, n)), s)])
    for x in (-0.5, 0.3, 1.0, 2.7, 4.25, 6.0):
        np.testing.assert_allclose(np.ravel(f(x)), [_cardinal(x - j) for j in range(n)], atol=2e-15)
        d_want = [BSpline.basis_element(np.arange(-2.0, 3.0), extrapolate=False).derivative()(x - j)
                  if abs(x - j) < 2 else 0.0 for j in range(n)]
        np.testing.assert_allclose(np.ravel(df(x)), d_want, atol=1e-14)


@pytest.mark.parametrize("f", [0.0, 0.125, 0.5, 0.8, 1.0 - 1e-12])
def test_uniform_cubic_weights_are_the_basis_at_the_four_offsets_and_sum_to_one(f):
    w = uniform_cubic_weights(f)
    want = [_cardinal(f + 1), _cardinal(f), _cardinal(f - 1), _cardinal(f - 2)]
    np.testing.assert_allclose(w, want, rtol=0, atol=1e-15)
    assert sum(w) == pytest.approx(1.0, abs=1e-15)
    # arrays too (the grid's numpy path)
    fa = np.array([f, 0.25, 0.75])
    wa = np.stack(uniform_cubic_weights(fa))
    np.testing.assert_allclose(wa.sum(axis=0), 1.0, atol=1e-15)
    np.testing.assert_allclose(wa[:, 1], [_cardinal(1.25), _cardinal(0.25), _cardinal(-0.75), _cardinal(-1.75)],
                               atol=1e-15)


def test_a_cell_evaluation_with_the_weights_equals_scipys_spline():
    c = RNG.normal(size=10)
    spl = _scipy_spline(c)
    u = RNG.uniform(1.0, 8.0, 200)           # u = i + f with the four coefficients i-1 .. i+2 in range
    i = np.floor(u).astype(int)
    w = np.stack(uniform_cubic_weights(u - i), axis=1)
    got = np.sum(w * c[i[:, None] + np.arange(-1, 3)], axis=1)
    np.testing.assert_allclose(got, spl(u), rtol=0, atol=2e-15)   # measured 2.2e-16


@pytest.mark.parametrize("n", [4, 5, 9, 12])
def test_truncated_power_basis_spans_the_same_splines(n):
    """An exact least-squares fit of a random spline (scipy) in the truncated-power basis, and the map
    ``to_truncated_power`` between the bases, at points that are not its own fit points."""
    c = RNG.normal(size=n)
    u = RNG.uniform(1.0, n - 2.0, 400)
    y = _scipy_spline(c)(u)
    T = truncated_power_basis(u, n)
    assert T.shape == (u.size, n)
    coef = np.linalg.lstsq(T, y, rcond=None)[0]
    np.testing.assert_allclose(T @ coef, y, rtol=0, atol=3e-12 * np.max(np.abs(y)))     # measured 3e-13 (n = 12)
    M = to_truncated_power(n)
    np.testing.assert_allclose(T @ (M @ c), y, rtol=0, atol=5e-12 * np.max(np.abs(y)))   # measured 6e-13 (n = 12)
    # the CasADi form is the same functions
    s = ca.SX.sym("u")
    f = ca.Function("t", [s], [ca.vertcat(*truncated_power_basis(s, n))])
    for x in u[:5]:
        np.testing.assert_allclose(np.ravel(f(x)), truncated_power_basis(np.array([x]), n)[0], rtol=1e-14, atol=1e-14)


def test_truncated_power_basis_does_not_reach_a_spline_with_a_missing_knot():
    """The span test is sharp: the basis holds the knots 2..n-3 only, so a spline that bends at the knot n-2
    (a B-spline of n + 1 coefficients, evaluated on [1, n-1]) is not reproduced - the residual (0.14 measured)
    is far from rounding, where a basis with that knot would fit it to 1e-13."""
    n = 7
    c = np.zeros(n + 1)
    c[n - 2] = 1.0                           # one B-spline whose knot n-2 lies beyond the basis' last knot n-3
    u = np.linspace(1.0, n - 1.0, 300)
    y = _scipy_spline(c)(u)
    T = truncated_power_basis(u, n)
    resid = y - T @ np.linalg.lstsq(T, y, rcond=None)[0]
    assert np.max(np.abs(resid)) > 1e-2


@pytest.mark.parametrize("n,oversample", [(5, 3), (12, 3), (7, 5)])
def test_fit_operator_recovers_spline_coefficients_and_is_least_squares(n, oversample):
    u, P = fit_operator(n, oversample)
    np.testing.assert_allclose(u, np.linspace(1.0, n - 2.0, (n - 3) * oversample + 1), rtol=0, atol=1e-15)
    assert P.shape == (n, u.size)
    c = RNG.normal(size=n)
    np.testing.assert_allclose(P @ _scipy_spline(c)(u), c, rtol=0, atol=2e-13)        # measured 2e-14
    # a function that is not a spline: the least-squares coefficients in scipy's basis
    y = np.sin(1.3 * u) + 0.1 * u ** 4
    A = np.stack([_scipy_spline(np.eye(n)[j])(u) for j in range(n)], axis=1)
    np.testing.assert_allclose(P @ y, np.linalg.lstsq(A, y, rcond=None)[0], rtol=0, atol=2e-11)   # measured 2.7e-12
