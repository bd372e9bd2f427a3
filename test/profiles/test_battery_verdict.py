"""The full profile's battery verdict at +-0.01 kWh of its threshold.

One plan gives the mission's energy (Simpson on the trajectory's own samples, per (node, midpoint, node) of
each phase) and its cruise altitude; the reserve is computed here from the configured policy written out
(planner.yaml: reserve_minutes of level flight at the best-endurance power - the minimum over the airspeed
limits of momentum theory, test/core/independent_flight.py, minimised by scipy - at the cruise altitude,
ISA density written out). The capacity that makes energy + reserve == usable energy (capacity x initial
state of charge) is then the threshold: 0.01 kWh below it the plan is INSUFFICIENT_ENERGY with a shortfall of
0.01 kWh x soc, 0.01 kWh above it the plan is OK. The battery does not change the plan (checked: the same
energy), so the verdict is the only difference.
"""

import dataclasses

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from evtol_wind_planner.mission import Mission
from evtol_wind_planner.wind import calm

from independent_flight import level_power_W
from independent_mission import isa_density

KEWR, SOUTH = (40.703869, -74.176071), (40.203523, -74.176071)
J_PER_KWH = 3.6e6


def _energy_kWh(tr):
    E = 0.0
    for k in np.unique(tr.phase_index):
        i = np.flatnonzero(tr.phase_index == k)
        t, P = tr.t_s[i], tr.power_W[i]
        E += sum((t[j + 2] - t[j]) / 6 * (P[j] + 4 * P[j + 1] + P[j + 2]) for j in range(0, i.size - 1, 2))
    return E / J_PER_KWH


def _reserve_kWh(config, battery, altitude_m):
    lim = config.planner.limits
    assert battery.reserve_policy == "best_endurance_minutes"
    rho = float(isa_density(altitude_m))
    best = minimize_scalar(lambda V: float(level_power_W(config.aircraft, rho, V)),
                           bounds=(lim.min_airspeed_mps, lim.max_airspeed_mps), method="bounded",
                           options={"xatol": 1e-8})
    return best.fun * 60.0 * battery.reserve_minutes / J_PER_KWH


@pytest.mark.parametrize("altitude", ["fixed", "optimal"])
def test_battery_verdict_at_the_threshold(config, planner, altitude):
    m = Mission.from_degrees(KEWR, SOUTH)
    r = planner.plan(m, calm(), "wind_optimal", "fixed", profile="full", altitude=altitude)
    assert r.ok, r.message
    tr = r.trajectory
    from evtol_wind_planner.result import PHASES   # the phase names (they may move with the profiles)

    h = float(tr.altitude_m[tr.phase_index == PHASES.index("cruise")][0])
    if altitude == "fixed":
        assert h == pytest.approx(config.aircraft.cruise_altitude_m, abs=1e-6)
    else:   # calm air: the thinner air of the top of the band is cheaper (measured 914.4 m, its upper end)
        fm = config.planner.full_mission
        assert fm.min_cruise_altitude_m <= h <= fm.max_cruise_altitude_m + 1e-3
    used = _energy_kWh(tr)
    b = config.planner.battery
    reserve = _reserve_kWh(config, b, h)       # 41.47 kWh at 1600 ft, 42.21 kWh at 3000 ft
    threshold = (used + reserve) / b.initial_soc
    for delta, status in ((-0.01, "INSUFFICIENT_ENERGY"), (+0.01, "OK")):
        battery = dataclasses.replace(b, usable_capacity_kWh=threshold + delta)
        rb = planner.plan(m, calm(), "wind_optimal", "fixed", profile="full", altitude=altitude, battery=battery)
        assert rb.status == status, (delta, rb.message)
        assert rb.summary.energy_MJ == r.summary.energy_MJ           # the same plan, another verdict
        s = rb.summary_dict()
        # shortfall = energy + reserve - usable = -delta x soc: measured to 2e-14 kWh (the rounding of ~97 kWh
        # sums). Allowed 5e-10 kWh: the reserve may differ by 1e-11 (two minimisers, below) x 42 kWh - still
        # 2e7 times finer than the 0.01 kWh either side of the threshold
        assert s["battery_shortfall_kWh"] == pytest.approx(-delta * b.initial_soc, abs=5e-10)
        assert s["reserve_kWh"] == pytest.approx(reserve, rel=1e-11)
        if status != "OK":
            assert "exceeds the usable" in rb.message and "by 0.01 kWh" in rb.message
