"""``profile: full`` - vertiport to vertiport as one multiphase NLP.

Phases (:data:`PHASES`): takeoff hover at the origin pad, vertical climb to the configured height above
it, climbing transition to the cruise altitude, cruise (the paper's problem: fixed or free speed,
wind-optimal or great-circle), descent to the configured height above the destination pad, vertical
descent and landing hover. Every phase has the same point-mass model - states position (scaled as in
:mod:`evtol_wind_planner.ocp`), the horizontal air velocity (v_N, v_E), altitude h, vertical airspeed V_z;
controls the air-relative accelerations a_N, a_E and dV_z/dt - and the same power model
(:func:`evtol_wind_planner.power.force_power_W`: climb, descent and hover from eq. 10 with alpha including the
flight-path angle). Cartesian, not heading and airspeed: over a pad the air velocity is minus the wind, which
points backwards along a tailwind route, and a heading state had to turn 180 deg through zero airspeed in
the transition (the paper's tailwind routes failed the re-simulation). The phases differ only in their bounds
and rows: the hover and vertical phases hold the position over the pad, the cruise holds V_z = 0 and
|v_h| = V_ref (speed=fixed) or the cruise-only problem's airspeed, acceleration and turn-rate limits; outside
the cruise the thrust's tilt from the vertical is limited instead of the bank (near hover there is no air
velocity to bank about). Each phase is transcribed by the configured Hermite-Simpson scheme with its own mesh
and its own free duration (within configured bounds); the phases are linked by continuity of all six states
and of time (each phase starts when the previous ends), and the sum of the phases' energies is minimised as
ONE NLP.

With ``speed=free`` the cruise airspeed is free at the cruise ends (the transitions carry it), so the
cruise-only artefact - V pinned to V_cruise at both ends - is gone. With ``speed=fixed`` the transitions
accelerate to V_ref and decelerate from it, never faster (:meth:`MissionNlp.g_bounds`).

Keep-out zones (:func:`plan_full_mission`): the zones the cruise altitude meets are rows of the climbing
transition, the cruise and the descent (the cruise profile's :func:`evtol_wind_planner.ocp.zone_rows`), one
solve per candidate way around; every plan's track is checked in 3-D.

Vortex-ring state: every phase carries the path constraint
:func:`evtol_wind_planner.power.vrs_descent_margin_mps` >= 0 (configured limits; see planner.yaml).

Cruise altitude: ``fixed`` (the aircraft's cruise_altitude_m) or ``optimal`` in the configured band: for a
field without levels the cruise altitude is a free variable of the same NLP (only the density depends on
it); for a field with levels (``WindField.levels_m``) each level inside the band (and the band's ends) is
solved with the wind of :meth:`WindField.at_altitude` and the cheapest mission wins.

Wind per phase: the pad phases see ``wind.at_altitude(pad elevation)``, the cruise
``wind.at_altitude(cruise altitude)``, the climbing transition and the descent the field piecewise linear in
height through the pad's height, every level of the field in between and the cruise altitude
(:class:`HeightBlend`; the field's own definition between its levels). With ``model.include_wind_rate_terms``
the rotors accelerate the ground velocity v + W: F = m (a + dW/dt) + D v / |v| + m g e_up, dW/dt the wind's
total rate along the flight (in time, lat, lon and, in a blend, height) - the eqs. 1-2 terms the cruise
profile has; off by default, as the paper sets them to zero.

Re-simulation (:class:`MissionResimulator`): the rotor force (north, east, up) rebuilt from the reported T,
theta, phi and heading is interpolated per phase and Newton's law for the air-relative velocity in Cartesian
north/east/up components, m dv/dt = F - D - m g e_up (- m dW/dt with the wind-rate terms), is integrated
by CVODES with the positions and the energy; the 3-D miss at the destination pad and the energy difference
are checked against the same tolerances as the cruise.

Gridded winds: the NLP sees the cruise's route window (:mod:`evtol_wind_planner.wind_window`) at each
phase's height, the re-simulation flies the grid itself; a path pressing on the window's edge is re-solved
in a wider window (as the cruise profile does), a warning after ``wind_window.max_widenings``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import geodesy
from .atmosphere import STANDARD_GRAVITY_MPS2, density_expression
from .baseline import fly_great_circle
from .battery import apply as apply_battery
from .battery import assess
from .config import Config
from .airspace import CIRCLE_PARAMS, PIECE_PARAMS, MissionAirspace
from .ocp import ACCEL_REF_MPS2, P, P_REF_W, CruiseOcp, earth_centred, great_circle_rows, zone_rows
from .power import (CASADI, FLIGHT_NEWTON_STEPS, NLP_FLIGHT_NEWTON_STEPS, force_power_W, heading_frame_trim,
                    hover_induced_velocity_mps, power_terms, trim_force_N, vrs_descent_margin_mps)
from .result import PlanResult, Summary, Trajectory, track_length_m
from .simulate import piecewise_lagrange
from .solver import IPOPT_STATUS, Z_BOUNDS
from .transcription import HermiteSimpson
from .wind import GridWind, WindField
from .wind_window import grid_crop

PHASES = ("takeoff_hover", "vertical_climb", "transition_climb", "cruise", "descent", "vertical_descent",
          "landing_hover")
PAD_PHASES = ("takeoff_hover", "vertical_climb", "vertical_descent", "landing_hover")
CRUISE = PHASES.index("cruise")
ZONE_PHASES = ("transition_climb", "cruise", "descent")   # with keep-out zone rows (the others hover or climb
#   vertically over a pad)
BLEND_PHASES = ("transition_climb", "descent")   # their wind: piecewise linear in height, pad to cruise (HeightBlend)
H_REF_M = 1000.0      # altitude scale: x[4] = h / H_REF
VZ_REF_MPS = 5.0      # vertical-speed scale
# IPOPT relaxes every bound by 1e-8 by default; the pad phases' position hold then cannot be met to
# better than 1e-8 (V_h may dip below 0) and IPOPT stalls at "acceptable". Exact bounds converge.
EXTRA_IPOPT = {"bound_relax_factor": 0.0}
NX, NU = 6, 3
SPEED_ROW = 3      # the path row of |v_h|^2 (PhaseOcp: P/Pmax, tilt, VRS, speed, acceleration, ...)
DURATION_PULL = 1e-7    # objective units per t_ref of a transition phase (see MissionNlp)
HOVER_HEADING_MPS = 0.1   # below this horizontal airspeed the reported heading is held (see _heading_and_trim)
OUTPUT_NAMES = ("lat", "lon", "van", "vae", "h", "vz", "an", "ae", "az", "wn", "we", "Fn", "Fe", "Fu",
                "p_induced", "p_parasite", "p_profile", "t")


@dataclass(frozen=True)
class HeightBlend:
    """The wind of a climbing or descending phase: piecewise linear in height h through ``fields`` at the
    ascending ``heights_m`` (the pad's height, every level of the forecast strictly between, the cruise
    altitude), held beyond the ends - a multi-level field's own definition (``GridWind.at_altitude`` is linear
    between its levels). A field without levels is the same at every knot (no change); with two knots it is
    the straight line between the pad's and the cruise's field."""

    fields: tuple
    heights_m: tuple

    def __post_init__(self):
        if len(self.fields) != len(self.heights_m) or len(self.fields) < 2:
            raise ValueError(f"HeightBlend: {len(self.fields)} fields for {len(self.heights_m)} heights (>= 2 each)")
        if any(b <= a for a, b in zip(self.heights_m[:-1], self.heights_m[1:])):
            raise ValueError(f"HeightBlend: heights_m {self.heights_m!r} not strictly ascending")

    @property
    def knots(self) -> int:
        return len(self.fields)

    def parameter_vector(self) -> np.ndarray:
        return np.concatenate([f.parameter_vector() for f in self.fields] + [np.asarray(self.heights_m, float)])

    def replace_fields(self, fn) -> "HeightBlend":
        return HeightBlend(tuple(fn(f) for f in self.fields), self.heights_m)


def blend_heights(levels_m, h_pad_m: float, h_cruise_m: float) -> tuple:
    """Knots of a :class:`HeightBlend` between a pad and the cruise: both heights and the field's levels
    strictly between them (m MSL; ascending)."""
    lo, hi = sorted((float(h_pad_m), float(h_cruise_m)))
    inside = [] if levels_m is None else [float(z) for z in np.ravel(levels_m) if lo < z < hi]
    return tuple(sorted({lo, hi, *inside}))


def wind_block_size(template: WindField, knots: int) -> int:
    """Length of a phase's wind parameter block (see :func:`phase_wind`); ``knots`` 0: not blended."""
    n = len(template.parameter_vector())
    return (n + 1) * knots if knots else n


def phase_wind(template: WindField, knots: int, lat, lon, t, h, pw):
    """The wind of a phase at (lat, lon, t) and height h (CasADi), from the template's field with the block
    ``pw`` (a blended phase's block, ``knots`` > 0, is a :class:`HeightBlend`'s parameter vector):
    ``(w, dw_dh)`` - ``w`` as :attr:`WindField.function` gives it (W_N, W_E and their partial derivatives
    in lat, lon, t) and ``dw_dh`` (dW_N/dh, dW_E/dh; m/s per m), zero outside a blend's knots."""
    if not knots:
        return template.function(lat, lon, t, pw), ca.DM.zeros(2)
    n = len(template.parameter_vector())
    f = [template.function(lat, lon, t, pw[j * n:(j + 1) * n]) for j in range(knots)]
    z = pw[knots * n:]
    out, dh = f[0], ca.DM.zeros(2)
    for j in range(knots - 1):        # each segment adds its change, ramped in over its height interval
        span = ca.fmax(z[j + 1] - z[j], 1e-3)
        lam = ca.fmin(ca.fmax((h - z[j]) / span, 0.0), 1.0)
        out = out + lam * (f[j + 1] - f[j])
        dh = dh + ca.if_else(ca.logic_and(h > z[j], h < z[j + 1]), 1.0 / span, 0.0) * (f[j + 1][:2] - f[j][:2])
    return out, dh


def wind_rate_mps2(wind, dw_dh, lat_dot, lon_dot, climb_rate_mps):
    """(dW_N/dt, dW_E/dt): the wind's total rate of change along the flight (m/s^2; the eqs. 1-2 terms),
    from :func:`phase_wind`'s partials and the ground track's rates (lat, lon in rad/s, height in m/s)."""
    rates = ca.vertcat(lat_dot, lon_dot, 1.0)
    return (ca.dot(wind[2:5], rates) + dw_dh[0] * climb_rate_mps,
            ca.dot(wind[5:8], rates) + dw_dh[1] * climb_rate_mps)


class PhaseOcp:
    """One phase's scaled dynamics, running cost and path constraints (the interface a scheme needs)."""

    nx, nu = NX, NU

    def __init__(self, name: str, mode: str, speed: str, wind: WindField, config: Config, knots: int = 0,
                 zone_slots: tuple[int, int] = (0, 0)):
        self.name, self.speed = name, speed
        self.config = config
        self.wind_template = wind
        self.knots = knots if name in BLEND_PHASES else 0      # a HeightBlend's knots (climb and descent)
        self.n_wind = wind_block_size(wind, self.knots)
        # keep-out zone slots (airspace.MissionAirspace.nlp_parameters) after the wind block, in the phases that
        # fly over the ground; every phase's p carries the block (one layout), the pad phases have no rows
        self.zone_slots = tuple(zone_slots)
        self.n_zone = zone_slots[0] * CIRCLE_PARAMS + zone_slots[1] * PIECE_PARAMS
        self.zone_rows = self.n_zone > 0 and name in ZONE_PHASES
        self.np = len(P) + self.n_wind + self.n_zone
        self.great_circle = mode == "great_circle" and name not in PAD_PHASES
        self.along_track = mode == "great_circle" and name == "cruise"
        lim = config.planner.limits
        x, u, z, s = ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("z"), ca.SX.sym("s")
        p = ca.SX.sym("p", self.np)
        dx, dJ, g, out = self._point(x, u, z, p, s)
        self.ng = g.shape[0]
        self.point = ca.Function("point", [x, u, z, p, s], [dx, dJ, g])
        self.outputs = ca.Function("outputs", [x, u, z, p, s], [out])
        # 0 <= P / P_max <= 1 (eq. 19; no regeneration: the rotors do not charge the battery in a descent),
        # |tan phi| / tan phi_max <= 1, VRS margin >= 0, then the horizontal airspeed and acceleration rows
        lbg, ubg = [0.0, -1.0 if name == "cruise" else -np.inf, 0.0], [1.0, 1.0, np.inf]
        if name == "cruise":
            if speed == "fixed":       # |v_h| = V_ref (the cruise-only problem's held airspeed)
                lbg.append(1.0)
                ubg.append(1.0)
            else:                      # min <= |v_h| <= max (as (|v_h| / max)^2)
                lbg.append((lim.min_airspeed_mps / lim.max_airspeed_mps) ** 2)
                ubg.append(1.0)
            lbg += [-1.0, -1.0]        # along-track acceleration and turn rate within their limits
            ubg += [1.0, 1.0]
        else:
            # |v_h| <= max_airspeed (with speed=fixed the transitions' samples are capped at V_ref instead by
            # MissionNlp.g_bounds), and |a_h| <= a_max (a multirotor at low speed turns by tilting its thrust:
            # no turn-rate row)
            lbg += [-np.inf, -np.inf]
            ubg += [1.0, 1.0]
        node = [False] * len(lbg)
        if name == "cruise" and speed == "fixed":
            node[3] = True     # |v_h| = V_ref at the nodes: with the midpoints' too the NLP is over-determined
        if self.great_circle:
            lbg.append(0.0)
            ubg.append(0.0)
            node.append(True)
        if self.along_track:
            lbg.append(0.0)
            ubg.append(np.inf)
            node.append(False)
        if self.zone_rows:             # outside every zone slot: each row >= 0
            n = sum(self.zone_slots)
            lbg += [0.0] * n
            ubg += [np.inf] * n
            node += [False] * n
        self.path_lbg, self.path_ubg = np.array(lbg), np.array(ubg)
        self.path_node_only = np.array(node)

    def _point(self, x, u, z, p, s):
        ac, lim, fm = self.config.aircraft, self.config.planner.limits, self.config.planner.full_mission
        lat_o, lon_o, L, t_ref, V_ref = p[P["lat_o"]], p[P["lon_o"]], p[P["L"]], p[P["t_ref"]], p[P["V_ref"]]
        lat = lat_o + L * x[0]
        lon = lon_o + L * x[1] / ca.cos(lat_o)
        van, vae, h, vz = V_ref * x[2], V_ref * x[3], H_REF_M * x[4], VZ_REF_MPS * x[5]
        an, ae, az = ACCEL_REF_MPS2 * u[0], ACCEL_REF_MPS2 * u[1], ACCEL_REF_MPS2 * u[2]
        tf = t_ref * z
        t = p[P["t0"]] + tf * s
        wind, dw_dh = phase_wind(self.wind_template, self.knots, lat, lon, t, h, p[len(P):len(P) + self.n_wind])
        wn, we = wind[0], wind[1]
        vn, ve = van + wn, vae + we
        R = geodesy.EARTH_RADIUS_M + h
        lat_dot, lon_dot = vn / R, ve / (R * ca.cos(lat))                       # eqs. 3-4 at altitude h
        rho = density_expression(h)
        floor = fm.airspeed_floor_mps
        # the ground velocity is v + W: the rotors accelerate it by a + dW/dt (model.include_wind_rate_terms,
        # as eqs. 1-2 in the cruise profile; the paper sets the terms to zero)
        dwn = dwe = 0.0
        if self.config.planner.model.include_wind_rate_terms:
            dwn, dwe = wind_rate_mps2(wind, dw_dh, lat_dot, lon_dot, vz)
        terms, (Fn, Fe, Fu) = force_power_W(van, vae, vz, an + dwn, ae + dwe, az, rho, ac, CASADI,
                                             airspeed_floor_mps=floor, steps=NLP_FLIGHT_NEWTON_STEPS)
        power_W = terms.total_W
        dx = ca.vertcat(tf * lat_dot / L, tf * lon_dot * ca.cos(lat_o) / L, tf * an / V_ref, tf * ae / V_ref,
                        tf * vz / H_REF_M, tf * az / VZ_REF_MPS)
        dJ = tf * power_W / (P_REF_W * t_ref)
        vh = hover_induced_velocity_mps(ac.mass_kg * STANDARD_GRAVITY_MPS2, rho, ac, CASADI)
        v2 = van ** 2 + vae ** 2
        Vh = ca.sqrt(v2 + floor ** 2)            # the horizontal airspeed, smooth in hover
        vrs = vrs_descent_margin_mps(Vh, vz, vh, fm.vrs_max_descent_rate_vh, fm.vrs_clear_forward_speed_vh,
                                     fm.vrs_descent_rate_slope, fm.vrs_smoothing_mps, CASADI)
        tan_max = math.tan(lim.max_bank_rad)
        if self.name == "cruise":
            # the bank phi about the air velocity (|v_h| >= min_airspeed here): F_y to its right, F_x along it
            fx = (Fn * van + Fe * vae) / Vh
            fy = (Fe * van - Fn * vae) / Vh
            tilt = fy / ca.sqrt(fx ** 2 + Fu ** 2) / tan_max
        else:
            # near hover the air velocity has no direction to bank about (a row dividing by |v_h| has
            # derivatives ~ m a / floor at the transition's start): the thrust's tilt from the vertical is
            # held within the same angle instead - tan^2(tilt) = (F_n^2 + F_e^2) / F_up^2 <= tan^2(max_bank)
            tilt = (Fn ** 2 + Fe ** 2) / Fu ** 2 / tan_max ** 2
        g = [power_W / ac.max_power_W, tilt, vrs / VZ_REF_MPS]
        if self.name == "cruise":
            g.append(v2 / V_ref ** 2 if self.speed == "fixed" else v2 / lim.max_airspeed_mps ** 2)
            g.append((an * van + ae * vae) / Vh / lim.max_acceleration_mps2)
            g.append((van * ae - vae * an) / (v2 + floor ** 2) / lim.max_turn_rate_radps)
        else:
            g.append(v2 / lim.max_airspeed_mps ** 2)
            g.append((an ** 2 + ae ** 2) / lim.max_acceleration_mps2 ** 2)
        if self.great_circle:   # eq. 23 in the tangent form of ocp.py
            cross_track, along_track = great_circle_rows(lat, lon, vn, ve, p, V_ref, lim.min_along_track_speed_mps)
            g.append(cross_track)
            if self.along_track:
                g.append(along_track)
        if self.zone_rows:
            # the zones' sphere is the frame's (Earth + the cruise altitude), as in the cruise profile
            R_zone = geodesy.EARTH_RADIUS_M + self.config.aircraft.cruise_altitude_m
            g += zone_rows(earth_centred(lat, lon), p[len(P) + self.n_wind:], R_zone, R_zone * L,
                           self.config.planner.airspace.smoothing_m, *self.zone_slots)
        out = ca.vertcat(lat, lon, van, vae, h, vz, an, ae, az, wn, we, Fn, Fe, Fu,
                         terms.induced_W, terms.parasite_W, terms.profile_W, t)
        return dx, dJ, ca.vertcat(*g), out


@dataclass
class PhaseLayout:
    name: str
    ocp: PhaseOcp
    scheme: HermiteSimpson
    offset: int          # first index of the phase's variables in the global w
    nw: int
    tr: object           # Transcribed (indices local to the phase)

    def idx(self, local):
        return self.offset + np.asarray(local)


class MissionNlp:
    """The multiphase NLP for one (mode, speed, wind structure), built once."""

    def __init__(self, mode: str, speed: str, wind: WindField, config: Config, max_wall_time_s: float | None = None,
                 knots: tuple[int, int] = (2, 2), zone_slots: tuple[int, int] = (0, 0)):
        """``knots``: of the climbing transition's and the descent's :class:`HeightBlend`; ``zone_slots``:
        keep-out zone slots (circles, polygon pieces) in the transitions and the cruise."""
        self.mode, self.speed, self.config = mode, speed, config
        fm = config.planner.full_mission
        segs = {"takeoff_hover": fm.hover_segments, "landing_hover": fm.hover_segments,
                "vertical_climb": fm.vertical_segments, "vertical_descent": fm.vertical_segments,
                "transition_climb": fm.transition_segments, "descent": fm.transition_segments,
                "cruise": config.planner.transcription.segments}
        t_build = time.perf_counter()
        self.phases: list[PhaseLayout] = []
        off = 0
        for name in PHASES:
            ocp = PhaseOcp(name, mode, speed, wind, config, knots[0] if name == "transition_climb" else knots[1],
                           zone_slots)
            # the cruise mesh of the cruise-only problem: clustered toward the ends for speed=free
            clus = config.planner.transcription.end_clustering if name == "cruise" and speed == "free" else 0.0
            scheme = HermiteSimpson(segs[name], clus)
            tr = scheme.transcribe(ocp)
            nw = tr.w.shape[0]
            self.phases.append(PhaseLayout(name, ocp, scheme, off, nw, tr))
            off += nw
        self.nw = off
        K = len(PHASES)
        # global parameters: the mission head (ocp.P), each phase's t_ref, each phase's wind block (a climbing
        # or descending phase's holds two fields and their heights: HeightBlend)
        sizes = [ph.ocp.n_wind for ph in self.phases]
        starts = len(P) + K + np.concatenate([[0], np.cumsum(sizes)]).astype(int)
        self.wind_slices = [slice(int(a), int(b)) for a, b in zip(starts[:-1], starts[1:])]
        n_zone = self.phases[0].ocp.n_zone
        self.zone_slice = slice(int(starts[-1]), int(starts[-1]) + n_zone)     # shared by every phase
        self.np = int(starts[-1]) + n_zone
        w = ca.SX.sym("w", self.nw)
        p = ca.SX.sym("p", self.np)
        head = p[:len(P)]
        t_refs = p[len(P):len(P) + K]
        J, G, lbg, ubg = 0, [], [], []
        t_start = head[P["t0"]]
        row = 0
        self.speed_cap_rows = []     # rows of g that cap the transitions' |v_h| at V_ref with speed=fixed
        for k, ph in enumerate(self.phases):
            if speed == "fixed" and ph.name in ("transition_climb", "descent"):
                rows = row + _path_rows(ph, SPEED_ROW)
                # not at the sample shared with the cruise: its |v_h| = V_ref row holds there, and a cap on the
                # same sample made a degenerate pair of active rows IPOPT stalled on
                self.speed_cap_rows.append(rows[:-1] if ph.name == "transition_climb" else rows[1:])
            row += ph.tr.g.shape[0] + (NX if k > 0 else 0)
            wk = w[ph.offset:ph.offset + ph.nw]
            pk = ca.vertcat(*[t_start if i == P["t0"] else t_refs[k] if i == P["t_ref"] else head[i]
                              for i in range(len(P))],
                            p[self.wind_slices[k]], p[self.zone_slice])
            F = ca.Function("phase", [ph.tr.w, ph.tr.p], [ph.tr.f, ph.tr.g])
            f, g = F(wk, pk)
            J = J + f * t_refs[k]
            if ph.name in ("transition_climb", "descent"):
                # a transition that reaches the cruise altitude early ends in level flight at the cruise's
                # state, which either phase can fly for the same energy: a flat direction of the NLP. A tiny
                # pull on the phase's duration picks the shortest (the energy changes by < 1e-9 relative)
                J = J + DURATION_PULL * wk[ph.tr.z_index]
            G.append(g)
            lbg.append(ph.tr.lbg)
            ubg.append(ph.tr.ubg)
            t_start = t_start + t_refs[k] * wk[ph.tr.z_index]
            if k > 0:   # continuity of the six states with the previous phase
                prev = self.phases[k - 1]
                G.append(w[list(prev.idx(prev.tr.last_x))] - w[list(ph.idx(ph.tr.first_x))])
                lbg.append(np.zeros(NX))
                ubg.append(np.zeros(NX))
        J = J / ca.sum1(t_refs)
        self.lbg, self.ubg = np.concatenate(lbg), np.concatenate(ubg)
        assert row == self.lbg.size
        self.speed_cap_rows = np.concatenate(self.speed_cap_rows) if self.speed_cap_rows else np.zeros(0, int)
        ip = config.planner.ipopt
        opts = {"expand": True, "print_time": False, "error_on_fail": False, "calc_lam_p": False,
                "ipopt": {"tol": ip.tol, "acceptable_tol": ip.acceptable_tol,
                          "acceptable_constr_viol_tol": ip.acceptable_constr_viol_tol,
                          "max_iter": max(ip.max_iter, 500), "mu_strategy": fm.mu_strategy,
                          "print_level": ip.print_level, "linear_solver": ip.linear_solver, "sb": "yes"}}
        opts["ipopt"].update(EXTRA_IPOPT)
        if max_wall_time_s is not None:      # the request's solve-time limit (a timeout is reported, not hidden)
            opts["ipopt"]["max_wall_time"] = float(max_wall_time_s)
        self.opts = opts
        nlp = {"x": w, "p": p, "f": J, "g": ca.vertcat(*G)}
        self.nlpsol = ca.nlpsol("evtol_mission", "ipopt", nlp, opts)
        # a warm start (primal and dual, mu from 1e-6) takes the cruise's barrier update: adaptive needs 5-6
        # iterations from the last route's solution where monotone needs ~20 (full_mission.mu_strategy is for
        # cold starts, where it is the other way round)
        warm = {**opts, "ipopt": {**opts["ipopt"], "warm_start_init_point": "yes", "warm_start_bound_push": 1e-9,
                                  "warm_start_mult_bound_push": 1e-9, "mu_init": 1e-6, "mu_strategy": ip.mu_strategy}}
        self.nlpsol_warm = ca.nlpsol("evtol_mission_warm", "ipopt", nlp, warm)
        self.outputs = [ph.ocp.outputs.map(ph.scheme.sample_s().size) for ph in self.phases]
        self.energy = [ca.Function("f", [ph.tr.w, ph.tr.p], [ph.tr.f]) for ph in self.phases]
        self.build_time_s = time.perf_counter() - t_build

    # -- parameters, bounds, guess --------------------------------------------------------------------
    def parameters(self, mission, winds: list[WindField], t_refs, V_ref, zone_p=None) -> np.ndarray:
        """``zone_p``: MissionAirspace.nlp_parameters for this NLP's zone slots (None: no slots)."""
        head = CruiseOcp.parameters(None, mission, winds[0], 1.0, V_ref)[:len(P)]
        zp = np.zeros(0) if zone_p is None else np.asarray(zone_p, float)
        if zp.size != self.zone_slice.stop - self.zone_slice.start:
            raise ValueError(f"zone parameters: {zp.size} values for {self.zone_slice.stop - self.zone_slice.start}")
        return np.concatenate([head, np.asarray(t_refs, float)] + [w.parameter_vector() for w in winds] + [zp])

    def bounds(self, mission, h_o: float, h_d: float, h_cruise: tuple[float, float], V_ref: float, t_refs):
        lim, fm = self.config.planner.limits, self.config.planner.full_mission
        lbx, ubx = np.full(self.nw, -np.inf), np.full(self.nw, np.inf)
        xi_d = mission.scale_position(mission.destination_lat, mission.destination_lon)
        xi_d = (float(xi_d[0]), float(xi_d[1]))
        h_vc = fm.vertical_climb_height_m
        band_hi = h_cruise[1]
        # a loose box on the horizontal acceleration components (the path rows hold the real limits: |a_h|
        # outside the cruise, along-track acceleration and turn rate in it)
        a_box = (lim.max_acceleration_mps2 + lim.max_turn_rate_radps * lim.max_airspeed_mps) / ACCEL_REF_MPS2
        for k, ph in enumerate(self.phases):
            X = ph.idx(ph.tr.x_index)     # (n_samples, 6)
            U = ph.idx(ph.tr.u_index)     # (n_u, 3)
            first, last = ph.idx(ph.tr.first_x), ph.idx(ph.tr.last_x)

            def box(cols, lo, hi, which=X):
                lbx[which[:, cols]] = lo
                ubx[which[:, cols]] = hi

            def pin(ix, lo, hi=None):
                lbx[ix] = lo
                ubx[ix] = lo if hi is None else hi

            box([2, 3], -lim.max_airspeed_mps / V_ref, lim.max_airspeed_mps / V_ref)
            box(5, -fm.max_descent_rate_mps / VZ_REF_MPS, fm.max_climb_rate_mps / VZ_REF_MPS)
            box([0, 1], -a_box, a_box, U)
            box(2, -fm.max_vertical_acceleration_mps2 / ACCEL_REF_MPS2,
                fm.max_vertical_acceleration_mps2 / ACCEL_REF_MPS2, U)
            # Equalities are imposed once: on a phase's last state (or the mission's first), never on both
            # sides of a continuity link, and a state held constant by a zero control is not pinned at
            # every sample - a row whose variables are all fixed is a zero row of the constraint Jacobian,
            # which IPOPT has to regularise at every iteration.
            name = ph.name
            inner = slice(0 if k == 0 else 1, None)      # samples not shared with the previous phase
            if name in PAD_PHASES:
                # over the pad the ground velocity is zero at the samples (measured <= 1e-6 m/s: Hermite-Simpson
                # would allow a ringing mode, +c at the nodes and -c/2 at the midpoints, not seen), so the air
                # velocity is minus the wind
                at = (0.0, 0.0) if name in ("takeoff_hover", "vertical_climb") else xi_d
                for col in (0, 1):
                    lbx[X[inner, col]] = ubx[X[inner, col]] = at[col]
            if name in ("takeoff_hover", "landing_hover", "cruise"):
                box(2, 0.0, 0.0, U)        # dV_z/dt = 0: V_z stays 0, h constant
            if name == "takeoff_hover":
                pin(first[4], h_o / H_REF_M)
                pin(first[5], 0.0)
            elif name == "vertical_climb":
                box(4, h_o / H_REF_M, (h_o + h_vc) / H_REF_M)
                box(5, 0.0, fm.max_climb_rate_mps / VZ_REF_MPS)
                pin(last[4], (h_o + h_vc) / H_REF_M)
            if fm.monotone_altitude and name == "transition_climb":
                box(5, 0.0, fm.max_climb_rate_mps / VZ_REF_MPS)
            elif fm.monotone_altitude and name == "descent":
                box(5, -fm.max_descent_rate_mps / VZ_REF_MPS, 0.0)
            if name == "transition_climb":
                box(4, (h_o + h_vc) / H_REF_M, band_hi / H_REF_M)
                pin(last[4], h_cruise[0] / H_REF_M, h_cruise[1] / H_REF_M)
                pin(last[5], 0.0)
            elif name == "cruise":
                if h_cruise[0] < h_cruise[1]:
                    box(4, h_cruise[0] / H_REF_M, h_cruise[1] / H_REF_M)
            elif name == "descent":
                box(4, (h_d + h_vc) / H_REF_M, band_hi / H_REF_M)
                pin(last[0], xi_d[0])
                pin(last[1], xi_d[1])
                pin(last[4], (h_d + h_vc) / H_REF_M)
            elif name == "vertical_descent":
                box(4, h_d / H_REF_M, (h_d + h_vc) / H_REF_M)
                box(5, -fm.max_descent_rate_mps / VZ_REF_MPS, 0.0)
                pin(last[4], h_d / H_REF_M)
                pin(last[5], 0.0)
            # durations
            zi = ph.offset + ph.tr.z_index
            if name in ("takeoff_hover", "landing_hover"):
                lbx[zi], ubx[zi] = fm.hover_min_s / t_refs[k], fm.hover_max_s / t_refs[k]
            elif name == "cruise":
                lbx[zi], ubx[zi] = Z_BOUNDS
            else:
                top = {"transition_climb": fm.transition_max_s, "descent": fm.descent_max_s}.get(name, fm.phase_max_s)
                lbx[zi], ubx[zi] = fm.phase_min_s / t_refs[k], top / t_refs[k]
        return lbx, ubx

    def guess(self, mission, h_o, h_d, h_cruise, V_ref, winds: list[WindField], path=None):
        """A time-consistent kinematic guess (not feasible; IPOPT repairs it), and each phase's t_ref.

        Over the pads the air velocity is minus the wind (the position held); the transitions blend it
        linearly into the cruise's air velocity (V_ref along the crabbed course) - a straight line in the
        air-velocity plane, never the 180 deg turn through zero airspeed a heading state would need.
        ``path``: (fractions -> (lat, lon) rad, length m) of a way around keep-out zones (the great circle:
        None); the cruise's air velocity then follows the path's local course."""
        fm, lim = self.config.planner.full_mission, self.config.planner.limits
        h_vc = fm.vertical_climb_height_m
        # the transitions accelerate over ~0.9 of their longest duration: the optimum usually sits at that bound
        # (240 s / 300 s on the calm KEWR route); on the paper's routes the slowest of 16 plans then took 84
        # iterations instead of 162 (at half the acceleration limit), the median unchanged (~46)
        a = min(0.5 * lim.max_acceleration_mps2, V_ref / (0.9 * fm.transition_max_s))
        route = mission.distance_m(h_cruise) if path is None else path[1]
        t_acc = V_ref / a
        d_acc = 0.5 * a * t_acc ** 2
        wn, we = winds[CRUISE].wind_mps(mission.origin_lat, mission.origin_lon, mission.departure_time_s)
        course = mission.initial_course_rad()
        w_along = float(wn) * math.cos(course) + float(we) * math.sin(course)
        vg = max(V_ref + w_along, 0.3 * V_ref)
        d_cruise = max(route - 2 * d_acc, 0.2 * route)
        vz_climb = min(fm.max_climb_rate_mps, (h_cruise - h_o - h_vc) / t_acc + 0.5)
        vz_desc = min(0.8 * fm.max_descent_rate_mps, max((h_cruise - h_d - h_vc) / t_acc, 0.5))
        t_dep = mission.departure_time_s
        pads = []
        for la, lo, wf in ((mission.origin_lat, mission.origin_lon, winds[0]),
                           (mission.destination_lat, mission.destination_lon, winds[-1])):
            pn, pe = (float(np.ravel(c)[0]) for c in wf.wind_mps(la, lo, t_dep))
            pads.append(np.array([-pn, -pe]))
        crab = -math.asin(max(-0.9, min(0.9, (-float(wn) * math.sin(course) + float(we) * math.cos(course)) / V_ref)))
        v_cruise = V_ref * np.array([math.cos(course + crab), math.sin(course + crab)])
        if path is None:
            where = lambda f: geodesy.intermediate_point(mission.origin_lat, mission.origin_lon,  # noqa: E731
                                                         mission.destination_lat, mission.destination_lon, f)
            v_along = lambda f: v_cruise + 0 * np.asarray(f)[:, None]  # noqa: E731
        else:
            where = path[0]

            def v_along(f):     # V_ref along the path's local course (a centred difference of its samples)
                f = np.asarray(f, float)
                a, b = where(np.clip(f - 1e-3, 0, 1)), where(np.clip(f + 1e-3, 0, 1))
                c = geodesy.initial_course_rad(a[0], a[1], b[0], b[1])
                return V_ref * np.column_stack([np.cos(c), np.sin(c)])
        pad_o, pad_d = pads
        v_top_of_descent = v_along([1 - d_acc / route])[0]
        plan = {  # (duration, s -> fraction of route, s -> air velocity (n, 2), s -> h, vz)
            "takeoff_hover": (fm.hover_min_s, lambda s: 0 * s, lambda s: pad_o + 0 * s[:, None],
                              lambda s: h_o + 0 * s, 0.0),
            "vertical_climb": (h_vc / 2.0, lambda s: 0 * s, lambda s: pad_o + 0 * s[:, None],
                               lambda s: h_o + h_vc * s, 2.0),
            "transition_climb": (min(max(t_acc, (h_cruise - h_o - h_vc) / vz_climb), fm.transition_max_s),
                                 lambda s: d_acc * s ** 2 / route,
                                 lambda s: pad_o + (v_along([d_acc / route])[0] - pad_o) * s[:, None],
                                 lambda s: h_o + h_vc + (h_cruise - h_o - h_vc) * s, vz_climb),
            "cruise": (d_cruise / vg, lambda s: (d_acc + d_cruise * s) / route,
                       lambda s: v_along((d_acc + d_cruise * s) / route),
                       lambda s: h_cruise + 0 * s, 0.0),
            "descent": (min(max(t_acc, (h_cruise - h_d - h_vc) / vz_desc), fm.descent_max_s),
                        lambda s: (d_acc + d_cruise + d_acc * (1 - (1 - s) ** 2)) / route,
                        lambda s: v_top_of_descent + (pad_d - v_top_of_descent) * s[:, None],
                        lambda s: h_cruise - (h_cruise - h_d - h_vc) * s, -vz_desc),
            "vertical_descent": (h_vc / 1.0, lambda s: 1 + 0 * s, lambda s: pad_d + 0 * s[:, None],
                                 lambda s: h_d + h_vc * (1 - s), -1.0),
            "landing_hover": (fm.hover_min_s, lambda s: 1 + 0 * s, lambda s: pad_d + 0 * s[:, None],
                              lambda s: h_d + 0 * s, 0.0),
        }
        w0 = np.zeros(self.nw)
        t_refs = []
        for ph in self.phases:
            dur, frac, v_air, h, vz = plan[ph.name]
            s = ph.scheme.sample_s()
            f = np.clip(frac(s), 0, 1)
            lat, lon = where(f)
            xi_n, xi_e = mission.scale_position(lat, lon)
            va = v_air(s)
            X = np.column_stack([xi_n, xi_e, va / V_ref, np.asarray(h(s), float) / H_REF_M,
                                 np.full(s.shape, vz) / VZ_REF_MPS])
            U = np.zeros((s.size, NU))
            if ph.name in ("transition_climb", "descent"):
                U[:, :2] = np.gradient(va, s * dur, axis=0) / ACCEL_REF_MPS2
            lw = np.zeros(ph.nw)
            lw[ph.tr.x_index] = X
            lw[ph.tr.u_index] = np.linalg.lstsq(ph.tr.u_samples, U, rcond=None)[0]
            lw[ph.tr.z_index] = 1.0
            w0[ph.offset:ph.offset + ph.nw] = lw
            t_refs.append(dur)
        return w0, np.asarray(t_refs)

    def g_bounds(self, V_ref: float) -> tuple[np.ndarray, np.ndarray]:
        """(lbg, ubg) for a mission flown at V_ref: with speed=fixed the transitions accelerate to V_ref and
        decelerate from it, never faster (their rows are (|v_h| / max_airspeed)^2)."""
        ubg = self.ubg.copy()
        ubg[self.speed_cap_rows] = (V_ref / self.config.planner.limits.max_airspeed_mps) ** 2
        return self.lbg, ubg

    def solve(self, p, w0, lbx, ubx, lam_x0=None, lam_g0=None, V_ref=None):
        lbg, ubg = self.g_bounds(V_ref) if V_ref is not None else (self.lbg, self.ubg)
        args = dict(x0=w0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        solver = self.nlpsol
        if lam_x0 is not None:
            args.update(lam_x0=lam_x0, lam_g0=lam_g0)
            solver = self.nlpsol_warm
        t = time.perf_counter()
        sol = solver(**args)
        st = solver.stats()
        ipopt_status = st.get("return_status", "unknown")
        return dict(w=np.asarray(sol["x"]).ravel(), lam_x=np.asarray(sol["lam_x"]).ravel(),
                    lam_g=np.asarray(sol["lam_g"]).ravel(), objective=float(sol["f"]),
                    status=IPOPT_STATUS.get(ipopt_status, "SOLVER_ERROR"), ipopt_status=ipopt_status,
                    iterations=int(st.get("iter_count", -1)), solve_time_s=time.perf_counter() - t,
                    p=np.asarray(p, float))

    def phase_outputs(self, w, p):
        """Per phase: dict of output arrays at its samples, and the phase's energy (J) by its quadrature."""
        K = len(PHASES)
        head, t_refs = p[:len(P)].copy(), p[len(P):len(P) + K]
        out, t0 = [], head[P["t0"]]
        for k, ph in enumerate(self.phases):
            lw = w[ph.offset:ph.offset + ph.nw]
            hk = head.copy()
            hk[P["t0"]], hk[P["t_ref"]] = t0, t_refs[k]
            pk = np.concatenate([hk, p[self.wind_slices[k]], p[self.zone_slice]])
            X, U, z = lw[ph.tr.x_index], ph.tr.u_samples @ lw[ph.tr.u_index], float(lw[ph.tr.z_index])
            o = np.asarray(self.outputs[k](X.T, U.T, z, pk, ph.scheme.sample_s()[None, :]))
            d = {name: o[i] for i, name in enumerate(OUTPUT_NAMES)}
            d.update(_heading_and_trim(d))
            f = float(self.energy[k](lw, pk))
            d["energy_J"] = f * P_REF_W * t_refs[k]
            d["duration_s"] = t_refs[k] * z
            d["t0"], d["pk"] = t0, pk
            out.append(d)
            t0 = t0 + t_refs[k] * z
        # a phase hovering in calm air has no heading of its own: hold the neighbouring phase's
        for k, d in enumerate(out):
            if np.isnan(d["psi"]).any():
                after = next((o["psi"][0] for o in out[k + 1:] if not np.isnan(o["psi"][0])), None)
                before = next((o["psi"][-1] for o in out[:k][::-1] if not np.isnan(o["psi"][-1])), None)
                d["psi"] = np.full(d["psi"].shape, after if before is None else before)
        for d in out:
            trim = heading_frame_trim(d["Fn"], d["Fe"], d["Fu"], d["psi"])
            d["thrust"], d["pitch"], d["roll"] = trim.thrust_N, trim.pitch_rad, trim.roll_rad
        return out


class MissionResimulator:
    """Independent 3-D re-simulation of a full mission (see the module docstring)."""

    def __init__(self, nlp: MissionNlp, wind_template: WindField, config: Config):
        self.config = config
        ac = config.aircraft
        sym = ca.MX if isinstance(wind_template, GridWind) else ca.SX    # MX for CasADi's bspline node
        self.integrators = []
        for ph in nlp.phases:
            ss = ph.scheme.sample_s()
            groups = ph.scheme.sample_groups()
            n = ss.size
            y = sym.sym("y", 7)      # lat, lon, h, v_N, v_E, v_up (air-relative), E (MJ)
            s = sym.sym("s")
            # the rotor force (north, east, up), interpolated per interval like the cruise's controls; run()
            # builds its samples from the reported thrust, pitch, roll and heading
            knots = ph.ocp.knots
            p = sym.sym("p", 3 * n + 2 + wind_block_size(wind_template, knots))
            Fn, Fe, fz = (piecewise_lagrange(s, p[i * n:(i + 1) * n], ss, groups) for i in range(3))
            t0, tf = p[3 * n], p[3 * n + 1]
            lat, lon, h, vn, ve, vu = y[0], y[1], y[2], y[3], y[4], y[5]
            wind, dw_dh = phase_wind(wind_template, knots, lat, lon, t0 + tf * s, h, p[3 * n + 2:])
            R = geodesy.EARTH_RADIUS_M + h
            lat_dot, lon_dot = (vn + wind[0]) / R, (ve + wind[1]) / (R * ca.cos(lat))
            dwn = dwe = 0.0
            if config.planner.model.include_wind_rate_terms:    # the air velocity changes by a - dW/dt
                dwn, dwe = wind_rate_mps2(wind, dw_dh, lat_dot, lon_dot, vu)
            rho = density_expression(h)
            T = ca.sqrt(Fn ** 2 + Fe ** 2 + fz ** 2)
            v = ca.sqrt(vn ** 2 + ve ** 2 + vu ** 2 + config.planner.full_mission.airspeed_floor_mps ** 2)
            d_over_v = ac.drag_area_m2 * 0.5 * rho * v
            m, g = ac.mass_kg, STANDARD_GRAVITY_MPS2
            Pw = power_terms(v, T, (Fn * vn + Fe * ve + fz * vu) / (T * v), rho, ac, CASADI,
                             FLIGHT_NEWTON_STEPS).total_W
            ode = tf * ca.vertcat(lat_dot, lon_dot, vu, (Fn - d_over_v * vn) / m - dwn, (Fe - d_over_v * ve) / m - dwe,
                                  (fz - d_over_v * vu) / m - g, Pw / 1e6)
            edges = [float(ss[gr[-1]]) for gr in groups]
            chk = config.planner.checks
            self.integrators.append(ca.integrator(
                "resim_" + ph.name, "cvodes", {"x": y, "t": s, "p": p, "ode": ode}, 0.0, edges,
                {"reltol": chk.resim_rtol, "abstol": chk.resim_atol, "max_num_steps": 100000}))

    def run(self, outs, winds, y0):
        y = np.asarray(y0, float)
        for k, o in enumerate(outs):
            F = trim_force_N(o["thrust"], o["pitch"], o["roll"], o["psi"])
            pp = np.concatenate([*F, [o["t0"], o["duration_s"]], winds[k].parameter_vector()])
            y = np.asarray(self.integrators[k](x0=y, p=pp)["xf"])[:, -1]
        return y


# ---------------------------------------------------------------------------------------------------
def _path_rows(ph: PhaseLayout, r: int) -> np.ndarray:
    """Rows (local to the phase's g) of path row r at each sample, in time order (Hermite-Simpson's layout:
    per interval the defects, the path rows at its start node and at its midpoint; the last node's at the end)."""
    nx, ng, N = ph.ocp.nx, ph.ocp.ng, ph.scheme.N
    block = 2 * nx + 2 * ng
    per_interval = np.arange(N)[:, None] * block + 2 * nx + np.array([0, ng])[None, :] + r
    return np.concatenate([per_interval.ravel(), [N * block + r]])


def _heading_and_trim(d: dict) -> dict:
    """Horizontal airspeed V, heading psi and turn rate omega of a phase's samples (the trim about psi is
    taken by MissionNlp.phase_outputs once every phase has a heading). The heading is the air velocity's
    direction; where the aircraft hovers in calm air (|v_h| below
    HOVER_HEADING_MPS) it has none, and the nearest sample's heading is held (a multirotor's yaw is free
    there: T, theta and phi about it give the same rotor force)."""
    V = np.hypot(d["van"], d["vae"])
    psi = np.arctan2(d["vae"], d["van"])
    ok = V >= HOVER_HEADING_MPS
    if ok.any():
        idx = np.where(ok, np.arange(V.size), -1)
        idx = np.maximum.accumulate(idx)                   # hold the last defined heading ...
        first = int(np.argmax(ok))
        idx[idx < 0] = first                               # ... and the first one before it
        psi = np.unwrap(psi[idx])
    else:
        psi = np.full(V.shape, np.nan)                     # filled from the neighbouring phases by the caller
    omega = np.where(V >= HOVER_HEADING_MPS, (d["van"] * d["ae"] - d["vae"] * d["an"]) / np.maximum(V, 1e-9) ** 2, 0.0)
    return {"V": V, "psi": psi, "omega": omega}


def _shift_m(ends, mission) -> float:
    """The larger distance (m) between the end points ``ends`` (rad: lat_o, lon_o, lat_d, lon_d) and a mission's."""
    return max(float(geodesy.distance_m(ends[0], ends[1], mission.origin_lat, mission.origin_lon)),
               float(geodesy.distance_m(ends[2], ends[3], mission.destination_lat, mission.destination_lon)))


def _route_wind(mission, field: WindField) -> np.ndarray:
    """(W_N, W_E) in m/s at the origin, the midpoint and the destination at departure: what
    full_mission.warm_from_last compares with the last solution's."""
    lat, lon = geodesy.intermediate_point(mission.origin_lat, mission.origin_lon, mission.destination_lat,
                                          mission.destination_lon, np.array([0.0, 0.5, 1.0]))
    return np.asarray(field.wind_mps(lat, lon, mission.departure_time_s), float)


def _elevations(mission) -> tuple[float, float]:
    return (float(getattr(mission, "origin_elevation_m", None) or 0.0),
            float(getattr(mission, "destination_elevation_m", None) or 0.0))


def plan_full_mission(planner, mission, wind: WindField, mode: str, speed: str, warm_start=None,
                      max_wall_time_s=None, altitude=None, battery_cfg=None, airspace=None) -> PlanResult:
    """Plan the whole mission (see the module docstring); battery-checked and, with ``airspace``, checked in
    3-D against its zones (Planner._full_mission_airspace_verdict). Called by Planner.plan.

    Keep-out zones: ``wind_optimal`` at ``altitude: fixed`` routes the transitions and the cruise around the
    zones the cruise altitude meets (the cruise profile's slots, candidates and margin tightening; zone rows
    at every collocation point of those phases); a zone the 3-D check finds entered that the rows do not hold
    (below the cruise, met in the climb) stays AIRSPACE_VIOLATION. ``great_circle`` and ``altitude:
    optimal`` plan without zones and are checked."""
    t_start = time.perf_counter()
    config = planner.config
    fm = config.planner.full_mission
    levelled = wind
    # every height of a multi-level field has the same structure: checks, the NLP and its cache key use the
    # field at the configured cruise altitude; the phases get their own heights' fields below
    wind = wind.at_altitude(config.aircraft.cruise_altitude_m)
    failure = planner.check(mission, wind, mode, speed)
    if failure is not None:
        return failure
    fail = lambda status, msg, **d: PlanResult.failure(status, msg, mode, speed, wind.describe(),  # noqa: E731
                                                       mission.request_id, **d)
    if mode == "baseline":
        return fail("INVALID_MISSION", "mode: 'baseline' has no full-mission profile; use wind_optimal or great_circle")
    altitude = altitude or fm.altitude
    if altitude not in ("fixed", "optimal"):
        return fail("INVALID_MISSION", f"altitude: {altitude!r} unknown; choose one of ['fixed', 'optimal']")
    h_o, h_d = _elevations(mission)
    if altitude == "fixed":
        candidates = [(config.aircraft.cruise_altitude_m,) * 2]
    else:
        lo, hi = fm.min_cruise_altitude_m, fm.max_cruise_altitude_m
        levels = levelled.levels_m
        if levels is None:
            candidates = [(lo, hi)]
        else:
            inside = [float(x) for x in levels if lo <= x <= hi]
            candidates = [(h, h) for h in sorted({lo, hi, *inside})]
    top = max(h_o, h_d) + fm.vertical_climb_height_m
    candidates = [(max(a, top + 1.0), max(b, top + 1.0)) for a, b in candidates]
    if config.aircraft.cruise_altitude_m <= top and altitude == "fixed":
        return fail("INVALID_MISSION", f"cruise altitude {config.aircraft.cruise_altitude_m:.1f} m is not above the "
                                       f"vertiports' vertical-climb height {top:.1f} m MSL")
    # a gridded field: the NLP sees its route window (Planner._nlp_wind, the cruise's; one NLP for every
    # grid), the re-simulation flies the field itself - as in the cruise profile
    to_nlp = lambda f: f  # noqa: E731
    yardstick = None
    if isinstance(wind, GridWind):
        yardstick = fly_great_circle(mission, wind, config, "fixed")
        to_nlp = lambda f: planner._nlp_wind(f, mission, yardstick)  # noqa: E731
    template = to_nlp(wind)
    cache = planner.__dict__.setdefault("_mission_nlps", {})
    V_ref = mission.airspeed_mps or config.aircraft.cruise_airspeed_mps

    def solve(band, path=None, zones=None, warm_raw=None, window=None):
        """One NLP solve for a cruise-altitude band; ``path``/``zones`` (slots, parameters) for a way around
        keep-out zones, ``warm_raw`` a solution of the same NLP to start from (the margin tightening, a wider
        wind window), ``window`` a gridded field's (half width, along margin) (None: the default)."""
        h_c = band[0] if band[0] == band[1] else config.aircraft.cruise_altitude_m
        h_c = min(max(h_c, band[0]), band[1])
        # the climb and the descent fly the field through every level between their pad and the cruise
        climb_z, desc_z = (blend_heights(levelled.levels_m, h, h_c) for h in (h_o, h_d))
        at = {z: levelled.at_altitude(z) for z in {*climb_z, *desc_z}}
        nlp_of = to_nlp if window is None else (lambda f: planner._nlp_wind(f, mission, yardstick, *window))
        base = {z: nlp_of(f) for z, f in at.items()}                       # what the NLP sees
        per_phase = lambda F: [F[h_o], F[h_o], HeightBlend(tuple(F[z] for z in climb_z), climb_z), F[h_c],  # noqa: E731
                               HeightBlend(tuple(F[z] for z in desc_z), desc_z), F[h_d], F[h_d]]
        fields, winds = per_phase(at), per_phase(base)
        knots = (len(climb_z), len(desc_z))
        slots, zone_p = zones if zones is not None else ((0, 0), None)
        key = ("full", mode, speed, template.structure_key(), config.planner, max_wall_time_s, knots, slots)
        nlp = cache.get(key)
        if nlp is None:
            nlp = cache[key] = MissionNlp(mode, speed, template, config, max_wall_time_s, knots, slots)
        w0, t_refs0 = nlp.guess(mission, h_o, h_d, h_c, V_ref, fields, path)
        warm, start = None, "cold"
        if warm_raw is not None:
            warm, start = warm_raw, "warm (tightened zone margins or a wider wind window)"
        elif zones is not None:
            pass
        elif (warm_start is not None and warm_start.ok and warm_start.details.get("structure") == key
              and len(candidates) == 1):
            warm, start = warm_start.details["raw"], "warm_start"
        elif fm.warm_from_last and len(candidates) == 1:
            # the last solution of this NLP, if its mission's end points are near this one's
            # (full_mission.warm_from_last; see planner.yaml)
            last = planner.__dict__.setdefault("_mission_last", {}).get(key)
            if (last is not None and _shift_m(last["ends"], mission) <= fm.warm_from_last_max_shift_m
                    and np.max(np.abs(last["route_wind"] - _route_wind(mission, fields[CRUISE])))
                    <= fm.warm_from_last_max_wind_change_mps):
                warm, start = last, "warm_from_last"
        t_refs = t_refs0 if warm is None else warm["p"][len(P):len(P) + len(PHASES)]
        p = nlp.parameters(mission, winds, t_refs, V_ref, zone_p)
        lbx, ubx = nlp.bounds(mission, h_o, h_d, band, V_ref, t_refs)
        if warm is not None:
            raw = nlp.solve(p, warm["w"], lbx, ubx, warm["lam_x"], warm["lam_g"], V_ref=V_ref)
            if raw["status"] != "OK":      # a start from another problem that failed: the cold start decides
                p = nlp.parameters(mission, winds, t_refs0, V_ref, zone_p)
                lbx, ubx = nlp.bounds(mission, h_o, h_d, band, V_ref, t_refs0)
                failed = raw
                raw, start, t_refs = nlp.solve(p, w0, lbx, ubx, V_ref=V_ref), start + ", failed; cold", t_refs0
                raw["iterations"] += failed["iterations"]         # the report counts both solves
                raw["solve_time_s"] += failed["solve_time_s"]
        else:
            raw = nlp.solve(p, w0, lbx, ubx, V_ref=V_ref)
        raw["start"] = start
        raw["ends"] = (mission.origin_lat, mission.origin_lon, mission.destination_lat, mission.destination_lon)
        raw["route_wind"] = _route_wind(mission, fields[CRUISE])
        raw["winds"], raw["nlp_winds"] = fields, winds
        raw["nlp"], raw["key"], raw["window"] = nlp, key, base[h_c]
        raw["energy_J"] = raw["objective"] * P_REF_W * float(np.sum(t_refs))   # incl. the DURATION_PULL term
        return raw

    def finish(raw):
        nlp = raw.pop("nlp")
        result = _assemble(planner, nlp, raw, mission, wind, mode, speed, raw["key"], h_o, h_d, t_start)
        raw["nlp"] = nlp
        if airspace is not None and len(airspace) > 0:
            result = planner._full_mission_airspace_verdict(result, mission, wind, airspace, routed=routed_names)
        return result

    def solve_fit(band, path=None, zones=None, warm_raw=None, window=None):
        """solve() and finish() -> (raw, result, window); a gridded field's path that presses on the wind
        window's edge is re-solved in a wider window (same NLP, new parameters; warm from a converged
        solution), as the cruise profile does (Planner._fit_window): a re-solve that fails keeps the converged
        plan, with a warning; ``details["wind_window"]`` says what was done. ``window``: (half width, along
        margin) to start from (None: the default)."""
        ww = config.planner.wind_window
        widenings, spent, kept = 0, (0, 0.0), None
        while True:
            raw = solve(band, path, zones, warm_raw, window)
            raw["iterations"] += spent[0]           # the report counts every solve of the plan
            raw["solve_time_s"] += spent[1]
            result = finish(raw)
            if template is wind:
                return raw, result, window
            if raw["status"] != "OK" and kept is not None:     # the wider window's re-solve failed
                raw, result, win_kept, why_kept = kept
                note = (f"the re-solve in a wider wind window failed ({why_kept}); the plan presses on the "
                        f"window's edge and the wind beyond it is held in the NLP, its re-simulation flew the grid")
                result.details["wind_window"] = {**result.details.get("wind_window", {}), "warning": note}
                return raw, result.with_warning(note), win_kept
            if result.trajectory is None:
                return raw, result, window
            win = raw["window"]
            why, c_max, beyond = win.outgrown(result.trajectory.lat_rad, result.trajectory.lon_rad, ww.edge_fraction)
            report = {"size": [win.n_a, win.n_c, win.n_k], "widenings": widenings, "reason": why,
                      "half_width": win.geometry.half_width, "along_margin": win.geometry.along_margin}
            note = None
            # a failed solve whose path came near the edge (beyond half the edge fraction) is also re-solved
            # wider: the wind held beyond a window the optimum wants to leave stalls IPOPT (MAX_ITERATIONS in a
            # window of 0.1 route lengths on NY's field, where 0.25 converges in 57 iterations)
            near = c_max > 0.5 * ww.edge_fraction * win.geometry.half_width
            if not why and raw["status"] != "OK" and near:
                why = f"failed ({raw['ipopt_status']}) with the path at {c_max:.3f} of half width " \
                      f"{win.geometry.half_width:.3f} route lengths"
                c_max = max(c_max, 1.0001 * ww.edge_fraction * win.geometry.half_width)
            if why and widenings == ww.max_widenings:
                note = (f"the full mission's path still presses on the wind window's edge after {widenings} "
                        f"widenings ({why}); the wind beyond it is held in the NLP, its re-simulation flew the grid")
            elif why:
                wider = planner._widened(win.geometry, c_max, beyond)
                if planner._nlp_wind(wind, mission, yardstick, *wider).structure_key() == win.structure_key():
                    if raw["status"] == "OK":
                        result.details["wind_window"] = report
                        kept = (raw, result, window, why)
                    window, widenings = wider, widenings + 1
                    warm_raw = raw if raw["status"] == "OK" else None
                    spent = (raw["iterations"], raw["solve_time_s"])
                    continue
                note = f"the wind window cannot be widened in place ({why})"
            result.details["wind_window"] = report
            if note:
                report["warning"] = note
                result = result.with_warning(note)     # a failure keeps its status and names it too
            return raw, result, window

    frame = None
    routed_names = frozenset()      # the zones the NLP's rows hold (the rest are checked only)
    if airspace is not None and len(airspace) > 0 and mode == "wind_optimal" and altitude == "fixed":
        acfg = config.planner.airspace
        h = config.aircraft.cruise_altitude_m
        yardstick = yardstick or fly_great_circle(mission, wind, config, "fixed")
        # the plausible window (which zones are considered): the great circle's cruise and the longest
        # hovers, transition and descent
        duration = ((yardstick.summary.duration_s if yardstick.summary else mission.distance_m(h) / V_ref)
                    + 2 * fm.hover_max_s + fm.transition_max_s + fm.descent_max_s)
        t0 = mission.departure_time_s
        v_max = config.planner.limits.max_airspeed_mps
        frame = MissionAirspace(airspace, mission, h, (t0, t0 + acfg.plausible_duration_factor * duration),
                                acfg.margin_m, acfg.smoothing_m, acfg.max_detour_factor,
                                max_ground_speed_mps=v_max + wind.max_speed_mps())
        if not frame.zones:
            frame = None
    if frame is None:
        best = result = None
        for band in candidates:
            raw, r, _ = solve_fit(band)
            better = raw["status"] == "OK" and (best is None or best["status"] != "OK"
                                                or raw["energy_J"] < best["energy_J"])
            if best is None or better:
                best, result = raw, r
        if best["status"] == "OK" and result.status not in ("RESIM_MISS",):
            # a solution that re-simulated (the battery's verdict is separate) seeds full_mission.warm_from_last
            best.pop("nlp", None)
            planner.__dict__.setdefault("_mission_last", {})[best["key"]] = best
        return _battery(result, config, battery_cfg)
    # around the zones: one NLP per slot count, one solve per candidate way around (as the cruise profile)
    slots = frame.slots()
    if max(slots) > acfg.max_slots:
        return fail("INVALID_MISSION", f"airspace: {slots[0]} circle / {slots[1]} polygon-piece slots near the route "
                                       f"exceed airspace.max_slots {acfg.max_slots}", zones_considered=len(frame.zones))
    ranked = planner._ranked_candidates(frame, wind, mission, V_ref)
    if ranked is None:
        return fail("AIRSPACE_CONFLICT", f"no way around the zones {[z.name for z in frame.zones]} "
                                         f"(origin or destination enclosed)", zones_considered=len(frame.zones))
    in_rows = {name for name, *_ in frame.parts()[0]} | {name for name, _ in frame.parts()[1]}
    routed_names = frozenset(in_rows)
    results, table = [], []
    for cand, _, row, skip in ranked:
        if skip:
            table.append({**row, "status": "SKIPPED", "energy_MJ": float("nan")})
            continue
        path = (lambda f, c=cand: frame.sample_path(c, np.asarray(f, float)), cand.length_m)
        extra, warm_raw, window = {}, None, None
        for attempt in range(acfg.max_tightenings + 1):
            # the path between samples cut into a zone: grow that zone's margin by twice the depth and the
            # margin, re-solve warm from the solution (the 3-D check stays the judge), in the wind window the
            # last attempt ended in
            raw, r, window = solve_fit(candidates[0], path, (slots, frame.nlp_parameters(slots, extra or None)),
                                       warm_raw, window)
            held = [(n, d) for n, d in r.details.get("airspace_violations") or [] if n in in_rows]
            if not held or attempt == acfg.max_tightenings or r.summary is None:
                break
            for name, depth in held:
                extra[name] = extra.get(name, 0.0) + 2.0 * depth + acfg.margin_m
            warm_raw = raw
        if extra:
            r = dataclasses.replace(r, details={**r.details, "airspace_tightened_m": extra})
        results.append(r)
        table.append({**row, "status": r.status,
                      "energy_MJ": float(r.summary.energy_MJ) if r.summary else float("nan")})
    if not results:
        why = "; ".join(f"{c['label']}: no wind-triangle flight" for c in table)
        return fail("WIND_INFEASIBLE", f"no way around the zones can be flown in this wind ({why})",
                    airspace_candidates=table, zones_considered=len(frame.zones))
    # the cheapest path that enters no zone wins (the battery's verdict comes after: it does not make a way
    # around worse)
    usable = [r for r in results if r.ok]
    best = min(usable, key=lambda r: r.summary.energy_MJ) if usable else next(
        (r for r in results if r.status == "AIRSPACE_VIOLATION"), results[0])
    details = {**best.details, "airspace_candidates": table, "plan_time_ms": (time.perf_counter() - t_start) * 1e3}
    return _battery(dataclasses.replace(best, details=details), config, battery_cfg)


def _assemble(planner, nlp, raw, mission, wind, mode, speed, key, h_o, h_d, t_start):
    config = planner.config
    outs = nlp.phase_outputs(raw["w"], raw["p"])
    cat = lambda k: np.concatenate([o[k] for o in outs])  # noqa: E731
    V, psi, wn, we = cat("V"), cat("psi"), cat("wn"), cat("we")
    vn, ve = cat("van") + wn, cat("vae") + we          # ground velocity from the air velocity itself
    traj = Trajectory(t_s=cat("t"), lat_rad=cat("lat"), lon_rad=cat("lon"), airspeed_mps=V, heading_rad=psi,
                      course_rad=np.arctan2(ve, vn), ground_speed_mps=np.hypot(vn, ve), wind_north_mps=wn,
                      wind_east_mps=we, thrust_N=cat("thrust"), pitch_rad=cat("pitch"), roll_rad=cat("roll"),
                      power_induced_W=cat("p_induced"), power_parasite_W=cat("p_parasite"),
                      power_profile_W=cat("p_profile"), altitude_m=cat("h"), climb_rate_mps=cat("vz"),
                      phase_index=np.concatenate([np.full(o["t"].size, k) for k, o in enumerate(outs)]))
    energy = float(sum(o["energy_J"] for o in outs))
    duration = float(sum(o["duration_s"] for o in outs))
    h_cruise = float(outs[CRUISE]["h"][0])
    route = mission.distance_m(h_cruise)
    status, message = raw["status"], f"IPOPT: {raw['ipopt_status']}"
    miss = e_rel = float("nan")
    if status == "OK":
        res = planner.__dict__.setdefault("_mission_resims", {})
        flown, template = raw["winds"], wind
        if isinstance(wind, GridWind):
            # the original field where the mission goes, in pure SX (a 201 x 201 grid through CasADi's MX
            # bspline made the re-simulation 14.6 s), as the cruise profile does
            t_s = traj.t_s
            leaves = [g for f in flown for g in (f.fields if isinstance(f, HeightBlend) else (f,))]
            crops = {id(f): grid_crop(f, traj.lat_rad, traj.lon_rad, float(t_s[0]), float(t_s[-1])) for f in leaves}
            if all(c is not None for c in crops.values()):
                flown = [f.replace_fields(lambda g: crops[id(g)]) if isinstance(f, HeightBlend) else crops[id(f)]
                         for f in flown]
                template = flown[CRUISE]
        rk = (key, template.structure_key())
        if rk not in res:
            res[rk] = MissionResimulator(nlp, template, config)
        o0 = outs[0]
        v0 = [o0["van"][0], o0["vae"][0], o0["vz"][0]]
        yf = res[rk].run(outs, flown, [mission.origin_lat, mission.origin_lon, h_o, *v0, 0.0])
        horiz = float(geodesy.distance_m(yf[0], yf[1], mission.destination_lat, mission.destination_lon, h_d))
        miss = math.hypot(horiz, yf[2] - h_d)
        e_rel = (yf[6] * 1e6 - energy) / energy
        chk = config.planner.checks
        tol = chk.max_resim_miss_fraction * route
        if not math.isfinite(miss) or miss > tol:
            status, message = "RESIM_MISS", (f"re-simulation misses the destination pad by {miss:.1f} m in 3-D "
                                             f"(tolerance {tol:.1f} m); plan rejected")
        elif not math.isfinite(e_rel) or abs(e_rel) > chk.max_resim_energy_rel:
            status, message = "RESIM_MISS", (f"re-simulation energy differs from the plan's by {100 * e_rel:+.3f} % "
                                             f"(tolerance {100 * chk.max_resim_energy_rel:g} %); plan rejected")
        else:
            message = (f"full mission {mode}/{speed}: {energy / 1e6:.2f} MJ in {duration:.1f} s, cruise at "
                       f"{h_cruise:.1f} m; re-simulation miss {miss:.2f} m")
    phases = [{"name": n, "energy_MJ": float(o["energy_J"]) / 1e6, "duration_s": float(o["duration_s"])}
              for n, o in zip(PHASES, outs)]
    summary = Summary(energy_MJ=energy / 1e6, duration_s=duration, distance_nm=route / geodesy.METERS_PER_NM,
                      max_power_kW=float(np.max(traj.power_W)) / 1e3, solver_status=status,
                      iterations=raw["iterations"], solve_time_ms=raw["solve_time_s"] * 1e3, resim_miss_m=miss,
                      resim_energy_rel=e_rel)
    mission_summary = {"profile": "full", "mission_energy_MJ": energy / 1e6, "cruise_altitude_m": h_cruise,
                       "cruise_energy_MJ": float(outs[CRUISE]["energy_J"]) / 1e6,
                       "phases": phases}
    details = {"raw": raw, "structure": key, "mission_summary": mission_summary, "phase_outputs": outs,
               "plan_time_ms": (time.perf_counter() - t_start) * 1e3, "ipopt_status": raw["ipopt_status"],
               "start": raw["start"],
               "build_time_s": nlp.build_time_s}
    return PlanResult(status=status, message=message, mode=mode, speed=speed, wind_source=wind.describe(),
                      summary=summary, trajectory=traj, request_id=mission.request_id,
                      ground_track_distance_m=track_length_m(traj.lat_rad, traj.lon_rad, h_cruise), details=details)


def _battery(result: PlanResult, config, battery_cfg) -> PlanResult:
    """The battery's verdict on a full mission's plan (after the airspace verdict: a plan that enters a zone
    is AIRSPACE_VIOLATION whatever its energy), its assessment in ``mission_summary``."""
    ms = result.details.get("mission_summary")
    if ms is None or result.summary is None:
        return result
    energy, h_cruise = result.summary.energy_MJ * 1e6, ms["cruise_altitude_m"]
    result = apply_battery(result, energy, config, battery_cfg, h_cruise)
    a = result.details.get("battery") or assess(energy, config, battery_cfg, h_cruise)
    return dataclasses.replace(result, details={**result.details, "mission_summary": {**ms, **a.as_dict()}})
