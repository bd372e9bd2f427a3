"""ocp.py: the cruise OCP's rows at single points against hand computation.

Truth: eqs. 3-4 (lat' = (V cos psi + W_N) / (R + h), lon' = (V sin psi + W_E) / ((R + h) cos lat)) with the
paper's linear wind; the power of a level turn (or an accelerating one) by momentum theory
(test/core/independent_flight.py; eq. 10 by bracketing); the great circle's tangent and positions by pyproj's
geodesics on the sphere R + h; a point's chord to a circle's centre, 2 R sin(theta / 2), and its distance to a
great-circle plane, R sin(delta).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from independent_flight import EARTH_RADIUS_M, G_MPS2, eq10_induced_velocity, momentum_theory
from pyproj import Geod

from evtol_wind_planner.airspace import CIRCLE_PARAMS, PIECE_EDGES, PIECE_PARAMS
from evtol_wind_planner.config import load_config
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.ocp import (ACCEL_REF_MPS2, NP_MISSION, OMEGA_REF_RADPS, P, P_REF_W, CruiseOcp, OcpSpec,
                                    great_circle_rows, mission_parameters, zone_rows)
from evtol_wind_planner.wind import LinearWind, paper_wind

ORIGIN, DEST = (40.70, -74.18), (40.35, -73.80)


@pytest.fixture(scope="module")
def cfg():
    return load_config()


def _sphere(cfg):
    R = EARTH_RADIUS_M + cfg.aircraft.cruise_altitude_m
    return R, Geod(a=R, b=R)


def _unit(lat_deg, lon_deg):
    la, lo = math.radians(lat_deg), math.radians(lon_deg)
    return np.array([math.cos(la) * math.cos(lo), math.cos(la) * math.sin(lo), math.sin(la)])


def _isa_density(h):
    T = 288.15 - 0.0065 * h
    return 101325.0 * (T / 288.15) ** (9.80665 / (287.05287 * 0.0065)) / (287.05287 * T)


def _params(cfg, t_ref, V_ref, wind, extra=()):
    """The OCP's parameter vector written from P_FIELDS by hand: end points, L (pyproj), t0, scales, the normal
    of the route's plane (numpy cross product), then the wind's and the zones' parameters."""
    R, geod = _sphere(cfg)
    L = geod.inv(ORIGIN[1], ORIGIN[0], DEST[1], DEST[0])[2] / R
    n = np.cross(_unit(*ORIGIN), _unit(*DEST))
    head = np.zeros(NP_MISSION)
    vals = dict(lat_o=math.radians(ORIGIN[0]), lon_o=math.radians(ORIGIN[1]), lat_d=math.radians(DEST[0]),
                lon_d=math.radians(DEST[1]), L=L, t0=1.7e9, t_ref=t_ref, V_ref=V_ref)
    for k, v in vals.items():
        head[P[k]] = v
    head[[P["n_x"], P["n_y"], P["n_z"]]] = n / np.linalg.norm(n)
    return np.concatenate([head, wind.parameter_vector(), np.asarray(extra, float)]), L


def test_mission_parameters_by_hand(cfg):
    m = Mission.from_degrees(ORIGIN, DEST, departure_time_s=1.7e9)
    p = mission_parameters(m, 1100.0, 48.0)
    want, _ = _params(cfg, 1100.0, 48.0, LinearWind(0, 0, 0, 0, 0, 0))
    np.testing.assert_allclose(p, want[:NP_MISSION], rtol=1e-12, atol=1e-15)   # measured: equal to 1e-16


def test_cruise_dynamics_cost_and_path_rows_are_eqs_3_4_and_the_turning_power(cfg):
    ac = cfg.aircraft
    wind = paper_wind("ny")                                     # W = a + b lat + c lon, eqs. 26-27
    ocp = CruiseOcp(OcpSpec("wind_optimal", "fixed", wind.structure_key(), False), wind, cfg)
    assert (ocp.nx, ocp.nu, ocp.ng) == (3, 1, 2)
    t_ref, V = 1200.0, 50.41
    p, L = _params(cfg, t_ref, V, wind)
    x, u, z, s = np.array([0.3, -0.2, 1.1]), np.array([4.0]), 1.05, 0.4
    dx, dJ, g = (np.ravel(v) for v in ocp.point(x, u, z, p, s))
    R = EARTH_RADIUS_M + ac.cruise_altitude_m
    lat_o, lon_o = math.radians(ORIGIN[0]), math.radians(ORIGIN[1])
    lat, lon, psi = lat_o + L * x[0], lon_o + L * x[1] / math.cos(lat_o), x[2]
    wn = 1218.0 - 691.3 * lat + 539.4 * lon
    we = 380.0 - 253.5 * lat + 153.9 * lon
    tf = t_ref * z
    lat_dot = (V * math.cos(psi) + wn) / R                                    # eq. 3
    lon_dot = (V * math.sin(psi) + we) / (R * math.cos(lat))                  # eq. 4
    omega = OMEGA_REF_RADPS * u[0]
    np.testing.assert_allclose(dx, [tf * lat_dot / L, tf * lon_dot * math.cos(lat_o) / L, tf * omega], rtol=1e-13)
    # the power of a level turn at omega: the bank that gives the centripetal force m V omega
    rho = _isa_density(ac.cruise_altitude_m)
    D = ac.drag_area_m2 * 0.5 * rho * V ** 2
    bank = math.atan2(ac.mass_kg * V * omega, math.hypot(D, ac.mass_kg * G_MPS2))
    power = momentum_theory(ac, rho, V, bank)[0]["total_W"]
    assert dJ[0] == pytest.approx(tf * power / (P_REF_W * t_ref), rel=1e-10)   # measured 3e-16
    np.testing.assert_allclose(g, [power / ac.max_power_W, bank / cfg.planner.limits.max_bank_rad], rtol=1e-10)
    np.testing.assert_array_equal(ocp.path_lbg, [-np.inf, -1.0])
    np.testing.assert_array_equal(ocp.path_ubg, [1.0, 1.0])


def test_free_speed_adds_the_airspeed_state_and_the_acceleration_power(cfg):
    ac = cfg.aircraft
    wind = LinearWind(4.0, 0.0, 0.0, -3.0, 0.0, 0.0)
    ocp = CruiseOcp(OcpSpec("wind_optimal", "free", wind.structure_key(), False), wind, cfg)
    assert (ocp.nx, ocp.nu) == (4, 2)
    t_ref, V_ref = 1000.0, 50.0
    p, L = _params(cfg, t_ref, V_ref, wind)
    x, u, z = np.array([0.1, 0.1, 0.7, 1.1]), np.array([-3.0, 5.0]), 0.9
    dx, dJ, g = (np.ravel(v) for v in ocp.point(x, u, z, p, 0.5))
    V, omega, accel = V_ref * x[3], OMEGA_REF_RADPS * u[0], ACCEL_REF_MPS2 * u[1]
    tf = t_ref * z
    assert dx[3] == pytest.approx(tf * accel / V_ref, rel=1e-14)
    R = EARTH_RADIUS_M + ac.cruise_altitude_m
    assert dx[0] == pytest.approx(tf * (V * math.cos(x[2]) + 4.0) / R / L, rel=1e-13)
    # eq. 1 with dV/dt: the rotor's forward force is D + m dV/dt; T = |(F_x, m V omega, m g)|
    rho = _isa_density(ac.cruise_altitude_m)
    m = ac.mass_kg
    fx = ac.drag_area_m2 * 0.5 * rho * V ** 2 + m * accel
    fy = m * V * omega
    T = math.sqrt(fx ** 2 + fy ** 2 + (m * G_MPS2) ** 2)
    vh = math.sqrt(T / ac.rotor_count / (2 * rho * ac.rotor_disk_area_m2))
    vi = eq10_induced_velocity(V, fx / T, vh)                     # sin(alpha) = F_x / T
    profile = (rho * ac.rotor_disk_area_m2 * (ac.rotor_speed_radps * ac.rotor_radius_m) ** 3 * ac.solidity
               * ac.mean_blade_drag_coefficient * ac.profile_power_factor / 8.0)
    power = ac.induced_power_factor * T * vi + fx * V + profile
    assert dJ[0] == pytest.approx(tf * power / (P_REF_W * t_ref), rel=1e-10)   # measured 2e-16
    assert g[0] == pytest.approx(power / ac.max_power_W, rel=1e-10)
    lo, hi = ocp.state_bounds(V_ref)
    assert (lo[3], hi[3]) == (cfg.planner.limits.min_airspeed_mps / V_ref, cfg.planner.limits.max_airspeed_mps / V_ref)
    lu, uu = ocp.control_bounds()
    np.testing.assert_allclose(uu, [cfg.planner.limits.max_turn_rate_radps / OMEGA_REF_RADPS,
                                    cfg.planner.limits.max_acceleration_mps2 / ACCEL_REF_MPS2])
    np.testing.assert_allclose(lu, -uu)


def _gc_rows(cfg, lat_deg, lon_deg, vn, ve, V_ref):
    lat, lon, vns, ves = (ca.SX.sym(k) for k in ("lat", "lon", "vn", "ve"))
    p = ca.SX.sym("p", NP_MISSION)
    f = ca.Function("gc", [lat, lon, vns, ves, p],
                    [ca.vertcat(*great_circle_rows(lat, lon, vns, ves, p, V_ref, 1.0))])
    pv, _ = _params(cfg, 1000.0, V_ref, LinearWind(0, 0, 0, 0, 0, 0))
    return np.ravel(f(math.radians(lat_deg), math.radians(lon_deg), vn, ve, pv[:NP_MISSION]))


@pytest.mark.parametrize("fraction", [0.0, 0.37, 1.0])
def test_great_circle_rows_vanish_along_the_tangent_and_measure_the_cross_track_speed_off_it(cfg, fraction):
    """On the route (pyproj's points along the geodesic, its forward azimuth there) a ground velocity along
    the tangent has no cross-track component - at the destination too (the tangent form is regular there) - and
    one turned by delta clockwise has V sin(delta) across and V cos(delta) along."""
    R, geod = _sphere(cfg)
    az, _, dist = geod.inv(ORIGIN[1], ORIGIN[0], DEST[1], DEST[0])
    lon, lat, back = geod.fwd(ORIGIN[1], ORIGIN[0], az, fraction * dist)
    az_here = back + 180.0                       # pyproj gives the back azimuth; the forward one is opposite
    V, V_ref = 55.0, 50.0
    for delta_deg in (0.0, 10.0, -25.0):
        a = math.radians(az_here + delta_deg)
        cross, along = _gc_rows(cfg, lat, lon, V * math.cos(a), V * math.sin(a), V_ref)
        d = math.radians(delta_deg)
        assert cross == pytest.approx(V * math.sin(d) / V_ref, abs=1e-12)        # measured 1e-14
        assert along == pytest.approx((V * math.cos(d) - 1.0) / V_ref, abs=1e-12)


def test_great_circle_rows_off_the_route_vanish_along_the_parallel_curve(cfg):
    """1 km right of the route the points at that distance form the small circle p.n = sin(1 km / R); a ground
    velocity along it (the chord of two such points 1 m either side, pyproj) has no cross-track component. The
    route's own azimuth has one there (meridian convergence, ~1.3e-4 rad): the row is not a distance."""
    R, geod = _sphere(cfg)
    az, _, dist = geod.inv(ORIGIN[1], ORIGIN[0], DEST[1], DEST[0])

    def beside(f):
        lon, lat, back = geod.fwd(ORIGIN[1], ORIGIN[0], az, f * dist)
        lon2, lat2, _ = geod.fwd(lon, lat, back + 180.0 + 90.0, 1000.0)
        return lat2, lon2

    lat_m, lon_m = beside(0.5)
    (la_a, lo_a), (la_b, lo_b) = beside(0.5 - 1.0 / dist), beside(0.5 + 1.0 / dist)
    chord = _unit(la_b, lo_b) - _unit(la_a, lo_a)
    la, lo = math.radians(lat_m), math.radians(lon_m)
    north = np.array([-math.sin(la) * math.cos(lo), -math.sin(la) * math.sin(lo), math.cos(la)])
    east = np.array([-math.sin(lo), math.cos(lo), 0.0])
    heading = math.atan2(chord @ east, chord @ north)
    V = 50.0
    cross, along = _gc_rows(cfg, lat_m, lon_m, V * math.cos(heading), V * math.sin(heading), V)
    assert abs(cross) < 1e-8                                       # measured 6e-10
    assert along == pytest.approx(1.0 - 1.0 / V, abs=1e-7)          # |n x p| = cos(1 km / R): 1.2e-8 short
    _, _, back = geod.fwd(ORIGIN[1], ORIGIN[0], az, 0.5 * dist)
    a = math.radians(back + 180.0)
    cross, _ = _gc_rows(cfg, lat_m, lon_m, V * math.cos(a), V * math.sin(a), V)
    assert 5e-5 < abs(cross) < 2e-4                                # measured 1.03e-4


def test_great_circle_mode_adds_the_rows_to_the_ocp(cfg):
    wind = LinearWind(0, 0, 0, 0, 0, 0)
    ocp = CruiseOcp(OcpSpec("great_circle", "fixed", wind.structure_key(), False), wind, cfg)
    assert ocp.ng == 4
    np.testing.assert_array_equal(ocp.path_lbg, [-np.inf, -1.0, 0.0, 0.0])
    np.testing.assert_array_equal(ocp.path_ubg, [1.0, 1.0, 0.0, np.inf])
    np.testing.assert_array_equal(ocp.path_node_only, [False, False, True, False])
    with pytest.raises(ValueError, match="baseline"):
        CruiseOcp(OcpSpec("baseline", "fixed", wind.structure_key(), False), wind, cfg)


def _circle_block(center_lat, center_lon, radius_m, R, on=1.0):
    chord = 2 * R * math.sin(radius_m / (2 * R))
    return [*_unit(center_lat, center_lon), chord ** 2, on]


def _eval_rows(pos, pz, R, route_m, ell, n_c, n_p):
    return np.array([float(r) for r in zone_rows(ca.DM(pos), ca.DM(pz), R, route_m, ell, n_c, n_p)])


def test_circle_rows_are_the_chord_condition_inside_and_outside(cfg):
    R, geod = _sphere(cfg)
    route_m = 50_000.0
    c_lat, c_lon, r = 40.5, -74.0, 3000.0
    pz = _circle_block(c_lat, c_lon, r, R) + _circle_block(c_lat, c_lon, r, R, on=0.0)   # a live slot, an unused one
    assert len(pz) == 2 * CIRCLE_PARAMS
    for d in (r - 10.0, r + 10.0, 0.2 * r, 3 * r):
        lon, lat, _ = geod.fwd(c_lon, c_lat, 33.0, d)
        want = ((2 * R * math.sin(d / (2 * R))) ** 2 - (2 * R * math.sin(r / (2 * R))) ** 2) / route_m ** 2
        rows = _eval_rows(_unit(lat, lon), pz, R, route_m, 20.0, 2, 0)
        assert rows[0] == pytest.approx(want, rel=1e-9)             # measured 5e-11 (cancellation at the edge)
        assert (rows[0] < 0) == (d < r)
        assert rows[1] == 1.0                                                # a switched-off slot
    # 10 m either side of the edge: +-(2 r 10 m) / route^2 to first order
    lon, lat, _ = geod.fwd(c_lon, c_lat, 200.0, r + 10.0)
    assert _eval_rows(_unit(lat, lon), pz, R, route_m, 20.0, 2, 0)[0] == pytest.approx(2 * r * 10 / route_m ** 2, rel=1e-2)


def _square_piece(c_lat, c_lon, half_m, R, route_m, offset_m):
    """A square of half side a around C as four great-circle planes: outward normal cos(alpha) u - sin(alpha) C
    for each direction u (north, east, south, west) at C, alpha = a / R; unused edges switched off."""
    C = _unit(c_lat, c_lon)
    la, lo = math.radians(c_lat), math.radians(c_lon)
    north = np.array([-math.sin(la) * math.cos(lo), -math.sin(la) * math.sin(lo), math.cos(la)])
    east = np.array([-math.sin(lo), math.cos(lo), 0.0])
    alpha = half_m / R
    normals = [math.cos(alpha) * u - math.sin(alpha) * C for u in (north, east, -north, -east)]
    blk = np.zeros(PIECE_PARAMS)
    for i, n in enumerate(normals):
        blk[3 * i: 3 * i + 3] = n
    blk[3 * PIECE_EDGES: 3 * PIECE_EDGES + 4] = offset_m
    blk[3 * PIECE_EDGES + 4:] = route_m                 # normal 0, offset route length: no edge
    return blk, C, north, east, alpha


def test_polygon_piece_rows_are_the_log_sum_exp_of_the_edge_distances(cfg):
    R, _ = _sphere(cfg)
    route_m, ell, a, off = 50_000.0, 20.0, 2000.0, 100.0
    blk, C, north, east, alpha = _square_piece(40.5, -74.0, a, R, route_m, off)

    def row_at(delta_n, delta_e):
        """A point delta_n north and delta_e east of C (radians, along great circles)."""
        p = math.cos(delta_n) * C + math.sin(delta_n) * north
        p = math.cos(delta_e) * p + math.sin(delta_e) * np.cross(p, np.cross(east, p)) / np.linalg.norm(np.cross(east, p))
        p /= np.linalg.norm(p)
        e = [R * (n @ p) - off for n in (blk[0:3], blk[3:6], blk[6:9], blk[9:12])]   # hand edge distances
        return _eval_rows(p, blk, R, route_m, ell, 0, 1)[0], ell * np.logaddexp.reduce(np.array(e) / ell) / route_m, e

    # the centre: every edge a / R away, e_i = -R sin(alpha) - offset
    got, want, e = row_at(0.0, 0.0)
    np.testing.assert_allclose(e, -R * math.sin(alpha) - off, rtol=1e-12)
    assert got == pytest.approx((-R * math.sin(alpha) - off + ell * math.log(4)) / route_m, rel=1e-12)
    for dn, de in ((0.0, 0.0), (1.5 * alpha, 0.0), (0.0, -1.2 * alpha), (0.5 * alpha, 0.3 * alpha), (3 * alpha, 2 * alpha)):
        got, want, _ = row_at(dn, de)
        assert got == pytest.approx(want, rel=1e-10)
    # 150 m north of the north edge: e_N = R sin(150 / R) - offset dominates, the row is its positive distance
    got, _, e = row_at(alpha + 150.0 / R, 0.0)
    assert got * route_m == pytest.approx(150.0 - off, abs=1e-3) and got > 0


def test_cruise_ocp_zone_rows_follow_the_wind_parameters(cfg):
    """A circle slot in the OCP: its path row is the chord row at the point the OCP's state puts the aircraft."""
    R, geod = _sphere(cfg)
    wind = LinearWind(0, 0, 0, 0, 0, 0)
    ocp = CruiseOcp(OcpSpec("wind_optimal", "fixed", wind.structure_key(), False, zone_slots=(1, 0)), wind, cfg)
    assert ocp.ng == 3 and ocp.path_lbg[-1] == 0.0 and ocp.path_ubg[-1] == np.inf
    r = 2500.0
    p, L = _params(cfg, 1000.0, 50.0, wind, _circle_block(40.5, -74.0, r, R))
    x = np.array([0.45, 0.5, 0.0])
    lat = math.radians(ORIGIN[0]) + L * x[0]
    lon = math.radians(ORIGIN[1]) + L * x[1] / math.cos(math.radians(ORIGIN[0]))
    d = geod.inv(-74.0, 40.5, math.degrees(lon), math.degrees(lat))[2]
    want = ((2 * R * math.sin(d / (2 * R))) ** 2 - (2 * R * math.sin(r / (2 * R))) ** 2) / (R * L) ** 2
    g = np.ravel(ocp.point(x, [0.0], 1.0, p, 0.5)[2])
    assert g[-1] == pytest.approx(want, rel=1e-9)
