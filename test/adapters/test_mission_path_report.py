"""Path <-> Mission, PlanResult -> Path (map, wgs84), reports and markers."""

import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from hypothesis import given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Path
from visualization_msgs.msg import Marker

from evtol_wind_planner import geodesy
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.result import STATUS_CODES, PlanResult, Summary, Trajectory
from evtol_wind_planner.wind import calm, uniform
from msg_adapters import AdapterError
from msg_adapters.markers import plan_markers
from msg_adapters.mission import get_plan_to_mission, mission_to_path, path_to_mission
from msg_adapters.path import (enu_origin, enu_path_arrays, geodetic_path_arrays, navsatfix_to_origin,
                               origin_to_navsatfix, quaternion_yaw, result_to_enu_path, result_to_geodetic_path)
from msg_adapters.report import REPORT_KEYS, TIMING_KEYS, result_to_status, status_values
from msg_adapters.stamps import request_id, s_to_time

ALT = 1600 * 0.3048   # m: the paper's cruise altitude, 1600 ft (any altitude would do for the adapters)
lat_st = st.floats(-85, 85)
lon_st = st.floats(-179.9, 179.9)


# -- mission_request ------------------------------------------------------------------------------
@settings(max_examples=80, deadline=None)
@given(la1=lat_st, lo1=lon_st, dla=st.floats(0.01, 1.0), dlo=st.floats(-1.0, 1.0),
       t=st.floats(1.0, 2e9), sec=st.integers(0, 2 ** 31 - 1), nsec=st.integers(0, 999_999_999))
def test_mission_round_trip(la1, lo1, dla, dlo, t, sec, nsec):
    la2, lo2 = la1 + dla * (1 if la1 < 0 else -1), max(-180.0, min(180.0, lo1 + dlo))
    m = Mission.from_degrees((la1, lo1), (la2, lo2), departure_time_s=t, request_id=f"{sec}.{nsec:09d}")
    msg = mission_to_path(m, ALT)
    assert msg.header.frame_id == "wgs84" and len(msg.poses) == 2
    assert msg.poses[0].pose.position.x == pytest.approx(lo1) and msg.poses[0].pose.position.y == pytest.approx(la1)
    back = path_to_mission(msg, now_s=0.0)
    assert back.request_id == m.request_id
    assert back.departure_time_s == pytest.approx(t, abs=1e-6)
    for a, b in ((back.origin_deg, m.origin_deg), (back.destination_deg, m.destination_deg)):
        assert a == pytest.approx(b, abs=1e-12)


def test_zero_departure_stamp_means_now_and_middle_poses_are_ignored():
    m = Mission.from_degrees((40.7, -74.2), (40.7, -73.5), request_id="3.000000007")
    msg = mission_to_path(m, ALT)
    middle = PoseStamped()
    middle.header.frame_id = "wgs84"
    middle.pose.position.x, middle.pose.position.y = -60.0, 10.0
    msg.poses.insert(1, middle)
    back = path_to_mission(msg, now_s=1234.5)
    assert back.departure_time_s == 1234.5 and back.request_id == "3.000000007"
    assert back.destination_deg == pytest.approx((40.7, -73.5))


def test_profile_full_reads_the_vertiport_elevations_from_z_and_cruise_ignores_z():
    m = Mission.from_degrees((40.7, -74.2), (40.7, -73.5), request_id="3.000000007")
    msg = mission_to_path(m, ALT)
    msg.poses[0].pose.position.z, msg.poses[-1].pose.position.z = 12.5, 301.0   # the pads, m MSL
    full = path_to_mission(msg, now_s=1.0, profile="full")
    assert (full.origin_elevation_m, full.destination_elevation_m) == (12.5, 301.0)
    cruise = path_to_mission(msg, now_s=1.0)     # z is the cruise altitude there: not an elevation
    assert cruise.origin_elevation_m is None and cruise.destination_elevation_m is None
    start, goal = msg.poses[0], msg.poses[-1]
    g = get_plan_to_mission(start, goal, now_s=1.0, profile="full")
    assert (g.origin_elevation_m, g.destination_elevation_m) == (12.5, 301.0)
    # round trip of a full mission: z carries the elevations
    back = path_to_mission(mission_to_path(full, ALT, profile="full"), now_s=1.0, profile="full")
    assert (back.origin_elevation_m, back.destination_elevation_m) == (12.5, 301.0)
    # an implausible pad elevation is refused naming the pose and the field; in a cruise request it is not read
    msg.poses[-1].pose.position.z = 20000.0
    with pytest.raises(AdapterError, match=r"poses\[-1\]\.pose\.position\.z \(destination_elevation_m"):
        path_to_mission(msg, now_s=1.0, profile="full")
    assert path_to_mission(msg, now_s=1.0).destination_elevation_m is None
    with pytest.raises(AdapterError, match="profile: 'climb' unknown"):
        path_to_mission(msg, now_s=1.0, profile="climb")


def _path(points, frame="wgs84"):
    msg = Path()
    msg.header.frame_id = frame
    for lat, lon in points:
        p = PoseStamped()
        p.pose.position.x, p.pose.position.y = lon, lat
        msg.poses.append(p)
    return msg


@pytest.mark.parametrize("points,frame,match", [
    ([(40.0, -74.0)], "wgs84", r"poses: 1 pose\(s\); need at least 2"),
    ([], "wgs84", r"poses: 0 pose\(s\)"),
    ([(40.0, -74.0), (40.5, -74.0)], "map", "header.frame_id: 'map'"),
    ([(40.0, -74.0), (40.0, -74.0)], "wgs84", "identical end points"),
    ([(40.0, -74.0), (91.0, -74.0)], "wgs84", r"poses\[-1\].pose.position.y \(latitude deg\): 91.0 outside"),
    ([(-90.5, -74.0), (40.0, -74.0)], "wgs84", r"poses\[0\].pose.position.y \(latitude deg\): -90.5 outside"),
    ([(40.0, -181.0), (40.0, -74.0)], "wgs84", r"poses\[0\].pose.position.x \(longitude deg\): -181.0 outside"),
    ([(math.nan, -74.0), (40.0, -74.0)], "wgs84", r"poses\[0\].pose.position.y \(latitude deg\): nan is not finite"),
    ([(40.0, -74.0), (40.0, math.inf)], "wgs84", r"poses\[-1\].pose.position.x \(longitude deg\): inf"),
])
def test_malformed_mission_requests(points, frame, match):
    with pytest.raises(AdapterError, match=match):
        path_to_mission(_path(points, frame), now_s=0.0)


def test_pose_in_wrong_frame_and_get_plan_request():
    msg = _path([(40.0, -74.0), (40.5, -74.0)])
    msg.poses[1].header.frame_id = "map"
    with pytest.raises(AdapterError, match=r"poses\[-1\].header.frame_id: 'map'"):
        path_to_mission(msg, 0.0)
    start, goal = _path([(40.0, -74.0), (40.5, -74.0)]).poses
    with pytest.raises(AdapterError, match="start.header.frame_id: ''"):
        get_plan_to_mission(start, goal, 0.0)
    start.header.frame_id = goal.header.frame_id = "wgs84"
    goal.header.stamp = s_to_time(42.5)
    m = get_plan_to_mission(start, goal, now_s=99.0)
    assert m.request_id == "42.500000000" and m.departure_time_s == 99.0


# -- plans as paths --------------------------------------------------------------------------------
def _result(lat1=40.70, lon1=-74.17, lat2=40.9, lon2=-73.6, n=17, t0=1.7e9, wiggle=0.01, status="OK"):
    f = np.linspace(0, 1, n)
    lat, lon = geodesy.intermediate_point(*np.radians([lat1, lon1, lat2, lon2]), f)
    lat = lat + np.radians(wiggle) * np.sin(np.pi * f)
    heading = np.pi / 2 - 0.3 * np.cos(np.pi * f)
    z = np.zeros(n)
    tr = Trajectory(t_s=t0 + 1000 * f, lat_rad=lat, lon_rad=lon, airspeed_mps=z + 49, heading_rad=heading,
                    course_rad=heading, ground_speed_mps=z + 49, wind_north_mps=z, wind_east_mps=z, thrust_N=z,
                    pitch_rad=z, roll_rad=z, power_induced_W=z + 1e5, power_parasite_W=z, power_profile_W=z)
    s = Summary(energy_MJ=100.123456789012, duration_s=1000.0, distance_nm=25.0, max_power_kW=100.0,
                solver_status=status, iterations=7, solve_time_ms=12.5, resim_miss_m=0.25)
    return PlanResult(status=status, message="fine", mode="wind_optimal", speed="fixed", wind_source="calm",
                      summary=s, trajectory=tr, request_id="17.000000042")


@settings(max_examples=30, deadline=None)
@given(lat1=st.floats(-70, 70), lon1=st.floats(-170, 170), dlat=st.floats(-0.5, 0.5), dlon=st.floats(0.05, 0.8),
       wiggle=st.floats(-0.05, 0.05))
def test_plan_paths_round_trip(lat1, lon1, dlat, dlon, wiggle):
    r = _result(lat1, lon1, lat1 + dlat, lon1 + dlon, wiggle=wiggle)
    tr = r.trajectory
    geo = result_to_geodetic_path(r, ALT)
    assert geo.header.frame_id == "wgs84" and request_id(geo.header.stamp) == "17.000000042"
    g = geodetic_path_arrays(geo)
    np.testing.assert_allclose(g["t_s"], tr.t_s, atol=1e-6)
    np.testing.assert_allclose(g["lat_deg"], np.degrees(tr.lat_rad), atol=1e-12)
    np.testing.assert_allclose(g["lon_deg"], np.degrees(tr.lon_rad), atol=1e-12)
    np.testing.assert_allclose(np.unwrap(g["heading_rad"]), tr.heading_rad, atol=1e-9)
    origin = enu_origin(r, ALT)
    fix = origin_to_navsatfix(origin)
    assert navsatfix_to_origin(fix) == pytest.approx(origin, abs=1e-12)
    enu = result_to_enu_path(r, navsatfix_to_origin(fix), ALT)
    assert enu.header.frame_id == "map"
    e = enu_path_arrays(enu, navsatfix_to_origin(fix))
    assert (e["x_m"][0], e["y_m"][0], e["z_m"][0]) == pytest.approx((0, 0, 0), abs=1e-6)
    np.testing.assert_allclose(e["lat_deg"], np.degrees(tr.lat_rad), atol=1e-9)
    np.testing.assert_allclose(e["lon_deg"], np.degrees(tr.lon_rad), atol=1e-9)
    np.testing.assert_allclose(e["alt_m"], ALT, atol=1e-4)
    assert np.all(np.diff(e["t_s"]) > 0)


def test_rep103_yaw_east_is_zero_north_is_half_pi():
    r = _result()
    geo = result_to_geodetic_path(r, ALT)
    q = geo.poses[len(geo.poses) // 2].pose.orientation   # heading pi/2 - 0.3 cos(pi/2) = pi/2 (east)
    assert quaternion_yaw(q) == pytest.approx(0.0, abs=1e-9)
    enu = result_to_enu_path(r, enu_origin(r, ALT), ALT)
    # at the origin the map axes are the local ones: yaw = pi/2 - heading
    assert quaternion_yaw(enu.poses[0].pose.orientation) == pytest.approx(0.3, abs=1e-9)


def test_enu_yaw_follows_the_track_including_meridian_convergence():
    # a great circle flown with heading = its course: the map yaw must point along the ENU track everywhere
    r = _result(40.0, -74.0, 40.6, -72.8, n=201, wiggle=0.0)
    tr = r.trajectory
    course = geodesy.initial_course_rad(tr.lat_rad[:-1], tr.lon_rad[:-1], tr.lat_rad[1:], tr.lon_rad[1:])
    r = PlanResult(**{**r.__dict__, "trajectory": Trajectory(**{**tr.__dict__, "heading_rad": np.append(course, course[-1])})})
    enu = result_to_enu_path(r, enu_origin(r, ALT), ALT)
    x = np.array([p.pose.position.x for p in enu.poses])
    y = np.array([p.pose.position.y for p in enu.poses])
    yaw = np.array([quaternion_yaw(p.pose.orientation) for p in enu.poses])
    track = np.arctan2(np.diff(y), np.diff(x))
    np.testing.assert_allclose(yaw[:-1], track, atol=2e-3)
    # far from the origin this differs from the local pi/2 - heading by the meridian convergence (~0.6 deg)
    assert abs((np.pi / 2 - course[-1]) - track[-1]) > 5e-3


def test_failed_result_has_no_path():
    f = PlanResult.failure("TIMEOUT", "too slow", "wind_optimal", "fixed", "calm", request_id="1.000000000")
    with pytest.raises(AdapterError, match="status 'TIMEOUT' has no plan"):
        result_to_geodetic_path(f, ALT)
    with pytest.raises(AdapterError):
        result_to_enu_path(_result(status="RESIM_MISS"), (0.7, -1.3, ALT), ALT)


# -- reports ---------------------------------------------------------------------------------------
def test_report_of_a_plan_has_every_key_at_full_precision():
    s = result_to_status(_result(), "wind_optimal_planner")
    assert s.level == DiagnosticStatus.OK and s.name == "wind_optimal_planner: plan"
    assert s.message.startswith("OK: ")
    v = status_values(s)
    assert list(v) == list(REPORT_KEYS)
    for k in ("request_id", "mode", "speed", "energy_MJ", "duration_s", "distance_nm", "max_power_kW",
              "solver_status", "iterations", "solve_time_ms", "resim_miss_m", "wind_source"):
        assert k in v
    assert v["energy_MJ"] == 100.123456789012 and v["request_id"] == "17.000000042"
    assert v["wind_source"] == "calm" and v["iterations"] == 7
    assert all(v[k] == "" for k in TIMING_KEYS)  # not set: a result the core made, not yet through a node
    timed = PlanResult(**{**_result().__dict__, "details": {"plan_time_ms": 9.5, "queue_wait_ms": 0.25,
                                                            "publish_ms": 0.125}})
    t = status_values(result_to_status(timed, "wind_optimal_planner"))
    assert (t["plan_time_ms"], t["queue_wait_ms"], t["publish_ms"]) == (9.5, 0.25, 0.125)


@pytest.mark.parametrize("status", sorted(STATUS_CODES))
def test_report_levels(status):
    r = PlanResult.failure(status, "why", "great_circle", "free", "ny", request_id="2.000000000")
    s = result_to_status(r, "great_circle_planner")
    expected = (DiagnosticStatus.OK if status in ("OK", "OK_RETRIED")
                else DiagnosticStatus.WARN if status == "SUPERSEDED" else DiagnosticStatus.ERROR)
    assert s.level == expected
    v = status_values(s)
    assert v["status"] == status and v["mode"] == "great_circle" and v["energy_MJ"] == ""
    assert s.message == f"{status}: why"


@pytest.mark.parametrize("status", sorted(STATUS_CODES))
def test_warnings_raise_an_ok_report_to_warn_and_are_named_in_it(status):
    # issue 10 item 2: a plan made while the last wind_field stood rejected; the same rule for every warning
    base = PlanResult.failure(status, "why", "wind_optimal", "fixed", "calm", request_id="3.000000000")
    clean = status_values(result_to_status(base, "p"))
    assert (clean["warnings"], clean["wind_rejected"]) == (0.0, "")
    r = base.with_warning("stale wind: x is 4000.0 s old").with_warning(
        "last wind_field rejected (fields: missing field 'wind_east'); planned in calm", wind_rejected="inf")
    s = result_to_status(r, "wind_optimal_planner")
    # OK and OK_RETRIED become WARN; SUPERSEDED is WARN anyway; a failure stays ERROR
    assert s.level == (DiagnosticStatus.ERROR if status not in ("OK", "OK_RETRIED", "SUPERSEDED")
                       else DiagnosticStatus.WARN)
    assert s.message == (f"{status}: why; WARN stale wind: x is 4000.0 s old; WARN last wind_field rejected "
                         f"(fields: missing field 'wind_east'); planned in calm")
    v = status_values(s)
    assert v["warnings"] == 2.0 and v["wind_rejected"] == "inf"   # a reason stays text, even one like a number
    assert r.status == status and base.details == {}                       # warnings change neither


def test_markers_line_strip_and_wind_arrows():
    r = _result()
    origin = enu_origin(r, ALT)
    ma = plan_markers(r, uniform(0.0, 10.0), origin, ALT, arrow_max_m=1000.0)
    assert ma.markers[0].action == Marker.DELETEALL
    line = [m for m in ma.markers if m.ns == "path"]
    arrows = [m for m in ma.markers if m.ns == "wind"]
    assert len(line) == 1 and line[0].type == Marker.LINE_STRIP and len(line[0].points) == 17
    assert len(arrows) == 121 and all(m.header.frame_id == "map" for m in ma.markers)
    a = arrows[60]   # wind toward east: arrow along +x of map, 1000 m long
    dx, dy = a.points[1].x - a.points[0].x, a.points[1].y - a.points[0].y
    assert math.hypot(dx, dy) == pytest.approx(1000.0, rel=1e-4)  # projected onto the map plane
    assert abs(math.atan2(dy, dx)) < 0.02
    ma = plan_markers(r, calm(), origin, ALT)   # zero wind: zero-length arrows, no division by zero
    assert all(np.isfinite([p.x for m in ma.markers for p in m.points]))
