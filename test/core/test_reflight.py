"""A plan flown in other winds (issue 21, reflight.py): the members' winds at the path, time in a wind that
changes in time, the wind-rate force, the pad phases held, and a plan re-flown in its own field.

Truth: each member's own GridWind evaluation (the members' winds); the flight time in a uniform wind that grows
linearly in time, d = (V + W0) T + beta T^2 / 2, solved here as a quadratic; momentum theory written here for the
force the rotors need when the ground velocity accelerates; hover power from test/core/independent_flight.py."""

import dataclasses
import math

import numpy as np
import pytest
from independent_flight import EARTH_RADIUS_M, G_MPS2, eq10_induced_velocity, level_power_W

from evtol_wind_planner import reflight
from evtol_wind_planner.atmosphere import density_kgpm3
from evtol_wind_planner.ensemble import EnsembleWind
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.reflight import MemberWinds, Track, fly
from evtol_wind_planner.result import PHASES
from evtol_wind_planner.wind import GridWind, paper_wind

ORIGIN, DESTINATION = (40.0, -74.0), (40.5, -74.0)
LAT = np.linspace(39.8, 40.7, 10)
LON = np.linspace(-74.3, -73.7, 7)
T0 = 1_737_000_000.0


def uniform(wn, we=0.0, times=None, rate=0.0):
    """A uniform field; with ``times`` (two epochs) W_N grows by ``rate`` m/s per s from ``wn`` at the first."""
    if times is None:
        return GridWind(LAT, LON, np.full((LAT.size, LON.size), wn), np.full((LAT.size, LON.size), we))
    wn_t = np.stack([np.full((LAT.size, LON.size), wn + rate * (t - times[0])) for t in times])
    return GridWind(LAT, LON, wn_t, np.full(wn_t.shape, we), times_s=np.asarray(times, float))


def test_member_winds_are_each_members_own_spline():
    """Three members varying in latitude, longitude, level and epoch: the batched evaluation at points of
    different altitudes and times equals each member's own GridWind at that altitude (at_altitude) and time."""
    lat, lon = np.linspace(39.5, 41.0, 9), np.linspace(-75.0, -73.0, 11)
    times, levels = T0 + 3600.0 * np.arange(3), np.array([100.0, 400.0, 900.0, 1500.0])
    t, z, la, lo = np.meshgrid(np.arange(3), np.arange(4), lat, lon, indexing="ij")
    members = [GridWind(lat, lon, k + np.sin(la * 3 + k) + 0.3 * t - 0.2 * z + np.cos(lo * 2),
                        -k + la * lo / 50 + 0.1 * t * z, times_s=times, levels_m=levels) for k in range(3)]
    ens = EnsembleWind(tuple(members), (0, 3, 8))
    rng = np.random.default_rng(3)
    K = 40
    plat, plon = np.radians(rng.uniform(39.4, 41.1, K)), np.radians(rng.uniform(-75.1, -72.9, K))  # some outside
    h = rng.uniform(0.0, 1700.0, K)
    pt = T0 + rng.uniform(-1800.0, 9000.0, (3, K))                    # before, inside, after the epochs
    w = MemberWinds(ens, plat, plon, h)
    wn, we = w.at(np.arange(K), pt)
    for m, g in enumerate(members):
        for k in range(K):
            en, ee = g.at_altitude(h[k]).wind_mps(plat[k], plon[k], pt[m, k])
            assert wn[m, k] == pytest.approx(float(en), abs=1e-11)
            assert we[m, k] == pytest.approx(float(ee), abs=1e-11)


@pytest.fixture(scope="module")
def calm_plan(planner):
    m = Mission.from_degrees(ORIGIN, DESTINATION, departure_time_s=T0)
    r = planner.plan(m, uniform(0.0), "great_circle", "fixed")
    assert r.ok, r.message
    return r


@pytest.mark.parametrize("march", [False, True])
def test_a_wind_changing_in_time_is_met_when_the_aircraft_gets_there(calm_plan, config, monkeypatch, march):
    """W_N = W0 + beta (t - t0): the ground speed V + W0 + beta t along the meridian covers d in T with
    d = (V + W0) T + beta T^2 / 2. Fixed-point iteration and the sample-by-sample march (forced) alike."""
    if march:
        monkeypatch.setattr(reflight, "_MAX_TIME_ITERATIONS", 0)
    ac = config.aircraft
    V = ac.cruise_airspeed_mps
    d = math.radians(DESTINATION[0] - ORIGIN[0]) * (EARTH_RADIUS_M + ac.cruise_altitude_m)
    cases = ((-5.0, 2e-3), (4.0, -3e-3), (0.0, 0.0))
    ens = EnsembleWind(tuple(uniform(w0, times=(T0, T0 + 7200.0), rate=b) for w0, b in cases), (0, 1, 2))
    f = fly(Track.from_plan(calm_plan, config), ens, config)
    P = float(level_power_W(ac, density_kgpm3(ac.cruise_altitude_m), np.array([V]))[0])
    for m, (w0, b) in enumerate(cases):
        T = d / (V + w0) if b == 0 else (-(V + w0) + math.sqrt((V + w0) ** 2 + 2 * b * d)) / b
        assert f.duration_s[m] == pytest.approx(T, rel=1e-8)
        assert f.energy_J[m] == pytest.approx(P * T, rel=1e-8)   # airspeed held: the same power throughout


def test_with_wind_rate_terms_the_rotors_accelerate_the_ground_velocity(calm_plan, config):
    """model.include_wind_rate_terms: a north wind growing by beta m/s^2 accelerates the ground velocity by
    beta while the air velocity stays (V, 0): the rotors supply F = (D + m beta, 0, m g). Momentum theory
    with that force: T = |F|, sin(alpha) = F_x / T, P = kappa T v_i + T V sin(alpha) + profile."""
    cfg = config.with_planner(model=dataclasses.replace(config.planner.model, include_wind_rate_terms=True))
    ac, beta = cfg.aircraft, 2e-3
    ens = EnsembleWind((uniform(0.0, times=(T0, T0 + 7200.0), rate=beta),), (0,))
    f = fly(Track.from_plan(calm_plan, cfg), ens, cfg)
    rho, V = density_kgpm3(ac.cruise_altitude_m), ac.cruise_airspeed_mps
    D = ac.drag_area_m2 * 0.5 * rho * V ** 2
    Fx, Fz = D + ac.mass_kg * beta, ac.mass_kg * G_MPS2
    T = math.hypot(Fx, Fz)
    vh = math.sqrt(T / ac.rotor_count / (2 * rho * ac.rotor_disk_area_m2))
    vi = eq10_induced_velocity(V, Fx / T, vh)
    profile = (rho * ac.rotor_disk_area_m2 * (ac.rotor_speed_radps * ac.rotor_radius_m) ** 3 * ac.solidity
               * ac.mean_blade_drag_coefficient * ac.profile_power_factor / 8.0)
    P = ac.induced_power_factor * T * vi + Fx * V + profile
    inner = f.power_W[0, 2:-2]      # away from the ends, where the differences are one-sided
    np.testing.assert_allclose(inner, P, rtol=1e-7)


@pytest.fixture(scope="module")
def full_plan(planner):
    m = Mission.from_degrees(ORIGIN, DESTINATION)
    r = planner.plan(m, uniform(0.0), "great_circle", "fixed", profile="full",
                     battery=planner.config.planner.battery)
    assert r.trajectory is not None and r.details["ipopt_status"] == "Solve_Succeeded", r.message
    return r


def test_the_pads_are_held_and_the_transitions_scaled(full_plan, config):
    """profile: full, planned in calm air, flown in north winds of -6, 0, +8 m/s: over the pads the air
    velocity is minus the wind for the planned time (hover power: level flight at airspeed |W| at the pad);
    the climbing transition and the descent fly the plan's ground path time-scaled by r = (V + W_N) / V, the
    member's ground speed where they meet the cruise over the plan's."""
    ac = config.aircraft
    V = ac.cruise_airspeed_mps
    winds = (-6.0, 0.0, 8.0)
    track = Track.from_plan(full_plan, config)
    f = fly(track, EnsembleWind(tuple(uniform(w) for w in winds), (0, 1, 2)), config)
    assert not any(f.failure)
    offsets = np.cumsum([0] + [leg.size for leg in track.legs])
    legs = {leg.phase: (leg, slice(offsets[i], offsets[i + 1])) for i, leg in enumerate(track.legs)}
    assert [leg.phase for leg in track.legs] == list(PHASES)
    for m, w in enumerate(winds):
        for name in ("takeoff_hover", "vertical_climb", "vertical_descent", "landing_hover"):
            leg, sl = legs[name]
            np.testing.assert_allclose(f.air_mps[0, m, sl], -w, atol=1e-12)
            np.testing.assert_allclose(f.air_mps[1, m, sl], 0.0, atol=1e-12)
            np.testing.assert_allclose(f.air_mps[2, m, sl], leg.climb, atol=1e-12)
            assert f.t_s[m, sl][-1] - f.t_s[m, sl][0] == pytest.approx(leg.tau_s[-1], rel=1e-12)
        leg, sl = legs["takeoff_hover"]
        hover = float(level_power_W(ac, density_kgpm3(0.0), np.array([abs(w)]))[0]) * leg.tau_s[-1]
        assert f.energy_cum_J[m, sl][-1] - f.energy_cum_J[m, sl][0] == pytest.approx(hover, rel=1e-9)
        for name in ("transition_climb", "descent"):
            leg, sl = legs[name]
            r = (V + w) / V
            assert leg.ground_speed_mps[-1 if name == "transition_climb" else 0] == pytest.approx(V, rel=1e-6)
            assert f.t_s[m, sl][-1] - f.t_s[m, sl][0] == pytest.approx(leg.tau_s[-1] / r, rel=1e-5)


GRID = (np.linspace(40.45 - 0.63, 40.45 + 0.63, 57), np.linspace(-74.176 - 0.83, -74.176 + 0.83, 57))


@pytest.fixture(scope="module")
def ny_grid():
    return GridWind.sample(paper_wind("ny"), *GRID, name="ny-57")


@pytest.mark.slow
@pytest.mark.parametrize("profile, speed, energy_rel, duration_rel", [
    ("cruise", "fixed", 2e-5, 2e-5),      # measured 4.7e-6, 4.7e-6
    ("cruise", "free", 2e-4, 5e-3),       # measured 2.0e-5, 5.7e-4: the plan's 33 samples hold its 1 m/s^2
    #                                       speed-up in the first interval of 33 s only coarsely
    ("full", "fixed", 5e-5, 4e-4),        # measured 4.3e-6, 3.6e-5
])
def test_a_plan_re_flown_in_its_own_field(planner, config, ny_grid, profile, speed, energy_rel, duration_rel):
    """The NY headwind route, wind-optimal, in the NY field on a 57 x 57 grid: the plan flown again in the
    field it was planned in - its path, its airspeed schedule by distance - needs its own energy and time."""
    m = Mission.from_degrees((40.703869, -74.176071), (40.203523, -74.176071))
    r = planner.plan(m, ny_grid, "wind_optimal", speed, profile=profile, battery=config.planner.battery)
    assert r.trajectory is not None and r.summary.solver_status in ("OK", "INSUFFICIENT_ENERGY"), r.message
    f = fly(Track.from_plan(r, config), EnsembleWind((ny_grid,), (0,)), config)
    assert f.failure == ("",)
    assert abs(f.energy_J[0] / (r.summary.energy_MJ * 1e6) - 1) < energy_rel
    assert abs(f.duration_s[0] / r.summary.duration_s - 1) < duration_rel


def test_the_member_mean_flown_with_the_members_is_the_mean_field_flown_alone(calm_plan, config):
    """fly(..., with_mean=True): the last flight is in the mean of the members' splines, which is the spline of
    ensemble.mean() (linear in the samples) - the same flight as the mean field flown on its own."""
    lat, lon = np.linspace(39.8, 40.7, 10), np.linspace(-74.3, -73.7, 7)
    la, lo = np.meshgrid(lat, lon, indexing="ij")
    times = (T0, T0 + 7200.0)
    members = [GridWind(lat, lon, np.stack([k * np.sin(3 * la) + e for e in range(2)]),
                        np.stack([np.cos(2 * lo) - k + 0.5 * e for e in range(2)]), times_s=times) for k in range(4)]
    ens = EnsembleWind(tuple(members), (0, 1, 2, 3))
    track = Track.from_plan(calm_plan, config)
    both = fly(track, ens, config, with_mean=True)
    alone = fly(track, EnsembleWind((ens.mean(),), (0,)), config)
    np.testing.assert_allclose(both.t_s[-1], alone.t_s[0], rtol=1e-13)
    np.testing.assert_allclose(both.energy_cum_J[-1], alone.energy_cum_J[0], rtol=1e-12)
    members_only = fly(track, ens, config)
    np.testing.assert_array_equal(both.energy_cum_J[:-1], members_only.energy_cum_J)
