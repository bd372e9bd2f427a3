"""A wind that changes in time, solved here independently: a uniform (in space) wind along the meridian that
grows linearly in time, W_N(t) = W0 + k (t - t0), as a multi-epoch GridWind (linear between epochs, held
beyond: the README's rule; the epochs here cover the whole flight, so the field is exactly linear in time).

Flying due south at the held airspeed V (wind_optimal, speed fixed: a heading along the meridian is optimal,
the wind has no cross component), the ground speed is V - W_N(t) and the distance d along the meridian (on
the sphere R_Earth + h, R_Earth = 6 371 008.8 m, the package's sphere) is flown in T with
    d = (V - W0) T - k T^2 / 2,     T = ((V - W0) - sqrt((V - W0)^2 - 2 k d)) / k,
and the energy is P(V) T, P by level-flight momentum theory (test/core/independent_flight.py: eqs. 7-16,
ISA density written out below). Wind-rate terms are off (the default, the paper's): the power does not see
dW/dt. For profile: full the cruise phase is checked the same way from its own start time and end points.
"""

import math

import numpy as np
import pytest

from evtol_wind_planner.mission import Mission
from evtol_wind_planner.wind import GridWind

from independent_flight import level_power_W
from independent_mission import great_circle_course_rad, isa_density

KEWR, SOUTH = (40.703869, -74.176071), (40.203523, -74.176071)     # 30 nm due south (Table 5's headwind route)
R_EARTH_M = 6371008.8
T0 = 1_737_000_000.0
W0_MPS, K_MPS2 = -8.0, 6.0e-3      # an 8 m/s tailwind at departure that dies away by 6 m/s every 1000 s


@pytest.fixture(scope="module")
def ramp():
    """W_N = W0 + k (t - t0) at four epochs an hour apart from t0 - 1 h (the flight lasts ~17-21 min; the
    planner takes the two around it: hourly epochs keep the full profile's NLP at two time slices, 38 s to
    build and solve where 15-minute epochs took 60 s), uniform on a 6 x 6 grid around the route; W_E = 0."""
    times = T0 + 3600.0 * np.arange(-1, 3)
    lat, lon = np.linspace(39.8, 41.1, 6), np.linspace(-74.8, -73.5, 6)
    wn = np.stack([np.full((6, 6), W0_MPS + K_MPS2 * (t - T0)) for t in times])
    return GridWind(lat, lon, wn, np.zeros_like(wn), times_s=times, name="linear ramp in time")


def _duration_s(d_m, V, w_start):
    """The root of d = (V - w) T - k T^2 / 2 that is the first arrival (the smaller positive one)."""
    a = V - w_start
    return (a - math.sqrt(a * a - 2.0 * K_MPS2 * d_m)) / K_MPS2


def _haversine_m(lat1, lon1, lat2, lon2, R):
    return 2 * R * math.asin(math.sqrt(math.sin((lat2 - lat1) / 2) ** 2
                                       + math.cos(lat1) * math.cos(lat2) * math.sin((lon2 - lon1) / 2) ** 2))


def test_cruise_in_a_wind_growing_linearly_in_time(config, planner, ramp):
    ac = config.aircraft
    m = Mission.from_degrees(KEWR, SOUTH, departure_time_s=T0)
    r = planner.plan(m, ramp, "wind_optimal", "fixed")
    assert r.ok and r.warnings == [], r.message
    h, V = ac.cruise_altitude_m, ac.cruise_airspeed_mps
    d = (R_EARTH_M + h) * (m.origin_lat - m.destination_lat)        # the meridian arc
    T = _duration_s(d, V, W0_MPS)
    E = level_power_W(ac, float(isa_density(h)), V) * T
    # the plan flies the wind of the moment: its samples carry W0 + k (t - t0) (measured to 1e-12 m/s)
    tr = r.trajectory
    assert np.allclose(tr.wind_north_mps, W0_MPS + K_MPS2 * (tr.t_s - T0), rtol=0, atol=1e-9)
    assert np.allclose(tr.wind_east_mps, 0.0, atol=1e-9)
    # measured 5.8e-11 (duration) and 1.8e-13 (energy) relative: 5e-10, 2e-12
    assert r.summary.duration_s == pytest.approx(T, rel=5e-10)
    assert r.summary.energy_MJ * 1e6 == pytest.approx(E, rel=2e-12)
    # the check can tell: the wind held at its departure value would arrive in d / (V - W0), 5 % sooner
    assert abs(d / (V - W0_MPS) / T - 1) > 0.04


@pytest.mark.slow
def test_full_mission_cruise_in_a_wind_growing_linearly_in_time(config, planner, ramp):
    from evtol_wind_planner.result import PHASES   # the phase names (they may move with the profiles)

    ac = config.aircraft
    m = Mission.from_degrees(KEWR, SOUTH, departure_time_s=T0)
    r = planner.plan(m, ramp, "wind_optimal", "fixed", profile="full")
    assert r.ok and r.warnings == [], r.message
    tr = r.trajectory
    k = PHASES.index("cruise")
    i = np.flatnonzero(tr.phase_index == k)
    h, V = float(tr.altitude_m[i[0]]), ac.cruise_airspeed_mps
    assert h == pytest.approx(ac.cruise_altitude_m, abs=1e-6)
    assert np.allclose(tr.wind_north_mps[i], W0_MPS + K_MPS2 * (tr.t_s[i] - T0), rtol=0, atol=1e-9)
    # the cruise starts when the climb ends (~260 s after departure), in the wind of that moment, and flies the
    # chord between its end points: within 0.0005 deg (~46 m) of the meridian (the transitions' ends), so the
    # chord (haversine) and the wind's component along it (W_N cos chi) are taken; the crosswind W_N sin chi
    # (< 0.01 m/s) changes the ground speed by < 1e-8 of it
    t_c = tr.t_s[i[0]]
    lat1, lon1, lat2, lon2 = tr.lat_rad[i[0]], tr.lon_rad[i[0]], tr.lat_rad[i[-1]], tr.lon_rad[i[-1]]
    d = _haversine_m(lat1, lon1, lat2, lon2, R_EARTH_M + h)
    cos_chi = math.cos(great_circle_course_rad(lat1, lon1, lat2, lon2))
    assert cos_chi < -0.999999                                      # due south
    # d = (V + W(t_c) cos chi) T + k cos chi T^2 / 2, the same quadratic with the along-track wind
    a, b = V + (W0_MPS + K_MPS2 * (t_c - T0)) * cos_chi, K_MPS2 * cos_chi
    T = (-a + math.sqrt(a * a + 2 * b * d)) / b
    phase = r.summary_dict()["phases"][k]
    assert phase["name"] == "cruise"
    # measured 4.2e-9 (duration) and 7.9e-9 (energy) relative - the neglected crab, (W_N sin chi / V)^2 / 2
    # ~ 9e-9: 5e-8
    assert phase["duration_s"] == pytest.approx(T, rel=5e-8)
    assert phase["energy_MJ"] * 1e6 == pytest.approx(level_power_W(ac, float(isa_density(h)), V) * T, rel=5e-8)
    assert abs(d / a / T - 1) > 0.02        # the wind of t_c held would arrive 2.x % sooner
