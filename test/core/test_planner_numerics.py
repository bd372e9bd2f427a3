"""Numerics of the planner: mesh convergence, schemes, speed policies, re-simulation, the guard."""

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from evtol_wind_planner import geodesy
from evtol_wind_planner.baseline import fly_great_circle
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.paper import KEWR, routes
from evtol_wind_planner.planner import Planner
from evtol_wind_planner.profiles import Request, usable_warm_start
from evtol_wind_planner.wind import paper_wind

NY_HEAD = {r.scenario: r for r in routes("ny")}["headwind"]
T7 = routes("dfw-simulated")[0]


def mission_of(route):
    return Mission.from_degrees(route.origin_deg, route.destination_deg)


def with_mesh(config, **kw):
    tc = dataclasses.replace(config.planner.transcription, **kw)
    return Planner(config.with_planner(transcription=tc))


@pytest.mark.parametrize("route", [NY_HEAD, T7], ids=["ny-headwind", "table-7"])
@pytest.mark.parametrize("speed", ["fixed", "free"])
def test_mesh_refinement_changes_energy_by_less_than_0_1_percent(config, route, speed):
    n = config.planner.transcription.segments
    e = []
    for k in (1, 2, 4):
        r = with_mesh(config, segments=n * k).plan(mission_of(route), paper_wind(route.wind), "wind_optimal", speed)
        assert r.ok, r.message
        e.append(r.summary.energy_MJ)
    # measured: fixed 2.2e-9 (ny-headwind) / 1.2e-12 (table-7); free 6.4e-4 / 4.2e-4 (its speed transients
    # at the pinned ends converge slowly); the free bound is the README's 0.1 % claim, 1.6 x the measurement
    tol = {"fixed": 2e-8, "free": 1e-3}[speed]
    assert abs(e[1] - e[0]) / e[2] < tol
    assert abs(e[2] - e[0]) / e[2] < tol


@pytest.mark.parametrize("degree, segments", [(1, 200), (2, 40), (3, 24)])
def test_radau_and_hermite_simpson_agree(config, planner, degree, segments):
    """Every Radau degree integrates the energy with its own quadrature weights (degree 1 once got
    half the energy from weights meant for d+1 points)."""
    radau = with_mesh(config, scheme="radau", segments=segments, radau_degree=degree)
    for route in (NY_HEAD, T7):
        a = planner.plan(mission_of(route), paper_wind(route.wind), "wind_optimal", "fixed")
        b = radau.plan(mission_of(route), paper_wind(route.wind), "wind_optimal", "fixed")
        assert a.ok
        # degree 1 is implicit Euler, first order: even 200 intervals miss the destination by ~290 m
        # in re-simulation and are rejected, but its energy must be the right one
        assert b.ok or (degree == 1 and b.status == "RESIM_MISS"), b.message
        # measured: degree 1 8.0e-4, degree 2 3.4e-8, degree 3 1.3e-9 (ny-headwind; table-7 closer)
        assert b.summary.energy_MJ == pytest.approx(a.summary.energy_MJ, rel=2e-3 if degree == 1 else 4e-7)
        assert abs(b.summary.resim_energy_rel) < 5e-9   # measured 4.4e-10


def test_resimulation_reproduces_the_plan(planner):
    for route in (NY_HEAD, T7):
        r = planner.plan(mission_of(route), paper_wind(route.wind), "wind_optimal", "fixed")
        # measured: misses 0.45 m (ny-headwind) and 0.02 m, energy 4.5e-11 and 2e-13; the planner rejects
        # above 0.1 % of the route (55-93 m) and 1e-3 in energy
        assert r.summary.resim_miss_m < 5.0
        assert abs(r.summary.resim_energy_rel) < 5e-10
        # an independent invariant: the along-path integral of ground speed is the track length
        # (trapezoid over the plan's samples: measured 7.4e-5 and 2.5e-5)
        tr = r.trajectory
        track = np.trapezoid(tr.ground_speed_mps, tr.t_s)
        assert track == pytest.approx(r.ground_track_distance_m, rel=7e-4)


@pytest.mark.parametrize("route", [NY_HEAD, T7, {r.scenario: r for r in routes("ny")}["tailwind"]],
                         ids=["ny-headwind", "table-7", "ny-tailwind"])
def test_free_speed_never_costs_more_than_fixed_and_respects_pmax(planner, config, route):
    m, w = mission_of(route), paper_wind(route.wind)
    fixed = planner.plan(m, w, "wind_optimal", "fixed")
    free = planner.plan(m, w, "wind_optimal", "free")
    assert free.ok, free.message
    assert free.summary.energy_MJ <= fixed.summary.energy_MJ * (1 + 1e-9)
    assert free.summary.max_power_kW <= config.aircraft.max_power_W / 1e3 * (1 + 1e-6)
    tr = free.trajectory
    lim = config.planner.limits
    # airspeed pinned at both ends, bounds not binding in between (the headwind route wants > 60 m/s)
    assert tr.airspeed_mps[0] == pytest.approx(config.aircraft.cruise_airspeed_mps)
    assert tr.airspeed_mps[-1] == pytest.approx(config.aircraft.cruise_airspeed_mps)
    assert lim.min_airspeed_mps + 1 < tr.airspeed_mps.min() and tr.airspeed_mps.max() < lim.max_airspeed_mps - 1
    if route is NY_HEAD:
        assert np.median(tr.airspeed_mps) > 60.0


def test_grid_edge_end_points_plan_like_the_analytic_field(planner):
    """End points on the grid's edge and corner (where the spline once returned no wind)."""
    from evtol_wind_planner.wind import GridWind, uniform

    w = uniform(-8.0, 6.0)
    g = GridWind.sample(w, np.linspace(40.0, 40.6, 7), np.linspace(-74.4, -73.6, 9))
    for dest in ((40.55, -73.7), (40.6, -73.7), (40.6, -73.6)):
        m = Mission.from_degrees((40.1, -74.3), dest)
        a, b = planner.plan(m, w), planner.plan(m, g)
        assert a.ok and b.ok, (dest, b.message)
        assert b.summary.energy_MJ == pytest.approx(a.summary.energy_MJ, rel=3e-10)   # measured 2.9e-11


def test_warm_start_only_from_a_valid_plan_of_the_same_structure(config):
    p = Planner(config)
    m, w = mission_of(NY_HEAD), paper_wind("ny")
    good = p.plan(m, w)
    failed = Planner(config.with_planner(ipopt=dataclasses.replace(config.planner.ipopt, max_iter=1))).plan(m, w)
    assert failed.status == "MAX_ITERATIONS"
    structure = p.profiles["cruise"].solvers.structure(good.details["spec"])
    assert usable_warm_start(failed, structure) is None
    other_mesh = with_mesh(config, segments=config.planner.transcription.segments + 1)
    assert usable_warm_start(good, other_mesh.profiles["cruise"].solvers.structure(good.details["spec"])) is None
    assert usable_warm_start(good, structure) is good.details["raw"]


@pytest.mark.parametrize("speed", ["fixed", "free"])
def test_a_warm_start_that_fails_is_re_solved_cold(config, speed):
    # a warm start of the right structure whose primal is garbage (NaN: IPOPT stops at once) - the cold start
    # decides, the report says so and counts both solves
    p = Planner(config)
    m, w = mission_of(NY_HEAD), paper_wind("ny")
    good = p.plan(m, w, speed=speed)
    raw = good.details["raw"]
    broken = dataclasses.replace(good, details={**good.details, "raw": dataclasses.replace(raw, w=raw.w * np.nan)})
    r = p.plan(m, w, speed=speed, warm_start=broken)
    assert r.ok and r.details["start"] == "warm_start, failed; cold", (r.status, r.details.get("start"))
    assert r.summary.energy_MJ == pytest.approx(good.summary.energy_MJ, rel=1e-9)
    assert r.summary.iterations >= good.summary.iterations
    assert p.plan(m, w, speed=speed, warm_start=good).details["start"] == "warm_start"


def test_cached_and_warm_plans_equal_cold_plans(config):
    cold = Planner(config)
    m, w = mission_of(NY_HEAD), paper_wind("ny")
    first = cold.plan(m, w)
    again = cold.plan(m, w)  # the NLP is built once and reused
    assert cold.nlp_count() == 1
    assert again.summary.energy_MJ == pytest.approx(first.summary.energy_MJ, rel=1e-12)   # measured: identical
    shifted = paper_wind("ny")
    shifted = dataclasses.replace(shifted, a_N=shifted.a_N + 2.0)
    warm = cold.plan(m, shifted, warm_start=first)
    fresh = Planner(config).plan(m, shifted)
    assert warm.ok and fresh.ok
    assert warm.summary.energy_MJ == pytest.approx(fresh.summary.energy_MJ, rel=2e-12)   # measured 2e-13
    assert warm.summary.energy_MJ != pytest.approx(first.summary.energy_MJ, rel=1e-3)


def test_local_optimum_guard_recovers_from_a_bad_guess(config):
    """A heading guess that winds once around (what a naive 2 pi unwrap of the guess produces) converges
    to a local optimum that flies a loop: 231.2 MJ on Table 7's route against 224.8 MJ for the great circle
    (measured). The guard must notice and return a plan no worse than the baseline. The looping guess goes
    in through the profile's plan (``solve(guess=...)``), the guard and the assembly are the planner's own."""
    p = Planner(config)
    m, w = mission_of(T7), paper_wind("dfw-simulated")
    good = p.plan(m, w)
    plan = p.profiles["cruise"].prepare(Request(m, w, "wind_optimal", "fixed"))
    w0 = plan.initial_guess()
    X = w0[plan.solver.tr.x_index]
    X[:, 2] += 2 * np.pi * plan.solver.sample_s  # heading winds once around
    w0[plan.solver.tr.x_index] = X
    looping = plan.solve(guess=w0)
    base = fly_great_circle(m, w, config)
    # the looping start lands on the loop: worse than the great circle (the case the guard exists for)
    assert looping.ok and plan.assemble(looping).summary.energy_MJ > base.summary.energy_MJ * 1.01
    bad = plan.assemble(plan.guarded(looping))
    assert bad.status == "OK_RETRIED", bad.message
    assert bad.summary.energy_MJ <= base.summary.energy_MJ * (1 + 1e-6)
    # re-solved from the great-circle solution it lands on the same optimum: measured identical
    assert bad.summary.energy_MJ == pytest.approx(good.summary.energy_MJ, rel=1e-9)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(bearing=st.floats(0, 360), length_nm=st.floats(20, 60), dlat=st.floats(-0.1, 0.1), dlon=st.floats(-0.1, 0.1))
def test_random_ny_routes_wind_optimal_never_worse_than_baseline(planner, config, bearing, length_nm, dlat, dlon):
    la0, lo0 = np.radians(KEWR[0] + dlat), np.radians(KEWR[1] + dlon)
    la1, lo1 = geodesy.destination_point(la0, lo0, np.radians(bearing), length_nm * geodesy.METERS_PER_NM,
                                         config.aircraft.cruise_altitude_m)
    m = Mission(float(la0), float(lo0), float(la1), float(lo1))
    w = paper_wind("ny")
    base = fly_great_circle(m, w, config)
    wo = planner.plan(m, w, "wind_optimal", "fixed")
    gc = planner.plan(m, w, "great_circle", "fixed")
    assert wo.ok and gc.ok, (wo.message, gc.message)
    assert wo.summary.energy_MJ <= base.summary.energy_MJ * (1 + 1e-6)
    # measured over 40 random routes: 9.3e-7; the worst found since, 1.2e-5 on a 60 nm route south-east into
    # NY's headwind (1238 MJ, ~2.2 h: the 16-interval mesh's error grows with the flight) - 2.5 x that
    assert gc.summary.energy_MJ == pytest.approx(base.summary.energy_MJ, rel=3e-5)


def test_bad_missions_are_reported_not_raised(planner):
    w = paper_wind("ny")
    same = Mission.from_degrees(KEWR, (KEWR[0], KEWR[1] + 1e-7))
    r = planner.plan(same, w)
    assert r.status == "INVALID_MISSION" and "identical" in r.message and r.summary is None
    far = Mission.from_degrees(KEWR, (KEWR[0] + 3.0, KEWR[1]))
    r = planner.plan(far, w)
    assert r.status == "INVALID_MISSION" and "exceeds the maximum 100.0 nm" in r.message
    r = planner.plan(mission_of(NY_HEAD), w, mode="fastest")
    assert r.status == "INVALID_MISSION" and "'fastest'" in r.message
    from evtol_wind_planner.wind import uniform
    r = planner.plan(mission_of(NY_HEAD), uniform(0.0, 55.0))
    assert r.status == "WIND_INFEASIBLE" and "55.0 m/s" in r.message


def test_gridded_wind_reproduces_the_analytic_field(planner):
    """A cubic B-spline through samples of a plane is the plane: the plan on the 10 km-like grid equals
    the plan on eqs. 26-27, and the grid's NLP is reused for a new field of the same shape."""
    from evtol_wind_planner.wind import GridWind

    ny = paper_wind("ny")
    lat, lon = np.linspace(39.9, 41.5, 17), np.linspace(-75.0, -73.0, 21)
    grid = GridWind.sample(ny, lat, lon)
    m = mission_of(NY_HEAD)
    a, b = planner.plan(m, ny), planner.plan(m, grid)
    assert b.ok, b.message
    assert b.summary.energy_MJ == pytest.approx(a.summary.energy_MJ, rel=3e-11)   # measured 2.8e-12
    n = planner.nlp_count()
    other = GridWind.sample(dataclasses.replace(ny, a_N=ny.a_N + 3.0), lat, lon)
    c = planner.plan(m, other)
    assert planner.nlp_count() == n and c.ok
    assert c.summary.energy_MJ != pytest.approx(b.summary.energy_MJ, rel=1e-3)
    # an end point off the grid is refused with its coordinates
    r = planner.plan(Mission.from_degrees((38.0, -74.0), (38.4, -74.0)), grid)
    assert r.status == "WIND_COVERAGE" and "origin (38.00000, -74.00000)" in r.message


def test_time_varying_wind_rate_terms(config):
    """A tailwind rising from 0 to 20 m/s in an hour: eqs. 1-2's dW/dt terms cost energy (the aircraft
    is carried by accelerating air); the collocation and the baseline agree with and without them."""
    from evtol_wind_planner.config import ModelConfig
    from evtol_wind_planner.wind import GridWind

    lat, lon = np.linspace(40.0, 41.4, 8), np.linspace(-74.6, -73.4, 8)
    wn = np.stack([np.full((8, 8), v) for v in (0.0, 10.0, 20.0)])
    field = GridWind(lat, lon, wn, np.zeros_like(wn), times_s=np.array([0.0, 1800.0, 3600.0]))
    m = mission_of({r.scenario: r for r in routes("ny")}["tailwind"])
    energies = {}
    for rates in (False, True):
        cfg = config.with_planner(model=ModelConfig(include_wind_rate_terms=rates))
        r = Planner(cfg).plan(m, field, "wind_optimal")
        base = fly_great_circle(m, field, cfg)
        assert r.ok, r.message
        # measured 2.7e-11 without the rate terms (constant power), 3.6e-5 with them (the power then varies,
        # and the baseline integrates a time-varying wind's P dt by the trapezoid rule: the likely part)
        assert r.summary.energy_MJ == pytest.approx(base.summary.energy_MJ, rel=1e-4 if rates else 3e-10)
        energies[rates] = r.summary.energy_MJ
    # the extra horizontal force m dW/dt (dW/dt = 20/3600 m/s^2) costs parasite-like power m (dW/dt) V
    # over the flight: 2940 * 0.005556 * 50.41 * 1043.6 s = 0.859 MJ (induced power changes are second order)
    extra = 2940 * (20 / 3600) * 50.41 * r.summary.duration_s / 1e6
    assert energies[True] - energies[False] == pytest.approx(extra, rel=1e-2)   # measured 0.36 % below


def test_time_varying_baseline_does_not_depend_on_the_epoch(config):
    """The baseline integrates the elapsed flight time: the same field and flight shifted to a 2026 epoch
    give the same energy and duration (integrating the epoch itself, a relative tolerance on 1.7e9 s
    allowed minutes of error per step: 3 % in energy here)."""
    from evtol_wind_planner.wind import GridWind

    lat, lon = np.linspace(40.0, 41.4, 8), np.linspace(-74.6, -73.4, 8)
    # a wind that turns from -20 to +20 m/s and back within the flight, varying across the route too
    ripple = 5.0 * np.sin(np.linspace(0, 3 * np.pi, 8))[:, None] * np.ones((8, 8))
    wn = np.stack([ripple + v for v in (-20.0, 20.0, -20.0, 20.0)])
    m0 = mission_of({r.scenario: r for r in routes("ny")}["headwind"])
    out = []
    for t0 in (0.0, 1.7e9):
        field = GridWind(lat, lon, wn, np.zeros_like(wn), times_s=t0 + np.array([0.0, 400.0, 800.0, 1200.0]))
        m = dataclasses.replace(m0, departure_time_s=t0)
        b = fly_great_circle(m, field, config, "fixed")
        assert b.ok, b.message
        out.append((b.summary.energy_MJ, b.summary.duration_s, b.trajectory.t_s[0] - t0))
    assert out[1][0] == pytest.approx(out[0][0], rel=1e-6)   # the guard's tolerance; integrating the epoch: 3e-2
    assert out[1][1] == pytest.approx(out[0][1], abs=1e-3)
    assert out[1][2] == out[0][2] == 0.0
