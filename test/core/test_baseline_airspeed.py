"""The free-speed baseline's best airspeed (nested grids) against a dense search of the same cost."""

import numpy as np
import pytest

from evtol_wind_planner.atmosphere import density_kgpm3
from evtol_wind_planner.baseline import _best_airspeed
from evtol_wind_planner.config import load_config
from evtol_wind_planner.power import NUMPY, cruise_power_W


def _cost(V, wn, we, course, rho, config):
    ac = config.aircraft
    w_cross = -wn * np.sin(course) + we * np.cos(course)
    w_along = wn * np.cos(course) + we * np.sin(course)
    with np.errstate(invalid="ignore", divide="ignore"):
        vgs = np.sqrt(np.maximum(V ** 2 - w_cross ** 2, 0.0)) + w_along
        p = cruise_power_W(V, 0.0, rho, ac, NUMPY)[0].total_W
        c = p / vgs
    return np.where((vgs <= 0) | (np.abs(w_cross) >= V) | (p > ac.max_power_W), np.inf, c)


@pytest.mark.parametrize("wind_scale", [0.0, 10.0, 30.0, 60.0])
def test_best_airspeed_matches_a_dense_search(wind_scale):
    config = load_config()
    lim = config.planner.limits
    rho = density_kgpm3(config.aircraft.cruise_altitude_m)
    rng = np.random.default_rng(int(wind_scale))
    n = 40
    wn, we = rng.normal(0, wind_scale, n), rng.normal(0, wind_scale, n)
    course = rng.uniform(-np.pi, np.pi, n)
    best = _best_airspeed(wn, we, course, rho, config, 1e-4)
    assert best.shape == (n,)
    assert np.all((best >= lim.min_airspeed_mps) & (best <= lim.max_airspeed_mps))
    dense = np.linspace(lim.min_airspeed_mps, lim.max_airspeed_mps, 160_001)[:, None]   # 0.5 mm/s
    c = _cost(dense, wn, we, course, rho, config)
    c_best = _cost(best[None, :], wn, we, course, rho, config)[0]
    c_min = c.min(axis=0)
    feasible = np.isfinite(c_min)
    assert feasible.any()
    # wherever some airspeed is feasible the search found a feasible one, as cheap as the dense optimum
    assert np.all(np.isfinite(c_best[feasible]))
    np.testing.assert_array_less(c_best[feasible], c_min[feasible] * (1 + 1e-7))
