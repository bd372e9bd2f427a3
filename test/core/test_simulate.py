"""simulate.py: the verdict at its thresholds, the control interpolation, and the cruise re-simulation of flights
whose outcome is known by hand.

Truth: straight level flight due north at airspeed V in a uniform wind (W_N, W_E) covers (V + W_N) T along the
meridian and drifts east with d lon / d lat = W_E / ((V + W_N) cos lat) (the Mercator integral); a coordinated
turn at a constant bank closes its circle after 2 pi / omega. The energy is P T with P from level-flight
momentum theory (test/core/independent_flight.py: eqs. 7-16 written from the paper, eq. 10 by bracketing).
"""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest
from independent_flight import EARTH_RADIUS_M, G_MPS2, level_power_W, momentum_theory

from evtol_wind_planner.config import load_config
from evtol_wind_planner.simulate import Resimulator, piecewise_lagrange, resim_verdict
from evtol_wind_planner.transcription import HermiteSimpson, RadauCollocation
from evtol_wind_planner.wind import uniform


@pytest.fixture(scope="module")
def cfg():
    return load_config()


def _isa_density(h):
    """ISA troposphere (ISO 2533): T = 288.15 - 0.0065 h, p = p0 (T / T0)^(g0 / (R L)), rho = p / (R T)."""
    T = 288.15 - 0.0065 * h
    return 101325.0 * (T / 288.15) ** (9.80665 / (287.05287 * 0.0065)) / (287.05287 * T)


# -- the verdict -------------------------------------------------------------------------------------------
def test_resim_verdict_at_its_thresholds(cfg):
    checks = dataclasses.replace(cfg.planner.checks, max_resim_miss_fraction=1e-3, max_resim_energy_rel=2e-3)
    route = 50_000.0                                               # tolerance 50 m
    assert resim_verdict(0.0, 0.0, route, checks) == ""
    assert resim_verdict(50.0, 2e-3, route, checks) == ""          # at the thresholds: accepted
    assert resim_verdict(50.0, -2e-3, route, checks) == ""
    msg = resim_verdict(50.01, 0.0, route, checks)
    assert "misses the destination by 50.0 m (tolerance 50.0 m)" in msg and "rejected" in msg
    assert "the pad" in resim_verdict(60.0, 0.0, route, checks, where="the pad")
    msg = resim_verdict(1.0, 2.0001e-3, route, checks)
    assert "energy differs" in msg and "+0.200 %" in msg and "tolerance 0.2 %" in msg
    assert "-0.300 %" in resim_verdict(1.0, -3e-3, route, checks)
    # a miss is judged before the energy; neither may be non-finite
    assert "misses" in resim_verdict(51.0, 0.5, route, checks)
    assert "misses" in resim_verdict(float("nan"), 0.0, route, checks)
    assert "energy" in resim_verdict(0.0, float("inf"), route, checks)
    assert "energy" in resim_verdict(0.0, float("nan"), route, checks)
    # the miss tolerance scales with the route
    assert resim_verdict(99.0, 0.0, 100_000.0, checks) == "" != resim_verdict(101.0, 0.0, 100_000.0, checks)


# -- the control interpolation -----------------------------------------------------------------------------
@pytest.mark.parametrize("scheme,degree", [(HermiteSimpson(5, 0.5), 2), (RadauCollocation(4, 3, 0.5), 3)],
                         ids=["hs-quadratic", "radau3-cubic"])
def test_piecewise_lagrange_is_exact_on_polynomials_of_the_intervals_degree(scheme, degree):
    """A polynomial of the interval's degree (3 samples: quadratic; Radau's d + 1: degree d) is reproduced
    everywhere, beyond [0, 1] too (the end pieces extend), and at an interval edge it is counted once."""
    s, groups = scheme.sample_s(), scheme.sample_groups()
    c = np.array([0.3, -1.2, 2.0, 0.7])[: degree + 1]
    values = np.polyval(c, s)
    q = np.concatenate([np.linspace(-0.05, 1.05, 101), scheme.edges])
    got = np.array([float(piecewise_lagrange(x, values, s, groups)) for x in q])
    np.testing.assert_allclose(got, np.polyval(c, q), rtol=0, atol=1e-13)     # measured 1e-15
    # CasADi (how the re-simulation uses it)
    x = ca.SX.sym("s")
    f = ca.Function("f", [x], [piecewise_lagrange(x, ca.DM(values), s, groups)])
    np.testing.assert_allclose([float(f(v)) for v in q[::7]], np.polyval(c, q[::7]), rtol=0, atol=1e-13)


def test_piecewise_lagrange_uses_each_intervals_own_polynomial():
    """One degree higher than the intervals hold: not reproduced inside the intervals (each piece is its own
    interpolant), but still exact at the samples."""
    hs = HermiteSimpson(4)
    s, groups = hs.sample_s(), hs.sample_groups()
    values = s ** 3
    q = np.linspace(0.01, 0.99, 50)
    got = np.array([float(piecewise_lagrange(x, values, s, groups)) for x in q])
    assert np.max(np.abs(got - q ** 3)) > 1e-4
    got = np.array([float(piecewise_lagrange(x, values, s, groups)) for x in s])
    np.testing.assert_allclose(got, values, rtol=0, atol=1e-15)
    # the piece of interval i interpolates its own samples: the cubic's Lagrange quadratic on (node, mid, node)
    a, m, b = s[2], s[3], s[4]
    x = 0.5 * (a + m)
    nodes = (a, m, b)
    lag = sum(t ** 3 * np.prod([(x - o) / (t - o) for o in nodes if o != t]) for t in nodes)
    assert float(piecewise_lagrange(x, values, s, groups)) == pytest.approx(lag, abs=1e-15)


# -- the cruise re-simulation --------------------------------------------------------------------------------
def _level_controls(ac, rho, V):
    """Straight level trim by hand: T cos(theta) = m g, T sin(theta) = D (eqs. 1 and 18 at dV/dt = 0)."""
    D = ac.drag_area_m2 * 0.5 * rho * V ** 2
    return math.hypot(D, ac.mass_kg * G_MPS2), math.atan2(D, ac.mass_kg * G_MPS2)


def test_straight_level_flight_in_a_uniform_wind_by_hand(cfg):
    ac = cfg.aircraft
    h = ac.cruise_altitude_m
    rho, R = _isa_density(h), EARTH_RADIUS_M + h
    V, WN, WE, dur = 45.0, 6.0, 4.0, 900.0
    T, theta = _level_controls(ac, rho, V)
    hs = HermiteSimpson(8)
    n = hs.sample_s().size
    wind = uniform(WN, WE)
    lat0, lon0 = math.radians(40.0), math.radians(-74.0)
    lat1 = lat0 + (V + WN) * dur / R                                     # eq. 3 along the meridian

    def merc(lat):
        return math.log(math.tan(math.pi / 4 + lat / 2))

    lon1 = lon0 + WE / (V + WN) * (merc(lat1) - merc(lat0))              # eq. 4, integrated in lat
    E = float(level_power_W(ac, rho, np.array([V]))[0]) * dur
    rs = Resimulator(hs.sample_s(), hs.sample_groups(), wind, cfg, points_per_interval=4)
    r = rs.run(np.full(n, T), np.full(n, theta), np.zeros(n), 1.0e9, dur, lat0, lon0, V, 0.0, wind, lat1, lon1, E)
    # CVODES' own error: reltol 1e-7 of lat (0.7 rad) is ~0.45 m; measured 1.1 mm
    assert r.miss_m < 1.0
    assert r.final_lat == pytest.approx(lat1, abs=1.0 / R) and r.final_lon == pytest.approx(lon1, abs=1.0 / R)
    assert r.final_airspeed_mps == pytest.approx(V, abs=1e-6)           # trimmed: no acceleration (measured 5e-11)
    assert r.energy_rel == pytest.approx(0.0, abs=1e-9)                  # measured 2e-15
    assert r.energy_J == pytest.approx(E, rel=1e-9)
    # the dense track: 4 outputs per interval, at the times of its fractions of the flight, on the meridian's
    # ground speed
    assert r.track_t_s.size == 8 * 4 + 1
    np.testing.assert_allclose(r.track_t_s, 1.0e9 + dur * np.linspace(0.0, 1.0, 33), rtol=0, atol=1e-6)
    np.testing.assert_allclose((r.track_lat_rad - lat0) * R, (V + WN) * (r.track_t_s - 1.0e9), rtol=0, atol=1.0)


def test_a_coordinated_turn_closes_its_circle_at_the_turning_power(cfg):
    ac = cfg.aircraft
    h = ac.cruise_altitude_m
    rho = _isa_density(h)
    V, bank = 45.0, math.radians(20.0)
    power, trim = momentum_theory(ac, rho, V, bank)
    period = 2 * math.pi / trim["turn_rate"]                             # ~79 s, radius V / omega ~ 567 m
    theta = math.atan2(trim["D"], ac.mass_kg * G_MPS2)
    hs = HermiteSimpson(8)
    n = hs.sample_s().size
    calm = uniform(0.0, 0.0)
    lat0, lon0 = math.radians(40.0), math.radians(-74.0)
    rs = Resimulator(hs.sample_s(), hs.sample_groups(), calm, cfg)
    r = rs.run(np.full(n, trim["T"]), np.full(n, theta), np.full(n, bank), 0.0, period, lat0, lon0, V, 0.0, calm,
               lat0, lon0, power["total_W"] * period)
    assert r.miss_m < 2.0                       # measured 0.40 m: CVODES' reltol 1e-7 of lat (~0.45 m)
    assert r.energy_rel == pytest.approx(0.0, abs=1e-9)                  # measured 2e-16
    assert r.final_airspeed_mps == pytest.approx(V, abs=1e-6)
    # half a period: the far side of the circle, one diameter 2 V / omega east of the start (heading north,
    # banked right)
    half = rs.run(np.full(n, trim["T"]), np.full(n, theta), np.full(n, bank), 0.0, period / 2, lat0, lon0, V, 0.0,
                  calm, lat0, lon0, 1.0)
    east_m = (half.final_lon - lon0) * (EARTH_RADIUS_M + h) * math.cos(lat0)
    assert east_m == pytest.approx(2 * V / trim["turn_rate"], abs=2.0)       # measured 0.3 m off


def test_controls_off_trim_are_seen_by_the_re_simulation(cfg):
    """1 % more thrust than the trim accelerates the aircraft: the flight overshoots and the verdict rejects it."""
    ac = cfg.aircraft
    h = ac.cruise_altitude_m
    rho, R = _isa_density(h), EARTH_RADIUS_M + h
    V, dur = 50.0, 600.0
    T, theta = _level_controls(ac, rho, V)
    hs = HermiteSimpson(6)
    n = hs.sample_s().size
    calm = uniform(0.0, 0.0)
    lat0, lon0 = math.radians(40.0), math.radians(-74.0)
    lat1 = lat0 + V * dur / R
    E = float(level_power_W(ac, rho, np.array([V]))[0]) * dur
    rs = Resimulator(hs.sample_s(), hs.sample_groups(), calm, cfg)
    ok = rs.run(np.full(n, T), np.full(n, theta), np.zeros(n), 0.0, dur, lat0, lon0, V, 0.0, calm, lat1, lon0, E)
    bad = rs.run(np.full(n, 1.01 * T), np.full(n, theta), np.zeros(n), 0.0, dur, lat0, lon0, V, 0.0, calm, lat1,
                 lon0, E)
    assert bad.final_airspeed_mps > V + 0.1 and bad.final_lat > lat1
    route = V * dur
    assert resim_verdict(ok.miss_m, ok.energy_rel, route, cfg.planner.checks) == ""
    assert "misses the destination" in resim_verdict(bad.miss_m, bad.energy_rel, route, cfg.planner.checks)
