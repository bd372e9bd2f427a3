"""A planned :class:`~evtol_wind_planner.result.PlanResult` -> nav_msgs/Path (``~/path`` in ``map``,
``~/path_geodetic`` in ``wgs84``) and the ENU origin as sensor_msgs/NavSatFix (``~/enu_origin``).

Every pose is stamped with its planned absolute time. Orientation is the REP-103 yaw of the heading (a
quaternion about z): in ``wgs84`` the yaw in each point's own east-north frame, yaw = pi/2 - heading
(heading clockwise from north, yaw counter-clockwise from east); in ``map`` the heading direction expressed
in the origin's east-north axes (this includes the meridian convergence away from the origin).
The ``map`` origin is the mission's origin at cruise altitude, so the ENU path begins at (0, 0, 0).
A full-mission plan (``profile: full``) carries its altitude profile: z is the planned altitude of each pose
(m MSL in ``wgs84``; up from the origin in ``map``, so the path starts at z = elevation - cruise altitude).
"""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import PoseStamped, Quaternion
from nav_msgs.msg import Path
from sensor_msgs.msg import NavSatFix, NavSatStatus
from std_msgs.msg import Header

from evtol_wind_planner import geodesy
from evtol_wind_planner.result import PlanResult

from .cdr import path_cdr
from .errors import ENU_FRAME, GEODETIC_FRAME, AdapterError
from .stamps import s_to_time, seconds_to_stamps, stamp_from_request_id, time_to_s


def yaw_quaternion(yaw_rad: float) -> Quaternion:
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw_rad / 2), w=math.cos(yaw_rad / 2))


def quaternion_yaw(q: Quaternion) -> float:
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


def _trajectory(result: PlanResult):
    if result.trajectory is None or not result.ok:
        raise AdapterError(f"result: status {result.status!r} has no plan to publish ({result.message})")
    return result.trajectory


def _header(result: PlanResult, frame: str) -> Header:
    h = Header(frame_id=frame)
    if result.request_id:
        h.stamp = stamp_from_request_id(result.request_id)
    return h


def enu_origin(result: PlanResult, altitude_m: float) -> tuple[float, float, float]:
    """(lat rad, lon rad, alt m) of the ``map`` origin for a plan: its first point at cruise altitude."""
    tr = _trajectory(result)
    return float(tr.lat_rad[0]), float(tr.lon_rad[0]), float(altitude_m)


def origin_to_navsatfix(origin: tuple[float, float, float], stamp_s: float = 0.0) -> NavSatFix:
    lat, lon, alt = origin
    fix = NavSatFix()
    fix.header = Header(stamp=s_to_time(stamp_s), frame_id=ENU_FRAME)
    fix.status.status = NavSatStatus.STATUS_FIX
    fix.status.service = NavSatStatus.SERVICE_GPS
    fix.latitude, fix.longitude, fix.altitude = math.degrees(lat), math.degrees(lon), alt
    fix.position_covariance_type = NavSatFix.COVARIANCE_TYPE_UNKNOWN
    return fix


def navsatfix_to_origin(fix: NavSatFix) -> tuple[float, float, float]:
    return math.radians(fix.latitude), math.radians(fix.longitude), fix.altitude


def _altitudes(tr, altitude_m: float) -> np.ndarray:
    """The plan's altitude profile (profile: full), else the cruise altitude at every pose (m MSL)."""
    if tr.altitude_m is not None:
        return np.asarray(tr.altitude_m, float)
    return np.full(np.shape(tr.lat_rad), float(altitude_m))


def _geodetic_samples(result: PlanResult, altitude_m: float):
    """(t_s, x = lon_deg, y = lat_deg, z = altitude m MSL, yaw_rad) of the ``wgs84`` path."""
    tr = _trajectory(result)
    yaw = math.pi / 2 - np.asarray(tr.heading_rad, float)
    return tr.t_s, np.degrees(tr.lon_rad), np.degrees(tr.lat_rad), _altitudes(tr, altitude_m), yaw


def _enu_samples(result: PlanResult, origin: tuple[float, float, float], altitude_m: float):
    """(t_s, east_m, north_m, up_m, yaw_rad) of the ``map`` path."""
    tr = _trajectory(result)
    lat0, lon0, alt0 = origin
    e, n, u = geodesy.enu_from_geodetic(tr.lat_rad, tr.lon_rad, _altitudes(tr, altitude_m), lat0, lon0, alt0)
    # heading direction at each point, expressed in the origin's east/north axes
    north_i, east_i = geodesy.north_east_basis(tr.lat_rad, tr.lon_rad)
    psi = np.asarray(tr.heading_rad, float)[:, None]
    d = np.cos(psi) * north_i + np.sin(psi) * east_i
    north0, east0 = geodesy.north_east_basis(lat0, lon0)
    return tr.t_s, e, n, u, np.arctan2(d @ north0, d @ east0)


def _path_message(result: PlanResult, frame: str, samples) -> Path:
    msg = Path(header=_header(result, frame))
    for t, x, y, z, w in zip(*samples):
        p = PoseStamped(header=Header(stamp=s_to_time(float(t)), frame_id=frame))
        p.pose.position.x, p.pose.position.y, p.pose.position.z = float(x), float(y), float(z)
        p.pose.orientation = yaw_quaternion(float(w))
        msg.poses.append(p)
    return msg


def _path_cdr(result: PlanResult, frame: str, samples) -> bytes:
    t, x, y, z, yaw = samples
    h = _header(result, frame)
    sec, nsec = seconds_to_stamps(t)
    half = 0.5 * np.asarray(yaw, float)
    zeros = np.zeros(half.shape)
    return path_cdr(frame, (h.stamp.sec, h.stamp.nanosec), sec, nsec, np.column_stack([x, y, z]),
                    np.column_stack([zeros, zeros, np.sin(half), np.cos(half)]))


def result_to_geodetic_path(result: PlanResult, altitude_m: float) -> Path:
    return _path_message(result, GEODETIC_FRAME, _geodetic_samples(result, altitude_m))


def result_to_enu_path(result: PlanResult, origin: tuple[float, float, float], altitude_m: float) -> Path:
    return _path_message(result, ENU_FRAME, _enu_samples(result, origin, altitude_m))


def result_to_geodetic_path_cdr(result: PlanResult, altitude_m: float) -> bytes:
    """:func:`result_to_geodetic_path`, serialised (for ``Publisher.publish``; see :mod:`msg_adapters.cdr`)."""
    return _path_cdr(result, GEODETIC_FRAME, _geodetic_samples(result, altitude_m))


def result_to_enu_path_cdr(result: PlanResult, origin: tuple[float, float, float], altitude_m: float) -> bytes:
    """:func:`result_to_enu_path`, serialised (for ``Publisher.publish``; see :mod:`msg_adapters.cdr`)."""
    return _path_cdr(result, ENU_FRAME, _enu_samples(result, origin, altitude_m))


def plan_messages(result: PlanResult, altitude_m: float, stamp_s: float):
    """What a plan puts out: (origin, ``~/enu_origin`` NavSatFix, ``~/path`` CDR bytes, ``~/path_geodetic``
    CDR bytes). Serialised straight from the arrays (:mod:`.cdr`, no Python message object per pose); all are
    built before any goes out, so a conversion error publishes nothing."""
    origin = enu_origin(result, altitude_m)
    return (origin, origin_to_navsatfix(origin, stamp_s), result_to_enu_path_cdr(result, origin, altitude_m),
            result_to_geodetic_path_cdr(result, altitude_m))


def geodetic_path_arrays(msg: Path) -> dict:
    """The samples of a ``wgs84`` Path: t_s, lat_deg, lon_deg, alt_m, heading_rad (clockwise from north)."""
    if msg.header.frame_id != GEODETIC_FRAME:
        raise AdapterError(f"header.frame_id: {msg.header.frame_id!r}; expected {GEODETIC_FRAME!r}")
    P = msg.poses
    return {"t_s": np.array([time_to_s(p.header.stamp) for p in P]),
            "lat_deg": np.array([p.pose.position.y for p in P]),
            "lon_deg": np.array([p.pose.position.x for p in P]),
            "alt_m": np.array([p.pose.position.z for p in P]),
            "heading_rad": np.array([math.pi / 2 - quaternion_yaw(p.pose.orientation) for p in P])}


def enu_path_arrays(msg: Path, origin: tuple[float, float, float]) -> dict:
    """The samples of a ``map`` Path back in geodetic terms: t_s, lat_deg, lon_deg, alt_m, and x/y/z (m)."""
    if msg.header.frame_id != ENU_FRAME:
        raise AdapterError(f"header.frame_id: {msg.header.frame_id!r}; expected {ENU_FRAME!r}")
    P = msg.poses
    x = np.array([p.pose.position.x for p in P])
    y = np.array([p.pose.position.y for p in P])
    z = np.array([p.pose.position.z for p in P])
    lat, lon, alt = geodesy.geodetic_from_enu(x, y, z, *origin)
    return {"t_s": np.array([time_to_s(p.header.stamp) for p in P]), "lat_deg": np.degrees(lat),
            "lon_deg": np.degrees(lon), "alt_m": alt, "x_m": x, "y_m": y, "z_m": z,
            "yaw_rad": np.array([quaternion_yaw(p.pose.orientation) for p in P])}
