"""checks.py: every refusal of a request, on either side of its limit, and the epochs a flight used.

Distances by pyproj's geodesics on the package's sphere R + h (the route's length is the great circle's at the
cruise altitude); the epochs a flight uses by the rule "an epoch whose linear-in-time weight (held beyond the
ends, as the fields blend) is non-zero at some time of the flight", evaluated here by sampling the weights
(numpy interp of each epoch's unit vector) densely over the flight.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from pyproj import Geod

from evtol_wind_planner.checks import forecast_span, request_failure
from evtol_wind_planner.config import load_config
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.result import PlanResult, Trajectory
from evtol_wind_planner.wind import GridWind, LinearWind, calm, uniform

ORIGIN = (40.70, -74.18)


@pytest.fixture(scope="module")
def cfg():
    return load_config()


def _geod(cfg):
    R = 6371008.8 + cfg.aircraft.cruise_altitude_m
    return Geod(a=R, b=R)


def _mission(cfg, distance_m, azimuth=135.0, **kw):
    lon, lat, _ = _geod(cfg).fwd(ORIGIN[1], ORIGIN[0], azimuth, distance_m)
    return Mission.from_degrees(ORIGIN, (lat, lon), request_id="r-7", **kw)


def _check(cfg, m, wind=None, mode="wind_optimal", speed="fixed"):
    return request_failure(m, wind or calm(), mode, speed, cfg)


def test_unknown_mode_and_speed(cfg):
    m = _mission(cfg, 30_000.0)
    r = _check(cfg, m, mode="fastest")
    assert r.status == "INVALID_MISSION" and "mode: 'fastest' unknown" in r.message and not r.ok
    assert (r.mode, r.speed, r.request_id) == ("fastest", "fixed", "r-7")
    r = _check(cfg, m, speed="slow")
    assert r.status == "INVALID_MISSION" and "speed: 'slow' unknown" in r.message
    for mode in ("wind_optimal", "great_circle", "baseline"):
        for speed in ("fixed", "free"):
            assert _check(cfg, m, mode=mode, speed=speed) is None


def test_route_length_limits(cfg):
    lim = cfg.planner.limits
    assert _check(cfg, _mission(cfg, lim.min_route_length_m + 1.0)) is None
    r = _check(cfg, _mission(cfg, lim.min_route_length_m - 1.0))
    assert r.status == "INVALID_MISSION" and f"{lim.min_route_length_m - 1.0:.1f} m apart" in r.message
    assert _check(cfg, _mission(cfg, lim.max_route_length_m - 100.0)) is None
    r = _check(cfg, _mission(cfg, lim.max_route_length_m + 100.0))
    assert r.status == "INVALID_MISSION"
    assert f"route length {(lim.max_route_length_m + 100.0) / 1852.0:.1f} nm exceeds" in r.message


def test_end_points_outside_the_wind_field(cfg):
    la, lo = np.linspace(40.0, 41.0, 6), np.linspace(-75.0, -73.5, 7)
    grid = GridWind(la, lo, np.zeros((6, 7)), np.zeros((6, 7)))
    inside = Mission.from_degrees(ORIGIN, (40.35, -73.80))
    assert _check(cfg, inside, grid) is None
    r = _check(cfg, Mission.from_degrees(ORIGIN, (41.05, -74.0)), grid)
    assert r.status == "WIND_COVERAGE" and r.message.startswith("destination (41.05000, -74.00000) deg lies outside")
    r = _check(cfg, Mission.from_degrees((40.5, -75.2), (40.35, -73.80)), grid)
    assert r.status == "WIND_COVERAGE" and r.message.startswith("origin (40.50000, -75.20000)")


def test_wind_at_or_above_the_airspeed_bound(cfg):
    m = _mission(cfg, 30_000.0)
    V = cfg.aircraft.cruise_airspeed_mps
    assert _check(cfg, m, uniform(V - 0.01, 0.0)) is None
    r = _check(cfg, m, uniform(V, 0.0))                             # at the bound: refused
    assert r.status == "WIND_INFEASIBLE" and f"wind speed {V:.1f} m/s" in r.message
    assert f"airspeed bound {V:.1f} m/s" in r.message
    # a requested fixed airspeed is the bound; a free airspeed's bound is the upper limit
    slow = _mission(cfg, 30_000.0, airspeed_mps=30.0)
    assert _check(cfg, slow, uniform(0.0, 29.9)) is None
    assert _check(cfg, slow, uniform(0.0, 30.0)).status == "WIND_INFEASIBLE"
    vmax = cfg.planner.limits.max_airspeed_mps
    assert _check(cfg, m, uniform(0.0, 60.0), speed="free") is None
    assert _check(cfg, m, uniform(vmax * 0.6, vmax * 0.8), speed="free").status == "WIND_INFEASIBLE"   # |W| = vmax


def test_only_the_wind_on_the_route_counts(cfg):
    """W_E = 80 m/s ((lat - lat_r) / 0.5 deg)^2 (a quadratic: the not-a-knot spline through its samples is exact):
    calm on the parallel of the route, 80 m/s half a degree away - the field's maximum is far above the airspeed,
    the route's wind is not; the same route half a degree north is refused."""
    la, lo = np.linspace(39.5, 41.5, 21), np.linspace(-75.0, -73.0, 21)
    LA, _ = np.meshgrid(la, lo, indexing="ij")
    lat_r = ORIGIN[0]
    grid = GridWind(la, lo, np.zeros_like(LA), 80.0 * ((LA - lat_r) / 0.5) ** 2)
    assert grid.max_speed_mps() > cfg.aircraft.cruise_airspeed_mps
    east = Mission.from_degrees((lat_r, -74.4), (lat_r, -73.9))      # 42 km along the parallel
    assert _check(cfg, east, grid) is None
    north = Mission.from_degrees((lat_r + 0.5, -74.4), (lat_r + 0.5, -73.9))
    r = _check(cfg, north, grid)
    # the strongest wind on it is at the midpoint, where the great circle bulges poleward of the parallel
    az, _, d = _geod(cfg).inv(-74.4, lat_r + 0.5, -73.9, lat_r + 0.5)
    _, lat_mid, _ = _geod(cfg).fwd(-74.4, lat_r + 0.5, az, d / 2)
    assert r.status == "WIND_INFEASIBLE" and f"wind speed {80.0 * ((lat_mid - lat_r) / 0.5) ** 2:.1f} m/s" in r.message
    assert f"({lat_mid:.4f}, -74.1500) deg on the route" in r.message


def test_a_fixed_airspeed_outside_the_limits(cfg):
    lim = cfg.planner.limits
    for v in (lim.min_airspeed_mps, lim.max_airspeed_mps):
        assert _check(cfg, _mission(cfg, 30_000.0, airspeed_mps=v)) is None
    for v in (lim.min_airspeed_mps - 0.1, lim.max_airspeed_mps + 0.1):
        r = _check(cfg, _mission(cfg, 30_000.0, airspeed_mps=v))
        assert r.status == "INVALID_MISSION" and f"airspeed_mps: {v!r} outside" in r.message
    # speed=free: the requested airspeed is the end points' value, not a held one: not refused here
    assert _check(cfg, _mission(cfg, 30_000.0, airspeed_mps=lim.min_airspeed_mps - 5.0), speed="free") is None


# -- the forecast's span ------------------------------------------------------------------------------------
EPOCHS = 1.7e9 + np.array([0.0, 3600.0, 7200.0, 10800.0])


def _forecast(epochs=EPOCHS):
    n = len(epochs)
    return GridWind(np.linspace(40, 41, 5), np.linspace(-75, -74, 5), np.zeros((n, 5, 5)), np.zeros((n, 5, 5)),
                    times_s=np.asarray(epochs) if n > 1 else None, valid_time_s=float(epochs[0]) if n == 1 else None)


def _flown(t0, t1, status="OK"):
    z = np.zeros(2)
    traj = Trajectory(np.array([t0, t1]), z, z, z, z, z, z, z, z, z, z, z, z, z, z)
    return PlanResult(status=status, message="planned", mode="wind_optimal", speed="fixed", wind_source="grid",
                      trajectory=traj)


def _used_by_rule(epochs, t0, t1):
    t = np.linspace(t0, t1, 20001)
    return [float(e) for k, e in enumerate(epochs) if np.any(np.interp(t, epochs, np.eye(len(epochs))[k]) > 0)]


@pytest.mark.parametrize("t0,t1", [(1800.0, 5400.0), (3600.0, 7200.0), (100.0, 200.0), (3600.0, 3700.0),
                                   (0.0, 10800.0), (7000.0, 7300.0)])
def test_the_epochs_a_flight_inside_the_forecast_uses(cfg, t0, t1):
    r = forecast_span(_flown(EPOCHS[0] + t0, EPOCHS[0] + t1), _forecast(), cfg)
    assert r.details["wind_epochs_used_s"] == _used_by_rule(EPOCHS, EPOCHS[0] + t0, EPOCHS[0] + t1)
    assert r.status == "OK" and r.warnings == []
    assert r.details["wind_levels_used_m"] == []


def test_a_flight_outside_the_forecast_is_a_warning_or_with_error_a_coverage_failure(cfg):
    before = _flown(EPOCHS[0] - 900.0, EPOCHS[0] + 600.0)
    r = forecast_span(before, _forecast(), cfg)
    assert r.details["wind_epochs_used_s"] == _used_by_rule(EPOCHS, EPOCHS[0] - 900.0, EPOCHS[0] + 600.0) \
        == [EPOCHS[0], EPOCHS[1]]
    assert r.ok and len(r.warnings) == 1 and "partly outside the forecast's time span" in r.warnings[0]
    assert "held at the first/last epoch" in r.warnings[0]
    after = _flown(EPOCHS[-1] - 60.0, EPOCHS[-1] + 1200.0)
    r = forecast_span(after, _forecast(), cfg)
    assert r.details["wind_epochs_used_s"] == [EPOCHS[-2], EPOCHS[-1]] and r.ok and r.warnings
    strict = cfg.with_planner(checks=dataclasses.replace(cfg.planner.checks, outside_forecast="error"))
    r = forecast_span(after, _forecast(), strict)
    assert r.status == "WIND_COVERAGE" and not r.ok and "(checks.outside_forecast: error)" in r.message
    assert r.details["wind_epochs_used_s"] == [EPOCHS[-2], EPOCHS[-1]]
    # a failed plan stays as it was (no warning added)
    failed = forecast_span(_flown(EPOCHS[-1] - 60.0, EPOCHS[-1] + 1200.0, status="MAX_ITERATIONS"), _forecast(), strict)
    assert failed.status == "MAX_ITERATIONS" and failed.warnings == []
    # exactly the span: inside
    assert forecast_span(_flown(EPOCHS[0], EPOCHS[-1]), _forecast(), strict).status == "OK"


def test_single_epoch_and_analytic_fields(cfg):
    one = forecast_span(_flown(5.0, 9000.0), _forecast(EPOCHS[:1]), cfg)
    assert one.details["wind_epochs_used_s"] == [EPOCHS[0]] and one.warnings == []
    lin = forecast_span(_flown(5.0, 9000.0), LinearWind(1, 0, 0, 0, 0, 0), cfg)
    assert lin.details["wind_epochs_used_s"] == [] and lin.details["wind_levels_used_m"] == []
    # no trajectory (a refused request): the field's epochs are listed, nothing is judged
    bare = PlanResult.failure("INFEASIBLE", "no", "wind_optimal", "fixed", "grid")
    r = forecast_span(bare, _forecast(), cfg)
    assert r.details["wind_epochs_used_s"] == [float(e) for e in EPOCHS] and r.status == "INFEASIBLE"
