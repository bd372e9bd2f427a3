"""wind_window.py: the route window and the grid crop against fields known independently.

Truth: a gridded sample of a field linear in (lat, lon) is that field (the window reproduces it exactly);
positions along and across a meridian route by pyproj's geodesics on the package's sphere; the grid's spline
by scipy (``make_interp_spline``, not-a-knot, along each axis) on the samples, blended linearly in time.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pyproj import Geod
from scipy.interpolate import make_interp_spline

from evtol_wind_planner.config import load_config
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.wind import GridWind, LinearWind
from evtol_wind_planner.wind_window import RouteWindow, WindowGeometry, grid_crop, route_window

R_M = 6371008.8 + 487.68          # the sphere of the cruise (IUGG mean radius + 1600 ft)
GEOD = Geod(a=R_M, b=R_M)
RNG = np.random.default_rng(11)


@pytest.fixture(scope="module")
def ww():
    return load_config().planner.wind_window


def _window(source, mission, ww, span_s=1800.0):
    return route_window(source, mission, span_s, ww.along_points, ww.cross_points, ww.min_epochs, ww.along_margin,
                        ww.half_width, ww.oversample)


def _near_route(mission, n, offset_rad=1e-3):
    """Points along the chord of the route (fractions 0..1) with small random offsets: inside the window."""
    f = RNG.uniform(0.0, 1.0, n)
    lat = mission.origin_lat + f * (mission.destination_lat - mission.origin_lat) + RNG.uniform(-1, 1, n) * offset_rad
    lon = mission.origin_lon + f * (mission.destination_lon - mission.origin_lon) + RNG.uniform(-1, 1, n) * offset_rad
    return lat, lon


def test_a_route_window_of_a_sampled_linear_field_is_that_field(ww):
    lin = LinearWind(3.0, 40.0, -25.0, -2.0, 15.0, 30.0)
    m = Mission.from_degrees((40.70, -74.18), (40.35, -73.80))
    grid = GridWind.sample(lin, np.linspace(39.9, 41.2, 27), np.linspace(-74.9, -73.1, 31))
    win = _window(grid, m, ww)
    assert win.structure_key() == ("window", ww.along_points, ww.cross_points, 1, "tp")
    lat, lon = _near_route(m, 200)
    wn, we = win.wind_mps(lat, lon)
    tn, te = lin.wind_mps(lat, lon)
    np.testing.assert_allclose(wn, tn, rtol=0, atol=1e-9)       # measured 9e-11 m/s
    np.testing.assert_allclose(we, te, rtol=0, atol=1e-9)
    # the partial derivatives too (the wind-rate terms and IPOPT's gradients see them)
    d = win.evaluate(lat[:20], lon[:20])
    np.testing.assert_allclose(d[2], 40.0, rtol=1e-8)           # dW_N/dlat; measured 7e-10 relative
    np.testing.assert_allclose(d[6], 30.0, rtol=1e-8)           # dW_E/dlon; 4e-10
    np.testing.assert_allclose(d[3], -25.0, rtol=1e-8)          # dW_N/dlon; 1e-9


def test_a_time_varying_window_blends_its_slices_linearly_in_time(ww):
    a = LinearWind(3.0, 40.0, -25.0, -2.0, 15.0, 30.0)
    b = LinearWind(-6.0, 10.0, 5.0, 4.0, -20.0, 12.0)
    la, lo = np.linspace(39.9, 41.2, 20), np.linspace(-74.9, -73.1, 22)
    LA, LO = np.meshgrid(np.radians(la), np.radians(lo), indexing="ij")
    wa, wb = a.wind_mps(LA, LO), b.wind_mps(LA, LO)
    t0 = 1.7e9
    grid = GridWind(la, lo, np.stack([wa[0], wb[0], wa[0]]), np.stack([wa[1], wb[1], wa[1]]),
                    times_s=t0 + np.array([0.0, 3600.0, 7200.0]))
    m = Mission.from_degrees((40.70, -74.18), (40.35, -73.80), departure_time_s=t0 + 600.0)
    win = _window(grid, m, ww, span_s=1800.0)
    assert win.n_k == 2 and win.geometry.epochs_s == (t0, t0 + 3600.0)
    lat, lon = _near_route(m, 50)
    t = t0 + RNG.uniform(0.0, 3600.0, 50)
    w = (t - t0) / 3600.0
    an, ae = a.wind_mps(lat, lon)
    bn, be = b.wind_mps(lat, lon)
    wn, we = win.wind_mps(lat, lon, t)
    np.testing.assert_allclose(wn, (1 - w) * an + w * bn, rtol=0, atol=1e-9)     # measured 1e-10
    np.testing.assert_allclose(we, (1 - w) * ae + w * be, rtol=0, atol=1e-9)


def test_the_windows_structure_does_not_depend_on_the_grid(ww):
    lin = LinearWind(3.0, 40.0, -25.0, -2.0, 15.0, 30.0)
    m = Mission.from_degrees((40.70, -74.18), (40.35, -73.80))
    small = _window(GridWind.sample(lin, np.linspace(40.0, 41.0, 9), np.linspace(-74.6, -73.4, 8)), m, ww)
    large = _window(GridWind.sample(lin, np.linspace(39.0, 42.0, 61), np.linspace(-76.0, -72.0, 75)), m, ww)
    assert small.structure_key() == large.structure_key()
    assert small.parameter_vector().size == large.parameter_vector().size == 6 + 1 + 2 * ww.along_points * ww.cross_points


def _meridian(lat_o=40.70, lon_o=-74.18, D=55_000.0, azimuth=180.0):
    """A route of D metres from (lat_o, lon_o) due south (or north), its geometry with a hand-computed central
    angle and destination (route frame: xi_n = -1 or +1, xi_e = 0)."""
    lon_d, lat_d, _ = GEOD.fwd(lon_o, lat_o, azimuth, D)
    L = GEOD.inv(lon_o, lat_o, lon_d, lat_d)[2] / R_M
    sign = -1.0 if azimuth == 180.0 else 1.0
    return WindowGeometry(math.radians(lat_o), math.radians(lon_o), L, (sign, 0.0), 0.1, 0.25, ()), D


def _offset(lat_o, lon_o, azimuth, s, q):
    """Points s metres along the route's azimuth, then q metres due east (pyproj), in radians."""
    n = np.size(s)
    lon1, lat1, _ = GEOD.fwd(np.full(n, lon_o), np.full(n, lat_o), np.full(n, azimuth), s)
    lon2, lat2, _ = GEOD.fwd(lon1, lat1, np.full(n, 90.0), np.full(n, q))
    return np.radians(lat2), np.radians(lon2), np.radians(lat1)


def test_along_and_cross_track_of_a_meridian_route_against_pyproj():
    g, D = _meridian()
    s = np.linspace(-0.1, 1.1, 13) * D
    lat, lon, _ = _offset(40.70, -74.18, 180.0, s, 0.0)
    a, c = g.along_cross(lat, lon)
    np.testing.assert_allclose(a, s / D, rtol=0, atol=1e-12)          # measured 2e-14
    np.testing.assert_allclose(c, 0.0, rtol=0, atol=1e-12)
    for q in (1000.0, 10000.0):
        lat, lon, lat_route = _offset(40.70, -74.18, 180.0, s, q)
        a, c = g.along_cross(lat, lon)
        # the route frame scales longitude by cos(lat_o) everywhere: across-track it is exact at the origin's
        # latitude and off by cos(lat_o) / cos(lat) - 1 ~ tan(lat) (lat_o - lat) elsewhere (measured 8.1e-3 at
        # 1.1 route lengths, 60 km south)
        bound = 1.05 * abs(math.tan(g.lat_o)) * np.abs(lat_route - g.lat_o) + 1e-6
        assert np.all(np.abs(np.abs(c) * D / q - 1.0) <= bound)
        # ... which is the frame the OCP flies in (lon = lon_o + L xi_e / cos(lat_o)) and the window's affine map
        # is written in: the cross-track distance is the longitude offset scaled by cos(lat_o), at every latitude
        np.testing.assert_allclose(np.abs(c), np.abs(lon - g.lon_o) * math.cos(g.lat_o) / g.L,
                                   rtol=1e-11)   # measured 1.1e-12
        # an eastward geodesic leaves the parallel toward the equator by q^2 tan(lat) / (2 R^2): 6.8 m at 10 km
        assert np.max(np.abs(a - s / D)) <= 1.2 * q ** 2 * math.tan(g.lat_o) / (2 * R_M ** 2) * R_M / D + 1e-12


def test_cross_track_is_positive_to_the_right_of_the_flight_direction_as_documented():
    # a point 2 km to the left (pyproj: the azimuth turned 90 deg anticlockwise) of the route's midpoint has a
    # negative cross-track coordinate, the same distance to the right a positive one
    for azimuth in (180.0, 0.0):
        g, D = _meridian(azimuth=azimuth)
        lon1, lat1, _ = GEOD.fwd(-74.18, 40.70, azimuth, 0.5 * D)
        for turn, sign in ((-90.0, -1.0), (90.0, 1.0)):
            lon2, lat2, _ = GEOD.fwd(lon1, lat1, (azimuth + turn) % 360.0, 2000.0)
            _, c = g.along_cross(math.radians(lat2), math.radians(lon2))
            assert c * sign > 0      # its size: test_cross_track_sign_flips_with_the_flight_direction


def test_cross_track_sign_flips_with_the_flight_direction():
    """Whatever the documented side, the same point east of the meridian has opposite cross-track signs for a
    southbound and a northbound route."""
    south, D = _meridian(azimuth=180.0)
    north, _ = _meridian(azimuth=0.0)
    lon, lat, _ = GEOD.fwd(-74.18, 40.70, 90.0, 3000.0)
    _, cs = south.along_cross(math.radians(lat), math.radians(lon))
    _, cn = north.along_cross(math.radians(lat), math.radians(lon))
    assert cs == pytest.approx(-cn, rel=1e-12) and abs(cs) == pytest.approx(3000.0 / D, rel=1e-3)


def test_outgrown_at_the_edge_fraction_of_the_half_width_and_the_along_margin():
    g, D = _meridian()                         # half width 0.25, along margin 0.1 route lengths
    win = RouteWindow(12, 7, 1, geometry=g)
    ef = 0.8
    s = np.linspace(0.0, 1.0, 9) * D
    route_lat, route_lon, _ = _offset(40.70, -74.18, 180.0, s, 0.0)

    def with_point(lat, lon):
        return np.append(route_lat, lat), np.append(route_lon, lon)

    # across, at the origin's latitude (where the frame is exact; measured 8e-7 relative, the geodesic's curvature):
    # 0.19 and 0.21 route lengths against 0.8 x 0.25 = 0.2
    for frac, pressed in ((0.19, False), (0.21, True)):
        lat, lon, _ = _offset(40.70, -74.18, 180.0, np.array([0.0]), frac * D)
        why, c_max, beyond = win.outgrown(*with_point(lat, lon), ef)
        assert bool(why) is pressed and c_max == pytest.approx(frac, rel=1e-5) and beyond == pytest.approx(0.0, abs=1e-12)
        if pressed:
            assert "cross-track 0.210 of half width 0.25" in why
    # along, before the origin: 0.079 and 0.081 route lengths vs 0.8 x 0.1 = 0.08; beyond the destination likewise
    for s_m, frac, pressed in ((-0.079 * D, 0.079, False), (-0.081 * D, 0.081, True), (1.081 * D, 0.081, True)):
        lat, lon, _ = _offset(40.70, -74.18, 180.0, np.array([s_m]), 0.0)
        why, c_max, beyond = win.outgrown(*with_point(lat, lon), ef)
        assert bool(why) is pressed and beyond == pytest.approx(frac, rel=1e-9) and c_max < 1e-12
        if pressed:
            assert "along-track 0.081 beyond an end point, margin 0.1" in why
    # both at once: both reasons
    lat, lon, _ = _offset(40.70, -74.18, 180.0, np.array([-0.09 * D]), 0.22 * D)
    why, _, _ = win.outgrown(*with_point(lat, lon), ef)
    assert "cross-track" in why and "along-track" in why


def _spline_truth(lat_deg, lon_deg, W, qlat_deg, qlon_deg):
    """Not-a-knot cubic interpolation of the samples W (lat x lon), by scipy, at points."""
    by_lat = make_interp_spline(lat_deg, W, k=3, axis=0)
    return np.array([make_interp_spline(lon_deg, by_lat(a), k=3)(b) for a, b in zip(qlat_deg, qlon_deg)])


def test_grid_crop_is_the_grids_own_spline_where_the_path_goes():
    la, lo = np.linspace(39.9, 41.2, 14), np.linspace(-74.9, -73.1, 17)
    times = 1.7e9 + np.array([0.0, 3600.0, 7200.0])
    LA, LO = np.meshgrid(la, lo, indexing="ij")
    WN = np.stack([10 * np.sin(2.1 * LA + 0.3 * k) * np.cos(1.7 * LO) + 3 * k for k in range(3)])
    WE = np.stack([-5 + 4 * np.cos(3 * LA - LO + k) for k in range(3)])
    grid = GridWind(la, lo, WN, WE, times_s=times)
    f = np.linspace(0.0, 1.0, 50)
    plat, plon = 40.2 + 0.5 * f, -74.3 + 0.6 * f + 0.1 * np.sin(6 * f)
    t0, t1 = times[0] + 1800.0, times[0] + 5400.0
    crop = grid_crop(grid, np.radians(plat), np.radians(plon), t0, t1)
    assert crop.n_k == 3 and crop.n_a < la.size + 2 and crop.n_c < lo.size + 2       # a block, not the grid
    n = 40
    qlat, qlon, qt = RNG.uniform(plat.min(), plat.max(), n), RNG.uniform(plon.min(), plon.max(), n), RNG.uniform(t0, t1, n)
    cn, ce = crop.wind_mps(np.radians(qlat), np.radians(qlon), qt)
    gn, ge = grid.wind_mps(np.radians(qlat), np.radians(qlon), qt)
    np.testing.assert_allclose(cn, gn, rtol=0, atol=1e-11)          # measured 1.1e-13 m/s
    np.testing.assert_allclose(ce, ge, rtol=0, atol=1e-11)
    # and both are the not-a-knot spline of the samples, linear in time between the epochs
    k0 = np.minimum(np.floor((qt - times[0]) / 3600.0).astype(int), 1)
    w = (qt - times[k0]) / 3600.0
    for got, W in ((cn, WN), (ce, WE)):
        want = np.array([(1 - w[i]) * _spline_truth(la, lo, W[k0[i]], [qlat[i]], [qlon[i]])[0]
                         + w[i] * _spline_truth(la, lo, W[k0[i] + 1], [qlat[i]], [qlon[i]])[0] for i in range(n)])
        np.testing.assert_allclose(got, want, rtol=0, atol=3e-12)     # measured 3.3e-13 m/s


def test_grid_crop_of_a_grid_with_an_axis_of_fewer_than_four_points_is_none():
    la, lo = np.linspace(40.0, 40.2, 3), np.linspace(-74.5, -73.5, 9)
    grid = GridWind(la, lo, np.ones((3, 9)), np.zeros((3, 9)))
    assert grid_crop(grid, np.radians([40.05, 40.1]), np.radians([-74.0, -73.9]), 0.0, 10.0) is None
