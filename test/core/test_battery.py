"""Battery and reserve: energy + reserve above the usable energy is INSUFFICIENT_ENERGY, with the shortfall."""

import dataclasses
import re

import numpy as np
import pytest

from evtol_wind_planner import battery
from evtol_wind_planner.config import BatteryConfig, load_config
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.planner import Planner
from evtol_wind_planner.wind import calm

ROUTE = ((40.703869, -74.176071), (40.503523, -74.176071))   # 12 nm north-south near KEWR


@pytest.fixture(scope="module")
def planned():
    planner = Planner(load_config())
    mission = Mission.from_degrees(*ROUTE)
    base = planner.plan(mission, calm(), "great_circle", "fixed")
    assert base.ok
    return planner, mission, base.summary.energy_MJ * 1e6


@pytest.mark.parametrize("margin_kWh, ok", [(-0.01, False), (+0.01, True)])
def test_battery_just_too_small_or_just_large_enough(planned, margin_kWh, ok):
    planner, mission, energy_J = planned
    f = 0.2
    # energy_fraction: usable C needs E + f C <= C, so the smallest battery is E / (1 - f)
    c_min_kWh = energy_J / 3.6e6 / (1 - f)
    b = BatteryConfig(usable_capacity_kWh=c_min_kWh + margin_kWh, initial_soc=1.0,
                      reserve_policy="energy_fraction", reserve_fraction=f)
    r = planner.plan(mission, calm(), "great_circle", "fixed", battery=b)
    a = r.details["battery"]
    assert a.used_kWh == pytest.approx(energy_J / 3.6e6, rel=1e-12)
    assert a.reserve_kWh == pytest.approx(f * (c_min_kWh + margin_kWh), rel=1e-12)
    if ok:
        assert r.ok and r.status == "OK"
        assert a.soc_at_landing == pytest.approx(1 - energy_J / 3.6e6 / (c_min_kWh + margin_kWh), rel=1e-12)
    else:
        assert r.status == "INSUFFICIENT_ENERGY" and not r.ok
        # shortfall = E + f C - C = -(1 - f) margin = 0.008 kWh
        short = float(re.search(r"by ([0-9.]+) kWh", r.message).group(1))
        assert short == pytest.approx(0.008, abs=0.005)
        assert a.shortfall_kWh == pytest.approx(-(1 - f) * margin_kWh, rel=1e-6)


def test_initial_soc_scales_the_usable_energy(planned):
    planner, mission, energy_J = planned
    b = BatteryConfig(usable_capacity_kWh=100.0, initial_soc=energy_J / 3.6e6 / 100.0 * 0.999,
                      reserve_policy="energy_fraction", reserve_fraction=0.0)
    assert planner.plan(mission, calm(), "great_circle", "fixed", battery=b).status == "INSUFFICIENT_ENERGY"


def test_reserve_policies_by_hand():
    c = load_config()
    ac, h = c.aircraft, c.aircraft.cruise_altitude_m
    rho = 1.16868  # ISA at 487.68 m (US 1976 table: 1.1687)
    # best endurance: minimum of eq. 16 in level flight, brute force on a 1 cm/s grid
    V = np.arange(15.0, 95.0, 0.01)
    T_rotor_share = ac.mass_kg * 9.80665
    Dr = ac.drag_area_m2 * 0.5 * rho * V ** 2
    T = np.hypot(Dr, T_rotor_share)
    s = Dr / T                                                # sin(pitch), level unaccelerated flight
    vh = np.sqrt(T / ac.rotor_count / (2 * rho * ac.rotor_disk_area_m2))
    vi = np.array([max(r.real for r in np.roots([1, 2 * v * si, v * v, 0, -w ** 4]) if abs(r.imag) < 1e-9 and r.real > 0)
                   for v, si, w in zip(V[::50], s[::50], vh[::50])])
    P = 1.75 * T[::50] * vi + T[::50] * V[::50] * s[::50] + rho * 50.26 * (30.12 * 4) ** 3 * 0.055 * 0.0089 * 0.97 / 8
    v_best, p_best = battery.best_endurance(c, h)
    assert p_best == pytest.approx(P.min(), rel=1e-4)          # grid 0.5 m/s near a flat minimum
    assert abs(v_best - V[::50][np.argmin(P)]) < 0.5
    b = dataclasses.replace(c.planner.battery, reserve_policy="best_endurance_minutes", reserve_minutes=20.0)
    assert battery.reserve_J(c, b, h) == pytest.approx(p_best * 1200.0, rel=1e-12)
    Th = ac.mass_kg * 9.80665
    hover = 1.75 * Th * np.sqrt(Th / 4 / (2 * rho * 50.26)) + rho * 50.26 * (30.12 * 4) ** 3 * 0.055 * 0.0089 * 0.97 / 8
    b = dataclasses.replace(b, reserve_policy="hover_minutes")
    assert battery.reserve_J(c, b, h) == pytest.approx(hover * 1200.0, rel=1e-4)   # rho to 5 digits
