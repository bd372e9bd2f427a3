"""The optimal control problem of Section III, in scaled form, as CasADi functions.

States (physical): latitude lat, longitude lon (rad), heading psi (rad, an *angle*: continuous between
nodes by construction, so IPOPT cannot exploit a 2 pi wrap) and, for ``speed=free``, the airspeed V.
Controls: turn rate dpsi/dt (rad/s) and, for ``speed=free``, the acceleration dV/dt (m/s^2).

Given V, dV/dt and dpsi/dt, eqs. 1 and 2 and the vertical balance eq. 18 fix the thrust T, the
tip-path-plane pitch theta and roll phi exactly (:func:`evtol_wind_planner.power.quasi_steady_trim`),
so the NLP carries the one or two free controls and T, theta, phi are reported from them: the same
equations, with the two algebraic constraints solved in closed form instead of handed to IPOPT.

* ``speed=fixed`` - the paper's quasi-steady cruise: V = V_cruise (or the mission's airspeed) throughout,
  dV/dt = 0. The paper's results imply it (its durations equal distance / (V_cruise + wind) within
  rounding).
* ``speed=free`` - V is a state, its rate a control, and the airspeed is *pinned at both ends* to the
  mission's airspeed (default V_cruise). Left free at the ends, the optimizer would "save" energy by
  spending kinetic energy it was handed for free at the top of climb (trap (a)); a quasi-steady free
  airspeed (V a control with dV/dt = 0 imposed) avoids that too but cannot be re-simulated: the
  independent integration of eq. 1 would never reach the speeds the plan assumes.

Objective: energy J = int P_required dt (eq. 17). Path constraints: P <= P_max (eq. 19), |phi| <= phi_max,
and in ``great_circle`` mode eq. 23. Free final time; the flight starts at the origin (top of climb) and
ends at the destination (top of descent); the headings at both ends are free.

Eq. 23 as a path constraint. With (lat1, lon1) the *current* position, eq. 20 is the course of the great
circle to the destination, and eq. 23 states that the ground velocity points along it. That form
vanishes identically at the destination (both factors are multiples of sin of the remaining arc), which
breaks constraint qualification at the last node. We use the same constraint divided by that factor:
the ground velocity is parallel to the tangent n x p of the great circle of the mission (n the unit normal
of its plane, p the position). On the great circle the two are the same equation; the tangent form is
regular everywhere, and d(p.n)/dt = 0 keeps the path on the plane of the great circle.

Scaling. Positions are offsets from the origin in units of the route's central angle L:
lat = lat_o + L xi_n, lon = lon_o + L xi_e / cos(lat_o); time is s in [0, 1] with t = t0 + t_f s and
t_f = t_ref z; turn rate = OMEGA_REF u_0; airspeed = V_ref x_3; dV/dt = ACCEL_REF u_1; energy in units
of P_REF t_ref.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import geodesy
from .airspace import CIRCLE_PARAMS, PIECE_EDGES, PIECE_PARAMS
from .atmosphere import density_kgpm3
from .config import Config
from .height_blend import wind_rate_mps2
from .mission import OPTIMISATION_MODES, SPEEDS
from .power import CASADI, cruise_power_W, wind_rate_along_across
from .wind import WindField

OMEGA_REF_RADPS = 0.01   # turn-rate scale
ACCEL_REF_MPS2 = 0.1     # acceleration scale
P_REF_W = 1.0e5          # power scale (the cruise needs ~1.6e5 W)

# parameter vector layout (before the wind's own parameters): origin and destination (rad), the route's
# central angle L (rad), departure epoch t0 (s), the time and airspeed scales, the unit normal of the
# route's great-circle plane, and the weight of the flight time in the objective (0: energy only; large: the
# fastest flight - the earliest arrival an arrival window can ask for)
P_FIELDS = ("lat_o", "lon_o", "lat_d", "lon_d", "L", "t0", "t_ref", "V_ref", "n_x", "n_y", "n_z", "w_time")
P = {name: i for i, name in enumerate(P_FIELDS)}
NP_MISSION = len(P_FIELDS)


@dataclass(frozen=True)
class OcpSpec:
    """What fixes the NLP's structure (the cache key of the solver)."""

    mode: str                    # wind_optimal | great_circle
    speed: str                   # fixed | free
    wind_key: tuple              # WindField.structure_key()
    wind_rate_terms: bool
    zone_slots: tuple = (0, 0)   # keep-out zone slots (circles, convex polygon pieces), see evtol_wind_planner.airspace
    in_flight: bool = False      # from a state in flight: the mesh refined at the start


def great_circle_rows(lat, lon, vn, ve, p, V_ref, min_along_track_speed_mps):
    """Eq. 23 in tangent form (module docstring): the ground velocity (vn, ve) parallel to n x p, n the
    unit normal of the route's great-circle plane (parameters ``n_x..n_z``), p the position; returns
    (cross-track ground speed, along-track ground speed - the minimum), both divided by V_ref (CasADi)."""
    n = ca.vertcat(p[P["n_x"]], p[P["n_y"]], p[P["n_z"]])
    pos = ca.vertcat(ca.cos(lat) * ca.cos(lon), ca.cos(lat) * ca.sin(lon), ca.sin(lat))
    tang = ca.cross(n, pos)
    e_n = ca.vertcat(-ca.sin(lat) * ca.cos(lon), -ca.sin(lat) * ca.sin(lon), ca.cos(lat))
    e_e = ca.vertcat(-ca.sin(lon), ca.cos(lon), 0)
    tn, te = ca.dot(tang, e_n), ca.dot(tang, e_e)
    return (ve * tn - vn * te) / V_ref, (vn * tn + ve * te - min_along_track_speed_mps) / V_ref


class CruiseOcp:
    """Scaled dynamics, running cost and path constraints for one :class:`OcpSpec`."""

    def __init__(self, spec: OcpSpec, wind: WindField, config: Config):
        if spec.mode not in OPTIMISATION_MODES:
            raise ValueError(f"mode {spec.mode!r} is not an optimisation mode ({', '.join(OPTIMISATION_MODES)})")
        if spec.speed not in SPEEDS:
            raise ValueError(f"speed {spec.speed!r} unknown ({', '.join(SPEEDS)})")
        self.spec = spec
        self.config = config
        self.wind_template = wind
        self.nu = 1 if spec.speed == "fixed" else 2
        self.nx = 3 if spec.speed == "fixed" else 4
        self.n_wind = len(wind.parameter_vector())
        # keep-out zone parameters follow the wind's (evtol_wind_planner.airspace: one row per slot)
        self.n_circle_slots, self.n_piece_slots = spec.zone_slots
        self.n_zone = self.n_circle_slots * CIRCLE_PARAMS + self.n_piece_slots * PIECE_PARAMS
        self.np = NP_MISSION + self.n_wind + self.n_zone
        ac = config.aircraft
        self.h = ac.cruise_altitude_m
        self.R = geodesy.EARTH_RADIUS_M + self.h
        self.rho = density_kgpm3(self.h)
        self._build()

    # ------------------------------------------------------------------------------------------------
    def physical(self, x, u, z, p):
        """Physical quantities at one point (CasADi SX): a dict of expressions."""
        ac, lim = self.config.aircraft, self.config.planner.limits
        lat_o, lon_o, L, t_ref, V_ref = p[P["lat_o"]], p[P["lon_o"]], p[P["L"]], p[P["t_ref"]], p[P["V_ref"]]
        lat = lat_o + L * x[0]
        lon = lon_o + L * x[1] / ca.cos(lat_o)
        psi = x[2]
        omega = OMEGA_REF_RADPS * u[0]
        free = self.nu == 2
        V = V_ref * x[3] if free else V_ref
        accel = ACCEL_REF_MPS2 * u[1] if free else 0.0
        tf = t_ref * z
        return dict(lat=lat, lon=lon, psi=psi, omega=omega, V=V, accel=accel, tf=tf, ac=ac, lim=lim)

    def _point(self, x, u, z, p, s):
        q = self.physical(x, u, z, p)
        ac = q["ac"]
        lat, lon, psi, omega, V, tf = q["lat"], q["lon"], q["psi"], q["omega"], q["V"], q["tf"]
        t = p[P["t0"]] + tf * s
        pw = p[NP_MISSION:NP_MISSION + self.n_wind]
        wind = self.wind_template.function(lat, lon, t, pw)
        wn, we = wind[0], wind[1]
        vn = V * ca.cos(psi) + wn
        ve = V * ca.sin(psi) + we
        lat_dot = vn / self.R                      # eq. 3
        lon_dot = ve / (self.R * ca.cos(lat))      # eq. 4
        along = across = 0.0
        if self.spec.wind_rate_terms:  # total derivatives along the flight, for eqs. 1-2
            along, across = wind_rate_along_across(*wind_rate_mps2(wind, lat_dot, lon_dot), psi, CASADI)
        terms, trim = cruise_power_W(V, omega, self.rho, ac, CASADI, along, across, q["accel"])
        power_W = terms.total_W
        L, t_ref, V_ref = p[P["L"]], p[P["t_ref"]], p[P["V_ref"]]
        dx = [tf * lat_dot / L, tf * lon_dot * ca.cos(p[P["lat_o"]]) / L, tf * omega]
        if self.nx == 4:
            dx.append(tf * q["accel"] / V_ref)
        dx = ca.vertcat(*dx)
        dJ = tf * power_W / (P_REF_W * t_ref) + p[P["w_time"]] * z   # energy (+ w_time t_f / t_ref)
        g = [power_W / ac.max_power_W, trim.roll_rad / q["lim"].max_bank_rad]
        if self.spec.mode == "great_circle":
            g += list(great_circle_rows(lat, lon, vn, ve, p, V_ref, q["lim"].min_along_track_speed_mps))
        if self.n_zone:
            g += self._zone_rows(earth_centred(lat, lon), p)
        outputs = ca.vertcat(lat, lon, V, psi, omega, wn, we, trim.thrust_N, trim.pitch_rad, trim.roll_rad,
                             terms.induced_W, terms.parasite_W, terms.profile_W, t)
        return dx, dJ, ca.vertcat(*g), outputs

    def _zone_rows(self, pos, p):
        """One row >= 0 per zone slot at Earth-centred position ``pos`` (:func:`zone_rows`)."""
        return zone_rows(pos, p[NP_MISSION + self.n_wind:], self.R, self.R * p[P["L"]],
                         self.config.planner.airspace.smoothing_m, self.n_circle_slots, self.n_piece_slots)

    OUTPUT_NAMES = ("lat", "lon", "V", "psi", "omega", "wn", "we", "thrust", "pitch", "roll",
                    "p_induced", "p_parasite", "p_profile", "t")

    def _build(self):
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        z = ca.SX.sym("z")
        p = ca.SX.sym("p", self.np)
        s = ca.SX.sym("s")
        dx, dJ, g, out = self._point(x, u, z, p, s)
        self.ng = g.shape[0]
        self.point = ca.Function("point", [x, u, z, p, s], [dx, dJ, g], ["x", "u", "z", "p", "s"],
                                 ["dx", "dJ", "g"])
        self.outputs = ca.Function("outputs", [x, u, z, p, s], [out])
        self.lim = self.config.planner.limits
        # P / P_max <= 1 (eq. 19); |phi| / phi_max <= 1; great_circle: cross-track ground speed = 0 (eq. 23),
        # along-track ground speed >= the configured minimum
        lbg, ubg = [-np.inf, -1.0], [1.0, 1.0]
        if self.spec.mode == "great_circle":
            lbg += [0.0, 0.0]
            ubg += [0.0, np.inf]
        n_slots = self.n_circle_slots + self.n_piece_slots
        lbg += [0.0] * n_slots     # keep-out zones: every row >= 0
        ubg += [np.inf] * n_slots
        self.path_lbg, self.path_ubg = np.array(lbg, float), np.array(ubg, float)
        # eq. 23 (an equality in the one node control) holds at the nodes only; the inequalities everywhere
        self.path_node_only = np.array([False, False] + [True, False] * (self.spec.mode == "great_circle")
                                       + [False] * n_slots)

    def control_bounds(self):
        lim = self.lim
        w = lim.max_turn_rate_radps / OMEGA_REF_RADPS
        if self.nu == 1:
            return np.array([-w]), np.array([w])
        a = lim.max_acceleration_mps2 / ACCEL_REF_MPS2
        return np.array([-w, -a]), np.array([w, a])

    def state_bounds(self, V_ref: float):
        """Bounds of the scaled states (positions and heading free; airspeed within the limits)."""
        lo, hi = np.full(self.nx, -np.inf), np.full(self.nx, np.inf)
        if self.nx == 4:
            lo[3], hi[3] = self.lim.min_airspeed_mps / V_ref, self.lim.max_airspeed_mps / V_ref
        return lo, hi

    # ------------------------------------------------------------------------------------------------
    def parameters(self, mission, wind: WindField, t_ref_s: float, V_ref_mps: float,
                   time_weight: float = 0.0) -> np.ndarray:
        return np.concatenate([mission_parameters(mission, t_ref_s, V_ref_mps, time_weight), wind.parameter_vector()])


def mission_parameters(mission, t_ref_s: float, V_ref_mps: float, time_weight: float = 0.0) -> np.ndarray:
    """The head of every OCP's parameter vector (:data:`P_FIELDS`): end points, central angle, departure,
    the time and airspeed scales, the route's great-circle normal, the time weight of the objective."""
    L = mission.central_angle_rad()
    n = geodesy.great_circle_normal(mission.origin_lat, mission.origin_lon, mission.destination_lat,
                                    mission.destination_lon)
    head = [mission.origin_lat, mission.origin_lon, mission.destination_lat, mission.destination_lon, L,
            mission.departure_time_s, t_ref_s, V_ref_mps, *n, time_weight]
    return np.asarray(head, float)


def zone_rows(pos, pz, R: float, route_m, smoothing_m: float, n_circle_slots: int, n_piece_slots: int) -> list:
    """One row >= 0 per zone slot at Earth-centred unit position ``pos`` (module docstring of
    evtol_wind_planner.airspace; ``pz`` the slots' parameters, MissionAirspace.nlp_parameters), scaled by the
    route length: circles R^2 |pos - c|^2 - b (exact chord form), convex polygon pieces the log-sum-exp of
    their signed edge distances (m). R: the sphere's radius (m; Earth's plus the cruise altitude)."""
    ell = smoothing_m
    rows = []
    for k in range(n_circle_slots):
        b = pz[k * CIRCLE_PARAMS: (k + 1) * CIRCLE_PARAMS]
        d = pos - b[0:3]
        rows.append(b[4] * (R ** 2 * ca.dot(d, d) - b[3]) / route_m ** 2 + (1 - b[4]))
    base = n_circle_slots * CIRCLE_PARAMS
    E = PIECE_EDGES
    for k in range(n_piece_slots):
        b = pz[base + k * PIECE_PARAMS: base + (k + 1) * PIECE_PARAMS]
        e = [R * ca.dot(b[3 * i: 3 * i + 3], pos) - b[3 * E + i] for i in range(E)]
        top = e[0]
        for ei in e[1:]:
            top = ca.fmax(top, ei)   # shift for a stable log-sum-exp (its value and derivatives are smooth)
        lse = top + ell * ca.log(sum(ca.exp((ei - top) / ell) for ei in e))
        rows.append(lse / route_m)
    return rows


def earth_centred(lat, lon):
    """Earth-centred unit vector of a point (CasADi)."""
    return ca.vertcat(ca.cos(lat) * ca.cos(lon), ca.cos(lat) * ca.sin(lon), ca.sin(lat))
