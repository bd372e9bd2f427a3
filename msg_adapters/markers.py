"""A plan and a wind field -> visualization_msgs/MarkerArray (``~/markers``, latched) in ``map``.

Namespace ``path``: the plan as a LINE_STRIP. Namespace ``wind``: one ARROW per wind sample at cruise
altitude (a GridWind's own points; an analytic field sampled on an 11 x 11 grid over the route), the arrow
pointing where the air moves, its length proportional to the speed (the strongest sample gets
``arrow_max_m``). The array starts with a DELETEALL so old arrows vanish.

:func:`zone_markers` draws keep-out zones (namespace ``zones``: one closed LINE_STRIP outline per zone at
the cruise altitude, red while active at the given time, grey otherwise; namespace ``zone_names``: the name
as a TEXT_VIEW_FACING at the zone's centre). :func:`plan_markers` appends them to a plan's array when given
``zones``; or publish them alone with ``clear=True``.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from evtol_wind_planner import geodesy
from evtol_wind_planner.airspace import Airspace
from evtol_wind_planner.ensemble import EnsembleWind
from evtol_wind_planner.wind import GridWind, WindField

from .errors import ENU_FRAME
from .path import result_to_enu_path
from .stamps import s_to_time


def _wind_samples(wind: WindField, lat_rad: np.ndarray, lon_rad: np.ndarray, t_s: float):
    if isinstance(wind, EnsembleWind):   # an ensemble forecast: its member mean
        wind = wind.mean()
    if isinstance(wind, GridWind):
        la, lo = np.meshgrid(np.radians(wind.lat_deg), np.radians(wind.lon_deg), indexing="ij")
        return la.ravel(), lo.ravel(), wind.wind_north_mps[0].ravel(), wind.wind_east_mps[0].ravel()
    pad = 0.2 * max(np.ptp(lat_rad), np.ptp(lon_rad), 1e-4)
    la, lo = np.meshgrid(np.linspace(lat_rad.min() - pad, lat_rad.max() + pad, 11),
                         np.linspace(lon_rad.min() - pad, lon_rad.max() + pad, 11), indexing="ij")
    wn, we = wind.wind_mps(la.ravel(), lo.ravel(), t_s)
    return la.ravel(), lo.ravel(), np.ravel(wn), np.ravel(we)


def plan_markers(result, wind: WindField, origin, altitude_m: float, stamp_s: float = 0.0,
                 arrow_max_m: float = 5000.0, line_width_m: float = 200.0,
                 zones: Airspace | None = None) -> MarkerArray:
    """The plan's path and wind arrows; with ``zones`` (the Airspace it was planned with) also their
    :func:`zone_markers`, coloured as active or not at the departure."""
    header = Header(stamp=s_to_time(stamp_s), frame_id=ENU_FRAME)
    out = MarkerArray(markers=[Marker(header=header, action=Marker.DELETEALL)])
    path = result_to_enu_path(result, origin, altitude_m)
    line = Marker(header=header, ns="path", id=0, type=Marker.LINE_STRIP, action=Marker.ADD)
    line.pose.orientation.w = 1.0
    line.scale.x = line_width_m
    line.color = ColorRGBA(r=0.1, g=0.6, b=1.0, a=1.0)
    line.points = [p.pose.position for p in path.poses]
    out.markers.append(line)
    tr = result.trajectory
    wind = wind.at_altitude(altitude_m)   # a multi-level forecast: the level the plan flew
    la, lo, wn, we = _wind_samples(wind, tr.lat_rad, tr.lon_rad, float(tr.t_s[0]))
    e, n, u = geodesy.enu_from_geodetic(la, lo, np.full(la.shape, altitude_m), *origin)
    speed = np.hypot(wn, we)
    scale = arrow_max_m / max(float(speed.max()), 1e-9)
    north0, east0 = geodesy.north_east_basis(*origin[:2])
    ni, ei = geodesy.north_east_basis(la, lo)
    d = wn[:, None] * ni + we[:, None] * ei          # wind vector, Earth-centred, then into map axes
    de, dn = d @ east0, d @ north0
    for k in range(la.size):
        a = Marker(header=header, ns="wind", id=k, type=Marker.ARROW, action=Marker.ADD)
        a.pose.orientation.w = 1.0
        a.points = [Point(x=float(e[k]), y=float(n[k]), z=float(u[k])),
                    Point(x=float(e[k] + scale * de[k]), y=float(n[k] + scale * dn[k]), z=float(u[k]))]
        a.scale.x, a.scale.y, a.scale.z = 150.0, 400.0, 400.0   # shaft and head diameter, head length (m)
        a.color = ColorRGBA(r=1.0, g=0.5, b=0.0, a=0.8)
        out.markers.append(a)
    if zones is not None:
        out.markers += zone_markers(zones, origin, altitude_m, stamp_s, float(tr.t_s[0])).markers
    return out


ZONE_CIRCLE_POINTS = 72   # outline vertices of a circular zone (5 deg steps)


def _zone_outline(zone, altitude_m: float):
    """(lat, lon) in radians of a zone's closed outline."""
    if zone.kind == "circle":
        az = np.linspace(0.0, 2 * np.pi, ZONE_CIRCLE_POINTS + 1)
        return geodesy.destination_point(zone.lat_rad[0], zone.lon_rad[0], az, zone.radius_m, altitude_m)
    lat, lon = np.asarray(zone.lat_rad), np.asarray(zone.lon_rad)
    return np.append(lat, lat[0]), np.append(lon, lon[0])


def zone_markers(airspace: Airspace, origin, altitude_m: float, stamp_s: float = 0.0, t_s: float | None = None,
                 clear: bool = False, line_width_m: float = 100.0) -> MarkerArray:
    """The zones of ``airspace`` in ``map`` about ``origin`` (lat, lon rad, alt m); active at ``t_s``
    (UNIX s; None: every zone drawn as active)."""
    header = Header(stamp=s_to_time(stamp_s), frame_id=ENU_FRAME)
    out = MarkerArray(markers=[Marker(header=header, action=Marker.DELETEALL)] if clear else [])
    for k, z in enumerate(airspace.zones):
        active = t_s is None or bool(z.active_at(t_s))
        color = ColorRGBA(r=0.9, g=0.1, b=0.1, a=0.9) if active else ColorRGBA(r=0.5, g=0.5, b=0.5, a=0.6)
        lat, lon = _zone_outline(z, altitude_m)
        e, n, u = geodesy.enu_from_geodetic(lat, lon, np.full(lat.shape, altitude_m), *origin)
        line = Marker(header=header, ns="zones", id=k, type=Marker.LINE_STRIP, action=Marker.ADD)
        line.pose.orientation.w = 1.0
        line.scale.x = line_width_m
        line.color = color
        line.points = [Point(x=float(a), y=float(b), z=float(c)) for a, b, c in zip(e, n, u)]
        out.markers.append(line)
        text = Marker(header=header, ns="zone_names", id=k, type=Marker.TEXT_VIEW_FACING, action=Marker.ADD)
        text.pose.orientation.w = 1.0
        text.pose.position = Point(x=float(np.mean(e[:-1])), y=float(np.mean(n[:-1])), z=float(np.mean(u[:-1])))
        text.scale.z = 600.0     # text height (m)
        text.color = color
        text.text = z.name
        out.markers.append(text)
    return out
