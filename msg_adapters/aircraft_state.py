"""nav_msgs/Odometry (``aircraft_state``) <-> the aircraft's measured state, a
:class:`~evtol_wind_planner.mission.StartState`; sensor_msgs/BatteryState (``battery_state``) <-> its state of
charge.

``aircraft_state``: ``header.frame_id`` ``wgs84``; ``header.stamp`` the state's time (zero: the receiver's
now); ``pose.pose.position`` x = longitude (deg), y = latitude (deg), z = altitude (m MSL);
``pose.pose.orientation`` the REP-103 yaw quaternion, yaw = pi/2 - heading (heading clockwise from true
north; a unit quaternion - a bank or pitch in it is not read); ``twist.twist.linear`` the ground velocity,
x east, y north, z up (m/s). Covariances and ``child_frame_id`` are not read. The state has no airspeed:
the wind a job plans in gives it (:meth:`evtol_wind_planner.inputs.InputSnapshot.start_state`).

``battery_state``: ``percentage`` (0-1) the state of charge, NaN unknown (None here); ``header.stamp`` its
time (zero: the receiver's now); nothing else is read.

A ``mission_request`` whose ``poses[0].header.frame_id`` is :data:`AIRCRAFT_FRAME` plans from the latest
``aircraft_state`` (:mod:`.mission`).
"""

from __future__ import annotations

import math

from nav_msgs.msg import Odometry
from sensor_msgs.msg import BatteryState
from std_msgs.msg import Header

from evtol_wind_planner import geodesy
from evtol_wind_planner.mission import StartState

from .errors import GEODETIC_FRAME, AdapterError
from .stamps import s_to_time, time_to_s

AIRCRAFT_FRAME = "aircraft"      # poses[0] of a mission_request in this frame: "from where the aircraft is"
UNIT_QUATERNION_TOLERANCE = 1e-3


def _stamp_s(header: Header, now_s: float) -> float:
    t = time_to_s(header.stamp)
    return t if t > 0 else float(now_s)


def odometry_to_state(msg: Odometry, now_s: float) -> StartState:
    """The state an ``aircraft_state`` message gives (module docstring); raises AdapterError naming the field."""
    if msg.header.frame_id != GEODETIC_FRAME:
        raise AdapterError(f"header.frame_id: {msg.header.frame_id!r}; aircraft_state must be in {GEODETIC_FRAME!r}")
    p, q, v = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist.linear
    for name, x in (("pose.pose.position.x (longitude deg)", p.x), ("pose.pose.position.y (latitude deg)", p.y),
                    ("pose.pose.position.z (altitude m MSL)", p.z), ("pose.pose.orientation.x", q.x),
                    ("pose.pose.orientation.y", q.y), ("pose.pose.orientation.z", q.z),
                    ("pose.pose.orientation.w", q.w), ("twist.twist.linear.x (east m/s)", v.x),
                    ("twist.twist.linear.y (north m/s)", v.y), ("twist.twist.linear.z (up m/s)", v.z)):
        if not math.isfinite(x):
            raise AdapterError(f"{name}: {x!r} is not finite")
    if abs(p.y) > 90:
        raise AdapterError(f"pose.pose.position.y (latitude deg): {p.y!r} outside [-90, 90]")
    if abs(p.x) > 180:
        raise AdapterError(f"pose.pose.position.x (longitude deg): {p.x!r} outside [-180, 180]")
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    if abs(norm - 1.0) > UNIT_QUATERNION_TOLERANCE:
        raise AdapterError(f"pose.pose.orientation: (x, y, z, w) = ({q.x!r}, {q.y!r}, {q.z!r}, {q.w!r}) has norm "
                           f"{norm:.6g}; must be a unit quaternion (the REP-103 yaw)")
    yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
    return StartState(math.radians(p.y), math.radians(p.x), float(p.z), _stamp_s(msg.header, now_s),
                      heading_rad=float(geodesy.wrap_pi(math.pi / 2 - yaw)),
                      ground_velocity_mps=(float(v.y), float(v.x)), climb_rate_mps=float(v.z))


def state_to_odometry(state: StartState) -> Odometry:
    """The ``aircraft_state`` message of a state with a heading and a ground velocity (a replay, a test client);
    raises AdapterError when either is missing or the time cannot be a stamp."""
    if state.heading_rad is None or state.ground_velocity_mps is None:
        raise AdapterError(f"state: heading_rad {state.heading_rad!r} and ground_velocity_mps "
                           f"{state.ground_velocity_mps!r} are both needed for an aircraft_state")
    msg = Odometry()
    msg.header = Header(stamp=s_to_time(state.time_s), frame_id=GEODETIC_FRAME)
    p = msg.pose.pose.position
    p.x, p.y, p.z = math.degrees(state.lon_rad), math.degrees(state.lat_rad), float(state.altitude_m)
    yaw = math.pi / 2 - state.heading_rad
    q = msg.pose.pose.orientation
    q.x, q.y, q.z, q.w = 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)
    v = msg.twist.twist.linear
    north, east = state.ground_velocity_mps
    v.x, v.y, v.z = float(east), float(north), float(state.climb_rate_mps)
    return msg


def battery_to_soc(msg: BatteryState, now_s: float) -> tuple[float | None, float]:
    """(state of charge 0-1 or None for an unknown NaN, its time s) of a ``battery_state`` message; raises
    AdapterError for a percentage outside [0, 1]."""
    v = float(msg.percentage)
    if math.isnan(v):
        return None, _stamp_s(msg.header, now_s)
    if not 0.0 <= v <= 1.0:
        raise AdapterError(f"percentage: {v!r} outside [0, 1] (the state of charge; NaN = unknown)")
    return v, _stamp_s(msg.header, now_s)


def soc_to_battery(soc: float | None, stamp_s: float) -> BatteryState:
    """The ``battery_state`` message of a state of charge (None: unknown, NaN)."""
    msg = BatteryState()
    msg.header = Header(stamp=s_to_time(stamp_s))
    msg.percentage = float("nan") if soc is None else float(soc)
    msg.present = True
    return msg
