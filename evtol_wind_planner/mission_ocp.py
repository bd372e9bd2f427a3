"""The whole mission's optimal control problem: seven phases, one multiphase NLP (``profile: full``).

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
velocity to bank about). Each phase is transcribed by the configured scheme with its own mesh and its own
free duration (within configured bounds); the phases are linked by continuity of all six states and of time
(each phase starts when the previous ends), and the sum of the phases' energies is minimised as ONE NLP,
solved through the package's one IPOPT wrapper (:class:`evtol_wind_planner.solver.NlpSolver`).

With ``speed=free`` the cruise airspeed is free at the cruise ends (the transitions carry it), so the
cruise-only artefact - V pinned to V_cruise at both ends - is gone. With ``speed=fixed`` the transitions
accelerate to V_ref and decelerate from it, never faster (:meth:`MissionNlp.g_bounds`).

Keep-out zones: the zones the cruise altitude meets are rows of the climbing transition, the cruise and the
descent (the cruise profile's :func:`evtol_wind_planner.ocp.zone_rows`), in slots keyed like the cruise's.

Vortex-ring state: every phase carries the path constraint
:func:`evtol_wind_planner.power.vrs_descent_margin_mps` >= 0 (configured limits; see planner.yaml).

Wind per phase: the pad phases see the field at the pad's elevation, the cruise at the cruise altitude, the
climbing transition and the descent a :class:`~evtol_wind_planner.height_blend.HeightBlend` through every
level in between. With ``model.include_wind_rate_terms`` the rotors accelerate the ground velocity v + W:
F = m (a + dW/dt) + D v / |v| + m g e_up (:func:`~evtol_wind_planner.height_blend.wind_rate_mps2`) - the
eqs. 1-2 terms the cruise profile has; off by default, as the paper sets them to zero.

Cruise altitude ``optimal`` for a field without levels: the cruise altitude is a free variable of the same
NLP (only the density depends on it) - the bounds of :meth:`MissionNlp.bounds` take the band.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import geodesy
from .atmosphere import STANDARD_GRAVITY_MPS2, density_expression
from .config import Config, ConfigError
from .airspace import CIRCLE_PARAMS, PIECE_PARAMS
from .height_blend import phase_wind, wind_block_size, wind_rate_mps2
from .ocp import ACCEL_REF_MPS2, P, P_REF_W, earth_centred, great_circle_rows, mission_parameters, zone_rows
from .power import (CASADI, FLIGHT_NEWTON_STEPS, NLP_FLIGHT_NEWTON_STEPS, NUMPY, force_power_W, heading_frame_trim,
                    hover_induced_velocity_mps, vrs_descent_margin_mps)
from .result import PHASES
from .solver import Z_BOUNDS, NlpSolver, RawSolution, ipopt_options
from .surfaces import SURFACE_PADS, pad_block_size, pad_row_count, pad_rows
from .transcription import make_scheme
from .wind import WindField

PAD_PHASES = ("takeoff_hover", "vertical_climb", "vertical_descent", "landing_hover")
# the seven-phase NLP's schemes. Radau (degree 3) was measured and refused: on four of the paper's routes it ended at
# MAX_ITERATIONS (2), SOLVER_ERROR (1) or RESIM_MISS (1) where Hermite-Simpson plans all eight cases, and its OK
# plans cost 0.2 % less to 20 % more (dfw-crosswind fixed: 240.7 vs 200.4 MJ)
FULL_MISSION_SCHEMES = ("hermite_simpson",)
RADAU_NOTE = "Radau was measured and refused for the whole mission (docs/decisions.md)"
ZONE_PHASES = ("transition_climb", "cruise", "descent")   # with keep-out zone rows (the others: over a pad)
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
# full_mission.induced_velocity: implicit - the bounds of the variable w = v_i / v_h at every sample. The root of eq. 10
# on the momentum-theory branch is in (0, 1] for sin(alpha) >= 0 (w ~ v_h / V at speed: ~0.1 at 95 m/s) and above 1 in
# descent, where it is the largest of up to three positive roots; the VRS rows keep the descent below 0.25 v_h at low
# speed (w <= 1.14 there; the branch ends at the windmill-brake state, a descent of 2 v_h). The bounds keep IPOPT's
# iterates off w = 0 (a double root of the residual's w^2 factor) and far from the windmill branch; the guess
# (the explicit form on the guess) starts on the branch.
INDUCED_RATIO_MIN = 0.02
INDUCED_RATIO_MAX = 2.0
OUTPUT_NAMES = ("lat", "lon", "van", "vae", "h", "vz", "an", "ae", "az", "wn", "we", "Fn", "Fe", "Fu",
                "p_induced", "p_parasite", "p_profile", "t")


class PhaseOcp:
    """One phase's scaled dynamics, running cost and path constraints (the interface a scheme needs)."""

    nx, nu = NX, NU

    def __init__(self, name: str, mode: str, speed: str, wind: WindField, config: Config, knots: int = 0,
                 zone_slots: tuple[int, int] = (0, 0), surfaces: bool = False, sectors: bool = False):
        self.name, self.speed, self.sectors = name, speed, sectors
        self.config = config
        self.wind_template = wind
        self.knots = knots if name in BLEND_PHASES else 0      # a HeightBlend's knots (climb and descent)
        self.n_wind = wind_block_size(wind, self.knots)
        # keep-out zone slots (airspace.MissionAirspace.nlp_parameters) after the wind block, in the phases that
        # fly over the ground; every phase's p carries the block (one layout), the pad phases have no rows
        self.zone_slots = tuple(zone_slots)
        self.n_zone = zone_slots[0] * CIRCLE_PARAMS + zone_slots[1] * PIECE_PARAMS
        self.zone_rows = self.n_zone > 0 and name in ZONE_PHASES
        # the approach/departure surfaces' (and sectors') parameters, both pads, after the zones'; rows in the
        # phase that leaves the origin's pad and the one that reaches the destination's
        self.n_surface = 2 * pad_block_size(sectors) if surfaces else 0
        self.surface_pad = SURFACE_PADS.get(name) if surfaces else None
        self.np = len(P) + self.n_wind + self.n_zone + self.n_surface
        self.great_circle = mode == "great_circle" and name not in PAD_PHASES
        self.along_track = mode == "great_circle" and name == "cruise"
        lim = config.planner.limits
        # full_mission.induced_velocity: implicit - v_i / v_h is an algebraic variable of every sample (the
        # transcription's na) and eq. 10's residual the last path row
        self.implicit = config.planner.full_mission.induced_velocity == "implicit"
        self.na = 1 if self.implicit else 0
        x, u, z, s = ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("z"), ca.SX.sym("s")
        a = ca.SX.sym("a", self.na)
        p = ca.SX.sym("p", self.np)
        dx, dJ, g, out = self._point(x, u, z, p, s, a[0] if self.implicit else None)
        self.ng = g.shape[0]
        args = [x, u, z, p, s] + ([a] if self.implicit else [])
        self.point = ca.Function("point", args, [dx, dJ, g])
        self.outputs = ca.Function("outputs", args, [out])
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
        if self.surface_pad is not None:   # above the pad's approach/departure surface (and within its sector)
            lbg += [0.0] * pad_row_count(sectors)
            ubg += [np.inf] * pad_row_count(sectors)
            node += [False] * pad_row_count(sectors)
        if self.implicit:                  # eq. 10 at the sample's v_i / v_h (every sample has its own)
            lbg.append(0.0)
            ubg.append(0.0)
            node.append(False)
        self.path_lbg, self.path_ubg = np.array(lbg), np.array(ubg)
        self.path_node_only = np.array(node)

    def induced_ratio_guess(self, X: np.ndarray, U: np.ndarray, V_ref: float) -> np.ndarray:
        """v_i / v_h of eq. 10 by the explicit form (:func:`~evtol_wind_planner.power.force_power_W`) at the
        samples' scaled states X (n, 6) and controls U (n, 3): the implicit form's guess (no wind-rate terms)."""
        ac, fm = self.config.aircraft, self.config.planner.full_mission
        h = H_REF_M * X[:, 4]
        rho = density_expression(h)
        terms, (fn, fe, fu) = force_power_W(V_ref * X[:, 2], V_ref * X[:, 3], VZ_REF_MPS * X[:, 5],
                                            *(ACCEL_REF_MPS2 * U.T), rho, ac, NUMPY,
                                            airspeed_floor_mps=fm.airspeed_floor_mps, steps=FLIGHT_NEWTON_STEPS)
        vh = hover_induced_velocity_mps(np.sqrt(fn ** 2 + fe ** 2 + fu ** 2), rho, ac, NUMPY)
        return np.clip(terms.induced_velocity_mps / vh, INDUCED_RATIO_MIN, INDUCED_RATIO_MAX)

    def _point(self, x, u, z, p, s, induced_ratio=None):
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
            dwn, dwe = wind_rate_mps2(wind, lat_dot, lon_dot, dw_dh, vz)
        terms, (Fn, Fe, Fu) = force_power_W(van, vae, vz, an + dwn, ae + dwe, az, rho, ac, CASADI,
                                             airspeed_floor_mps=floor, steps=NLP_FLIGHT_NEWTON_STEPS,
                                             induced_ratio=induced_ratio)
        power_W = terms.total_W
        dx = ca.vertcat(tf * lat_dot / L, tf * lon_dot * ca.cos(lat_o) / L, tf * an / V_ref, tf * ae / V_ref,
                        tf * vz / H_REF_M, tf * az / VZ_REF_MPS)
        dJ = tf * power_W / (P_REF_W * t_ref) + p[P["w_time"]] * z   # energy (+ w_time t_f / t_ref)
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
        if self.surface_pad is not None:
            size = pad_block_size(self.sectors)
            base = len(P) + self.n_wind + self.n_zone + self.surface_pad * size
            g += pad_rows(x[0], x[1], h, L * R, p[base:base + size], ca.cos(lat) / ca.cos(lat_o), self.sectors)
        if induced_ratio is not None:
            g.append(terms.eq10_residual)
        out = ca.vertcat(lat, lon, van, vae, h, vz, an, ae, az, wn, we, Fn, Fe, Fu,
                         terms.induced_W, terms.parasite_W, terms.profile_W, t)
        return dx, dJ, ca.vertcat(*g), out


@dataclass
class PhaseLayout:
    name: str
    ocp: PhaseOcp
    scheme: object       # transcription.HermiteSimpson or RadauCollocation
    offset: int          # first index of the phase's variables in the global w
    nw: int
    tr: object           # Transcribed (indices local to the phase)

    def idx(self, local):
        return self.offset + np.asarray(local)


class MissionNlp:
    """The multiphase NLP for one (mode, speed, wind structure), built once."""

    def __init__(self, mode: str, speed: str, wind: WindField, config: Config, max_wall_time_s: float | None = None,
                 knots: tuple[int, int] = (2, 2), zone_slots: tuple[int, int] = (0, 0), phases: tuple = PHASES,
                 arrival_row: bool = False, surfaces: bool = False, sectors: bool = False):
        """``knots``: of the climbing transition's and the descent's :class:`HeightBlend`; ``zone_slots``:
        keep-out zone slots (circles, polygon pieces) in the transitions and the cruise; ``phases``: the ones
        flown, in order - all of :data:`PHASES`, or in flight the rest of them from ``transition_climb`` (to
        the cruise altitude, climbing or descending) or from ``cruise``; ``arrival_row``: one more row, the
        mission's duration over the sum of the phases' t_ref, bounded by :meth:`g_bounds`' arrival window;
        ``surfaces``: rows keeping departure and arrival above their pads' surfaces (``sectors``: in their sectors)."""
        if config.planner.transcription.scheme not in FULL_MISSION_SCHEMES:
            raise ConfigError(f"transcription.scheme: {config.planner.transcription.scheme!r} is not supported by "
                              f"profile: full (one of {list(FULL_MISSION_SCHEMES)}); {RADAU_NOTE}")
        if tuple(phases) not in (PHASES, PHASES[2:], PHASES[3:]):
            raise ValueError(f"phases: {phases!r} is not the whole mission nor its rest from transition_climb "
                             f"or cruise")
        self.mode, self.speed, self.config = mode, speed, config
        self.names = tuple(phases)
        self.cruise = self.names.index("cruise")
        fm = config.planner.full_mission
        t_build = time.perf_counter()
        self.phases = self._layout(wind, knots, zone_slots, surfaces, sectors)
        self.nw = sum(ph.nw for ph in self.phases)
        K = len(self.names)
        # global parameters: the mission head (ocp.P), each phase's t_ref, each phase's wind block (a climbing
        # or descending phase's holds two fields and their heights: HeightBlend)
        sizes = [ph.ocp.n_wind for ph in self.phases]
        starts = len(P) + K + np.concatenate([[0], np.cumsum(sizes)]).astype(int)
        self.wind_slices = [slice(int(a), int(b)) for a, b in zip(starts[:-1], starts[1:])]
        n_zone = self.phases[0].ocp.n_zone
        self.zone_slice = slice(int(starts[-1]), int(starts[-1]) + n_zone)     # shared by every phase
        n_surface = self.phases[0].ocp.n_surface
        self.surface_slice = slice(self.zone_slice.stop, self.zone_slice.stop + n_surface)   # shared too
        self.np = self.surface_slice.stop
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
                rows, samples = ph.scheme.path_rows(NX, ph.ocp.ng, SPEED_ROW)
                # not at the sample shared with the cruise: its |v_h| = V_ref row holds there, and a cap on the
                # same sample made a degenerate pair of active rows IPOPT stalled on
                shared = ph.tr.sample_s.size - 1 if ph.name == "transition_climb" else 0
                self.speed_cap_rows.append(row + rows[samples != shared])
            row += ph.tr.g.shape[0] + (NX if k > 0 else 0)
            wk = w[ph.offset:ph.offset + ph.nw]
            pk = ca.vertcat(*[t_start if i == P["t0"] else t_refs[k] if i == P["t_ref"] else head[i]
                              for i in range(len(P))],
                            p[self.wind_slices[k]], p[self.zone_slice], p[self.surface_slice])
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
        self.arrival_row = None
        if arrival_row:      # the mission's duration, in units of the sum of the phases' t_ref
            self.arrival_row = row
            G.append((t_start - head[P["t0"]]) / ca.sum1(t_refs))
            lbg.append(np.array([-np.inf]))
            ubg.append(np.array([np.inf]))
            row += 1
        J = J / ca.sum1(t_refs)
        self.lbg, self.ubg = np.concatenate(lbg), np.concatenate(ubg)
        assert row == self.lbg.size
        self.speed_cap_rows = np.concatenate(self.speed_cap_rows) if self.speed_cap_rows else np.zeros(0, int)
        ip = config.planner.ipopt
        nlp = {"x": w, "p": p, "f": J, "g": ca.vertcat(*G)}
        # cold starts take full_mission.mu_strategy (monotone: 37-63 iterations on the paper's routes where
        # adaptive took 86-500) from the barrier full_mission.mu_init (1e-4: 1478 iterations over the pin's 30
        # full cases where IPOPT's 0.1 took 2723; planner.yaml); a warm start (primal and dual, mu from 1e-6)
        # the cruise's ipopt.mu_strategy (adaptive: 5-6 iterations from the last route's solution where
        # monotone needs ~20)
        self.solver = NlpSolver("evtol_mission", nlp, ipopt_options(
            config, max_wall_time_s, mu_strategy=fm.mu_strategy, max_iter=max(ip.max_iter, 500),
            mu_init=fm.mu_init, extra=EXTRA_IPOPT))
        self.outputs = [ph.ocp.outputs.map(ph.scheme.sample_s().size) for ph in self.phases]
        self.energy = [ca.Function("f", [ph.tr.w, ph.tr.p], [ph.tr.f]) for ph in self.phases]
        self.build_time_s = time.perf_counter() - t_build

    def _layout(self, wind: WindField, knots, zone_slots, surfaces: bool, sectors: bool) -> list[PhaseLayout]:
        """Each phase's OCP transcribed on its mesh, laid out one after another in the decision vector."""
        fm, tc = self.config.planner.full_mission, self.config.planner.transcription
        segs = {"takeoff_hover": fm.hover_segments, "landing_hover": fm.hover_segments,
                "vertical_climb": fm.vertical_segments, "vertical_descent": fm.vertical_segments,
                "transition_climb": fm.transition_segments, "descent": fm.transition_segments,
                "cruise": tc.segments}
        phases, off = [], 0
        for name in self.names:
            ocp = PhaseOcp(name, self.mode, self.speed, wind, self.config,
                           knots[0] if name == "transition_climb" else knots[1], zone_slots, surfaces, sectors)
            # the cruise mesh of the cruise-only problem: clustered toward the ends for speed=free
            clus = tc.end_clustering if name == "cruise" and self.speed == "free" else 0.0
            scheme = make_scheme(tc.scheme, segs[name], tc.radau_degree, clus)
            tr = scheme.transcribe(ocp)
            phases.append(PhaseLayout(name, ocp, scheme, off, tr.w.shape[0], tr))
            off += tr.w.shape[0]
        return phases

    # -- parameters, bounds, guess --------------------------------------------------------------------
    def parameters(self, mission, winds: list[WindField], t_refs, V_ref, zone_p=None,
                   time_weight: float = 0.0, surface_p=None) -> np.ndarray:
        """``zone_p``: MissionAirspace.nlp_parameters for this NLP's zone slots (None: no slots);
        ``time_weight``: of the mission's duration in the objective (0: energy only); ``surface_p``: both pads'
        surface blocks (:func:`surface_parameters`; None: no surfaces)."""
        head = mission_parameters(mission, 1.0, V_ref, time_weight)
        zp = np.zeros(0) if zone_p is None else np.asarray(zone_p, float)
        if zp.size != self.zone_slice.stop - self.zone_slice.start:
            raise ValueError(f"zone parameters: {zp.size} values for {self.zone_slice.stop - self.zone_slice.start}")
        sp = np.zeros(0) if surface_p is None else np.asarray(surface_p, float)
        if sp.size != self.surface_slice.stop - self.surface_slice.start:
            raise ValueError(f"surface parameters: {sp.size} values for "
                             f"{self.surface_slice.stop - self.surface_slice.start}")
        return np.concatenate([head, np.asarray(t_refs, float)] + [w.parameter_vector() for w in winds] + [zp, sp])

    def bounds(self, mission, h_o: float, h_d: float, h_cruise: tuple[float, float], V_ref: float, t_refs,
               start: tuple | None = None):
        """lbx, ubx of a solve. ``start``: in flight, the first sample's (v_N, v_E air m/s, h m MSL, V_z m/s) -
        at the mission's origin (the state's position); ``h_o`` is then the state's height."""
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
            down = start is not None and k == 0 and h_o > h_cruise[1]   # in flight above the cruise: descend to it
            if fm.monotone_altitude and name == "transition_climb":
                box(5, *((-fm.max_descent_rate_mps / VZ_REF_MPS, 0.0) if down else (0.0, fm.max_climb_rate_mps / VZ_REF_MPS)))
            elif fm.monotone_altitude and name == "descent":
                box(5, -fm.max_descent_rate_mps / VZ_REF_MPS, 0.0)
            if name == "transition_climb" and start is not None and k == 0:
                box(4, min(h_o, h_cruise[0]) / H_REF_M, max(h_o, band_hi) / H_REF_M)
                pin(last[4], h_cruise[0] / H_REF_M, h_cruise[1] / H_REF_M)
                pin(last[5], 0.0)
            elif name == "transition_climb":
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
            if start is not None and k == 0:     # in flight: the first sample is the state
                van, vae, h0, vz0 = start
                for i, v in enumerate((0.0, 0.0, van / V_ref, vae / V_ref, h0 / H_REF_M, vz0 / VZ_REF_MPS)):
                    pin(first[i], v)
            if ph.tr.a_index is not None:     # v_i / v_h (full_mission.induced_velocity: implicit)
                box(0, INDUCED_RATIO_MIN, INDUCED_RATIO_MAX, ph.idx(ph.tr.a_index))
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

    def g_bounds(self, V_ref: float, arrival: tuple[float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(lbg, ubg) for a mission flown at V_ref: with speed=fixed the transitions accelerate to V_ref and
        decelerate from it, never faster (their rows are (|v_h| / max_airspeed)^2); ``arrival`` the window of
        the mission's duration in units of the sum of the phases' t_ref (the arrival row)."""
        lbg, ubg = self.lbg, self.ubg.copy()
        ubg[self.speed_cap_rows] = (V_ref / self.config.planner.limits.max_airspeed_mps) ** 2
        if arrival is not None:
            if self.arrival_row is None:
                raise ValueError("an arrival window needs a MissionNlp built with arrival_row=True")
            lbg = lbg.copy()
            lbg[self.arrival_row], ubg[self.arrival_row] = arrival
        return lbg, ubg

    def solve(self, p, w0, lbx, ubx, lam_x0=None, lam_g0=None, V_ref=None, arrival=None) -> RawSolution:
        """One solve (warm when both multipliers are given) with the row bounds of :meth:`g_bounds`."""
        lbg, ubg = self.g_bounds(V_ref, arrival) if V_ref is not None else (self.lbg, self.ubg)
        return self.solver.solve(p, w0, lbx, ubx, lbg, ubg, lam_x0, lam_g0)

    def phase_outputs(self, w, p):
        """Per phase: dict of output arrays at its samples, and the phase's energy (J) by its quadrature."""
        K = len(self.names)
        head, t_refs = p[:len(P)].copy(), p[len(P):len(P) + K]
        out, t0 = [], head[P["t0"]]
        for k, ph in enumerate(self.phases):
            lw = w[ph.offset:ph.offset + ph.nw]
            hk = head.copy()
            hk[P["t0"]], hk[P["t_ref"]] = t0, t_refs[k]
            pk = np.concatenate([hk, p[self.wind_slices[k]], p[self.zone_slice], p[self.surface_slice]])
            X, U, z = lw[ph.tr.x_index], ph.tr.u_samples @ lw[ph.tr.u_index], float(lw[ph.tr.z_index])
            alg = () if ph.tr.a_index is None else (lw[ph.tr.a_index].T,)
            o = np.asarray(self.outputs[k](X.T, U.T, z, pk, ph.scheme.sample_s()[None, :], *alg))
            d = {name: o[i] for i, name in enumerate(OUTPUT_NAMES)}
            d.update(_heading_and_trim(d))
            f = float(self.energy[k](lw, pk)) - head[P["w_time"]] * z    # the quadrature of the power alone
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


