"""The paper's case studies (Tables 3, 5, 6, 7) through the planner, fixed speed at V_cruise."""

import numpy as np
import pytest

from evtol_wind_planner import geodesy
from evtol_wind_planner.baseline import fly_great_circle
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.paper import routes
from evtol_wind_planner.wind import paper_wind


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
    assert wo.summary.energy_MJ == pytest.approx(gc.summary.energy_MJ, rel=5e-4)
    assert np.max(cross_track_m(m, wo.trajectory, config.aircraft.cruise_altitude_m)) < 50.0
    assert np.max(cross_track_m(m, gc.trajectory, config.aircraft.cruise_altitude_m)) < 1.0


def test_table_7_simulated_wind(planner):
    (route,) = routes("dfw-simulated")
    _, _, wo, gc = plan_pair(planner, route)
    assert gc.summary.duration_s == pytest.approx(1430.02, rel=5e-3)
    assert wo.summary.duration_s == pytest.approx(1413.76, rel=5e-3)
    assert gc.summary.energy_MJ == pytest.approx(223.12, rel=1.5e-2)
    assert wo.summary.energy_MJ == pytest.approx(220.54, rel=1.5e-2)
    saving = 1 - wo.summary.energy_MJ / gc.summary.energy_MJ
    assert 0.010 <= saving <= 0.014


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
    assert wo.summary.energy_MJ < gc.summary.energy_MJ * (1 - 1e-3)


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
    assert gc.summary.energy_MJ == pytest.approx(base.summary.energy_MJ, rel=2e-3)
    assert gc.summary.duration_s == pytest.approx(base.summary.duration_s, rel=2e-3)
    # every plan is re-simulated; the miss is well within 0.1 % of the route
    assert gc.summary.resim_miss_m < 1e-3 * m.distance_m()
