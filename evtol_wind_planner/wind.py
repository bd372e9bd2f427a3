"""Wind fields behind one interface: (W_N, W_E) in m/s at (lat, lon[, t]) in radians.

Conventions are those of :mod:`evtol_wind_planner.geodesy`: components point where the air moves *toward*;
``t_s`` is absolute time in seconds (UNIX epoch for gridded fields with a time axis).

Each field exists once, as a CasADi expression in the field's parameter vector ``p``; the numeric
evaluation (baseline, re-simulation, tests) calls the very same expression with ``p`` filled in, so the
optimizer and the independent checks can never see different winds. The NLP is built once per
``structure_key()`` and receives ``parameter_vector()`` at solve time, so a wind update on the same grid,
or a new uniform/linear model, does not rebuild the solver.

Kinds
-----
* :class:`LinearWind` - W = a + b*lat + c*lon (lat/lon in radians), eqs. 26-29; uniform winds (eqs.
  24-25) are the special case b = c = 0 and share the NLP.
* :class:`GridWind` - samples on a regular lat/lon grid (optionally a time axis), interpolated by the
  tensor-product cubic B-spline through the samples (not-a-knot, ``scipy.interpolate.make_interp_spline``
  along each axis): C2, so IPOPT sees continuous second derivatives (bilinear interpolation has gradient
  jumps at every cell edge, which stall the line search). The NLP parameters are the spline
  *coefficients*, computed once per wind update, and CasADi's ``bspline`` evaluates them: a wind update
  on the same grid shape reuses the NLP. (CasADi's parametric ``interpolant`` takes the samples instead,
  but re-fits the spline - a linear solve - at every evaluation: 5 ms per call, 12 s per plan.) Axes
  with fewer than 4 points use a lower degree. Several epochs are blended linearly in time (as FACET
  does).
* :func:`fit_linear` - the paper's least-squares plane W = a + b*lat + c*lon with R^2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache

import casadi as ca
import numpy as np
from scipy.interpolate import BSpline, make_interp_spline

from .splines import bspline_basis, uniform_cubic_weights

__all__ = ["WindField", "LinearWind", "GridWind", "LinearFit", "fit_linear", "uniform", "calm",
           "paper_wind", "PAPER_WINDS", "WIND_NAMES", "WindError"]


class WindError(ValueError):
    """A wind field is malformed; the message names the field and the value."""


class WindField:
    """Interface of every wind field. Subclasses define ``kind``, ``structure_key``,
    ``parameter_vector`` and ``symbolic``."""

    kind: str = "abstract"
    name: str = "wind"
    varies_in_time: bool = False
    #: ascending altitude levels (m MSL) of a multi-level field, or None (one level: the field as it is)
    levels_m: np.ndarray | None = None

    def at_altitude(self, altitude_m: float) -> "WindField":
        """The field at ``altitude_m`` (m MSL): a multi-level grid interpolates linearly in height between
        its levels (clamped beyond the ends); every other field is the same at every height (self)."""
        return self

    def levels_used_m(self) -> tuple:
        """The altitude levels (m MSL) this field was interpolated from, () if it was not."""
        return ()

    def structure_key(self) -> tuple:
        raise NotImplementedError

    def parameter_vector(self) -> np.ndarray:
        raise NotImplementedError

    def symbolic(self, lat, lon, t, p):
        """(W_N, W_E) as CasADi expressions of lat, lon (rad), t (s) and the parameter vector ``p``."""
        raise NotImplementedError

    def bounds_rad(self):
        """(lat_min, lat_max, lon_min, lon_max) in radians where the field is defined, or None (everywhere)."""
        return None

    def contains(self, lat, lon) -> bool:
        b = self.bounds_rad()
        if b is None:
            return True
        eps = 1e-12
        return bool(b[0] - eps <= lat <= b[1] + eps and b[2] - eps <= lon <= b[3] + eps)

    # -- one CasADi function for the optimizer, the re-simulation and numeric evaluation -------------
    @cached_property
    def function(self) -> ca.Function:
        """``wind(lat, lon, t, p) -> [W_N, W_E, dW_N/dlat, dW_N/dlon, dW_N/dt, dW_E/dlat, dW_E/dlon, dW_E/dt]``.

        Built on pure symbols (so the partial derivatives exist) and called with expressions by the
        optimal control problem and the re-simulation; an SX function is inlined there.
        """
        lat, lon, t = ca.SX.sym("lat"), ca.SX.sym("lon"), ca.SX.sym("t")
        p = ca.SX.sym("p", len(self.parameter_vector()))
        wn, we = self.symbolic(lat, lon, t, p)
        x = ca.vertcat(lat, lon, t)
        jn, je = ca.jacobian(wn, x), ca.jacobian(we, x)
        return ca.Function("wind", [lat, lon, t, p], [ca.vertcat(wn, we, jn.T, je.T)])

    def evaluate(self, lat, lon, t_s=0.0):
        """Wind and its partial derivatives at points (arrays broadcast).

        Returns an array of shape (8, n): W_N, W_E (m/s), dW_N/d(lat, lon, t), dW_E/d(lat, lon, t)
        (m/s per rad, per rad, per s).
        """
        lat, lon, t = np.broadcast_arrays(np.atleast_1d(np.asarray(lat, float)),
                                          np.atleast_1d(np.asarray(lon, float)),
                                          np.atleast_1d(np.asarray(t_s, float)))
        out = self.function(lat.ravel()[None, :], lon.ravel()[None, :], t.ravel()[None, :],
                            self.parameter_vector())
        return np.asarray(out).reshape(8, -1)

    def wind_mps(self, lat, lon, t_s=0.0):
        """(W_N, W_E) in m/s at (lat, lon) radians and time ``t_s``; arrays in, arrays out."""
        shape = np.broadcast(np.asarray(lat), np.asarray(lon), np.asarray(t_s)).shape
        v = self.evaluate(lat, lon, t_s)
        return v[0].reshape(shape), v[1].reshape(shape)

    def max_speed_mps(self) -> float:
        """An upper bound of the wind speed where the field is defined (for feasibility checks)."""
        raise NotImplementedError

    def describe(self) -> str:
        return self.name


@dataclass(frozen=True, eq=False)
class LinearWind(WindField):
    """W_N = a_N + b_N*lat + c_N*lon and W_E = a_E + b_E*lat + c_E*lon; lat, lon in radians; W in m/s."""

    a_N: float
    b_N: float
    c_N: float
    a_E: float
    b_E: float
    c_E: float
    name: str = "linear"
    region_rad: tuple | None = None  # (lat_min, lat_max, lon_min, lon_max) where a fit is valid, or None

    kind = "linear"

    def __post_init__(self):
        for k in ("a_N", "b_N", "c_N", "a_E", "b_E", "c_E"):
            v = getattr(self, k)
            if not np.isfinite(v):
                raise WindError(f"{self.name}: coefficient {k}={v!r} is not finite")

    def structure_key(self) -> tuple:
        return ("linear",)

    def parameter_vector(self) -> np.ndarray:
        return np.array([self.a_N, self.b_N, self.c_N, self.a_E, self.b_E, self.c_E], float)

    def symbolic(self, lat, lon, t, p):
        return p[0] + p[1] * lat + p[2] * lon, p[3] + p[4] * lat + p[5] * lon

    def wind_mps(self, lat, lon, t_s=0.0):  # a direct numpy path: same formula, no CasADi call
        lat, lon = np.asarray(lat, float), np.asarray(lon, float)
        shape = np.broadcast(lat, lon, np.asarray(t_s)).shape
        return (np.broadcast_to(self.a_N + self.b_N * lat + self.c_N * lon, shape).copy(),
                np.broadcast_to(self.a_E + self.b_E * lat + self.c_E * lon, shape).copy())

    def bounds_rad(self):
        return self.region_rad

    @property
    def is_uniform(self) -> bool:
        return self.b_N == self.c_N == self.b_E == self.c_E == 0.0

    def max_speed_mps(self) -> float:
        if self.is_uniform:
            return float(np.hypot(self.a_N, self.a_E))
        if self.region_rad is None:
            return float("inf")
        la = np.array(self.region_rad[:2])
        lo = np.array(self.region_rad[2:])
        corners = np.array([(a, b) for a in la for b in lo])
        wn, we = self.wind_mps(corners[:, 0], corners[:, 1])
        return float(np.max(np.hypot(wn, we)))  # a plane's extremes lie on the corners

    def describe(self) -> str:
        if self.is_uniform:
            return f"{self.name} (uniform W_N={self.a_N:g} m/s, W_E={self.a_E:g} m/s)"
        return (f"{self.name} (linear W_N={self.a_N:g}{self.b_N:+g} lat{self.c_N:+g} lon, "
                f"W_E={self.a_E:g}{self.b_E:+g} lat{self.c_E:+g} lon; rad)")


def uniform(wind_north_mps: float, wind_east_mps: float, name: str = "uniform") -> LinearWind:
    """A uniform wind (eqs. 24-25 form)."""
    return LinearWind(float(wind_north_mps), 0.0, 0.0, float(wind_east_mps), 0.0, 0.0, name=name)


def calm() -> LinearWind:
    return uniform(0.0, 0.0, name="calm")


# The paper's wind models, coefficients exactly as printed (lat, lon in radians).
PAPER_WINDS = {
    # eqs. 24-25: DFW, 19 Jan 2019 08:00 CST, uniform
    "dfw": dict(a_N=-16.92, b_N=0.0, c_N=0.0, a_E=10.83, b_E=0.0, c_E=0.0),
    # eqs. 26-27: New York, 24 Jan 2019 10:00 EST, linear fit (R^2 0.9764 / 0.9441)
    "ny": dict(a_N=1218.0, b_N=-691.3, c_N=539.4, a_E=380.0, b_E=-253.5, c_E=153.9),
    # eqs. 28-29: simulated DFW field, W_N from +15 to -15 m/s across the route, W_E = 15 m/s
    "dfw-simulated": dict(a_N=-2931.03, b_N=0.0, c_N=-1736.68, a_E=15.0, b_E=0.0, c_E=0.0),
}
WIND_NAMES = ("calm", *PAPER_WINDS)    # the names paper_wind knows


def paper_wind(name: str) -> LinearWind:
    """One of the paper's wind models by name: ``dfw``, ``ny``, ``dfw-simulated``, or ``calm``."""
    if name == "calm":
        return calm()
    try:
        return LinearWind(**PAPER_WINDS[name], name=name)
    except KeyError:
        raise WindError(f"wind name {name!r} unknown; choose one of {list(WIND_NAMES)}") from None


def _regular_axis(values, what: str) -> np.ndarray:
    v = np.asarray(values, dtype=float).ravel()
    if v.size < 2:
        raise WindError(f"{what}: need at least 2 values, got {v.size}")
    if not np.all(np.isfinite(v)):
        raise WindError(f"{what}: non-finite value {v[~np.isfinite(v)][0]!r}")
    d = np.diff(v)
    if np.any(d <= 0):
        i = int(np.argmax(d <= 0))
        raise WindError(f"{what}: not strictly increasing at index {i + 1} ({v[i]!r} then {v[i + 1]!r})")
    if np.max(np.abs(d - d.mean())) > 1e-6 * max(abs(d.mean()), 1e-12) + 1e-9:
        i = int(np.argmax(np.abs(d - d.mean())))
        raise WindError(f"{what}: irregular spacing (step {d[i]!r} at index {i}, mean {d.mean()!r})")
    return v


@lru_cache(maxsize=64)
def _to_uniform_basis(n: int, knots: tuple) -> np.ndarray:
    """The (n + 2) x n matrix taking the not-a-knot cubic's coefficients on ``knots`` (an axis of n points) to
    the uniform cubic B-spline basis (:attr:`GridWind.uniform_coefficients`): a least-squares solve on 3
    samples per cell, exact to rounding. It depends on the axis length only, so it is solved once per length
    (every new field of a known shape took two such solves, 10-370 ms on this VM, under load the latter)."""
    u = np.linspace(0.0, n - 1.0, 3 * (n - 1) + 1)
    T = np.linalg.lstsq(bspline_basis(u + 1.0, n + 2), BSpline.design_matrix(u, np.asarray(knots), 3).toarray(),
                        rcond=None)[0]
    T.setflags(write=False)
    return T


@dataclass(frozen=True, eq=False)
class GridWind(WindField):
    """Wind samples on a regular latitude/longitude grid, optionally at several epochs and altitude levels.

    ``lat_deg`` (n_lat,), ``lon_deg`` (n_lon,) ascending and evenly spaced; ``wind_north_mps`` and
    ``wind_east_mps`` of shape (n_lat, n_lon) or (n_time, n_lat, n_lon) - or, with ``levels_m``,
    (n_level, n_lat, n_lon) or (n_time, n_level, n_lat, n_lon); ``times_s`` (n_time,) UNIX seconds when
    there is a time axis (evenly spaced); ``levels_m`` (n_level,) strictly ascending altitudes (m MSL, any
    spacing); ``valid_time_s`` the epoch a single-epoch field is valid for (or None).

    A multi-level field is a forecast, not yet a wind: :meth:`at_altitude` gives the (time, lat, lon)
    field at one height, and only that is evaluated or planned in.
    """

    lat_deg: np.ndarray
    lon_deg: np.ndarray
    wind_north_mps: np.ndarray
    wind_east_mps: np.ndarray
    times_s: np.ndarray | None = None
    valid_time_s: float | None = None
    name: str = "grid"
    levels_m: np.ndarray | None = None
    interpolated_from_m: tuple = ()   # the levels an at_altitude() result was interpolated from

    kind = "grid"

    def __post_init__(self):
        lat = _regular_axis(self.lat_deg, f"{self.name}: latitude")
        lon = _regular_axis(self.lon_deg, f"{self.name}: longitude")
        if lat[0] < -90 or lat[-1] > 90:
            raise WindError(f"{self.name}: latitude {lat[0] if lat[0] < -90 else lat[-1]!r} deg outside [-90, 90]")
        if lon[0] < -180 or lon[-1] > 360:
            raise WindError(f"{self.name}: longitude {lon[0] if lon[0] < -180 else lon[-1]!r} deg outside [-180, 360]")
        wn = np.asarray(self.wind_north_mps, float)
        we = np.asarray(self.wind_east_mps, float)
        levels = None
        if self.levels_m is not None:
            levels = np.asarray(self.levels_m, float).ravel()
            if levels.size < 1 or not np.all(np.isfinite(levels)):
                raise WindError(f"{self.name}: levels_m {self.levels_m!r} must be finite altitudes (m MSL)")
            if np.any(np.diff(levels) <= 0):
                i = int(np.argmax(np.diff(levels) <= 0))
                raise WindError(f"{self.name}: levels_m not strictly ascending at index {i + 1} "
                                f"({levels[i]!r} then {levels[i + 1]!r} m)")
            if wn.ndim == 3:
                wn, we = wn[None], we[None]
            expected = (levels.size, lat.size, lon.size)
            for label, w in (("wind_north", wn), ("wind_east", we)):
                if w.ndim != 4 or w.shape[1:] != expected:
                    raise WindError(f"{self.name}: {label} has shape {np.shape(w)}, expected {expected} "
                                    f"(levels x latitudes x longitudes) or (times, {', '.join(map(str, expected))})")
        else:
            if wn.ndim == 2:
                wn, we = wn[None], we[None]
            expected = (lat.size, lon.size)
            for label, w in (("wind_north", wn), ("wind_east", we)):
                if w.ndim != 3 or w.shape[1:] != expected:
                    raise WindError(f"{self.name}: {label} has shape {np.shape(w)}, expected {expected} "
                                    f"(latitudes x longitudes) or (times, {expected[0]}, {expected[1]})")
        for label, w in (("wind_north", wn), ("wind_east", we)):
            bad = ~np.isfinite(w)
            if bad.any():
                idx = np.argwhere(bad)[0]
                raise WindError(f"{self.name}: {label} value {w[tuple(idx)]!r} at latitude {lat[idx[-2]]:g} deg, "
                                f"longitude {lon[idx[-1]]:g} deg is not finite")
        if wn.shape != we.shape:
            raise WindError(f"{self.name}: wind_north shape {wn.shape} differs from wind_east shape {we.shape}")
        times = None
        if wn.shape[0] > 1:
            if self.times_s is None:
                raise WindError(f"{self.name}: {wn.shape[0]} epochs but no times_s")
            times = _regular_axis(self.times_s, f"{self.name}: times_s")
            if times.size != wn.shape[0]:
                raise WindError(f"{self.name}: times_s has {times.size} values for {wn.shape[0]} epochs")
        elif self.times_s is not None and np.size(self.times_s) == 1 and self.valid_time_s is None:
            object.__setattr__(self, "valid_time_s", float(np.ravel(self.times_s)[0]))
        object.__setattr__(self, "lat_deg", lat)
        object.__setattr__(self, "lon_deg", lon)
        object.__setattr__(self, "wind_north_mps", wn)
        object.__setattr__(self, "wind_east_mps", we)
        object.__setattr__(self, "times_s", times)
        object.__setattr__(self, "levels_m", levels)

    @property
    def n_time(self) -> int:
        return self.wind_north_mps.shape[0]

    @property
    def varies_in_time(self) -> bool:  # type: ignore[override]
        return self.n_time > 1

    @property
    def epochs_s(self) -> np.ndarray | None:
        """The epochs (UNIX s) of the samples: ``times_s``, ``[valid_time_s]``, or None."""
        if self.times_s is not None:
            return self.times_s
        return None if self.valid_time_s is None else np.array([float(self.valid_time_s)])

    @property
    def shape(self) -> tuple:
        return (self.n_time, self.lat_deg.size, self.lon_deg.size)

    def _flat(self) -> None:
        if self.levels_m is not None:
            raise WindError(f"{self.name}: a field with {self.levels_m.size} altitude levels is evaluated at one "
                            f"height: call at_altitude(altitude_m) first")

    # -- heights ----------------------------------------------------------------------------------
    def at_altitude(self, altitude_m: float) -> "GridWind":
        """The (time, lat, lon) field at ``altitude_m`` (m MSL): linear in height between the bracketing
        levels, the nearest level beyond the ends (clamped). A single-level field is returned as it is."""
        if self.levels_m is None:
            return self
        z = self.levels_m
        h = float(altitude_m)
        if not math.isfinite(h):
            raise WindError(f"{self.name}: altitude {altitude_m!r} m is not finite")
        if z.size == 1 or h <= z[0]:
            k0 = k1 = 0
            w = 0.0
        elif h >= z[-1]:
            k0 = k1 = z.size - 1
            w = 0.0
        else:
            k0 = int(np.searchsorted(z, h, side="right") - 1)
            k1 = k0 + 1
            w = (h - z[k0]) / (z[k1] - z[k0])
        wn = (1 - w) * self.wind_north_mps[:, k0] + w * self.wind_north_mps[:, k1]
        we = (1 - w) * self.wind_east_mps[:, k0] + w * self.wind_east_mps[:, k1]
        used = (float(z[k0]),) if (k0 == k1 or w == 0.0) else (float(z[k0]), float(z[k1]))
        return GridWind(self.lat_deg, self.lon_deg, wn, we, times_s=self.times_s, valid_time_s=self.valid_time_s,
                        name=self.name, interpolated_from_m=used)

    def levels_used_m(self) -> tuple:
        return self.interpolated_from_m

    # -- the spline ------------------------------------------------------------------------------
    def _degrees(self) -> tuple[int, int]:
        return min(3, self.lat_deg.size - 1), min(3, self.lon_deg.size - 1)

    def structure_key(self) -> tuple:
        self._flat()
        return ("grid", self.shape)

    @cached_property
    def _knots(self):
        """Not-a-knot knot vectors on the index axes 0..n-1 (those of ``make_interp_spline``)."""
        (n_lat, n_lon), (k1, k2) = self.shape[1:], self._degrees()
        return (make_interp_spline(np.arange(n_lat, dtype=float), np.zeros(n_lat), k=k1).t,
                make_interp_spline(np.arange(n_lon, dtype=float), np.zeros(n_lon), k=k2).t)

    @cached_property
    def _coefs(self) -> np.ndarray:
        """B-spline coefficients (2 components, n_time, n_lat, n_lon) on the index grid, fitted once."""
        self._flat()
        (n_lat, n_lon), (k1, k2) = self.shape[1:], self._degrees()
        w = np.stack([self.wind_north_mps, self.wind_east_mps])              # (2, n_t, n_lat, n_lon)
        c = make_interp_spline(np.arange(n_lat, dtype=float), w, k=k1, axis=2).c   # (n_lat, 2, n_t, n_lon)
        c = make_interp_spline(np.arange(n_lon, dtype=float), c, k=k2, axis=3).c   # (n_lon, n_lat, 2, n_t)
        return np.ascontiguousarray(np.transpose(c, (2, 3, 1, 0)))

    def _coefficients(self, component: int, epoch: int) -> np.ndarray:
        """One slice's coefficients, first axis fastest (CasADi's order)."""
        return self._coefs[component, epoch].T.ravel()

    def parameter_vector(self) -> np.ndarray:
        return self._parameters

    @cached_property
    def _parameters(self) -> np.ndarray:
        """Grid origin and steps (rad, s) and the spline coefficients: fitted once per field."""
        lat, lon = np.radians(self.lat_deg), np.radians(self.lon_deg)
        head = [lat[0], lat[1] - lat[0], lon[0], lon[1] - lon[0]]
        if self.n_time > 1:
            head += [self.times_s[0], self.times_s[1] - self.times_s[0]]
        else:
            head += [0.0, 1.0]
        coefs = [self._coefficients(c, k) for c in (0, 1) for k in range(self.n_time)]
        return np.concatenate([np.asarray(head, float), *coefs])

    @cached_property
    def _spline(self) -> ca.Function:
        """B-spline on the index grid with its coefficients as an input (MX: CasADi's bspline is MX-only;
        SX graphs call it as a function)."""
        x = ca.MX.sym("x", 2)
        c = ca.MX.sym("c", self.shape[1] * self.shape[2])
        k1, k2 = self._degrees()
        y = ca.bspline(x, c, [list(self._knots[0]), list(self._knots[1])], [k1, k2], 1, {})
        # never_inline: an SX graph keeps it as a call node (MX bspline has no SX form)
        return ca.Function("wind_bspline", [x, c], [y], {"never_inline": True})

    def symbolic(self, lat, lon, t, p):
        self._flat()
        n_t, n_lat, n_lon = self.shape
        m = n_lat * n_lon
        # fractional grid indices, clamped: CasADi's bspline is 0 outside its knots, so without the clamp
        # the top row (index n-1 + 1e-13 after rounding) and any iterate a hair outside would see no wind;
        # clamped, the field is held constant beyond the edges (continuous; plans stay inside the grid)
        i = ca.fmin(ca.fmax((lat - p[0]) / p[1], 0), n_lat - 1)
        j = ca.fmin(ca.fmax((lon - p[2]) / p[3], 0), n_lon - 1)
        x = ca.vertcat(i, j)
        f = self._spline
        off = 6
        wn_k = [f(x, p[off + k * m: off + (k + 1) * m]) for k in range(n_t)]
        we_k = [f(x, p[off + (n_t + k) * m: off + (n_t + k + 1) * m]) for k in range(n_t)]
        if n_t == 1:
            return wn_k[0], we_k[0]
        s = (t - p[4]) / p[5]  # fractional epoch index
        s = ca.fmin(ca.fmax(s, 0), n_t - 1)
        wn = 0
        we = 0
        for k in range(n_t):  # hat functions: linear in time between epochs, held beyond the ends
            w = ca.fmax(0, 1 - ca.fabs(s - k))
            wn += w * wn_k[k]
            we += w * we_k[k]
        return wn, we

    @cached_property
    def uniform_coefficients(self) -> np.ndarray:
        """The same spline in the *uniform* cubic B-spline basis B(u + 1 - j), j = 0..n+1, on each index axis
        u (2 components, n_time, n_lat + 2, n_lon + 2), or None for an axis with fewer than 4 points.

        A not-a-knot cubic spline is a C2 cubic with breakpoints at (some of) the integers, so it lies in
        the span of the uniform B-splines on the integer knots: the conversion (a least-squares solve on
        3 samples per cell, exact to rounding) loses nothing, and any block of these coefficients
        evaluates to the original field wherever the block's basis is complete (see
        :func:`~evtol_wind_planner.wind_window.grid_crop`)."""
        if min(self.shape[1:]) < 4:
            return None
        T = [_to_uniform_basis(n, tuple(t)) for n, t in zip(self.shape[1:], self._knots)]
        return np.einsum("ai,qkij,bj->qkab", T[0], self._coefs, T[1], optimize=True)

    # -- the same spline in numpy (resampling, checks): no CasADi call, no parameter vector ----------
    def _design(self, lat_rad, lon_rad):
        n_lat, n_lon = self.shape[1:]
        (k1, k2), (t1, t2) = self._degrees(), self._knots
        i = np.clip((lat_rad - math.radians(self.lat_deg[0])) / math.radians(self.lat_deg[1] - self.lat_deg[0]),
                    0, n_lat - 1)
        j = np.clip((lon_rad - math.radians(self.lon_deg[0])) / math.radians(self.lon_deg[1] - self.lon_deg[0]),
                    0, n_lon - 1)
        return BSpline.design_matrix(i, t1, k1), BSpline.design_matrix(j, t2, k2)

    def slice_mps(self, epoch, lat_rad, lon_rad):
        """(W_N, W_E) of epoch ``epoch`` (an index, or one per point) at points (1-D arrays, rad), from the
        same spline as the NLP's (evaluated locally in its uniform B-spline form: 16 coefficients a point)."""
        lat_rad, lon_rad = np.asarray(lat_rad, float).ravel(), np.asarray(lon_rad, float).ravel()
        D = self.uniform_coefficients
        if D is None:  # an axis of < 4 points: the lower-degree spline through scipy's design matrices
            Bi, Bj = self._design(lat_rad, lon_rad)
            ks = np.broadcast_to(np.asarray(epoch, int), lat_rad.shape)
            out = np.zeros((2, lat_rad.size))
            for k in np.unique(ks):
                sel = ks == k
                for q in (0, 1):
                    out[q, sel] = np.asarray(Bj.multiply(Bi @ self._coefs[q, k]).sum(axis=1)).ravel()[sel]
            return out[0], out[1]
        idx, wts = [], []
        for x, x0, dx, n in ((lat_rad, self.lat_deg[0], self.lat_deg[1] - self.lat_deg[0], self.shape[1]),
                             (lon_rad, self.lon_deg[0], self.lon_deg[1] - self.lon_deg[0], self.shape[2])):
            u = np.clip((x - math.radians(x0)) / math.radians(dx), 0, n - 1)
            i = np.minimum(np.floor(u), n - 2).astype(int)
            idx.append(i[:, None] + np.arange(4))
            wts.append(np.stack(uniform_cubic_weights(u - i), axis=1))
        k = np.broadcast_to(np.asarray(epoch, int), lat_rad.shape)[:, None, None]
        rows, cols = idx[0][:, :, None], idx[1][:, None, :]
        w = wts[0][:, :, None] * wts[1][:, None, :]
        c = D[:, k, rows, cols]                                     # (2, points, 4, 4)
        v = (c * w).sum(axis=(2, 3))
        return v[0], v[1]

    @cached_property
    def _scalar_axes(self):
        return tuple((math.radians(ax[0]), math.radians(ax[1] - ax[0]), ax.size) for ax in (self.lat_deg, self.lon_deg))

    def _point_mps(self, lat: float, lon: float, t: float) -> tuple[float, float]:
        """:meth:`wind_mps` at one point, in plain Python (the same local uniform B-spline evaluation)."""
        D = self.uniform_coefficients
        ij, ws = [], []
        for x, (x0, dx, n) in zip((lat, lon), self._scalar_axes):
            u = min(max((x - x0) / dx, 0.0), n - 1.0)
            i = min(int(math.floor(u)), n - 2)
            ij.append(i)
            ws.append(uniform_cubic_weights(u - i))
        if self.n_time == 1:
            ks, kw = (0,), (1.0,)
        else:
            s = min(max((t - self.times_s[0]) / (self.times_s[1] - self.times_s[0]), 0.0), self.n_time - 1.0)
            k0 = min(int(math.floor(s)), self.n_time - 2)
            ks, kw = (k0, k0 + 1), (1.0 - (s - k0), s - k0)
        (i, j), (wa, wb) = ij, ws
        out = []
        for q in (0, 1):
            acc = 0.0
            for k, wk in zip(ks, kw):
                if wk == 0.0:
                    continue
                block = D[q, k, i:i + 4, j:j + 4].tolist()
                acc += wk * sum(wa[r] * sum(wb[c] * block[r][c] for c in range(4)) for r in range(4))
            out.append(acc)
        return out[0], out[1]

    def wind_mps(self, lat, lon, t_s=0.0):
        self._flat()
        lat, lon, t = np.broadcast_arrays(np.asarray(lat, float), np.asarray(lon, float), np.asarray(t_s, float))
        shape = lat.shape
        la, lo, tt = lat.ravel(), lon.ravel(), t.ravel()
        if la.size == 1 and self.uniform_coefficients is not None:  # one point (an ODE step): no array overhead
            wn, we = self._point_mps(float(la[0]), float(lo[0]), float(tt[0]))
            return np.full(shape, wn), np.full(shape, we)
        if self.n_time == 1:
            wn, we = self.slice_mps(0, la, lo)
            return wn.reshape(shape), we.reshape(shape)
        # linear in time between the bracketing epochs, held beyond the ends: both epochs in one gather
        s = np.clip((tt - self.times_s[0]) / (self.times_s[1] - self.times_s[0]), 0, self.n_time - 1)
        k0 = np.minimum(np.floor(s), self.n_time - 2).astype(int)
        f = s - k0
        wn, we = self.slice_mps(np.concatenate([k0, k0 + 1]), np.tile(la, 2), np.tile(lo, 2))
        n = la.size
        return (((1 - f) * wn[:n] + f * wn[n:]).reshape(shape), ((1 - f) * we[:n] + f * we[n:]).reshape(shape))

    def bounds_rad(self):
        return (np.radians(self.lat_deg[0]), np.radians(self.lat_deg[-1]),
                np.radians(self.lon_deg[0]), np.radians(self.lon_deg[-1]))

    def max_speed_mps(self) -> float:
        return float(np.max(np.hypot(self.wind_north_mps, self.wind_east_mps)))

    def describe(self) -> str:
        extra = f"x{self.n_time} epochs" if self.n_time > 1 else ""
        if self.levels_m is not None:
            extra += f"x{self.levels_m.size} levels"
        if self.interpolated_from_m:
            extra += f" at levels {'/'.join(f'{z:g}' for z in self.interpolated_from_m)} m"
        return (f"{self.name} (grid {self.lat_deg.size}x{self.lon_deg.size}"
                f"{extra}, lat {self.lat_deg[0]:.4f}..{self.lat_deg[-1]:.4f}, "
                f"lon {self.lon_deg[0]:.4f}..{self.lon_deg[-1]:.4f} deg)")

    @classmethod
    def sample(cls, field: WindField, lat_deg, lon_deg, t_s: float = 0.0, name: str | None = None) -> "GridWind":
        """Sample any field on the grid ``lat_deg`` x ``lon_deg``."""
        la, lo = np.meshgrid(np.radians(lat_deg), np.radians(lon_deg), indexing="ij")
        wn, we = field.wind_mps(la, lo, t_s)
        return cls(np.asarray(lat_deg, float), np.asarray(lon_deg, float), wn, we,
                   valid_time_s=None, name=name or f"{field.name}-grid")


@dataclass(frozen=True)
class LinearFit:
    """W = a + b*lat + c*lon (lat, lon radians) fitted by least squares, with its R^2."""

    a: float
    b: float
    c: float
    r2: float
    mean_mps: float
    std_mps: float


def fit_linear(lat_rad, lon_rad, values_mps) -> LinearFit:
    """Least-squares plane through samples (the paper's curve fit, eqs. 26-27), with R^2.

    R^2 = 1 - SS_res / SS_tot; a field with no variance (SS_tot = 0) that the plane reproduces has R^2 = 1.
    """
    lat = np.asarray(lat_rad, float).ravel()
    lon = np.asarray(lon_rad, float).ravel()
    w = np.asarray(values_mps, float).ravel()
    if not (lat.size == lon.size == w.size) or w.size < 3:
        raise WindError(f"fit_linear: need >= 3 samples of equal length, got {lat.size}, {lon.size}, {w.size}")
    # centre the regressors: lat ~ 0.7 rad with a spread of 1e-3 makes the raw normal equations ill-conditioned
    lat0, lon0 = lat.mean(), lon.mean()
    A = np.column_stack([np.ones_like(lat), lat - lat0, lon - lon0])
    coef, *_ = np.linalg.lstsq(A, w, rcond=None)
    res = w - A @ coef
    ss_tot = float(np.sum((w - w.mean()) ** 2))
    ss_res = float(np.sum(res ** 2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else (1.0 if ss_res < 1e-20 else 0.0)
    a = coef[0] - coef[1] * lat0 - coef[2] * lon0
    return LinearFit(a=float(a), b=float(coef[1]), c=float(coef[2]), r2=r2,
                     mean_mps=float(w.mean()), std_mps=float(w.std()))
