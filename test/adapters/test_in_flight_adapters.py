"""In flight (issue 19) at the message edge: nav_msgs/Odometry <-> the aircraft's measured state,
sensor_msgs/BatteryState <-> its charge, a mission_request from frame ``aircraft`` and its required time of
arrival. Messages are built (and read back) here field by field with an independent rotation library
(scipy's Rotation for the REP-103 yaw quaternion), not with the adapter's inverse."""

import math

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from hypothesis import given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import BatteryState

from evtol_wind_planner.mission import Mission, StartState
from msg_adapters import AdapterError
from msg_adapters.aircraft_state import battery_to_soc, odometry_to_state, soc_to_battery, state_to_odometry
from msg_adapters.mission import mission_to_path, path_to_mission, path_to_request

ALT = 487.68
NOW_S = 1_700_000_123.25


def _odometry(lat_deg, lon_deg, alt_m, heading_deg, v_east, v_north, v_up, sec=1_700_000_000, nsec=500_000_000,
              frame="wgs84"):
    msg = Odometry()
    msg.header.frame_id = frame
    msg.header.stamp = Time(sec=sec, nanosec=nsec)
    p = msg.pose.pose.position
    p.x, p.y, p.z = lon_deg, lat_deg, alt_m
    x, y, z, w = Rotation.from_euler("z", 90.0 - heading_deg, degrees=True).as_quat()   # yaw = 90 deg - heading
    q = msg.pose.pose.orientation
    q.x, q.y, q.z, q.w = float(x), float(y), float(z), float(w)
    v = msg.twist.twist.linear
    v.x, v.y, v.z = v_east, v_north, v_up
    return msg


@settings(max_examples=60, deadline=None)
@given(lat=st.floats(-89, 89), lon=st.floats(-179.9, 179.9), alt=st.floats(-100, 5000),
       heading=st.floats(-179.9, 179.9), ve=st.floats(-90, 90), vn=st.floats(-90, 90), vu=st.floats(-6, 6),
       sec=st.integers(1, 2 ** 31 - 1), nsec=st.integers(0, 999_999_999))
def test_an_odometry_message_is_the_state_it_encodes_and_back(lat, lon, alt, heading, ve, vn, vu, sec, nsec):
    s = odometry_to_state(_odometry(lat, lon, alt, heading, ve, vn, vu, sec, nsec), NOW_S)
    assert math.degrees(s.lat_rad) == pytest.approx(lat, abs=1e-12)
    assert math.degrees(s.lon_rad) == pytest.approx(lon, abs=1e-12)
    assert s.altitude_m == alt and s.climb_rate_mps == vu
    assert s.ground_velocity_mps == (vn, ve)                                 # (north, east)
    assert math.degrees(s.heading_rad) == pytest.approx(heading, abs=1e-9)   # clockwise from north
    assert s.time_s == pytest.approx(sec + nsec * 1e-9, abs=1e-6)
    assert s.airspeed_mps is None and s.soc is None                          # the job's wind gives the airspeed
    # and back, read here with scipy: the yaw about z, the velocity east/north/up
    back = state_to_odometry(s)
    o = back.pose.pose.orientation
    yaw = Rotation.from_quat([o.x, o.y, o.z, o.w]).as_euler("zyx", degrees=True)[0]
    assert ((90.0 - yaw - heading + 180.0) % 360.0 - 180.0) == pytest.approx(0.0, abs=1e-9)
    assert (back.pose.pose.position.x, back.pose.pose.position.y) == pytest.approx((lon, lat), abs=1e-12)
    lin = back.twist.twist.linear
    assert (lin.x, lin.y, lin.z) == (ve, vn, vu)
    # the state's time is a float of UNIX s (its ULP ~0.2 us at 2^31 s): back to the stamp within a microsecond
    assert back.header.stamp.sec + back.header.stamp.nanosec * 1e-9 == pytest.approx(sec + nsec * 1e-9, abs=1e-6)
    assert back.header.frame_id == "wgs84"


def test_a_zero_stamp_is_the_receivers_now():
    assert odometry_to_state(_odometry(40.7, -74.2, ALT, 180.0, 0.0, -50.0, 0.0, 0, 0), NOW_S).time_s == NOW_S
    m = BatteryState(percentage=0.5)
    assert battery_to_soc(m, NOW_S) == (0.5, NOW_S)


@pytest.mark.parametrize("change, words", [
    (dict(frame="map"), "header.frame_id: 'map'; aircraft_state must be in 'wgs84'"),
    (dict(frame=""), "header.frame_id: ''"),
    (dict(lat_deg=float("nan")), "pose.pose.position.y (latitude deg): nan is not finite"),
    (dict(lon_deg=float("inf")), "pose.pose.position.x (longitude deg): inf is not finite"),
    (dict(alt_m=float("nan")), "pose.pose.position.z (altitude m MSL): nan is not finite"),
    (dict(v_east=float("nan")), "twist.twist.linear.x (east m/s): nan is not finite"),
    (dict(v_up=float("-inf")), "twist.twist.linear.z (up m/s): -inf is not finite"),
    (dict(lat_deg=91.0), "latitude deg): 91.0 outside [-90, 90]"),
    (dict(lon_deg=-180.5), "longitude deg): -180.5 outside [-180, 180]"),
])
def test_a_malformed_state_is_named(change, words):
    args = dict(lat_deg=40.7, lon_deg=-74.2, alt_m=ALT, heading_deg=180.0, v_east=0.0, v_north=-50.0, v_up=0.0)
    args.update(change)
    frame = args.pop("frame", "wgs84")
    with pytest.raises(AdapterError) as e:
        odometry_to_state(_odometry(frame=frame, **args), NOW_S)
    assert words in str(e.value)


def test_an_orientation_that_is_no_unit_quaternion_is_named():
    msg = _odometry(40.7, -74.2, ALT, 180.0, 0.0, -50.0, 0.0)
    msg.pose.pose.orientation.w = 0.0
    msg.pose.pose.orientation.z = 0.0        # the default (0, 0, 0, 0): nobody set it
    with pytest.raises(AdapterError, match=r"pose\.pose\.orientation: .* has norm 0; must be a unit quaternion"):
        odometry_to_state(msg, NOW_S)
    msg.pose.pose.orientation.w = float("nan")
    with pytest.raises(AdapterError, match=r"pose\.pose\.orientation\.w: nan is not finite"):
        odometry_to_state(msg, NOW_S)


def test_a_state_without_heading_or_ground_velocity_has_no_message():
    with pytest.raises(AdapterError, match="heading_rad None and ground_velocity_mps"):
        state_to_odometry(StartState(0.7, -1.3, ALT, NOW_S, airspeed_mps=50.0))


@pytest.mark.parametrize("pct, soc", [(0.0, 0.0), (0.4375, 0.4375), (1.0, 1.0), (float("nan"), None)])
def test_a_battery_percentage_is_the_state_of_charge_and_nan_is_unknown(pct, soc):
    got, t = battery_to_soc(BatteryState(percentage=pct, header=_header(1_700_000_001)), NOW_S)
    assert got == soc and t == 1_700_000_001.0
    back = soc_to_battery(soc, 1_700_000_001.0)
    assert (math.isnan(back.percentage) if soc is None else back.percentage == soc)
    assert back.header.stamp.sec == 1_700_000_001


@pytest.mark.parametrize("pct", [1.5, -0.01, float("inf"), 100.0])
def test_a_battery_percentage_outside_0_1_is_named(pct):
    with pytest.raises(AdapterError, match=r"percentage: .* outside \[0, 1\] \(the state of charge; NaN = unknown\)"):
        battery_to_soc(BatteryState(percentage=pct), NOW_S)


def _header(sec):
    from std_msgs.msg import Header
    return Header(stamp=Time(sec=sec))


# -- mission_request: from the aircraft's state, and its required time of arrival -------------------
def _mission(**kw):
    return Mission.from_degrees((40.7, -74.2), (40.2, -74.2), departure_time_s=1_700_000_000.0,
                                request_id="7.000000000", **kw)


def test_the_last_poses_stamp_is_the_rta_met_within_the_window():
    msg = mission_to_path(_mission(), ALT)
    msg.poses[-1].header.stamp = Time(sec=1_700_001_200)
    exact = path_to_mission(msg, NOW_S)
    assert exact.arrival_window_s == (1_700_001_199.0, 1_700_001_201.0)          # the core's exact: +- 1 s
    assert path_to_mission(msg, NOW_S, arrival_window_s=30.0).arrival_window_s == (1_700_001_170.0, 1_700_001_230.0)
    msg.poses[-1].header.stamp = Time()
    assert path_to_mission(msg, NOW_S, arrival_window_s=30.0).arrival_window_s is None     # 0: no RTA
    # the inverse writes the window's middle
    back = mission_to_path(exact, ALT)
    assert (back.poses[-1].header.stamp.sec, back.poses[-1].header.stamp.nanosec) == (1_700_001_200, 0)


def test_a_request_from_frame_aircraft_is_its_destination_rta_and_id_with_the_origin_left_to_the_state():
    m = _mission().with_arrival(1_700_001_500.0, 1_700_001_560.0)
    msg = mission_to_path(m, ALT, from_state=True)
    assert msg.poses[0].header.frame_id == "aircraft"
    msg.poses[0].pose.position.x = float("nan")       # poses[0]'s position and stamp are not read
    req = path_to_request(msg, NOW_S)
    assert req.from_state
    got = req.mission
    assert got.destination_deg == pytest.approx((40.2, -74.2), abs=1e-12) and got.request_id == "7.000000000"
    assert got.arrival_window_s == (1_700_001_529.0, 1_700_001_531.0)     # the middle, exactly (window 0)
    assert got.start is None                                              # the worker fills the state in
    s = StartState(math.radians(40.5), math.radians(-74.1), ALT, NOW_S, airspeed_mps=50.0, heading_rad=math.pi)
    flown = got.from_state(s)
    assert flown.origin_deg == pytest.approx((40.5, -74.1)) and flown.departure_time_s == NOW_S
    assert flown.arrival_window_s == got.arrival_window_s and flown.request_id == got.request_id
    # profile full: the last pose's z is the destination pad, named when implausible
    msg.poses[-1].pose.position.z = 12.0
    assert path_to_request(msg, NOW_S, profile="full").mission.destination_elevation_m == 12.0
    msg.poses[-1].pose.position.z = 20_000.0
    with pytest.raises(AdapterError, match=r"poses\[-1\]\.pose\.position\.z \(destination_elevation_m, profile full\)"):
        path_to_request(msg, NOW_S, profile="full")
    # the destination is still checked, and a wgs84-only reader refuses it by name
    msg.poses[-1].pose.position.z = ALT
    with pytest.raises(AdapterError, match="a mission from the aircraft's state has no origin"):
        path_to_mission(msg, NOW_S)
    msg.poses[-1].pose.position.y = float("nan")
    with pytest.raises(AdapterError, match=r"poses\[-1\]\.pose\.position\.y \(latitude deg\): nan is not finite"):
        path_to_request(msg, NOW_S)


def test_a_wgs84_request_is_unchanged_by_the_new_reader():
    msg = mission_to_path(_mission(), ALT)
    req = path_to_request(msg, NOW_S)
    assert not req.from_state and req.mission == path_to_mission(msg, NOW_S)
    assert req.mission.origin_deg == pytest.approx((40.7, -74.2), abs=1e-12) and req.mission.arrival_window_s is None
    assert np.isclose(req.mission.departure_time_s, 1_700_000_000.0) and req.mission.request_id == "7.000000000"


# -- ~/plan_report: the in-flight keys --------------------------------------------------------------
def test_the_report_carries_the_replan_reason_the_arrival_and_the_state_notes():
    from evtol_wind_planner.result import PlanResult
    from msg_adapters.report import REPORT_KEYS, result_to_status, status_values

    r = PlanResult.failure("RTA_INFEASIBLE", "no plan arrives within ...", "wind_optimal", "free", "calm",
                           "7.000000000", replan_reason="wind_field; cross_track 400.0 m > 150 m",
                           arrival_time_s=None, earliest_arrival_s=1_700_001_000.5, latest_arrival_s=1_700_003_000.25,
                           state_age_s=0.125, state_rejected="header.frame_id: 'map'", battery_rejected="")
    s = result_to_status(r, "n")
    assert [kv.key for kv in s.values] == list(REPORT_KEYS)
    assert list(REPORT_KEYS[-7:]) == ["replan_reason", "arrival_time_s", "earliest_arrival_s", "latest_arrival_s",
                                      "state_age_s", "state_rejected", "battery_rejected"]
    v = status_values(s)
    assert v["replan_reason"] == "wind_field; cross_track 400.0 m > 150 m" and v["arrival_time_s"] == ""
    assert (v["earliest_arrival_s"], v["latest_arrival_s"], v["state_age_s"]) == (1_700_001_000.5, 1_700_003_000.25,
                                                                                  0.125)
    assert v["state_rejected"] == "header.frame_id: 'map'" and v["battery_rejected"] == ""
    assert s.level == b"\x02" and status_values(result_to_status(PlanResult.failure(
        "STATE_UNAVAILABLE", "no aircraft_state received", "wind_optimal", "fixed", "calm"), "n"))["replan_reason"] == ""
