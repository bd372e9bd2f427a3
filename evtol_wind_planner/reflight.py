"""A plan flown again in other winds: the members of an ensemble forecast (issue 21).

A plan is made in one field (the ensemble's nominal: :meth:`~evtol_wind_planner.ensemble.EnsembleWind.nominal`);
the aircraft is then told to follow its PATH - the ground track in 3-D (latitude, longitude, altitude) - and
its AIRSPEED SCHEDULE. :func:`fly` flies exactly that in every member of an ensemble at once (numpy,
vectorised over the members) and returns each member's time, air velocity and power at every sample
(:class:`Flights`). Nothing is optimised here: it is the plan's answer to "what if the wind is that member".

The path is cut into legs by the plan's phases (``Trajectory.phase_index`` indexes
:data:`~evtol_wind_planner.result.PHASES`; the cruise profile is one cruise leg):

* ``air`` (the cruise): flown by along-track distance s. The course is the track's tangent (a cubic spline
  of the Earth-centred unit vectors through the plan's samples, each interval cut into
  ``ensemble.track_subdivisions`` steps); the horizontal airspeed V(s) is the plan's, interpolated by
  along-track distance (PCHIP: no overshoot); the wind triangle gives the heading and the ground speed,
  v_g = sqrt(V^2 - W_cross^2) + W_along. **The schedule is by distance, not by time**: in another wind the
  aircraft reaches each point at another time, and what the plan decided - a faster airspeed through a
  headwind band, the slow-down before the descent - belongs to the place, as a flight-management system
  attaches speed constraints to waypoints; a schedule in time would put the speed-up where the aircraft
  happens to be at that minute. A member whose crosswind reaches the airspeed, or whose headwind leaves
  less than ``limits.min_along_track_speed_mps`` of ground speed, cannot fly the track: a named failure of
  that member (:attr:`Flights.failure`), never an exception.
* ``hold`` (takeoff and landing hover, vertical climb and descent): the position is held over the pad at
  the planned altitude and vertical speed, for the planned time; the horizontal air velocity is minus the
  member's wind there.
* ``ground`` (the climbing transition, the descent): these join zero ground speed over a pad to the cruise,
  where no airspeed schedule can hold the aircraft still in another wind. They fly the plan's own ground
  path in time, time-scaled by r = (the member's ground speed where the leg meets the cruise) / (the
  plan's there): positions x_m(t) = x_p(r t), so the ground speed is continuous with the cruise's at the
  junction and zero over the pad, the climb rate scales by r, and the air velocity is the ground velocity
  minus the member's wind.

Time advances by dt = 2 ds / (v_g,k + v_g,k+1) (the trapezoid in time: exact for a speed linear in time,
and finite where the ground speed is zero). A field with several epochs makes v_g depend on the time it is
reached: the discrete equations are solved by fixed-point iteration over the whole leg (every sample,
every member at once) to ``ensemble.time_tolerance_s``, and by a sample-by-sample march when that does
not converge. The wind is blended in height between the members' levels at each sample's altitude (as
:meth:`~evtol_wind_planner.wind.GridWind.at_altitude`) and linearly in time between epochs.

Power is :func:`~evtol_wind_planner.power.force_power_W` (eq. 10 momentum theory, the parasite drag
D = f q and the profile power of eq. 15) of the air velocity (v_N, v_E, V_z) and its rate of change in
the member's time (second-order finite differences within each leg): the along-track acceleration and
the turn the schedule and the crab-angle changes imply, as the cruise's eqs. 1-2 have them; with
``model.include_wind_rate_terms`` the rotors accelerate the ground velocity instead (the rate of the
member's wind along the flight is added). Energy is the trapezoid of P over the member's time.

Units: SI, radians inside; winds toward north/east (m/s); times UNIX s.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BSpline, CubicSpline, PchipInterpolator, make_interp_spline

from . import geodesy
from .atmosphere import density_expression
from .config import Config
from .ensemble import EnsembleWind
from .power import force_power_W
from .result import PHASES, PlanResult

__all__ = ["Leg", "Track", "MemberWinds", "Flights", "fly", "LEG_KINDS"]

#: how each phase of a full mission is flown in another wind (module docstring)
LEG_KINDS = {"takeoff_hover": "hold", "vertical_climb": "hold", "transition_climb": "ground", "cruise": "air",
             "descent": "ground", "vertical_descent": "hold", "landing_hover": "hold"}
#: a ground leg is time-scaled to the air leg after it (+1: the transition) or before it (-1: the descent)
GROUND_ANCHOR = {"transition_climb": +1, "descent": -1}
_MAX_TIME_ITERATIONS = 50      # fixed-point passes before the sample-by-sample march takes over


@dataclass(frozen=True)
class Leg:
    """One piece of the path, at its samples (K): positions (rad, m MSL), the along-track distance from the
    flight's start ``s_m``, the planned time from the leg's start ``tau_s``, and what the leg holds:
    ``air`` - the track's course and the airspeed schedule; ``ground`` - the plan's ground velocity and
    climb rate; ``hold`` - the planned climb rate over the pad."""

    kind: str                      # air | ground | hold
    phase: str
    lat_rad: np.ndarray
    lon_rad: np.ndarray
    altitude_m: np.ndarray
    s_m: np.ndarray
    tau_s: np.ndarray
    course_rad: np.ndarray         # air: the track's tangent; ground: the plan's ground course
    airspeed_mps: np.ndarray       # air: the schedule V(s), horizontal
    ground_speed_mps: np.ndarray   # the plan's horizontal ground speed
    climb: np.ndarray              # air: the path's slope dh/ds; ground, hold: the plan's V_z (m/s)
    anchor: int = 0                # ground: +1 scaled to the next leg's start, -1 to the previous leg's end

    @property
    def size(self) -> int:
        return int(self.lat_rad.size)


@dataclass(frozen=True)
class Track:
    """The path a plan tells the aircraft to follow, as legs (module docstring), departing at ``t0_s``."""

    legs: tuple
    t0_s: float
    planned_energy_J: float
    planned_duration_s: float

    @classmethod
    def from_plan(cls, result: PlanResult, config: Config) -> "Track":
        """The legs of ``result``'s trajectory (a plan with a trajectory; the cruise profile flies at the
        aircraft's cruise altitude). ``ensemble.track_subdivisions`` steps per interval of the air legs."""
        tr = result.trajectory
        if tr is None:
            raise ValueError(f"result {result.status}: no trajectory to fly")
        n_sub = config.planner.ensemble.track_subdivisions
        h = tr.altitude_m if tr.altitude_m is not None else np.full(tr.t_s.shape, config.aircraft.cruise_altitude_m)
        phase = tr.phase_index if tr.phase_index is not None else np.full(tr.t_s.shape, PHASES.index("cruise"))
        gn, ge = tr.ground_speed_mps * np.cos(tr.course_rad), tr.ground_speed_mps * np.sin(tr.course_rad)
        vz = tr.climb_rate_mps if tr.climb_rate_mps is not None else np.zeros(tr.t_s.shape)
        legs, s0 = [], 0.0
        for k in _runs(phase):
            name = PHASES[int(phase[k[0]])]
            kind = LEG_KINDS[name]
            lat, lon, hh, t = tr.lat_rad[k], tr.lon_rad[k], h[k], tr.t_s[k]
            ds = geodesy.distance_m(lat[:-1], lon[:-1], lat[1:], lon[1:], 0.5 * (hh[:-1] + hh[1:]))
            s = s0 + np.concatenate([[0.0], np.cumsum(ds)])
            if kind == "air":
                leg = _air_leg(name, lat, lon, hh, s, t - t[0], tr.airspeed_mps[k], tr.ground_speed_mps[k], n_sub)
            else:
                leg = Leg(kind, name, lat, lon, hh, s if kind == "ground" else np.full(s.shape, s0), t - t[0],
                          np.arctan2(ge[k], gn[k]), tr.airspeed_mps[k], np.hypot(gn[k], ge[k]), vz[k],
                          GROUND_ANCHOR.get(name, 0) if kind == "ground" else 0)
            legs.append(leg)
            s0 = float(leg.s_m[-1])
        for i, leg in enumerate(legs):   # a ground leg needs its air leg beside it
            j = i + leg.anchor
            if leg.kind == "ground" and not (0 <= j < len(legs) and legs[j].kind == "air"):
                raise ValueError(f"phase {leg.phase}: no cruise leg {'after' if leg.anchor > 0 else 'before'} it")
        energy = result.summary.energy_MJ * 1e6 if result.summary else float("nan")
        duration = result.summary.duration_s if result.summary else float("nan")
        return cls(tuple(legs), float(tr.t_s[0]), energy, duration)

    def concat(self, name: str) -> np.ndarray:
        return np.concatenate([getattr(leg, name) for leg in self.legs])

    @property
    def size(self) -> int:
        return sum(leg.size for leg in self.legs)


def _runs(phase: np.ndarray):
    """Index arrays of the consecutive runs of equal phase."""
    cut = np.flatnonzero(np.diff(phase)) + 1
    return np.split(np.arange(phase.size), cut)


def _air_leg(name, lat, lon, h, s, tau, V, vg, n_sub: int) -> Leg:
    """An air leg resampled: every interval between the plan's samples cut into ``n_sub`` steps; positions
    on a cubic spline of the unit vectors in s, the course its tangent, V(s) and h(s) by PCHIP."""
    keep = np.concatenate([[True], np.diff(s) > 0])      # a repeated sample has no length to fly
    lat, lon, h, s, tau, V, vg = (a[keep] for a in (lat, lon, h, s, tau, V, vg))
    if s.size < 2:
        raise ValueError(f"phase {name}: a track of {s.size} distinct sample(s) cannot be flown")
    f = np.arange(n_sub) / n_sub
    s_new = np.concatenate([s[:-1, None] + f * np.diff(s)[:, None], s[-1:, None]], axis=None)
    p = geodesy.unit_vector(lat, lon)
    spline = CubicSpline(s, p, axis=0) if s.size > 2 else None
    if spline is None:   # two samples: the great circle between them
        q = geodesy.unit_vector(*geodesy.intermediate_point(lat[0], lon[0], lat[1], lon[1], (s_new - s[0]) / (s[1] - s[0])))
        course = np.full(s_new.shape, geodesy.initial_course_rad(lat[0], lon[0], lat[1], lon[1]))
    else:
        q = spline(s_new)
        q /= np.linalg.norm(q, axis=-1, keepdims=True)
        dq = spline(s_new, 1)
    la, lo = geodesy.from_unit_vector(q)
    if spline is not None:
        north, east = geodesy.north_east_basis(la, lo)
        course = np.arctan2(np.sum(dq * east, -1), np.sum(dq * north, -1))
    ys = np.stack([h, tau, V, vg], axis=-1)               # by along-track distance, without overshoot
    hh, tau_new, V_new, vg_new = (PchipInterpolator(s, ys, axis=0)(s_new) if s.size > 2 else
                                  np.stack([np.interp(s_new, s, y) for y in ys.T], axis=-1)).T
    # the distance flown: along the resampled curve (the chords of the plan's samples are shorter than it)
    ds = geodesy.distance_m(la[:-1], lo[:-1], la[1:], lo[1:], 0.5 * (hh[:-1] + hh[1:]))
    s_flown = s[0] + np.concatenate([[0.0], np.cumsum(ds)])
    slope = np.gradient(hh, s_flown) if hh.size > 2 else np.full(hh.shape, (hh[-1] - hh[0]) / ds[0])
    return Leg("air", name, la, lo, hh, s_flown, tau_new, course, V_new, vg_new, slope)


# -- the members' winds at the path's samples -----------------------------------------------------------
_COEFFICIENTS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _coefficients(ens: EnsembleWind):
    """The members' spline coefficients, every member, epoch and level at once: the not-a-knot B-spline
    through the samples on the index grid, as :class:`~evtol_wind_planner.wind.GridWind` fits it (degree
    min(3, n - 1) per axis); (coefficients (n_lat, n_lon, 2, M, n_epoch, n_level), knots, degrees), cached
    per ensemble."""
    got = _COEFFICIENTS.get(ens)
    if got is not None:
        return got
    m0 = ens.members[0]
    n_lat, n_lon = m0.lat_deg.size, m0.lon_deg.size

    def samples(w):   # (n_t, [n_level,] n_lat, n_lon) -> (n_t, n_level, n_lat, n_lon)
        return w if w.ndim == 4 else w[:, None]
    W = np.stack([np.stack([samples(m.wind_north_mps) for m in ens.members]),
                  np.stack([samples(m.wind_east_mps) for m in ens.members])])      # (2, M, n_t, n_l, n_lat, n_lon)
    W = np.ascontiguousarray(np.moveaxis(W, (-2, -1), (0, 1)))                     # (n_lat, n_lon, 2, M, n_t, n_l)
    knots, degrees, inverse = [], [], []
    for n in (n_lat, n_lon):
        k = min(3, n - 1)
        t = make_interp_spline(np.arange(n, dtype=float), np.zeros(n), k=k).t
        # the interpolation conditions B(i) c = w at the grid indices, solved once for every right-hand side:
        # the inverse of the n x n collocation matrix as one matrix product (make_interp_spline's banded
        # solve per right-hand side took 20x longer for 31 members x 3 epochs on 57 x 57)
        inverse.append(np.linalg.inv(BSpline.design_matrix(np.arange(n, dtype=float), t, k).toarray()))
        knots.append(t)
        degrees.append(k)
    c = (inverse[0] @ W.reshape(n_lat, -1)).reshape(n_lat, n_lon, -1)              # along latitude
    c = (inverse[1] @ np.ascontiguousarray(c.transpose(1, 0, 2)).reshape(n_lon, -1))  # along longitude
    c = np.ascontiguousarray(c.reshape(n_lon, n_lat, -1).transpose(1, 0, 2)).reshape(W.shape)
    got = (c, tuple(knots), tuple(degrees))
    _COEFFICIENTS[ens] = got
    return got


def _design(x, knots, k, n):
    """(indices (K, k+1), weights (K, k+1)) of the B-spline basis at fractional indices ``x`` (clamped to
    the grid, as GridWind holds the field beyond its edges)."""
    B = BSpline.design_matrix(np.clip(x, 0.0, n - 1.0), knots, k)
    return B.indices.reshape(-1, k + 1), B.data.reshape(-1, k + 1)


class MemberWinds:
    """(W_N, W_E) of every member at the path's samples, tabulated per epoch: the positions and altitudes
    are those of the held path, so only the time at which a member reaches a sample remains free
    (:meth:`at`). ``table`` (2, M, n_epoch, K) m/s."""

    def __init__(self, ens: EnsembleWind, lat_rad, lon_rad, altitude_m, with_mean: bool = False):
        C, knots, (k1, k2) = _coefficients(ens)
        m0 = ens.members[0]
        lat0, dlat = math.radians(m0.lat_deg[0]), math.radians(m0.lat_deg[1] - m0.lat_deg[0])
        lon0, dlon = math.radians(m0.lon_deg[0]), math.radians(m0.lon_deg[1] - m0.lon_deg[0])
        ia, wa = _design((np.asarray(lat_rad) - lat0) / dlat, knots[0], k1, m0.lat_deg.size)
        ib, wb = _design((np.asarray(lon_rad) - lon0) / dlon, knots[1], k2, m0.lon_deg.size)
        blocks = C[ia[:, :, None], ib[:, None, :]]                       # (K, k1+1, k2+1, 2, M, n_t, n_l)
        v = np.einsum("kab,kabqmel->qmelk", wa[:, :, None] * wb[:, None, :], blocks, optimize=True)
        lw = _level_weights(ens.levels_m, np.asarray(altitude_m, float))  # (n_l, K)
        self.table = np.einsum("qmelk,lk->qmek", v, lw)
        if with_mean:   # the member mean as one more member: the spline is linear in the samples, so the mean
            #             of the members' splines is the spline of ensemble.mean()
            self.table = np.concatenate([self.table, self.table.mean(axis=1, keepdims=True)], axis=1)
        self.epochs_s = ens.epochs_s if (ens.epochs_s is not None and ens.epochs_s.size > 1) else None
        self.members = self.table.shape[1]

    @property
    def varies_in_time(self) -> bool:
        return self.epochs_s is not None

    def at(self, k, t_s):
        """(W_N, W_E) of each member at samples ``k`` (int or index array (K',)) and times ``t_s`` ((M,) or
        (M, K')): linear in time between epochs, held beyond the first and the last."""
        tab = self.table
        if self.epochs_s is None:
            sel = tab[:, :, 0, k]
            shape = np.broadcast_shapes(sel.shape[1:], np.shape(t_s))
            return np.broadcast_to(sel[0], shape), np.broadcast_to(sel[1], shape)
        e = self.epochs_s
        t = np.asarray(t_s, float)
        x = np.clip((np.nan_to_num(t, nan=e[0]) - e[0]) / (e[1] - e[0]), 0.0, e.size - 1.0)
        k0 = np.minimum(x.astype(int), e.size - 2)       # x >= 0: the cast floors
        f = np.where(np.isnan(t), np.nan, x - k0)         # an unknown time (a member that failed): NaN
        M, n_e, K = tab.shape[1:]
        m = np.arange(M).reshape((-1,) + (1,) * (x.ndim - 1))
        flat = (m * n_e + k0) * K + np.asarray(k)         # into (M, n_epoch, K), one gather per component
        out = []
        for q in (0, 1):
            v = tab[q].reshape(-1)
            a, b = v[flat], v[flat + K]
            out.append(a + f * (b - a))
        return out[0], out[1]


def _level_weights(levels_m, h):
    """(n_level, K) weights: linear in height between the bracketing levels, the nearest beyond the ends."""
    if levels_m is None or np.size(levels_m) == 1:
        return np.ones((1, h.size))
    z = np.asarray(levels_m, float)
    x = np.interp(h, z, np.arange(z.size, dtype=float))               # fractional level index, clamped
    k0 = np.minimum(np.floor(x).astype(int), z.size - 2)
    f = x - k0
    w = np.zeros((z.size, h.size))
    w[k0, np.arange(h.size)] = 1.0 - f
    w[k0 + 1, np.arange(h.size)] += f
    return w


# -- the flights ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Flights:
    """Every member's flight of one track, (M, K) arrays over the track's samples (legs concatenated; a
    junction sample appears in both legs at the same time): time ``t_s``, air velocity ``air_mps`` (3, M,
    K: north, east, up), power ``power_W``, cumulative energy ``energy_cum_J``; the along-track distance
    ``s_m`` (K); ``failure[m]`` why member m cannot fly the track ("" when it can; then its arrays are
    NaN from the failure on)."""

    track: Track
    t_s: np.ndarray
    air_mps: np.ndarray
    power_W: np.ndarray
    energy_cum_J: np.ndarray
    s_m: np.ndarray
    failure: tuple

    @property
    def flown(self) -> np.ndarray:
        return np.array([not f for f in self.failure])

    @property
    def energy_J(self) -> np.ndarray:
        """(M,) energy of each member's flight; +inf for a member that cannot fly the track."""
        return np.where(self.flown, self.energy_cum_J[:, -1], np.inf)

    @property
    def duration_s(self) -> np.ndarray:
        """(M,) flight time of each member; +inf for a member that cannot fly the track."""
        return np.where(self.flown, self.t_s[:, -1] - self.t_s[:, 0], np.inf)

    @property
    def max_power_W(self) -> np.ndarray:
        return np.where(self.flown, np.nanmax(self.power_W, axis=1), np.nan)


def fly(track: Track, ens: EnsembleWind, config: Config, with_mean: bool = False) -> Flights:
    """Fly ``track`` in every member of ``ens`` (module docstring) - and, ``with_mean``, in the member mean
    (:meth:`~evtol_wind_planner.ensemble.EnsembleWind.mean`) as the last of M + 1 flights; failures are named
    per member."""
    lat, lon, h = track.concat("lat_rad"), track.concat("lon_rad"), track.concat("altitude_m")
    winds = MemberWinds(ens, lat, lon, h, with_mean)
    M = winds.members
    ev = config.planner.ensemble
    v_min = config.planner.limits.min_along_track_speed_mps
    failure = [""] * M
    offsets = np.cumsum([0] + [leg.size for leg in track.legs])
    t = np.full((M, track.size), np.nan)
    air = np.full((3, M, track.size), np.nan)
    t_start = np.full(M, track.t0_s)
    solved: dict[int, tuple] = {}      # air legs flown: leg index -> (t (M, K), ground speed (M, K))

    def fly_air(i, start):
        if i not in solved:
            solved[i] = _fly_air(track.legs[i], offsets[i], winds, start, v_min, ev.time_tolerance_s, failure)
        return solved[i]

    for i, leg in enumerate(track.legs):
        sl = slice(offsets[i], offsets[i + 1])
        idx = np.arange(offsets[i], offsets[i + 1])
        if leg.kind == "hold":
            tt = t_start[:, None] + leg.tau_s[None, :]
            wn, we = winds.at(idx, tt)
            air[:, :, sl] = np.stack([-wn, -we, np.broadcast_to(leg.climb, wn.shape)])
        elif leg.kind == "air":
            tt, vg = fly_air(i, t_start)
            wn, we = winds.at(idx, tt)
            air[:, :, sl] = np.stack([vg * np.cos(leg.course_rad) - wn, vg * np.sin(leg.course_rad) - we,
                                      vg * leg.climb])
        else:
            r, tt = _ground_scale(leg, i, track, offsets, winds, t_start, fly_air, solved)
            wn, we = winds.at(idx, tt)
            g = r[:, None] * leg.ground_speed_mps[None, :]
            air[:, :, sl] = np.stack([g * np.cos(leg.course_rad) - wn, g * np.sin(leg.course_rad) - we,
                                      r[:, None] * leg.climb[None, :]])
        t[:, sl] = tt
        t_start = tt[:, -1]
    power = _power(track, offsets, t, air, winds, config)
    p_max = config.aircraft.max_power_W * (1.0 + ev.max_power_excess)
    s = track.concat("s_m")
    for m in range(M):
        if not failure[m] and np.nanmax(power[m]) > p_max:
            k = int(np.nanargmax(power[m]))
            failure[m] = (f"needs {power[m, k] / 1e3:.1f} kW > P_max {config.aircraft.max_power_W / 1e3:.1f} kW "
                          f"(+{ev.max_power_excess:.0%}) at {s[k] / 1e3:.2f} km along the track")
    dE = 0.5 * (power[:, 1:] + power[:, :-1]) * np.diff(t, axis=1)
    energy = np.concatenate([np.zeros((M, 1)), np.cumsum(dE, axis=1)], axis=1)
    bad = np.array([bool(f) for f in failure])
    for a in (t, power, energy):
        a[bad] = np.nan
    air[:, bad] = np.nan
    return Flights(track, t, air, power, energy, s, tuple(failure))


def _fly_air(leg: Leg, offset: int, winds: MemberWinds, t_start, v_min: float, tol_s: float, failure: list):
    """(t (M, K), ground speed (M, K)) along an air leg: the wind triangle at every sample, time by the
    trapezoid in time; a member that cannot fly it is named in ``failure``."""
    idx = np.arange(offset, offset + leg.size)
    ds = np.diff(leg.s_m)
    V, chi = leg.airspeed_mps, leg.course_rad

    def speeds(tt, k=slice(None)):
        wn, we = winds.at(idx[k], tt)
        c, s = np.cos(chi[k]), np.sin(chi[k])
        w_along, w_cross = wn * c + we * s, -wn * s + we * c
        return np.sqrt(np.maximum(V[k] ** 2 - w_cross ** 2, 0.0)) + w_along, w_along, w_cross

    def times(vg):
        safe = np.where(vg >= v_min, vg, np.nan)
        dt = 2.0 * ds / (safe[:, 1:] + safe[:, :-1])
        return t_start[:, None] + np.concatenate([np.zeros((vg.shape[0], 1)), np.cumsum(dt, axis=1)], axis=1)

    tt = t_start[:, None] + leg.tau_s[None, :]            # the plan's timing as the first guess
    vg, wa, wc = speeds(tt)
    if winds.varies_in_time:
        for _ in range(_MAX_TIME_ITERATIONS):
            new = times(vg)
            new = np.where(np.isfinite(new), new, tt)          # a member that fails keeps its last times
            change = float(np.max(np.abs(new - tt), initial=0.0))
            tt = new
            vg, wa, wc = speeds(tt)
            if change <= tol_s:
                break
        else:
            tt = _march(ds, t_start, v_min, speeds)
            vg, wa, wc = speeds(tt)
    tt = times(vg)
    for m in range(vg.shape[0]):
        if failure[m]:
            continue
        cross = np.abs(wc[m]) >= V
        slow = ~cross & ~(vg[m] >= v_min)
        if cross.any() or slow.any():
            k = int(np.argmax(cross | slow))
            where = f"at {leg.s_m[k] / 1e3:.2f} km along the track"
            failure[m] = (f"crosswind {abs(wc[m, k]):.2f} m/s reaches the airspeed {V[k]:.2f} m/s {where}"
                          if cross[k] else
                          f"headwind {-wa[m, k]:.2f} m/s leaves a ground speed of {vg[m, k]:.2f} m/s (below "
                          f"limits.min_along_track_speed_mps {v_min:g}) at airspeed {V[k]:.2f} m/s {where}")
    return tt, vg


def _march(ds, t_start, v_min, speeds):
    """The same discrete equations marched sample by sample (predictor, corrector), every member at once:
    the fallback when the fixed-point iteration does not converge."""
    M, K = t_start.size, ds.size + 1
    tt = np.empty((M, K))
    tt[:, 0] = t_start
    ok = lambda v: np.where(v >= v_min, v, np.nan)  # noqa: E731
    v0 = ok(speeds(tt[:, :1], slice(0, 1))[0][:, 0])
    for k in range(K - 1):
        col = slice(k + 1, k + 2)
        pred = np.nan_to_num(tt[:, k] + ds[k] / v0, nan=tt[:, k])
        v1 = ok(speeds(pred[:, None], col)[0][:, 0])
        tt[:, k + 1] = np.nan_to_num(tt[:, k] + 2.0 * ds[k] / (v0 + v1), nan=tt[:, k])
        v0 = ok(speeds(tt[:, col], col)[0][:, 0])
    return tt


def _ground_scale(leg: Leg, i: int, track: Track, offsets, winds, t_start, fly_air, solved):
    """(r (M,), times (M, K)) of a ground leg: its time scale r = the member's ground speed where the leg
    meets its air leg over the plan's, and its samples' times tau / r after ``t_start``."""
    j = i + leg.anchor
    plan_speed = leg.ground_speed_mps[-1] if leg.anchor > 0 else leg.ground_speed_mps[0]
    if plan_speed <= 0:
        raise ValueError(f"phase {leg.phase}: no ground speed where it meets the cruise")
    if leg.anchor < 0:         # the descent: the cruise before it is flown
        r = solved[j][1][:, -1] / plan_speed
    else:                      # the transition: the cruise after it starts when it ends (fixed point in r)
        r = np.ones(t_start.size)
        for _ in range(3):
            t_end = t_start + leg.tau_s[-1] / np.where(r > 0, r, np.nan)
            t_end = np.where(np.isfinite(t_end), t_end, t_start + leg.tau_s[-1])
            wn, we = winds.at(offsets[j], t_end)
            nxt = track.legs[j]
            chi, V = nxt.course_rad[0], nxt.airspeed_mps[0]
            wc = -wn * np.sin(chi) + we * np.cos(chi)
            r = (np.sqrt(np.maximum(V ** 2 - wc ** 2, 0.0)) + wn * np.cos(chi) + we * np.sin(chi)) / plan_speed
    r_safe = np.where(r > 0, r, np.nan)
    tt = t_start[:, None] + leg.tau_s[None, :] / r_safe[:, None]
    return np.where(np.isfinite(r), r, np.nan), np.where(np.isfinite(tt), tt, t_start[:, None] + leg.tau_s[None, :])


def _power(track: Track, offsets, t, air, winds: MemberWinds, config: Config):
    """(M, K) power of every member's flight: force_power_W of the air velocity and its rate of change in
    the member's time within each leg (with the wind-rate terms: of the ground velocity)."""
    acc = np.full_like(air, np.nan)
    rates = config.planner.model.include_wind_rate_terms
    for i in range(len(track.legs)):
        sl = slice(offsets[i], offsets[i + 1])
        a = _ddt(air[:, :, sl], t[:, sl])
        if rates:
            idx = np.arange(offsets[i], offsets[i + 1])
            wn, we = winds.at(idx, t[:, sl])
            a[0] += _ddt(wn[None], t[:, sl])[0]
            a[1] += _ddt(we[None], t[:, sl])[0]
        acc[:, :, sl] = a
    rho = density_expression(track.concat("altitude_m"))[None, :]
    with np.errstate(invalid="ignore"):
        terms, _ = force_power_W(air[0], air[1], air[2], acc[0], acc[1], acc[2], rho, config.aircraft)
    return np.asarray(terms.total_W, float)


def _ddt(f, t):
    """d f / d t along the last axis of ``f`` (..., M, K) at the times ``t`` (M, K): second-order central
    differences inside, second-order one-sided at the ends (numpy.gradient's edge_order=2 on a
    non-uniform grid, per member); zero for a single sample."""
    K = t.shape[-1]
    out = np.zeros_like(f)
    if K < 2:
        return out
    if K == 2:
        out[...] = ((f[..., 1] - f[..., 0]) / (t[:, 1] - t[:, 0]))[..., None]
        return out
    h1, h2 = t[:, 1:-1] - t[:, :-2], t[:, 2:] - t[:, 1:-1]
    out[..., 1:-1] = (h1 ** 2 * f[..., 2:] - h2 ** 2 * f[..., :-2] + (h2 ** 2 - h1 ** 2) * f[..., 1:-1]) / (
        h1 * h2 * (h1 + h2))
    for end, (i0, i1, i2) in ((0, (0, 1, 2)), (-1, (-1, -2, -3))):
        a, b = t[:, i1] - t[:, i0], t[:, i2] - t[:, i1]
        # the derivative at i0 of the parabola through i0, i1, i2
        c0 = -(2 * a + b) / (a * (a + b))
        c1 = (a + b) / (a * b)
        c2 = -a / (b * (a + b))
        out[..., end] = c0 * f[..., i0] + c1 * f[..., i1] + c2 * f[..., i2]
    return out
