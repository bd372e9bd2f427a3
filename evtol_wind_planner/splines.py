"""The uniform cubic B-spline, once: the basis the gridded winds and the route window are written in.

B(x) is the cardinal cubic B-spline on the integer knots -2..2 (support [-2, 2], B(0) = 2/3). It appears in
two equivalent forms, chosen by who evaluates it:

* :func:`uniform_cubic_weights` - the four non-zero values B(f + 1), B(f), B(f - 1), B(f - 2) at the offset
  f in [0, 1) inside a cell: what a numeric evaluation at a known cell needs (:class:`~.wind.GridWind`);
  plain arithmetic, so it takes Python floats (one point of an ODE step) and numpy arrays alike;
* :func:`bspline_basis` - B(u - j) for every j at once, written with one-sided truncated powers on a clamped
  argument: no cell index, C2 everywhere and exact under automatic differentiation, so CasADi can take it
  (the route window in the NLP); also numpy.

:func:`truncated_power_basis` spans the same spline space with a tenth of the operations (the route
window's symbolic form); :func:`to_truncated_power` maps coefficients between the two bases and
:func:`fit_operator` is the least-squares fit of one window axis.

Imports nothing of the package (numpy and CasADi only).
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

__all__ = ["uniform_cubic_weights", "bspline_basis", "truncated_power_basis", "to_truncated_power",
           "fit_operator"]


def uniform_cubic_weights(f):
    """(B(f + 1), B(f), B(f - 1), B(f - 2)): the weights of the four coefficients j = i-1 .. i+2 that are
    non-zero at u = i + f, f in [0, 1] (floats or numpy arrays; they sum to 1)."""
    g = 1 - f
    f3, g3 = f * f * f, g * g * g
    return (g3 * (1 / 6), (3 * f3 - 6 * f * f + 4) * (1 / 6), (3 * g3 - 6 * g * g + 4) * (1 / 6), f3 * (1 / 6))


def _cardinal(y):
    """B(x) with y = clamp(x + 2, 0, 4), numpy or CasADi (truncated powers: C2, exact derivatives)."""
    fmax = np.maximum if isinstance(y, np.ndarray) else ca.fmax
    cube = lambda x: x * x * x  # noqa: E731 - products, not pow (cheaper in SX and in its derivatives)
    return (cube(y) - 4 * cube(fmax(y - 1, 0)) + 6 * cube(fmax(y - 2, 0)) - 4 * cube(fmax(y - 3, 0))) / 6


def bspline_basis(u, n: int):
    """The n basis functions B(u - j), j = 0..n-1, at u (numpy array -> (u.size, n); CasADi -> list)."""
    if isinstance(u, np.ndarray):
        y = np.clip(u[:, None] - np.arange(n)[None, :] + 2, 0, 4)
        return _cardinal(y)
    return [_cardinal(ca.fmin(ca.fmax(u - j + 2, 0), 4)) for j in range(n)]


def truncated_power_basis(u, n: int):
    """n functions spanning the same cubic splines as :func:`bspline_basis` on u in [1, n-2]: 1, x, x^2, x^3
    (x = u - (n-1)/2, centred for conditioning) and (u - j)_+^3 for the interior knots j = 2..n-3. About a
    tenth of the operations of the B-spline form (4 per function), so the route window uses it."""
    x = u - 0.5 * (n - 1)
    if isinstance(u, np.ndarray):
        x = x[:, None]
        tp = np.maximum(u[:, None] - np.arange(2, n - 2)[None, :], 0)
        return np.hstack([np.ones_like(x), x, x * x, x * x * x, tp * tp * tp])
    x2 = x * x
    out = [1, x, x2, x2 * x]
    for j in range(2, n - 2):
        y = ca.fmax(u - j, 0)
        out.append(y * y * y)
    return out


@lru_cache(maxsize=16)
def to_truncated_power(n: int) -> np.ndarray:
    """M with bspline_basis(u) = truncated_power_basis(u) @ M on [1, n-2] (exact: the same spline space)."""
    u = np.linspace(1.0, n - 2.0, 3 * (n - 3) + 1)
    return np.linalg.lstsq(truncated_power_basis(u, n), bspline_basis(u, n), rcond=None)[0]


@lru_cache(maxsize=16)
def fit_operator(n: int, oversample: int) -> tuple[np.ndarray, np.ndarray]:
    """(sample positions u in [1, n-2], least-squares operator (n x samples)) of one axis of n coefficients."""
    u = np.linspace(1.0, n - 2.0, (n - 3) * oversample + 1)
    return u, np.linalg.pinv(bspline_basis(u, n))
