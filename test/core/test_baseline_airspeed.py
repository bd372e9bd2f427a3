"""The free-speed baseline's best airspeed (nested grids) against a dense search of an independently
written cost: momentum-theory power (test/core/independent_flight.py) over the ground speed of the wind
triangle, infeasible where the crosswind or headwind is too strong or P > P_max."""

import numpy as np
import pytest

from evtol_wind_planner.atmosphere import density_kgpm3
from evtol_wind_planner.baseline import _best_airspeed
from evtol_wind_planner.config import load_config

from independent_flight import level_power_W

# the search stops at 1e-4 m/s where the cost is flat: measured at most 1.4e-12 above the dense optimum
# (and up to 1e-5 below it where P_max binds, between two dense samples); 10 x the measured excess
TOL = 1e-11


def _cost(V, P, wn, we, course, max_power_W):
    """Energy per ground metre (J/m) at airspeeds V (m, 1) with power P(V) (m, 1), for n points (n,)."""
    cross = we * np.cos(course) - wn * np.sin(course)     # wind component to the right of the course
    along = wn * np.cos(course) + we * np.sin(course)
    with np.errstate(invalid="ignore"):
        ground = np.sqrt(V ** 2 - cross ** 2) + along     # V cos(crab) + along, sin(crab) = -cross / V
    ok = (np.abs(cross) < V) & (ground > 0) & (P <= max_power_W)
    return np.where(ok, P / np.where(ok, ground, 1.0), np.inf)


@pytest.mark.parametrize("wind_scale", [0.0, 10.0, 30.0, 60.0])
def test_best_airspeed_matches_a_dense_search(wind_scale):
    config = load_config()
    ac, lim = config.aircraft, config.planner.limits
    rho = density_kgpm3(ac.cruise_altitude_m)
    rng = np.random.default_rng(int(wind_scale))
    n = 40
    wn, we = rng.normal(0, wind_scale, n), rng.normal(0, wind_scale, n)
    course = rng.uniform(-np.pi, np.pi, n)
    best = _best_airspeed(wn, we, course, rho, config, 1e-4)
    assert best.shape == (n,)
    assert np.all((best >= lim.min_airspeed_mps) & (best <= lim.max_airspeed_mps))
    dense = np.linspace(lim.min_airspeed_mps, lim.max_airspeed_mps, 160_001)[:, None]   # 0.5 mm/s
    c = _cost(dense, level_power_W(ac, rho, dense), wn, we, course, ac.max_power_W)
    c_best = _cost(best[None, :], level_power_W(ac, rho, best)[None, :], wn, we, course, ac.max_power_W)[0]
    c_min = c.min(axis=0)
    feasible = np.isfinite(c_min)
    # 60 m/s winds (above V_max or beyond what P_max allows) leave some points infeasible: 13 of 40 here
    assert feasible.sum() == (27 if wind_scale == 60.0 else n)
    # wherever some airspeed is feasible the search found a feasible one, as cheap as the dense optimum
    assert np.all(np.isfinite(c_best[feasible]))
    np.testing.assert_array_less(c_best[feasible], c_min[feasible] * (1 + TOL))
