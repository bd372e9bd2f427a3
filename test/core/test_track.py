"""The drift check (evtol_wind_planner.track.deviation) against hand geometry on the package's sphere: plans
and states placed with pyproj's Geod (a sphere of radius R_Earth + h), an independent implementation of
the geodesics - a point moved a known distance perpendicular to a great circle is that far off it, and the
plan's time at the foot of the perpendicular is the distance flown over the ground speed."""

import math

import numpy as np
import pytest
from pyproj import Geod

from evtol_wind_planner.track import deviation

R = 6_371_008.8          # geodesy.EARTH_RADIUS_M, written here
H = 487.68               # the cruise altitude, m MSL: the sphere R + H
GEOD = Geod(a=R + H, b=R + H)
LAT0, LON0, AZ = 40.70, -74.17, 30.0    # the plan: a great circle from here at 30 deg east of north
V = 50.0                                 # ground speed, m/s
T0 = 1_700_000_000.0


def _plan(length_m=20_000.0, n=33):
    s = np.linspace(0.0, length_m, n)
    lon, lat, _ = GEOD.fwd(np.full(n, LON0), np.full(n, LAT0), np.full(n, AZ), s)
    return T0 + s / V, np.radians(lat), np.radians(lon)


def _point(along_m, cross_m):
    """The point ``along_m`` on the plan's great circle, then ``cross_m`` perpendicular to it (positive: left)."""
    lon, lat, back = GEOD.fwd(LON0, LAT0, AZ, along_m)
    forward = back + 180.0                           # the course there
    lon2, lat2, _ = GEOD.fwd(lon, lat, forward - 90.0 * math.copysign(1.0, cross_m), abs(cross_m))
    return math.radians(lat2), math.radians(lon2)


@pytest.mark.parametrize("along_m, cross_m, late_s", [
    (7_300.0, 250.0, 12.0),        # left of the track, behind the plan
    (7_300.0, -250.0, -30.0),      # right of it, ahead
    (12_345.0, 3.0, 0.0),          # on it, on time
    (1_000.0, -1_500.0, 400.0),    # far off and very late
])
def test_a_state_off_a_great_circle_plan_is_that_far_off_and_that_late(along_m, cross_m, late_s):
    t, lat, lon = _plan()
    la, lo = _point(along_m, cross_m)
    d = deviation(t, lat, lon, la, lo, T0 + along_m / V + late_s, H)
    # the perpendicular of length c from the great circle: c exactly (spherical geometry); the polyline of
    # samples 625 m apart sags below the circle by 625^2 / (8 R) = 8 mm, the tangent plane errs by (d/R)^2
    assert d.cross_track_m == pytest.approx(cross_m, abs=0.02)
    assert d.planned_time_s == pytest.approx(T0 + along_m / V, abs=1e-3)    # the foot of the perpendicular
    assert d.along_track_lag_s == pytest.approx(late_s, abs=1e-3)
    assert d.remaining_s == pytest.approx((20_000.0 - along_m) / V, abs=1e-3)


def test_a_state_on_a_meridian_plan_east_of_it_is_to_the_right():
    # along a meridian northward; a state dlon east of it at the same latitude is (R + H) dlon cos(lat) away
    # - to first order: the meridian is the great circle, the parallel is not - and on the right
    lat = np.radians(np.linspace(40.0, 40.2, 9))
    t = T0 + np.linspace(0.0, 445.0, 9)
    lon = np.full(9, math.radians(-74.0))
    dlon = math.radians(0.003)
    d = deviation(t, lat, lon, math.radians(40.1), math.radians(-74.0) + dlon, T0 + 222.5, H)
    hand = (R + H) * dlon * math.cos(math.radians(40.1))
    assert d.cross_track_m == pytest.approx(-hand, rel=1e-5)
    assert d.along_track_lag_s == pytest.approx(0.0, abs=0.05)   # the parallel bends 0.02 m toward the pole


def test_beyond_the_ends_the_nearest_point_is_the_end():
    t, lat, lon = _plan()
    lo_, la_, _ = GEOD.fwd(LON0, LAT0, AZ + 180.0, 400.0)            # 400 m before the start, on the circle
    d = deviation(t, lat, lon, math.radians(la_), math.radians(lo_), T0 - 5.0, H)
    assert abs(d.cross_track_m) == pytest.approx(400.0, abs=0.05) and d.planned_time_s == T0
    assert d.along_track_lag_s == pytest.approx(-5.0)
    end_lon, end_lat, back = GEOD.fwd(LON0, LAT0, AZ, 20_000.0)
    lo2, la2, _ = GEOD.fwd(end_lon, end_lat, back + 180.0, 300.0)    # 300 m past the end
    d2 = deviation(t, lat, lon, math.radians(la2), math.radians(lo2), t[-1] + 6.0, H)
    assert abs(d2.cross_track_m) == pytest.approx(300.0, abs=0.05)
    assert d2.remaining_s == 0.0 and d2.along_track_lag_s == pytest.approx(6.0)


def test_a_plan_that_turns_is_followed_segment_by_segment():
    # east 5 km, then north 5 km (a 90 deg corner): a state 100 m west of the northbound leg, 2 km up it
    e1_lon, e1_lat, _ = GEOD.fwd(LON0, LAT0, 90.0, 5_000.0)
    legs = [GEOD.fwd(LON0, LAT0, 90.0, s)[:2] for s in np.linspace(0, 5_000, 6)]
    legs += [GEOD.fwd(e1_lon, e1_lat, 0.0, s)[:2] for s in np.linspace(1_000, 5_000, 5)]
    lon, lat = (np.radians([p[k] for p in legs]) for k in (0, 1))
    t = T0 + np.arange(len(legs)) * 1_000.0 / V
    up_lon, up_lat, _ = GEOD.fwd(e1_lon, e1_lat, 0.0, 2_000.0)
    s_lon, s_lat, _ = GEOD.fwd(up_lon, up_lat, 270.0, 100.0)
    d = deviation(t, lat, lon, math.radians(s_lat), math.radians(s_lon), T0 + 7_000.0 / V, H)
    assert d.cross_track_m == pytest.approx(100.0, abs=0.05)      # left of the northbound leg
    assert d.planned_time_s == pytest.approx(T0 + 7_000.0 / V, abs=0.01)


def test_a_plan_of_one_sample_is_refused():
    with pytest.raises(ValueError, match="at least 2 samples"):
        deviation([T0], [0.7], [-1.3], 0.7, -1.3, T0)
