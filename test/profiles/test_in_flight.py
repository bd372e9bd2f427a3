"""In flight (issue 19): a plan from a state the aircraft is in, to a required time of arrival - against
answers worked out here: the wind triangle along a meridian, momentum theory (independent_flight.py),
Bellman's principle (the best rest of a best plan is its rest), the limits the plan must respect."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from independent_flight import EARTH_RADIUS_M, level_power_W
from scipy.optimize import brentq

from evtol_wind_planner.config import load_config
from evtol_wind_planner.mission import Mission, MissionError, StartState
from evtol_wind_planner.planner import Planner
from evtol_wind_planner.result import PHASES
from evtol_wind_planner.wind import calm, paper_wind, uniform

ORIGIN, NORTH = (40.0, -74.0), (40.9, -74.0)            # due north along a meridian, 0.9 deg: 100.1 km
KEWR, SOUTH = (40.703869, -74.176071), (40.203523, -74.176071)
W_N = 6.0                                                # a tailwind toward the north, m/s


def isa_density(h_m: float) -> float:
    """The ISA troposphere: rho = 1.225 (1 - 0.0065 h / 288.15)^(g / (R L) - 1), written here."""
    return 1.225 * (1.0 - 0.0065 * h_m / 288.15) ** (9.80665 / (287.05287 * 0.0065) - 1.0)


@pytest.fixture(scope="module")
def config():
    return load_config()


@pytest.fixture(scope="module")
def planner(config):
    return Planner(config)


@pytest.fixture(scope="module")
def meridian(config):
    d = (EARTH_RADIUS_M + config.aircraft.cruise_altitude_m) * math.radians(NORTH[0] - ORIGIN[0])
    return Mission.from_degrees(ORIGIN, NORTH), d


def test_an_arrival_time_is_met_at_the_hand_airspeed(planner, config, meridian):
    # great_circle along a meridian in a uniform tailwind: the ground speed is V + W_N, so an arrival T after
    # departure needs a mean airspeed d / T - W_N; held constant but for the accelerations from and back to
    # V_cruise at the ends (speed=free pins the ends), at the energy P(V) T of momentum theory
    m, d = meridian
    V_target = 62.0
    T = d / (V_target + W_N)
    r = planner.plan(m.with_arrival(m.departure_time_s + T), uniform(W_N, 0.0), "great_circle", "free")
    assert r.ok, r.message
    tr = r.trajectory
    assert abs(r.details["arrival_time_s"] - (m.departure_time_s + T)) <= 1.0 + 1e-6      # within 1 s
    el = tr.t_s - tr.t_s[0]
    mean_V = _simpson_triples(tr.airspeed_mps, el) / el[-1]
    assert mean_V == pytest.approx(d / el[-1] - W_N, rel=1e-5)       # the kinematics (measured 2e-7)
    middle = (el > 0.15 * el[-1]) & (el < 0.85 * el[-1])
    V_c = float(np.median(tr.airspeed_mps[middle]))
    assert np.ptp(tr.airspeed_mps[middle]) < 0.1                      # held (measured 0.053 m/s)
    # the accelerations at <= 1 m/s^2 at both ends cost distance: the held airspeed is a little above d/T - W
    assert V_target < V_c < V_target * 1.01
    rho = isa_density(config.aircraft.cruise_altitude_m)
    E_hand = float(level_power_W(config.aircraft, rho, V_c)) * T
    assert r.summary.energy_MJ == pytest.approx(E_hand / 1e6, rel=0.01)   # measured 0.3 % (the end accelerations)


def _simpson_triples(f, t):
    """The integral of samples taken as (node, midpoint, node) per interval (the Hermite-Simpson layout):
    Simpson's rule on each triple, exact for the scheme's quadratic-in-time airspeed."""
    t0, tm, t1 = t[0:-1:2], t[1::2], t[2::2]
    assert np.allclose(tm, 0.5 * (t0 + t1))
    return float(np.sum((t1 - t0) / 6.0 * (f[0:-1:2] + 4.0 * f[1::2] + f[2::2])))


def _fastest_airspeed(config, rho):
    """min(V_max, the airspeed at which level flight needs P_max): momentum theory, bracketed here."""
    ac = config.aircraft
    f = lambda V: float(level_power_W(ac, rho, V)) - ac.max_power_W  # noqa: E731
    V_p = brentq(f, 60.0, 200.0)
    return min(V_p, config.planner.limits.max_airspeed_mps)


def test_an_arrival_earlier_than_the_fastest_flight_is_refused_naming_the_window(planner, config, meridian):
    m, d = meridian
    rho = isa_density(config.aircraft.cruise_altitude_m)
    V_f, V_0, a = _fastest_airspeed(config, rho), config.aircraft.cruise_airspeed_mps, 1.0
    # from V_cruise to V_f and back at the acceleration limit, flat out in between, ground speed V + W_N
    t_a = (V_f - V_0) / a
    d_a = (0.5 * (V_0 + V_f) + W_N) * t_a
    earliest_hand = 2 * t_a + (d - 2 * d_a) / (V_f + W_N)
    t0 = m.departure_time_s
    r = planner.plan(m.with_arrival(t0 + 0.9 * d / (V_f + W_N)), uniform(W_N, 0.0), "great_circle", "free")
    assert r.status == "RTA_INFEASIBLE" and not r.ok, r.message
    assert "feasible window" in r.message
    earliest, latest = r.details["earliest_arrival_s"], r.details["latest_arrival_s"]
    assert earliest - t0 == pytest.approx(earliest_hand, rel=0.01)
    # the latest: the limits' slowest airspeed, V_min, in the tailwind (its own accelerations: a little later)
    V_min = config.planner.limits.min_airspeed_mps
    assert latest - t0 == pytest.approx(d / (V_min + W_N), rel=0.02)
    # inside the window the same request plans
    ok = planner.plan(m.with_arrival(0.5 * (earliest + latest)), uniform(W_N, 0.0), "great_circle", "free")
    assert ok.ok, ok.message


def test_a_start_heading_off_the_route_is_flown_from_and_turned_within_the_limits(planner, config):
    m = Mission.from_degrees(KEWR, SOUTH)         # due south; the aircraft heads east
    w = paper_wind("ny")
    lim = config.planner.limits
    for speed in ("fixed", "free"):
        free = planner.plan(m, w, "wind_optimal", speed)
        s = StartState(m.origin_lat, m.origin_lon, config.aircraft.cruise_altitude_m, 0.0,
                       airspeed_mps=config.aircraft.cruise_airspeed_mps, heading_rad=math.pi / 2)
        r = planner.plan(m.from_state(s), w, "wind_optimal", speed)
        assert r.ok, r.message
        tr = r.trajectory
        assert tr.heading_rad[0] == pytest.approx(math.pi / 2, abs=1e-9)
        assert tr.airspeed_mps[0] == pytest.approx(config.aircraft.cruise_airspeed_mps, abs=1e-9)
        turn = np.gradient(np.unwrap(tr.heading_rad), tr.t_s)
        assert np.max(np.abs(turn)) <= lim.max_turn_rate_radps * 1.02           # the samples' own differences
        assert np.max(np.abs(tr.roll_rad)) <= lim.max_bank_rad + 1e-6
        assert np.max(np.abs(tr.roll_rad)) > 0.5 * lim.max_bank_rad             # it did turn
        # the state's heading costs the turn: more than the free start's plan, by less than a few per cent
        assert free.summary.energy_MJ < r.summary.energy_MJ < free.summary.energy_MJ * 1.03
        assert r.details["start_state"]["heading_deg"] == pytest.approx(90.0)


def test_a_state_without_a_position_is_no_mission():
    m = Mission.from_degrees(KEWR, SOUTH)
    with pytest.raises(MissionError, match="start state lat_rad: value nan is not a finite number"):
        m.from_state(StartState(float("nan"), m.origin_lon, 487.68, 0.0, airspeed_mps=50.0, heading_rad=3.1))


@pytest.mark.parametrize("change, words", [
    (dict(heading_rad=float("nan")), "heading_rad: nan"),
    (dict(altitude_m=float("inf")), "altitude_m: inf"),
    (dict(airspeed_mps=5.0), "airspeed 5.00 m/s"),
    (dict(altitude_m=-20.0), "below the destination pad"),
    (dict(soc=1.5), "soc: 1.5"),
    (dict(airspeed_mps=None, heading_rad=None), "needs airspeed_mps and heading_rad, or ground_velocity_mps"),
])
def test_a_state_outside_the_envelope_is_a_named_invalid_mission(planner, change, words):
    m = Mission.from_degrees(KEWR, SOUTH)
    s = dataclasses.replace(StartState(m.origin_lat, m.origin_lon, 487.68, 0.0, airspeed_mps=50.0, heading_rad=3.1),
                            **change)
    for profile in ("cruise", "full"):
        r = planner.plan(m.from_state(s), calm(), profile=profile)
        if profile == "full" and "airspeed 5.00" in words:
            continue       # the whole mission may start slow (it hovers); 5 m/s is inside its envelope
        assert r.status == "INVALID_MISSION" and words in r.message, (profile, r.message)


def test_the_battery_starts_at_the_states_charge(planner, config):
    m = Mission.from_degrees(KEWR, SOUTH)
    s = StartState(m.origin_lat, m.origin_lon, 487.68, 0.0, airspeed_mps=50.41, heading_rad=math.pi, soc=0.8)
    r = planner.plan(m.from_state(s), calm(), "wind_optimal", "fixed")
    assert r.ok, r.message
    b = config.planner.battery
    used_kWh = r.summary.energy_MJ / 3.6
    assert r.details["battery"].soc_at_landing == pytest.approx(0.8 - used_kWh / b.usable_capacity_kWh, rel=1e-9)
    used = dataclasses.replace(s, soc=None, energy_used_J=30.0 * 3.6e6)         # 30 kWh already used
    r2 = planner.plan(m.from_state(used), calm(), "wind_optimal", "fixed")
    assert r2.details["battery"].soc_at_landing == pytest.approx(
        b.initial_soc - (30.0 + used_kWh) / b.usable_capacity_kWh, rel=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("where", ["cruise", "transition_climb"])
def test_the_rest_of_a_whole_mission_from_a_state_on_it_is_its_rest(planner, config, where):
    # Bellman: from a state on an optimal mission, the optimal rest of the mission is that mission's rest -
    # the same energy (the trapezoid of its samples from the state on) and the same arrival, to what the
    # meshes resolve; the plan flies only the phases left
    big = dataclasses.replace(config.planner.battery, usable_capacity_kWh=400.0)
    m = Mission.from_degrees(KEWR, SOUTH)
    base = planner.plan(m, calm(), "wind_optimal", "fixed", profile="full", battery=big)
    assert base.ok, base.message
    tr = base.trajectory
    on = np.flatnonzero(tr.phase_index == PHASES.index(where))
    k = int(on[len(on) // 3])
    gv = (float(tr.ground_speed_mps[k] * math.cos(tr.course_rad[k])),
          float(tr.ground_speed_mps[k] * math.sin(tr.course_rad[k])))
    s = StartState(float(tr.lat_rad[k]), float(tr.lon_rad[k]), float(tr.altitude_m[k]), float(tr.t_s[k]),
                   ground_velocity_mps=gv, climb_rate_mps=float(tr.climb_rate_mps[k]))
    r = planner.plan(m.from_state(s), calm(), "wind_optimal", "fixed", profile="full", battery=big)
    assert r.ok, r.message
    names = [p["name"] for p in r.details["mission_summary"]["phases"]]
    assert names == list(PHASES[PHASES.index(where):])
    rest_J = np.trapezoid(tr.power_W[k:], tr.t_s[k:])
    # measured -6e-5 from the cruise, -1.1e-3 from the climb (the rest of the transition on a whole mesh of its
    # own: finer than the base plan's, a little cheaper)
    assert r.summary.energy_MJ == pytest.approx(rest_J / 1e6, rel=2e-3)
    # the energy is flat in the arrival time at the optimum (dE/dT = 0 there), so the arrival is looser:
    # within 1 % of the rest's duration (measured 2e-5 s of 752 s from the cruise, 6.3 s of 1136 s from the climb)
    assert r.details["arrival_time_s"] == pytest.approx(tr.t_s[-1], abs=0.01 * (tr.t_s[-1] - tr.t_s[k]))
    assert r.trajectory.altitude_m[0] == pytest.approx(tr.altitude_m[k], abs=1e-6)


def test_the_arrival_curve_gives_a_scheduler_the_window_and_each_arrivals_energy(planner, config):
    from evtol_wind_planner.arrival import arrival_curve

    m = Mission.from_degrees(KEWR, SOUTH)
    out = arrival_curve(planner, m, calm())
    b = config.planner.battery
    curve = out["curve"]
    assert len(curve) == config.planner.arrival.curve_points and all(c["status"] == "OK" for c in curve)
    for c in curve:      # each point's own state of charge, from its energy
        assert c["soc_at_landing"] == pytest.approx(b.initial_soc - c["energy_MJ"] / 3.6 / b.usable_capacity_kWh,
                                                    rel=1e-9)
    # the 150 kWh battery ends the window before 15 m/s does: the latest arrival flies, a later one does not
    assert out["latest_bound"] == "battery"
    late = out["latest_arrival_s"] + 0.2 * (out["latest_arrival_s"] - out["optimal_arrival_s"])
    r = planner.plan(m.with_arrival(late), calm(), battery=b)
    assert r.status == "INSUFFICIENT_ENERGY", r.status
    assert planner.plan(m.with_arrival(out["latest_arrival_s"] - 1.0), calm(), battery=b).ok
