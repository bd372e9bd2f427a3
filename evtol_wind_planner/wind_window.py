"""A gridded wind as the NLP sees it: a fixed-size, route-aligned window resampled at solve time.

Why. Handing IPOPT the whole grid (all B-spline coefficients as parameters, CasADi's MX ``bspline`` as a
call node) made a plan's cost grow with the grid: 54 ms at 13 x 13, 4.6 s at 201 x 201 against 7-11 ms in
the analytic field (issue 10). A route only ever reaches a corridor around its great circle, so the NLP
gets exactly that: a window of ``along_points`` x ``cross_points`` coefficients of a *uniform* cubic
B-spline, aligned with the route (along-track from ``along_margin`` route lengths before the origin to as
far beyond the destination, cross-track +- ``half_width`` route lengths), at ``epochs`` time slices (the
field's own epochs around the flight; 1 for a static field). Its structure - the key of the built NLP -
does not depend on the grid's size or position, so one NLP serves every forecast and every route of the
same kind; only the parameter vector changes.

Evaluation is pure SX, inlined into the NLP: the window coordinates (u_a, u_c) are an affine map of (lat,
lon) (its 6 coefficients are parameters, so the map carries the route's frame), and the wind is
b(u_a)^T C_k b(u_c) with b the vector of uniform cubic B-spline basis functions and C_k the slice's
coefficients. The basis is written with one-sided truncated powers on a clamped argument, C2 everywhere
and exact under automatic differentiation (no |x| whose second derivative vanishes at a knot). Slices are
blended linearly in time between their epochs and held beyond the ends, as :class:`~.wind.GridWind` does.

Resampling is a least-squares fit (a fixed linear map per window size) to the grid's own spline sampled
``oversample`` times per coefficient spacing; it reproduces fields linear in (lat, lon) exactly, so a plan in
a sampled linear field equals the analytic plan. The re-simulation of every plan flies the *original*
field, so the window's approximation is checked on every plan; a path that presses on the window's edge is
re-solved in a wider window (:meth:`RouteWindow.outgrown`, used by the planner).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
import casadi as ca
import numpy as np

from . import geodesy
from .splines import bspline_basis, fit_operator, to_truncated_power, truncated_power_basis
from .wind import GridWind, WindField

__all__ = ["RouteWindow", "WindowGeometry", "route_window", "grid_crop"]


@dataclass(frozen=True)
class WindowGeometry:
    """Where a window lies: the route's frame and the window's extent (route lengths), its epochs."""

    lat_o: float                 # rad, the origin
    lon_o: float
    L: float                     # rad, the route's central angle (the OCP's position scale)
    dest_xi: tuple               # the destination in the OCP's scaled coordinates (xi_n, xi_e)
    along_margin: float          # route lengths before the origin and beyond the destination
    half_width: float            # route lengths either side of the track
    epochs_s: tuple              # the slices' epochs (UNIX s); () for a static field
    epoch_indices: tuple = ()    # their indices in the source field

    @property
    def _frame(self):
        d = np.asarray(self.dest_xi, float)
        D = float(np.hypot(*d))
        ea = d / D
        return D, ea, np.array([-ea[1], ea[0]])

    def to_xi(self, a, c):
        """Scaled OCP coordinates of along/cross-track positions (route lengths)."""
        D, ea, ec = self._frame
        return D * (a * ea[0] + c * ec[0]), D * (a * ea[1] + c * ec[1])

    def to_latlon(self, a, c):
        xn, xe = self.to_xi(np.asarray(a, float), np.asarray(c, float))
        return self.lat_o + self.L * xn, self.lon_o + self.L * xe / math.cos(self.lat_o)

    def along_cross(self, lat, lon):
        """(along, cross) in route lengths of positions (rad)."""
        xn, xe = geodesy.scale_position(lat, lon, self.lat_o, self.lon_o, self.L)
        return geodesy.along_cross(xn, xe, self.dest_xi)

    def affine(self, n_a: int, n_c: int) -> np.ndarray:
        """[M_aa, M_ao, b_a, M_ca, M_co, b_c]: u_a = M_aa lat + M_ao lon + b_a (index coordinates)."""
        D, ea, ec = self._frame
        h_a = (1 + 2 * self.along_margin) / (n_a - 3)
        h_c = 2 * self.half_width / (n_c - 3)
        k_n, k_e = 1.0 / self.L, math.cos(self.lat_o) / self.L   # xi per rad of lat, lon
        out = []
        for e, lo_edge, h in ((ea, -self.along_margin, h_a), (ec, -self.half_width, h_c)):
            m_lat, m_lon = e[0] * k_n / (D * h), e[1] * k_e / (D * h)
            out += [m_lat, m_lon, 1.0 - lo_edge / h - m_lat * self.lat_o - m_lon * self.lon_o]
        return np.asarray(out)


class RouteWindow(WindField):
    """The window as a wind field: structure (n_a, n_c, n_k), geometry and coefficients in the parameters.

    Parameter layout: the affine map (6), the slices' epochs (n_k), then the coefficients of W_N and W_E
    per slice, each (n_a x n_c) row-major.
    """

    kind = "window"

    def __init__(self, n_a: int, n_c: int, n_k: int, params: np.ndarray | None = None,
                 geometry: WindowGeometry | None = None, source: GridWind | None = None,
                 truncated_power: bool = True):
        if n_a < 4 or n_c < 4 or n_k < 1:
            raise ValueError(f"window size {n_a} x {n_c} x {n_k}: need >= 4 x 4 coefficients and >= 1 epoch")
        self.n_a, self.n_c, self.n_k = int(n_a), int(n_c), int(n_k)
        # coefficients in the truncated-power basis (the route window: few coefficients, cheap basis) or
        # in the B-spline basis (a crop of a grid's own spline: many coefficients, well conditioned)
        self.truncated_power = bool(truncated_power)
        self.n_params = 6 + self.n_k + 2 * self.n_k * self.n_a * self.n_c
        self._p = np.zeros(self.n_params) if params is None else np.asarray(params, float)
        self.geometry = geometry
        self.source = source
        self.name = f"window({source.name if source is not None else 'template'})"

    @property
    def varies_in_time(self) -> bool:  # type: ignore[override]
        return self.n_k > 1

    def structure_key(self) -> tuple:
        return ("window", self.n_a, self.n_c, self.n_k, "tp" if self.truncated_power else "bspline")

    def parameter_vector(self) -> np.ndarray:
        return self._p

    def symbolic(self, lat, lon, t, p):
        na, nc, nk = self.n_a, self.n_c, self.n_k
        # clamped to the window's complete span [1, n-2]: beyond it the field is held (and the planner
        # widens the window when the path gets near an edge)
        ua = ca.fmin(ca.fmax(p[0] * lat + p[1] * lon + p[2], 1), na - 2)
        uc = ca.fmin(ca.fmax(p[3] * lat + p[4] * lon + p[5], 1), nc - 2)
        basis = truncated_power_basis if self.truncated_power else bspline_basis
        ba = ca.vertcat(*basis(ua, na))
        bc = ca.vertcat(*basis(uc, nc))
        off = 6 + nk
        m = na * nc

        def value(q, k):
            C = ca.reshape(p[off + (q * nk + k) * m: off + (q * nk + k + 1) * m], nc, na).T   # (na, nc)
            return ca.dot(ba, ca.mtimes(C, bc))

        out = []
        for q in (0, 1):
            v = [value(q, k) for k in range(nk)]
            w = v[0]
            for k in range(nk - 1):   # piecewise linear in time between the slices, held beyond the ends
                t0, t1 = p[6 + k], p[6 + k + 1]
                w += (v[k + 1] - v[k]) * ca.fmin(ca.fmax((t - t0) / (t1 - t0), 0), 1)
            out.append(w)
        return out[0], out[1]

    def bounds_rad(self):
        return None if self.source is None else self.source.bounds_rad()

    def max_speed_mps(self) -> float:
        return self.source.max_speed_mps() if self.source is not None else float("nan")

    def describe(self) -> str:
        g = self.geometry
        extra = "" if g is None else f", half width {g.half_width:g}, margin {g.along_margin:g} route lengths"
        return f"{self.name}: {self.n_a}x{self.n_c}x{self.n_k} window{extra}"

    # -- the planner's edge check --------------------------------------------------------------------
    def outgrown(self, lat, lon, edge_fraction: float) -> tuple[str, float, float]:
        """Why a path (rad) outgrows the window ('' if it does not): a sample beyond ``edge_fraction`` of
        the cross-track half width, or beyond that fraction of the along-track margin; with the path's
        largest cross-track offset and along-track overshoot (route lengths)."""
        g = self.geometry
        a, c = g.along_cross(lat, lon)
        c_max = float(np.max(np.abs(c)))
        beyond = float(max(-np.min(a), np.max(a) - 1.0, 0.0))
        why = []
        if c_max > edge_fraction * g.half_width:
            why.append(f"cross-track {c_max:.3f} of half width {g.half_width:g} route lengths")
        if beyond > edge_fraction * g.along_margin:
            why.append(f"along-track {beyond:.3f} beyond an end point, margin {g.along_margin:g} route lengths")
        return "; ".join(why), c_max, beyond


def select_epochs(source: GridWind, t0_s: float, span_s: float, n_min: int) -> tuple[tuple, tuple]:
    """Indices and epochs of the source's epochs that bracket [t0, t0 + span]: at least ``n_min`` slices
    (padded with the last epoch one second apart: no change, so held), more if the flight spans more."""
    if source.n_time == 1:
        return (0,), ()
    times = source.times_s
    i0 = int(np.clip(np.searchsorted(times, t0_s, side="right") - 1, 0, times.size - 1))
    i1 = int(np.clip(np.searchsorted(times, t0_s + span_s, side="left"), 0, times.size - 1))
    idx = list(range(i0, max(i1, i0) + 1))
    while len(idx) < n_min and idx[0] > 0 and idx[-1] == times.size - 1:
        idx.insert(0, idx[0] - 1)   # at the end of the forecast: widen backwards
    while len(idx) < n_min and idx[-1] < times.size - 1:
        idx.append(idx[-1] + 1)
    eps = [float(times[i]) for i in idx]
    while len(idx) < n_min:         # a forecast with fewer epochs than slices
        idx.append(idx[-1])
        eps.append(eps[-1] + 1.0)
    return tuple(idx), tuple(eps)


def route_window(source: GridWind, mission, span_s: float, along_points: int, cross_points: int,
                 min_epochs: int, along_margin: float, half_width: float, oversample: int) -> RouteWindow:
    """The window of ``source`` for ``mission``, resampled from the source's spline."""
    xi = mission.scale_position(mission.destination_lat, mission.destination_lon)
    idx, eps = select_epochs(source, mission.departure_time_s, span_s, min_epochs if source.n_time > 1 else 1)
    g = WindowGeometry(mission.origin_lat, mission.origin_lon, mission.central_angle_rad(),
                       (float(xi[0]), float(xi[1])), along_margin, half_width, eps, idx)
    na, nc, nk = along_points, cross_points, len(idx)
    ua, Pa = fit_operator(na, oversample)
    uc, Pc = fit_operator(nc, oversample)
    h_a = (1 + 2 * along_margin) / (na - 3)
    h_c = 2 * half_width / (nc - 3)
    A, Cc = np.meshgrid(-along_margin + (ua - 1) * h_a, -half_width + (uc - 1) * h_c, indexing="ij")
    lat, lon = g.to_latlon(A.ravel(), Cc.ravel())
    Pa, Pc = to_truncated_power(na) @ Pa, to_truncated_power(nc) @ Pc
    coefs = np.empty((2, nk, na, nc))
    for k, i in enumerate(idx):
        wn, we = source.slice_mps(i, lat, lon)
        for q, w in enumerate((wn, we)):
            coefs[q, k] = Pa @ w.reshape(ua.size, uc.size) @ Pc.T
    params = np.concatenate([g.affine(na, nc), np.asarray(eps if eps else (0.0,), float)[:nk], coefs.ravel()])
    return RouteWindow(na, nc, nk, params, g, source)


def _bucket(m: int, smallest: int) -> int:
    """The block size for ``m`` coefficients: ``smallest`` x 2^k or x 1.5 x 2^k (8, 12, 16, 24, 32, 48, ... for
    4): jittered routes land in the same few shapes, so the re-simulator (built per shape) is reused."""
    size = 2 * smallest
    while size < m:
        size = size * 3 // 2 if (size & (size - 1)) == 0 else size * 4 // 3
    return size


def grid_crop(source: GridWind, lat_rad, lon_rad, t0_s: float, t1_s: float, round_to: int = 4,
              margin_cells: int = 1) -> RouteWindow | None:
    """The *original* field where a path (rad) goes, as a pure-SX window on the grid's own axes.

    A block of :attr:`GridWind.uniform_coefficients` covering the path's bounding box (plus
    ``margin_cells``) and the epochs bracketing [t0, t1]: it evaluates to the source's spline there (to
    rounding), at a cost that depends on the block, not on the grid. The block's shape is rounded up
    (:func:`_bucket`: few shapes, few re-simulators built). None when the grid has an axis of
    fewer than 4 points."""
    D = source.uniform_coefficients
    if D is None:
        return None
    n_lat, n_lon = source.shape[1:]
    lat0, lon0 = math.radians(source.lat_deg[0]), math.radians(source.lon_deg[0])
    dlat = math.radians(source.lat_deg[1] - source.lat_deg[0])
    dlon = math.radians(source.lon_deg[1] - source.lon_deg[0])
    affine, start = [], []
    for lo_rad, hi_rad, x0, dx, n, col in ((np.min(lat_rad), np.max(lat_rad), lat0, dlat, n_lat, 0),
                                           (np.min(lon_rad), np.max(lon_rad), lon0, dlon, n_lon, 1)):
        u_lo = np.clip(math.floor((lo_rad - x0) / dx) - margin_cells, 0, n - 1)
        u_hi = np.clip(math.ceil((hi_rad - x0) / dx) + margin_cells, 0, n - 1)
        m = min(n + 2, _bucket(u_hi - u_lo + 3, round_to))   # complete on [r0, r0 + m - 3]
        r0 = int(np.clip(u_lo, 0, n + 2 - m))
        start.append((r0, m))
        a = [0.0, 0.0, 1.0 - r0 - x0 / dx]
        a[col] = 1.0 / dx
        affine += a
    (r0, ma), (c0, mc) = start
    idx, eps = select_epochs(source, t0_s, max(t1_s - t0_s, 0.0), 1)
    block = D[:, list(idx), r0:r0 + ma, c0:c0 + mc]
    params = np.concatenate([affine, np.asarray(eps if eps else (0.0,), float)[:len(idx)], block.ravel()])
    return RouteWindow(ma, mc, len(idx), params, None, source, truncated_power=False)
