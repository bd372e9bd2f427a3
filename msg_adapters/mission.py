"""nav_msgs/Path <-> :class:`~evtol_wind_planner.mission.Mission` (the ``mission_request`` topic) and the
nav_msgs/srv/GetPlan request.

Contract: ``header.frame_id`` ``wgs84`` (x = longitude deg, y = latitude deg, z = altitude m);
``header.stamp`` is the request id; ``poses[0]`` is the origin (top of climb), its stamp the departure time
(zero: "now", filled in by the caller's clock); the last pose is the destination (top of descent), its stamp
the required time of arrival (RTA; zero: none), met within +- ``arrival_window_s`` (zero: the core's exact
arrival, ``Mission.with_arrival``). Poses in between are ignored (the planner chooses the path). Pose frame
ids must be empty or ``wgs84`` - but ``poses[0]``'s may be ``aircraft`` (:func:`path_to_request`): the mission
flown from the latest ``aircraft_state``, whose position and time replace ``poses[0]``'s (not read).

z depends on the planner's ``profile`` (the node parameter): ``cruise`` (the default, the paper's problem)
- z is the cruise altitude of the end points (m MSL), informative only (the planner flies
``aircraft.cruise_altitude_m``); ``full`` (vertiport to vertiport) - z of the first and last poses are the
origin and destination vertiports' elevations (m MSL, the pads' surface; Mission.origin_elevation_m /
destination_elevation_m, validated there: [-610, 11000] m).

Pad bearings (profile ``full`` only; README "Full mission"): the first and last poses' orientation is the
aircraft's heading as it leaves the origin's pad and as it reaches the destination's, i.e. the pad's published
departure / approach bearing (``PadSettings.bearing_rad``, the course flown). The frame is ``wgs84``'s axes,
x east (longitude) and y north (latitude), z up (REP 103's ENU): a yaw psi (counter-clockwise from east) is the
true bearing 90 deg - psi. The message's default orientation, exactly (0, 0, 0, 1), or an all-zero quaternion
means "no bearing published"; a bearing due east (yaw 0) is sent as (0, 0, 0, -1), the same rotation. Any other
orientation must be a unit quaternion (within :data:`QUATERNION_NORM_TOLERANCE`) tilting z by at most
:data:`MAX_TILT_RAD`. ``mission_to_path`` writes a mission's bearings back the same way.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from std_msgs.msg import Header

from evtol_wind_planner import geodesy
from evtol_wind_planner.mission import PROFILES, Mission, MissionError, PadSettings

from .aircraft_state import AIRCRAFT_FRAME
from .errors import GEODETIC_FRAME, AdapterError
from .stamps import request_id, s_to_time, stamp_from_request_id, time_to_s

#: end points closer than this (m, on the sphere at z of the origin) are "identical"
MIN_SEPARATION_M = 1.0
#: a pose orientation that publishes a bearing: |q| within this of 1, and its z axis at most MAX_TILT_RAD from up
QUATERNION_NORM_TOLERANCE = 1e-3
MAX_TILT_RAD = math.radians(1.0)


def bearing_from_orientation(q, label: str) -> float | None:
    """A pad's bearing (rad true, [0, 2 pi)) from a pose's orientation ``q`` (x, y, z, w: module docstring);
    None for the default (0, 0, 0, 1) or an all-zero quaternion; AdapterError naming ``label`` when it is not
    finite, not a unit quaternion or tilted."""
    x, y, z, w = (float(v) for v in (q.x, q.y, q.z, q.w))
    if (x, y, z, w) in ((0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 0.0)):
        return None
    where = f"{label}.pose.orientation ({x!r}, {y!r}, {z!r}, {w!r})"
    if not all(math.isfinite(v) for v in (x, y, z, w)):
        raise AdapterError(f"{where}: not finite")
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        raise AdapterError(f"{where}: norm {norm:.6g} is not 1 (a bearing is a unit quaternion; (0, 0, 0, 1) = none)")
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    up_z = 1.0 - 2.0 * (x * x + y * y)              # the body z axis' up component: cos(tilt)
    if up_z < math.cos(MAX_TILT_RAD):
        raise AdapterError(f"{where}: tilted {math.degrees(math.acos(max(-1.0, up_z))):.2f} deg from level (at most "
                           f"{math.degrees(MAX_TILT_RAD):g} deg: a bearing is a yaw about z up)")
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))   # counter-clockwise from east
    bearing = (math.pi / 2 - yaw) % (2 * math.pi)
    return 0.0 if bearing >= 2 * math.pi else bearing     # -1e-17 % 2 pi rounds to 2 pi itself


def orientation_from_bearing(bearing_rad: float | None) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a pose publishing ``bearing_rad`` (None: the default, no bearing); yaw 0 as (0, 0, 0, -1)."""
    if bearing_rad is None:
        return 0.0, 0.0, 0.0, 1.0
    yaw = math.pi / 2 - bearing_rad
    z, w = math.sin(yaw / 2), math.cos(yaw / 2)
    return (0.0, 0.0, z, w) if (z, w) != (0.0, 1.0) else (0.0, 0.0, 0.0, -1.0)


def _pose(lat_deg: float, lon_deg: float, alt_m: float, t_s: float) -> PoseStamped:
    p = PoseStamped()
    p.header = Header(stamp=s_to_time(t_s), frame_id=GEODETIC_FRAME)
    p.pose.position.x, p.pose.position.y, p.pose.position.z = float(lon_deg), float(lat_deg), float(alt_m)
    return p


def mission_to_path(mission: Mission, altitude_m: float, profile: str = "cruise", from_state: bool = False) -> Path:
    """The ``mission_request`` message for a mission; its request id must be ``"<sec>.<nanosec>"`` or empty.
    z: ``altitude_m`` (profile cruise), or the vertiports' elevations (profile full; None = 0 m MSL); the
    last pose's stamp: the middle of the mission's arrival window (none: 0); ``from_state``: ``poses[0]`` in
    frame ``aircraft`` (from the latest aircraft_state)."""
    msg = Path()
    msg.header.frame_id = GEODETIC_FRAME
    if mission.request_id:
        msg.header.stamp = stamp_from_request_id(mission.request_id)
    (la1, lo1), (la2, lo2) = mission.origin_deg, mission.destination_deg
    z1 = z2 = altitude_m
    if profile == "full":
        z1, z2 = mission.origin_elevation_m or 0.0, mission.destination_elevation_m or 0.0
    rta = 0.0 if mission.arrival_window_s is None else 0.5 * sum(mission.arrival_window_s)
    msg.poses = [_pose(la1, lo1, z1, mission.departure_time_s), _pose(la2, lo2, z2, rta)]
    if profile == "full":
        for pose, pad in zip(msg.poses, (mission.origin_pad, mission.destination_pad)):
            o = pose.pose.orientation
            o.x, o.y, o.z, o.w = orientation_from_bearing(None if pad is None else pad.bearing_rad)
    if from_state:
        msg.poses[0].header.frame_id = AIRCRAFT_FRAME
    return msg


def _point(pose: PoseStamped, label: str) -> tuple[float, float, float]:
    if pose.header.frame_id not in ("", GEODETIC_FRAME):
        raise AdapterError(f"{label}.header.frame_id: {pose.header.frame_id!r}; must be {GEODETIC_FRAME!r} or empty")
    p = pose.pose.position
    lon, lat, alt = p.x, p.y, p.z
    for axis, v in (("x (longitude deg)", lon), ("y (latitude deg)", lat), ("z (altitude m)", alt)):
        if not math.isfinite(v):
            raise AdapterError(f"{label}.pose.position.{axis}: {v!r} is not finite")
    if abs(lat) > 90:
        raise AdapterError(f"{label}.pose.position.y (latitude deg): {lat!r} outside [-90, 90]")
    if abs(lon) > 180:
        raise AdapterError(f"{label}.pose.position.x (longitude deg): {lon!r} outside [-180, 180]")
    return lat, lon, alt


def endpoints_to_mission(start: PoseStamped, goal: PoseStamped, rid: str, now_s: float,
                         labels=("poses[0]", "poses[-1]"), profile: str = "cruise") -> Mission:
    """A Mission from origin and destination poses (validated); a zero departure stamp means ``now_s``;
    ``profile`` ``full``: the poses' z are the vertiports' elevations (module docstring)."""
    if profile not in PROFILES:
        raise AdapterError(f"profile: {profile!r} unknown; one of {list(PROFILES)}")
    la1, lo1, z1 = _point(start, labels[0])
    la2, lo2, z2 = _point(goal, labels[1])
    elevations = {"origin_elevation_m": z1, "destination_elevation_m": z2} if profile == "full" else {}
    d = float(geodesy.distance_m(math.radians(la1), math.radians(lo1), math.radians(la2), math.radians(lo2)))
    if d < MIN_SEPARATION_M:
        raise AdapterError(f"{labels[0]} and {labels[1]}: identical end points ({la1!r}, {lo1!r}) deg and "
                           f"({la2!r}, {lo2!r}) deg ({d:.3g} m apart); origin and destination must differ")
    t = time_to_s(start.header.stamp)
    pads = _pads(((start, labels[0], "origin_pad"), (goal, labels[1], "destination_pad"))) if profile == "full" else {}
    try:
        m = Mission.from_degrees((la1, lo1), (la2, lo2), departure_time_s=t if t > 0 else float(now_s),
                                 request_id=rid, **elevations)
        return dataclasses.replace(m, **pads)
    except MissionError as e:
        names = {"origin_elevation_m": f"{labels[0]}.pose.position.z", "destination_elevation_m":
                 f"{labels[1]}.pose.position.z"}
        text = str(e)
        for field_name, where in names.items():
            text = text.replace(field_name, f"{where} ({field_name}, profile full)")
        raise AdapterError(text) from e


def _pads(ends) -> dict:
    """``origin_pad`` / ``destination_pad`` PadSettings with the bearing of each (pose, label, key) that
    publishes one (module docstring)."""
    out = {}
    for pose, label, key in ends:
        bearing = bearing_from_orientation(pose.pose.orientation, label)
        if bearing is not None:
            out[key] = PadSettings(bearing_rad=bearing)
    return out


class MissionRequest(NamedTuple):
    """A ``mission_request``: the mission as requested, and whether it is flown from the aircraft's state (then
    the mission's origin and departure are placeholders - the destination's, 0 - until the planner fills the
    latest state in with ``Mission.from_state``)."""

    mission: Mission
    from_state: bool


def _with_rta(mission: Mission, goal: PoseStamped, arrival_window_s: float) -> Mission:
    rta = time_to_s(goal.header.stamp)
    if rta <= 0:
        return mission
    w = float(arrival_window_s)
    return mission.with_arrival(rta) if w <= 0 else mission.with_arrival(rta - w, rta + w)


def path_to_request(msg: Path, now_s: float, profile: str = "cruise", arrival_window_s: float = 0.0) -> MissionRequest:
    """The request of a ``mission_request`` Path, from ``wgs84`` or from the aircraft's state (module docstring);
    raises AdapterError naming what is malformed."""
    if msg.header.frame_id != GEODETIC_FRAME:
        raise AdapterError(f"header.frame_id: {msg.header.frame_id!r}; mission_request must be in {GEODETIC_FRAME!r}")
    if len(msg.poses) < 2:
        raise AdapterError(f"poses: {len(msg.poses)} pose(s); need at least 2 (origin first, destination last)")
    rid, goal = request_id(msg.header.stamp), msg.poses[-1]
    if msg.poses[0].header.frame_id != AIRCRAFT_FRAME:
        m = endpoints_to_mission(msg.poses[0], goal, rid, now_s, profile=profile)
        return MissionRequest(_with_rta(m, goal, arrival_window_s), False)
    if profile not in PROFILES:
        raise AdapterError(f"profile: {profile!r} unknown; one of {list(PROFILES)}")
    la, lo, z = _point(goal, "poses[-1]")
    try:
        m = Mission.from_degrees((la, lo), (la, lo), request_id=rid,
                                 **({"destination_elevation_m": z} if profile == "full" else {}))
        m = dataclasses.replace(m, **(_pads(((goal, "poses[-1]", "destination_pad"),)) if profile == "full" else {}))
    except MissionError as e:
        where = "poses[-1].pose.position.z (destination_elevation_m, profile full)"
        raise AdapterError(str(e).replace("destination_elevation_m", where)) from e
    return MissionRequest(_with_rta(m, goal, arrival_window_s), True)


def path_to_mission(msg: Path, now_s: float, profile: str = "cruise", arrival_window_s: float = 0.0) -> Mission:
    """The Mission of a ``mission_request`` Path from ``wgs84`` (its RTA included); raises AdapterError naming what
    is malformed - also for a request from the aircraft's state (use :func:`path_to_request`)."""
    req = path_to_request(msg, now_s, profile, arrival_window_s)
    if req.from_state:
        raise AdapterError(f"poses[0].header.frame_id: {AIRCRAFT_FRAME!r}: a mission from the aircraft's state has no "
                           f"origin of its own (path_to_request)")
    return req.mission


def get_plan_to_mission(start: PoseStamped, goal: PoseStamped, now_s: float, profile: str = "cruise") -> Mission:
    """The Mission of a GetPlan request: start and goal in ``wgs84``; the departure time is
    ``start.header.stamp`` (zero: now) and the request id is ``goal.header.stamp``."""
    for label, p in (("start", start), ("goal", goal)):
        if p.header.frame_id != GEODETIC_FRAME:
            raise AdapterError(f"{label}.header.frame_id: {p.header.frame_id!r}; GetPlan start and goal must be "
                               f"in {GEODETIC_FRAME!r}")
    return endpoints_to_mission(start, goal, request_id(goal.header.stamp), now_s, labels=("start", "goal"),
                                profile=profile)
