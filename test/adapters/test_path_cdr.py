"""Paths serialised from arrays (msg_adapters.cdr) against rclpy's own serialisation of the message objects."""

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from hypothesis import given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Path
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Header
from test_mission_path_report import ALT, _result

from evtol_wind_planner.result import PlanResult, Trajectory
from msg_adapters import AdapterError
from msg_adapters.cdr import path_cdr
from msg_adapters.path import (enu_origin, result_to_enu_path, result_to_enu_path_cdr, result_to_geodetic_path,
                               result_to_geodetic_path_cdr)


def _same(raw: bytes, msg: Path):
    """Bytes that deserialise to exactly ``msg`` and are as long as rclpy's serialisation of it (rclpy
    leaves padding bytes uninitialised, so the bytes themselves may differ there)."""
    assert len(raw) == len(serialize_message(msg))
    assert deserialize_message(raw, Path) == msg


@settings(max_examples=40, deadline=None)
# frame ids: ASCII of every length 0..11 (all paddings) and multi-byte UTF-8 (the length is in bytes)
@given(frame=st.text(alphabet="abcdefghij_/\u00e9\u65e5\U0001f642", min_size=0, max_size=11),
       path_frame=st.text("xyz\u00e9", max_size=9),
       n=st.integers(0, 5), sec=st.integers(0, 2 ** 31 - 1), nsec=st.integers(0, 999_999_999),
       seed=st.integers(0, 2 ** 16))
def test_any_frame_length_and_pose_count_serialises_like_rclpy(frame, path_frame, n, sec, nsec, seed):
    # frame lengths 0..11 cover every padding before the first and the following poses' float64 fields
    rng = np.random.default_rng(seed)
    pos, quat = rng.normal(size=(n, 3)) * 1e4, rng.normal(size=(n, 4))
    secs, nsecs = rng.integers(0, 2 ** 31, n), rng.integers(0, 10 ** 9, n)
    msg = Path(header=Header(stamp=Time(sec=sec, nanosec=nsec), frame_id=path_frame))
    for k in range(n):
        p = PoseStamped(header=Header(stamp=Time(sec=int(secs[k]), nanosec=int(nsecs[k])), frame_id=frame))
        p.pose.position.x, p.pose.position.y, p.pose.position.z = (float(v) for v in pos[k])
        o = p.pose.orientation
        o.x, o.y, o.z, o.w = (float(v) for v in quat[k])
        msg.poses.append(p)
    # the poses' frame is the path's in the adapters; here they differ, to catch a mix-up
    raw = path_cdr(path_frame, (sec, nsec), secs, nsecs, pos, quat)
    if n == 0:
        _same(raw, msg)
    else:
        assert deserialize_message(raw, Path).header == msg.header
        msg.header.frame_id = frame
        _same(path_cdr(frame, (sec, nsec), secs, nsecs, pos, quat), msg)


@pytest.mark.parametrize("n", [2, 33, 401])
def test_plan_paths_serialise_to_the_message_adapters(n):
    r = _result(n=n)
    origin = enu_origin(r, ALT)
    _same(result_to_enu_path_cdr(r, origin, ALT), result_to_enu_path(r, origin, ALT))
    _same(result_to_geodetic_path_cdr(r, ALT), result_to_geodetic_path(r, ALT))


def test_stamp_rounding_carries_into_the_seconds_as_the_message_adapter_does():
    r = _result(n=3)
    t = np.array([100.9999999996, 200.5, 300.0])
    r = PlanResult(**{**r.__dict__, "trajectory": Trajectory(**{**r.trajectory.__dict__, "t_s": t})})
    _same(result_to_geodetic_path_cdr(r, ALT), result_to_geodetic_path(r, ALT))
    back = deserialize_message(result_to_geodetic_path_cdr(r, ALT), Path)
    assert (back.poses[0].header.stamp.sec, back.poses[0].header.stamp.nanosec) == (101, 0)


@pytest.mark.parametrize("bad", [-1.0, float("nan"), 2.0 ** 31])
def test_unrepresentable_stamps_are_refused_by_name_and_value(bad):
    r = _result(n=3)
    t = np.array([1.0, bad, 3.0])
    r = PlanResult(**{**r.__dict__, "trajectory": Trajectory(**{**r.trajectory.__dict__, "t_s": t})})
    with pytest.raises(AdapterError, match="stamp: .* cannot be a builtin_interfaces/Time"):
        result_to_geodetic_path_cdr(r, ALT)
    with pytest.raises(AdapterError):
        result_to_enu_path_cdr(r, enu_origin(r, ALT), ALT)


def test_full_mission_altitude_profile_in_both_paths_and_the_cdr_fast_path():
    r = _result(n=21)
    tr = r.trajectory
    alt = 5.0 + 480.0 * np.sin(np.linspace(0, np.pi, 21))       # up from a pad and back down, m MSL
    r = PlanResult(**{**r.__dict__, "trajectory": Trajectory(**{**tr.__dict__, "altitude_m": alt})})
    geo = result_to_geodetic_path(r, ALT)
    np.testing.assert_allclose([p.pose.position.z for p in geo.poses], alt, atol=1e-12)
    _same(result_to_geodetic_path_cdr(r, ALT), geo)
    origin = enu_origin(r, ALT)
    enu = result_to_enu_path(r, origin, ALT)
    _same(result_to_enu_path_cdr(r, origin, ALT), enu)
    # back to altitudes by hand on the sphere of the package's ENU (R = 6371008.8 m): |r0 u0 + E e + N n + U u| - R
    la, lo = origin[0], origin[1]
    u0 = np.array([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)])
    e0 = np.array([-np.sin(lo), np.cos(lo), 0.0])
    n0 = np.array([-np.sin(la) * np.cos(lo), -np.sin(la) * np.sin(lo), np.cos(la)])
    P = np.array([(6371008.8 + origin[2]) * u0 + p.pose.position.x * e0 + p.pose.position.y * n0
                  + p.pose.position.z * u0 for p in enu.poses])
    np.testing.assert_allclose(np.linalg.norm(P, axis=1) - 6371008.8, alt, atol=1e-6)
    assert enu.poses[0].pose.position.z == pytest.approx(5.0 - ALT, abs=1e-9)
