"""Gridded and 4-D winds through Planner.plan (issue 10): the route window the NLP sees, the original field
the re-simulation flies, time- and height-varying forecasts with answers computed here by hand."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.interpolate import make_interp_spline

from evtol_wind_planner import geodesy
from evtol_wind_planner.config import load_config
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.planner import Planner
from evtol_wind_planner.wind import GridWind, paper_wind, uniform
from evtol_wind_planner.wind_window import grid_crop

ORIGIN, DEST = (40.703869, -74.176071), (40.203523, -74.176071)   # the NY headwind route: due south, 30 nm
T0 = 1_737_000_000.0


@pytest.fixture(scope="module")
def planner():
    return Planner(load_config())


def square(field, n, half_km=70.0, centre=(40.45, -74.176071), times=None):
    """``field`` sampled on an n x n grid over a (2 half_km) square (the issue's 140 km square)."""
    d = half_km / 111.2
    lat = np.linspace(centre[0] - d, centre[0] + d, n)
    lon = np.linspace(centre[1] - d / math.cos(math.radians(centre[0])), centre[1] + d / math.cos(math.radians(centre[0])), n)
    return GridWind.sample(field, lat, lon, name=f"ny-{n}")


@pytest.mark.parametrize("speed", ["fixed", "free"])
def test_a_sampled_linear_field_plans_like_the_analytic_one(planner, speed):
    m = Mission.from_degrees(ORIGIN, DEST)
    ref = planner.plan(m, paper_wind("ny"), "wind_optimal", speed)
    for n in (13, 57):
        r = planner.plan(m, square(paper_wind("ny"), n), "wind_optimal", speed)
        assert r.ok, r.message
        # the window reproduces a field linear in (lat, lon) exactly; what is left is IPOPT's tolerance (1e-9)
        # on two different NLPs (measured 3e-12 .. 6e-12)
        assert r.summary.energy_MJ == pytest.approx(ref.summary.energy_MJ, rel=1e-9)
        assert r.summary.duration_s == pytest.approx(ref.summary.duration_s, rel=1e-8)


def test_one_nlp_serves_every_grid_size_and_position(planner):
    m = Mission.from_degrees(ORIGIN, DEST)
    planner.plan(m, square(paper_wind("ny"), 13), "wind_optimal", "fixed")
    n_built = planner.nlp_count()
    keys = set()
    for n, centre in ((57, (40.45, -74.176071)), (201, (40.5, -74.1)), (9, (40.40, -74.2))):
        r = planner.plan(m, square(paper_wind("ny"), n, centre=centre), "wind_optimal", "fixed")
        assert r.ok, r.message
        keys.add(r.details["structure"])
    assert planner.nlp_count() == n_built and len(keys) == 1


def test_the_resimulated_crop_is_the_original_spline():
    """grid_crop (what the re-simulation flies) against the not-a-knot tensor spline built here with scipy."""
    rng = np.random.default_rng(3)
    lat = 40 + 0.02 * np.arange(31)
    lon = -74.6 + 0.025 * np.arange(27)
    wn = rng.normal(0, 5, (2, 31, 27))
    g = GridWind(lat, lon, wn, -wn, times_s=[T0, T0 + 3600])
    qla = rng.uniform(40.15, 40.4, 40)
    qlo = rng.uniform(-74.4, -74.1, 40)
    qt = rng.uniform(T0, T0 + 3600, 40)
    crop = grid_crop(g, np.radians(qla), np.radians(qlo), T0, T0 + 3600)
    got = crop.evaluate(np.radians(qla), np.radians(qlo), qt)[0]

    def spline_at(values, la, lo):  # along longitude for every row, then across the rows
        rows = make_interp_spline(np.arange(27.0), values, k=3, axis=1)((lo - lon[0]) / 0.025)   # (31,)
        return make_interp_spline(np.arange(31.0), rows, k=3)((la - lat[0]) / 0.02)

    s = (qt - T0) / 3600
    want = [(1 - si) * spline_at(wn[0], a, b) + si * spline_at(wn[1], a, b) for a, b, si in zip(qla, qlo, s)]
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)   # conversion residual measured ~5e-11 m/s


def test_a_wind_that_grows_linearly_in_time_gives_the_hand_solved_duration(planner):
    """Due south along a meridian, a uniform tailwind w(t) = w0 + beta (t - t0): ground speed V + w(t), so the
    distance D = (V + w0) T + beta T^2 / 2, a quadratic in the flight time T."""
    w0, beta = 4.0, 6.0 / 3600.0          # 4 m/s at departure, +6 m/s an hour
    times = T0 - 600.0 + 1800.0 * np.arange(4)
    lat = np.linspace(40.0, 40.9, 10)
    lon = np.linspace(-74.6, -73.8, 9)
    wn = np.stack([np.full((10, 9), -(w0 + beta * (t - T0))) for t in times])
    g = GridWind(lat, lon, wn, np.zeros_like(wn), times_s=times, name="ramp")
    m = Mission.from_degrees(ORIGIN, DEST, departure_time_s=T0)
    r = planner.plan(m, g, "great_circle", "fixed")
    assert r.ok, r.message
    V = planner.config.aircraft.cruise_airspeed_mps
    D = (geodesy.EARTH_RADIUS_M + planner.config.aircraft.cruise_altitude_m) * math.radians(ORIGIN[0] - DEST[0])
    T = (-(V + w0) + math.sqrt((V + w0) ** 2 + 2 * beta * D)) / beta
    assert r.summary.duration_s == pytest.approx(T, rel=1e-6)     # measured 3e-8 (collocation error)
    used = r.details["wind_epochs_used_s"]
    assert used == [float(t) for t in times if T0 - 1800 < t < T0 + T + 1800]
    assert not r.details.get("warnings")


@pytest.mark.parametrize("profile", ["cruise", "full"])
def test_outside_the_forecast_span_warns_or_fails_per_config(profile):
    times = T0 + 1800.0 * np.arange(3)
    lat = np.linspace(40.0, 40.9, 10)
    lon = np.linspace(-74.6, -73.8, 9)
    wn = np.stack([np.full((10, 9), -5.0 - k) for k in range(3)])
    g = GridWind(lat, lon, wn, np.zeros_like(wn), times_s=times)
    early = Mission.from_degrees(ORIGIN, DEST, departure_time_s=T0 - 900.0)
    r = Planner(load_config()).plan(early, g, "wind_optimal", "fixed", profile=profile)
    assert r.status == "OK" and any("outside the forecast's time span" in w for w in r.details["warnings"])
    cfg = load_config()
    strict = cfg.with_planner(checks=dataclasses.replace(cfg.planner.checks, outside_forecast="error"))
    r = Planner(strict).plan(early, g, "wind_optimal", "fixed", profile=profile)
    assert r.status == "WIND_COVERAGE" and "outside_forecast: error" in r.message
    inside = Mission.from_degrees(ORIGIN, DEST, departure_time_s=T0 + 60.0)
    assert Planner(strict).plan(inside, g, "wind_optimal", "fixed", profile=profile).status == "OK"


def test_the_cruise_level_is_interpolated_linearly_in_height(planner):
    lat = np.linspace(40.0, 40.9, 10)
    lon = np.linspace(-74.6, -73.8, 9)
    levels = [300.0, 600.0, 900.0]
    wn = np.stack([np.full((10, 9), v) for v in (2.0, 8.0, 20.0)])
    we = np.stack([np.full((10, 9), v) for v in (-3.0, 3.0, 0.0)])
    g = GridWind(lat, lon, wn, we, levels_m=levels, valid_time_s=T0)
    h = planner.config.aircraft.cruise_altitude_m
    w = (h - 300.0) / 300.0
    m = Mission.from_degrees(ORIGIN, DEST, departure_time_s=T0)
    r = planner.plan(m, g, "wind_optimal", "fixed")
    ref = planner.plan(m, uniform(2.0 + 6.0 * w, -3.0 + 6.0 * w), "wind_optimal", "fixed")
    assert r.ok and r.details["wind_levels_used_m"] == [300.0, 600.0]
    assert r.summary.energy_MJ == pytest.approx(ref.summary.energy_MJ, rel=1e-9)
    # the whole mission flies the pads (0 m: the lowest level, held), the climb through 300 m and the cruise
    # between 300 and 600 m: the levels it used are those two, and no more
    full = planner.plan(m, g, "wind_optimal", "fixed", profile="full")
    assert full.summary is not None and full.details["wind_levels_used_m"] == [300.0, 600.0]


def test_a_path_that_presses_on_the_window_edge_is_resolved_in_a_wider_window():
    cfg = load_config()
    narrow = cfg.with_planner(wind_window=dataclasses.replace(cfg.planner.wind_window, half_width=0.003))
    m = Mission.from_degrees(ORIGIN, DEST)
    g = square(paper_wind("ny"), 57)
    wide = Planner(cfg).plan(m, g, "wind_optimal", "fixed")
    r = Planner(narrow).plan(m, g, "wind_optimal", "fixed")
    assert r.ok and r.details["wind_window"]["widenings"] >= 1
    assert r.details["wind_window"]["half_width"] > 0.003
    assert r.summary.energy_MJ == pytest.approx(wide.summary.energy_MJ, rel=1e-9)
    stuck = cfg.with_planner(wind_window=dataclasses.replace(cfg.planner.wind_window, half_width=0.003,
                                                             max_widenings=0))
    r = Planner(stuck).plan(m, g, "wind_optimal", "fixed")
    assert any("presses on the wind window's edge" in w for w in r.details["warnings"])


@pytest.mark.slow
def test_a_full_mission_that_presses_on_the_window_edge_is_resolved_in_a_wider_window():
    # NY's field on a 57 x 57 grid; in a window of 0.14 route lengths the full mission's optimum presses on
    # the edge (0.8 of the half width): re-solved once in a wider window, warm, it is the default window's
    # plan (the window reproduces the linear field exactly: same optimum, measured 3e-10). Without the approach
    # surfaces: with them this mission has two local optima 2e-6 apart (470.8118 / 470.8128 MJ) and the two
    # windows' solves may take either
    cfg = load_config()
    cfg = cfg.with_planner(full_mission=dataclasses.replace(cfg.planner.full_mission, surfaces=False))
    m = Mission.from_degrees(ORIGIN, DEST)
    g = square(paper_wind("ny"), 57)
    wide = Planner(cfg).plan(m, g, "wind_optimal", "fixed", profile="full")
    narrow = cfg.with_planner(wind_window=dataclasses.replace(cfg.planner.wind_window, half_width=0.14))
    r = Planner(narrow).plan(m, g, "wind_optimal", "fixed", profile="full")
    assert r.summary is not None and wide.summary is not None, r.message
    report = r.details["wind_window"]
    assert report["widenings"] == 1 and report["half_width"] > 0.14 and not report.get("warning")
    assert wide.details["wind_window"]["widenings"] == 0
    assert r.summary.energy_MJ == pytest.approx(wide.summary.energy_MJ, rel=1e-8)
    stuck = cfg.with_planner(wind_window=dataclasses.replace(cfg.planner.wind_window, half_width=0.14,
                                                             max_widenings=0))
    r = Planner(stuck).plan(m, g, "wind_optimal", "fixed", profile="full")
    assert any("presses on the wind window's edge" in w for w in r.details["warnings"])


@pytest.mark.slow
def test_a_failed_re_solve_in_a_wider_window_keeps_the_converged_full_mission():
    # the one window loop (profiles/windowing.py) with the full profile's plan: the plan that only pressed on
    # the edge is kept, with a warning, when the re-solve in the wider window fails (forced here: the re-solve
    # callable reports MAX_ITERATIONS); the planner's own plan of the same mission widens once
    import copy

    from evtol_wind_planner.profiles import Request

    cfg = load_config()
    narrow = cfg.with_planner(wind_window=dataclasses.replace(cfg.planner.wind_window, half_width=0.14,
                                                              max_widenings=1))
    m, g = Mission.from_degrees(ORIGIN, DEST), square(paper_wind("ny"), 57)
    planner = Planner(narrow)
    widened = planner.plan(m, g, "wind_optimal", "fixed", profile="full")
    assert widened.details["wind_window"]["widenings"] == 1, widened.details["wind_window"]
    profile = planner.profiles["full"]
    plan = profile.prepare(Request(m, g, "wind_optimal", "fixed"))
    first = plan.solve()
    calls = []

    def failing(window, warm):
        a = copy.copy(plan.solve(window, warm))
        a.raw = dataclasses.replace(a.raw, status="MAX_ITERATIONS", ipopt_status="Maximum_Iterations_Exceeded")
        calls.append(window)
        return a

    kept, report = profile.windows.fit(first, failing)
    assert len(calls) == 1 and calls[0][0] > 0.14       # one re-solve, in a wider window
    assert kept is first and "re-solve in a wider wind window failed" in report["warning"]
    r = profile.windows.apply_report(plan.assemble(kept), report)
    assert r.summary.energy_MJ == pytest.approx(plan.assemble(first).summary.energy_MJ, rel=1e-12)
    assert r.status == "OK" and any("re-solve in a wider wind window failed" in w for w in r.warnings)
    # the narrow window's plan is the widened one's to 1e-6 (the wind beyond the edge matters little here)
    assert r.summary.energy_MJ == pytest.approx(widened.summary.energy_MJ, rel=1e-6)


@pytest.mark.parametrize("radius_m, profile", [(3000.0, "cruise"), (12000.0, "cruise"),
                                               pytest.param(12000.0, "full", marks=pytest.mark.slow)])
def test_a_plan_around_a_zone_in_a_sampled_linear_field_uses_the_route_window(planner, radius_m, profile):
    """A circle centred on the route in the NY field sampled on a 57 x 57 grid: the same energy as around it
    in the analytic field (eqs. 26-27; the window reproduces a linear field exactly), through the window NLP
    (not the full grid's), and - for the 12 km circle, whose detour lies beyond the default window's edge -
    in a window widened to hold the detour before the first solve (no widening after it)."""
    from pyproj import Geod

    from evtol_wind_planner.airspace import Airspace

    mid = (0.5 * (ORIGIN[0] + DEST[0]), ORIGIN[1])
    zone = Airspace.from_geojson({"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [mid[1], mid[0]]},
         "properties": {"name": "TFR", "radius_m": radius_m}}]})
    m = Mission.from_degrees(ORIGIN, DEST)
    big = dataclasses.replace(planner.config.planner.battery, usable_capacity_kWh=400.0)   # NY's headwind
    kw = dict(airspace=zone, profile=profile, battery=big)
    ref = planner.plan(m, paper_wind("ny"), "wind_optimal", "fixed", **kw)
    r = planner.plan(m, square(paper_wind("ny"), 57), "wind_optimal", "fixed", **kw)
    assert ref.ok and r.ok, (ref.message, r.message)
    # two different NLPs (linear field vs window) at IPOPT's tolerance: measured 2e-13 (3 km), 5e-10 (12 km)
    assert r.summary.energy_MJ == pytest.approx(ref.summary.energy_MJ, rel=1e-8)
    wind_key, zone_slots = (r.details["structure"][0].wind_key, r.details["structure"][0].zone_slots) \
        if profile == "cruise" else (r.details["structure"][3], r.details["structure"][7])
    assert wind_key[0] == "window" and zone_slots != (0, 0)
    # the path's cross-track offset (the route is a meridian: along the parallel, pyproj) lies inside the window
    R = geodesy.EARTH_RADIUS_M + planner.config.aircraft.cruise_altitude_m
    geod = Geod(a=R, b=R)
    lat = np.degrees(r.trajectory.lat_rad)
    _, _, off_m = geod.inv(np.degrees(r.trajectory.lon_rad), lat, np.full_like(lat, ORIGIN[1]), lat)
    _, _, length_m = geod.inv(ORIGIN[1], ORIGIN[0], DEST[1], DEST[0])
    reach = float(np.max(off_m)) / length_m
    half_width = r.details["wind_window"]["half_width"]
    assert reach < planner.config.planner.wind_window.edge_fraction * half_width
    if radius_m > 10000.0:   # the detour is beyond the default window's edge: the window grew to hold it
        default = planner.config.planner.wind_window.half_width
        assert reach > planner.config.planner.wind_window.edge_fraction * default and half_width > default
        assert r.details["wind_window"]["widenings"] == 0      # ... before the first solve


def test_a_cruise_altitude_outside_the_levels_is_a_warning(planner):
    """Levels 1500 and 3000 m, the cruise at 487.68 m: the wind is held at the lowest level (the plan equals
    the uniform field of that level) and the OK plan says so; inside the levels there is no warning."""
    lat = np.linspace(40.0, 40.9, 10)
    lon = np.linspace(-74.6, -73.8, 9)
    m = Mission.from_degrees(ORIGIN, DEST, departure_time_s=T0)
    high = GridWind(lat, lon, np.stack([np.full((10, 9), v) for v in (5.0, 9.0)]),
                    np.stack([np.full((10, 9), v) for v in (1.0, 2.0)]), levels_m=[1500.0, 3000.0], valid_time_s=T0)
    r = planner.plan(m, high)
    ref = planner.plan(m, uniform(5.0, 1.0))
    assert r.ok and r.summary.energy_MJ == pytest.approx(ref.summary.energy_MJ, rel=1e-9)
    assert len(r.warnings) == 1 and "outside the forecast's levels (1500 .. 3000 m MSL)" in r.warnings[0]
    inside = GridWind(lat, lon, high.wind_north_mps, high.wind_east_mps, levels_m=[300.0, 3000.0], valid_time_s=T0)
    assert planner.plan(m, inside).warnings == []
    # the whole mission's cruise is held the same way, and says so; inside the levels it does not
    full = planner.plan(m, high, profile="full")
    assert full.ok and [w for w in full.warnings if "outside the forecast's levels (1500 .. 3000 m MSL)" in w]
    assert not [w for w in planner.plan(m, inside, profile="full").warnings if "forecast's levels" in w]


@pytest.mark.slow
def test_a_full_mission_in_a_sampled_linear_field_flies_like_the_analytic_one(planner):
    # profile: full sees the same route window; the re-simulation flies a crop of the grid's own spline.
    # A field linear in (lat, lon) is reproduced exactly by both, so the mission equals the analytic one to
    # IPOPT's tolerance, whatever the grid's size (one NLP serves both grids)
    m = Mission.from_degrees(ORIGIN, DEST)
    ref = planner.plan(m, paper_wind("ny"), "wind_optimal", "fixed", profile="full")
    for n in (13, 201):
        r = planner.plan(m, square(paper_wind("ny"), n), "wind_optimal", "fixed", profile="full")
        assert r.summary is not None and r.status == ref.status, r.message
        assert r.summary.energy_MJ == pytest.approx(ref.summary.energy_MJ, rel=1e-6)
        # the re-simulation in the grid's own spline lands where the analytic field's does: measured misses
        # 1.073 / 1.071 m against 1.097 m, energy -8.5e-6 / -8.1e-6 against -8.3e-6 (the acceptance check
        # allows 55 m and 1e-3); bounds ~5-10x those
        assert r.summary.resim_miss_m < 5.0
        assert r.summary.resim_miss_m == pytest.approx(ref.summary.resim_miss_m, abs=0.25)
        assert abs(r.summary.resim_energy_rel) < 5e-5
        assert r.summary.resim_energy_rel == pytest.approx(ref.summary.resim_energy_rel, abs=2e-6)
        assert r.details["wind_window"]["size"] == [12, 7, 1]
