"""The paper's case studies (Tables 3, 5, 6, 7) through the planner, fixed speed at V_cruise."""

import numpy as np
import pytest

from evtol_wind_planner import geodesy
from evtol_wind_planner.atmosphere import density_kgpm3
from evtol_wind_planner.baseline import fly_great_circle
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.paper import routes
from evtol_wind_planner.wind import paper_wind

from independent_flight import PAPER_WIND, great_circle_by_quadrature

# Measured on the paper's routes (fixed speed): the great-circle collocation and the optimizer-free baseline
# agree with each other to 3.9e-7 in energy and duration (Table 7; < 1e-7 elsewhere), and with the
# test's own quadrature to 2.2e-6 in energy, 4e-7 in duration. Tolerances: 10 x those.
GC_VS_BASELINE_REL = 4e-6
VS_QUADRATURE_ENERGY_REL = 2e-5
VS_QUADRATURE_DURATION_REL = 4e-6
# Table 7 as printed vs ours: energies +0.75 % (great circle) / +0.76 % (wind-optimal), durations -0.09 % /
# -0.10 %, saving 1.15 % vs 1.16 %. The energy offset is unexplained (README, "Where and why our numbers
# differ") and never tuned; these bounds are ~1.3 x (energy), ~2 x (duration), 10 x (saving) the offsets.
TABLE7_ENERGY_REL, TABLE7_DURATION_REL, TABLE7_SAVING_ABS = 1e-2, 2e-3, 1e-3


def plan_pair(planner, route, speed="fixed"):
    m = Mission.from_degrees(route.origin_deg, route.destination_deg)
    w = paper_wind(route.wind)
    wo = planner.plan(m, w, "wind_optimal", speed)
    gc = planner.plan(m, w, "great_circle", speed)
    assert wo.ok, wo.message
    assert gc.ok, gc.message
    return m, w, wo, gc


def cross_track_m(mission, traj, altitude_m):
    """Distance (m) of each sample from the mission's great-circle plane."""
    p1 = geodesy.unit_vector(mission.origin_lat, mission.origin_lon)
    p2 = geodesy.unit_vector(mission.destination_lat, mission.destination_lon)
    n = np.cross(p1, p2)
    n /= np.linalg.norm(n)
    return np.abs(geodesy.unit_vector(traj.lat_rad, traj.lon_rad) @ n) * (geodesy.EARTH_RADIUS_M + altitude_m)


@pytest.mark.parametrize("route", routes("dfw"), ids=lambda r: r.scenario)
def test_dfw_uniform_wind_optimal_equals_great_circle(planner, config, route):
    m, _, wo, gc = plan_pair(planner, route)
    # a uniform wind: the great circle is optimal; measured: equal to 1.7e-7 (IPOPT's tolerance)
    assert wo.summary.energy_MJ == pytest.approx(gc.summary.energy_MJ, rel=2e-6)
    # measured: the wind-optimal path strays up to 14 m (a flat optimum), the great circle 3.5e-5 m
    assert np.max(cross_track_m(m, wo.trajectory, config.aircraft.cruise_altitude_m)) < 50.0
    assert np.max(cross_track_m(m, gc.trajectory, config.aircraft.cruise_altitude_m)) < 4e-4


def test_table_7_simulated_wind(planner, config):
    (route,) = routes("dfw-simulated")
    _, _, wo, gc = plan_pair(planner, route)
    # the paper's printed numbers, within the measured (unexplained) offset
    assert gc.summary.duration_s == pytest.approx(1430.02, rel=TABLE7_DURATION_REL)
    assert wo.summary.duration_s == pytest.approx(1413.76, rel=TABLE7_DURATION_REL)
    assert gc.summary.energy_MJ == pytest.approx(223.12, rel=TABLE7_ENERGY_REL)
    assert wo.summary.energy_MJ == pytest.approx(220.54, rel=TABLE7_ENERGY_REL)
    saving = 1 - wo.summary.energy_MJ / gc.summary.energy_MJ
    assert saving == pytest.approx(1 - 220.54 / 223.12, abs=TABLE7_SAVING_ABS)
    # independent truth: the great circle of eqs. 28-29 flown by the test's own quadrature
    ac = config.aircraft
    E, T = great_circle_by_quadrature(ac, density_kgpm3(ac.cruise_altitude_m), route.origin_deg,
                                      route.destination_deg, PAPER_WIND["dfw-simulated"], ac.cruise_airspeed_mps)
    assert gc.summary.energy_MJ * 1e6 == pytest.approx(E, rel=VS_QUADRATURE_ENERGY_REL)
    assert gc.summary.duration_s == pytest.approx(T, rel=VS_QUADRATURE_DURATION_REL)
    assert wo.summary.energy_MJ * 1e6 < E * (1 - 1e-2)


def test_headwind_tailwind_duration_ratios(planner):
    def ratio(case):
        by = {r.scenario: r for r in routes(case)}
        head = plan_pair(planner, by["headwind"])[2].summary.duration_s
        tail = plan_pair(planner, by["tailwind"])[2].summary.duration_s
        return head / tail

    assert 4.0 <= ratio("ny") <= 5.0
    assert 2.0 <= ratio("dfw") <= 3.0


def test_ny_headwind_route_saves_energy(planner):
    route = {r.scenario: r for r in routes("ny")}["headwind"]
    _, _, wo, gc = plan_pair(planner, route)
    # measured 1.65 % (the paper: 1.2 %; the rounding of eqs. 26-27 alone moves this route's energy by
    # +-2.6 %, README), so a band around the paper's value, not a tolerance on ours
    assert 0.010 < 1 - wo.summary.energy_MJ / gc.summary.energy_MJ < 0.025


def test_table_6_end_points_as_printed(planner, config):
    """The end points as printed are 70 nm apart (the paper: 50 nm); we report, not tune."""
    (route,) = routes("ny-headwind-50nm")
    _, _, wo, gc = plan_pair(planner, route)
    assert wo.summary.distance_nm == pytest.approx(70.0, abs=0.1)
    # 70 nm into a ~28 m/s headwind at 50.41 m/s takes far longer than the paper's 4143.9 s
    assert gc.summary.duration_s > 1.3 * 4143.9
    assert wo.summary.energy_MJ < gc.summary.energy_MJ


@pytest.mark.parametrize("route", routes(), ids=lambda r: f"{r.case}-{r.scenario}")
def test_collocation_great_circle_matches_independent_baseline(planner, config, route):
    m = Mission.from_degrees(route.origin_deg, route.destination_deg)
    w = paper_wind(route.wind)
    gc = planner.plan(m, w, "great_circle", "fixed")
    base = fly_great_circle(m, w, config, "fixed")
    assert gc.summary.energy_MJ == pytest.approx(base.summary.energy_MJ, rel=GC_VS_BASELINE_REL)
    assert gc.summary.duration_s == pytest.approx(base.summary.duration_s, rel=GC_VS_BASELINE_REL)
    # and both with the test's own quadrature of the paper's wind equations
    ac = config.aircraft
    E, T = great_circle_by_quadrature(ac, density_kgpm3(ac.cruise_altitude_m), route.origin_deg,
                                      route.destination_deg, PAPER_WIND[route.wind], ac.cruise_airspeed_mps)
    for plan in (gc, base):
        assert plan.summary.energy_MJ * 1e6 == pytest.approx(E, rel=VS_QUADRATURE_ENERGY_REL)
        assert plan.summary.duration_s == pytest.approx(T, rel=VS_QUADRATURE_DURATION_REL)
    # every plan is re-simulated; the miss is well within 0.1 % of the route
    assert gc.summary.resim_miss_m < 1e-3 * m.distance_m()
