"""Geodesy conventions and the wind models."""

import math

import numpy as np
import pytest

from evtol_wind_planner import geodesy
from evtol_wind_planner.wind import GridWind, LinearWind, WindError, fit_linear, paper_wind, uniform

R = np.radians


def test_distances_of_the_paper_routes():
    d = lambda a, b: geodesy.distance_m(R(a[0]), R(a[1]), R(b[0]), R(b[1])) / geodesy.METERS_PER_NM  # noqa: E731
    # Table 5 headwind route: 0.500346 deg of latitude x 6371008.8 m x pi/180 / 1852 = 30.04 nm
    assert d((40.703869, -74.176071), (40.203523, -74.176071)) == pytest.approx(30.04, abs=0.01)
    # Table 6 end points as printed: 1.1661 deg = 70.01 nm (the paper says 50 nm)
    assert d((41.3661, -74.176071), (40.2, -74.176071)) == pytest.approx(70.01, abs=0.02)
    # Table 7: ~50 nm (the paper says 30 nm)
    assert d((32.901767, -97.193954), (32.897850, -96.204208)) == pytest.approx(49.9, abs=0.1)


def test_initial_course_eq20_quadrants():
    o = (R(40.0), R(-74.0))
    assert geodesy.initial_course_rad(*o, R(41.0), R(-74.0)) == pytest.approx(0.0, abs=1e-12)
    assert geodesy.initial_course_rad(*o, R(39.0), R(-74.0)) == pytest.approx(math.pi, abs=1e-12)
    east = geodesy.initial_course_rad(*o, R(40.0), R(-73.0))
    assert math.pi / 2 - 0.01 < east < math.pi / 2  # a great circle due "east" starts slightly north of east
    assert geodesy.initial_course_rad(*o, R(40.0), R(-75.0)) == pytest.approx(-east, abs=1e-12)


def test_intermediate_and_destination_points_lie_on_the_arc():
    la1, lo1, la2, lo2 = R(40.7), R(-74.2), R(40.2), R(-73.5)
    d = geodesy.distance_m(la1, lo1, la2, lo2)
    lat, lon = geodesy.intermediate_point(la1, lo1, la2, lo2, np.array([0.0, 0.25, 1.0]))
    assert geodesy.distance_m(la1, lo1, lat[1], lon[1]) == pytest.approx(0.25 * d, rel=1e-9)
    assert (lat[2], lon[2]) == pytest.approx((la2, lo2), abs=1e-12)
    c = geodesy.initial_course_rad(la1, lo1, la2, lo2)
    assert geodesy.destination_point(la1, lo1, c, d) == pytest.approx((la2, lo2), abs=1e-10)


def test_enu_round_trip_and_axes():
    lat0, lon0 = R(40.7), R(-74.2)
    h = 1600 * 0.3048   # m: the cruise altitude, 1600 ft
    e, n, u = geodesy.enu_from_geodetic(lat0 + 1e-3, lon0, h, lat0, lon0, h)
    assert abs(e) < 1e-6 and n == pytest.approx((geodesy.EARTH_RADIUS_M + h) * 1e-3, rel=1e-6)
    e, n, u = geodesy.enu_from_geodetic(lat0, lon0 + 1e-3, 0.0, lat0, lon0, 0.0)
    # a parallel curves away from the tangent plane: n = R sin(lat) cos(lat) dlon^2 / 2 = 1.57 m
    assert e == pytest.approx(geodesy.EARTH_RADIUS_M * math.cos(lat0) * 1e-3, rel=1e-6)
    assert n == pytest.approx(geodesy.EARTH_RADIUS_M * math.sin(lat0) * math.cos(lat0) * 1e-6 / 2, rel=1e-3)
    back = geodesy.geodetic_from_enu(1234.0, -5678.0, 10.0, lat0, lon0, 100.0)
    assert geodesy.enu_from_geodetic(*back, lat0, lon0, 100.0) == pytest.approx((1234.0, -5678.0, 10.0), abs=1e-6)


def test_paper_winds_at_their_vertiports():
    wn, we = paper_wind("dfw").wind_mps(R(32.9), R(-97.2))
    assert (float(wn), float(we)) == (-16.92, 10.83)
    # eqs. 26-27 at KEWR: 1218 - 691.3*0.71042 + 539.4*(-1.29462) = 28.7 m/s north (Table 4 mean: 28.35)
    wn, we = paper_wind("ny").wind_mps(R(40.703869), R(-74.176071))
    assert float(wn) == pytest.approx(1218 - 691.3 * R(40.703869) + 539.4 * R(-74.176071), abs=1e-9)
    assert 26 < float(wn) < 31 and abs(float(we)) < 3
    # eqs. 28-29: W_N = +15 at the origin, -15 at the destination (to rounding of the printed coefficients)
    sim = paper_wind("dfw-simulated")
    for lon_deg, printed in ((-97.193954, 15.0), (-96.204208, -15.0)):
        wn = float(sim.wind_mps(R(32.9), R(lon_deg))[0])
        assert wn == pytest.approx(-1736.68 * R(lon_deg) - 2931.03, abs=1e-9)   # eq. 28 by hand
        assert wn == pytest.approx(printed, abs=0.01)      # +14.995 / -15.005: the printed coefficients' rounding
    with pytest.raises(WindError, match="unknown"):
        paper_wind("la")


def test_grid_interpolation_reproduces_a_plane_and_its_derivatives():
    lin = paper_wind("ny")
    lat = np.linspace(40.2, 41.2, 11)
    lon = np.linspace(-74.8, -73.4, 13)
    g = GridWind.sample(lin, lat, lon)
    rng = np.random.default_rng(0)
    la, lo = R(rng.uniform(40.2, 41.2, 40)), R(rng.uniform(-74.8, -73.4, 40))
    exact = lin.wind_mps(la, lo)
    got = g.wind_mps(la, lo)
    np.testing.assert_allclose(got[0], exact[0], atol=1e-8)  # a cubic spline is exact for a plane
    np.testing.assert_allclose(got[1], exact[1], atol=1e-8)
    ev = g.evaluate(la, lo)
    np.testing.assert_allclose(ev[2], -691.3, rtol=1e-7)      # dW_N/dlat
    np.testing.assert_allclose(ev[3], 539.4, rtol=1e-7)       # dW_N/dlon
    assert g.contains(R(40.7), R(-74.0)) and not g.contains(R(39.0), R(-74.0))
    # edges and corners too (CasADi's bspline is zero outside its knots; rounding put the top row there)
    edge_la = R(np.array([41.2, 41.2, 40.2, 40.2, 41.2, 40.7, 40.7]))
    edge_lo = R(np.array([-74.8, -73.4, -74.8, -73.4, -74.1, -74.8, -73.4]))
    np.testing.assert_allclose(g.wind_mps(edge_la, edge_lo)[0], lin.wind_mps(edge_la, edge_lo)[0], atol=1e-8)
    la_all, lo_all = np.meshgrid(R(lat), R(lon), indexing="ij")
    np.testing.assert_allclose(g.wind_mps(la_all, lo_all)[0], g.wind_north_mps[0], atol=1e-8)
    # a hair outside: held at the edge value, not dropped to zero
    wn_out = float(g.wind_mps(R(41.2) + 1e-12, R(-74.1))[0])
    assert wn_out == pytest.approx(float(lin.wind_mps(R(41.2), R(-74.1))[0]), abs=1e-6)


def test_grid_time_axis_blends_linearly():
    lat, lon = np.linspace(0, 1, 5), np.linspace(0, 1, 5)
    wn = np.stack([np.full((5, 5), 0.0), np.full((5, 5), 10.0)])
    g = GridWind(lat, lon, wn, np.zeros_like(wn), times_s=np.array([0.0, 3600.0]))
    assert g.varies_in_time
    assert float(g.wind_mps(R(0.5), R(0.5), 900.0)[0]) == pytest.approx(2.5)
    assert g.evaluate(R(0.5), R(0.5), 900.0)[4, 0] == pytest.approx(10.0 / 3600.0)


@pytest.mark.parametrize("bad, match", [
    (dict(lat_deg=[0, 1, 1, 2]), "not strictly increasing"),
    (dict(lat_deg=[0, 1, 3, 4]), "irregular spacing"),
    (dict(wind_north_mps=np.full((4, 4), np.nan)), "not finite"),
    (dict(wind_north_mps=np.zeros((3, 4))), "shape"),
])
def test_grid_rejects_malformed_input(bad, match):
    args = dict(lat_deg=[0, 1, 2, 3], lon_deg=[0, 1, 2, 3], wind_north_mps=np.zeros((4, 4)),
                wind_east_mps=np.zeros((4, 4)))
    args.update(bad)
    with pytest.raises(WindError, match=match):
        GridWind(**args)


def test_linear_fit_recovers_a_planted_plane_with_r2():
    rng = np.random.default_rng(3)
    la, lo = np.meshgrid(R(np.linspace(40.2, 41.2, 11)), R(np.linspace(-74.8, -73.4, 11)), indexing="ij")
    truth = 1218.0 - 691.3 * la + 539.4 * lo
    fit = fit_linear(la, lo, truth)
    assert (fit.a, fit.b, fit.c) == pytest.approx((1218.0, -691.3, 539.4), rel=1e-9)
    assert fit.r2 == pytest.approx(1.0)
    noisy = truth + rng.normal(0, 1.0, truth.shape)
    fit = fit_linear(la, lo, noisy)
    assert fit.b == pytest.approx(-691.3, rel=0.05) and 0.5 < fit.r2 < 1.0
    # R^2 computed independently: 1 - var(residual)/var(data)
    resid = noisy - (fit.a + fit.b * la + fit.c * lo)
    assert fit.r2 == pytest.approx(1 - resid.var() / noisy.var(), rel=1e-9)


def test_uniform_is_linear_with_zero_slopes():
    u = uniform(3.0, -4.0)
    assert u.is_uniform and u.max_speed_mps() == pytest.approx(5.0)
    assert u.structure_key() == LinearWind(1, 2, 3, 4, 5, 6).structure_key()  # one NLP serves both
