"""The Earth convention of this package, stated once.

* The Earth is a sphere of radius ``EARTH_RADIUS_M`` (IUGG mean radius R1 = 6 371 008.8 m); an aircraft
  at altitude h moves on the sphere of radius ``EARTH_RADIUS_M + h`` (eqs. 3-4 of the paper).
* Inside the package, latitude ``lat`` and longitude ``lon`` are radians (the paper's lambda and tau; its
  nomenclature misprints tau as "Lantide": it is longitude). Degrees appear only at the edges (CLI, YAML,
  messages) and are named ``*_deg``.
* Heading psi and course chi are radians clockwise from true north (psi = 0 north, pi/2 east).
* Wind components W_N, W_E are the direction the air moves *toward* (m/s).
* Local ENU: x east, y north, z up, metres, on the tangent plane of the sphere at an origin point.
* The route frame of the optimal control problems: positions as offsets from the origin in units of the
  route's central angle L, xi_n = (lat - lat_o) / L, xi_e = (lon - lon_o) cos(lat_o) / L
  (:func:`scale_position`), so the destination sits at distance ~1; along/cross-track coordinates
  (:func:`along_cross`) measure in route lengths along the line origin -> destination of that frame.

All functions accept numpy arrays (broadcasting) as well as floats.
"""

from __future__ import annotations

import numpy as np

EARTH_RADIUS_M = 6_371_008.8
METERS_PER_NM = 1852.0
FEET_TO_M = 0.3048


def central_angle_rad(lat1, lon1, lat2, lon2):
    """Great-circle central angle (rad) between two points, haversine form (well-conditioned for short arcs)."""
    dlat = lat2 - lat1
    dlon = lon2 - lon1
    a = np.sin(dlat / 2) ** 2 + np.cos(lat1) * np.cos(lat2) * np.sin(dlon / 2) ** 2
    return 2 * np.arcsin(np.sqrt(np.clip(a, 0.0, 1.0)))


def distance_m(lat1, lon1, lat2, lon2, altitude_m: float = 0.0):
    """Great-circle distance (m) on the sphere of radius R_Earth + h."""
    return (EARTH_RADIUS_M + altitude_m) * central_angle_rad(lat1, lon1, lat2, lon2)


def initial_course_rad(lat1, lon1, lat2, lon2):
    """Initial great-circle course (rad, clockwise from north, in (-pi, pi]), eq. 20 of the paper.

    tan chi = sin(dtau) cos(lat2) / (sin(lat2) cos(lat1) - sin(lat1) cos(lat2) cos(dtau)), evaluated with
    atan2 so that the quadrant is right.
    """
    dlon = lon2 - lon1
    y = np.sin(dlon) * np.cos(lat2)
    x = np.sin(lat2) * np.cos(lat1) - np.sin(lat1) * np.cos(lat2) * np.cos(dlon)
    return np.arctan2(y, x)


def unit_vector(lat, lon):
    """Earth-centred unit vector(s) of a point; the last axis holds (x, y, z)."""
    cl = np.cos(lat)
    return np.stack([cl * np.cos(lon), cl * np.sin(lon), np.sin(lat)], axis=-1)


def great_circle_normal(lat1, lon1, lat2, lon2):
    """Unit normal p1 x p2 / |p1 x p2| (Earth-centred x, y, z) of the great circle from point 1 to point 2;
    a point moving from 1 to 2 turns positively about it. Undefined for coincident or antipodal points."""
    n = np.cross(unit_vector(lat1, lon1), unit_vector(lat2, lon2))
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def from_unit_vector(p):
    """(lat, lon) in radians of unit vector(s) ``p`` (last axis x, y, z)."""
    p = np.asarray(p, dtype=float)
    return (np.arctan2(p[..., 2], np.hypot(p[..., 0], p[..., 1])), np.arctan2(p[..., 1], p[..., 0]))


def intermediate_point(lat1, lon1, lat2, lon2, fraction):
    """Point(s) at ``fraction`` (0 = start, 1 = end; array allowed) of the great-circle arc (slerp)."""
    p1, p2 = unit_vector(lat1, lon1), unit_vector(lat2, lon2)
    d = float(central_angle_rad(lat1, lon1, lat2, lon2))
    f = np.asarray(fraction, dtype=float)[..., None]
    if d < 1e-15:
        p = np.broadcast_to(p1, f.shape[:-1] + (3,))
    else:
        p = (np.sin((1 - f) * d) * p1 + np.sin(f * d) * p2) / np.sin(d)
    return from_unit_vector(p)


def destination_point(lat, lon, course_rad, distance_along_m, altitude_m: float = 0.0):
    """The point reached by flying ``distance_along_m`` on the great circle of initial ``course_rad``."""
    d = distance_along_m / (EARTH_RADIUS_M + altitude_m)
    lat2 = np.arcsin(np.sin(lat) * np.cos(d) + np.cos(lat) * np.sin(d) * np.cos(course_rad))
    lon2 = lon + np.arctan2(np.sin(course_rad) * np.sin(d) * np.cos(lat), np.cos(d) - np.sin(lat) * np.sin(lat2))
    return lat2, lon2


def north_east_basis(lat, lon):
    """Unit vectors (north, east), each with last axis (x, y, z), of the local horizontal at a point."""
    sl, cl, so, co = np.sin(lat), np.cos(lat), np.sin(lon), np.cos(lon)
    north = np.stack([-sl * co, -sl * so, cl], axis=-1)
    east = np.stack([-so, co, np.zeros_like(so * cl)], axis=-1)
    return north, east


def enu_from_geodetic(lat, lon, alt_m, lat0, lon0, alt0_m):
    """Local ENU coordinates (m) of point(s) relative to the origin (lat0, lon0, alt0_m), spherical Earth.

    Exact for the sphere: the point's Earth-centred position minus the origin's, rotated into the
    origin's east/north/up axes.
    """
    r = EARTH_RADIUS_M + np.asarray(alt_m, dtype=float)
    r0 = EARTH_RADIUS_M + alt0_m
    d = r[..., None] * unit_vector(lat, lon) - r0 * unit_vector(lat0, lon0)
    north, east = north_east_basis(lat0, lon0)
    up = unit_vector(lat0, lon0)
    return d @ east, d @ north, d @ up


def geodetic_from_enu(east_m, north_m, up_m, lat0, lon0, alt0_m):
    """Inverse of :func:`enu_from_geodetic`: (lat, lon, alt_m)."""
    north, east = north_east_basis(lat0, lon0)
    up = unit_vector(lat0, lon0)
    r0 = EARTH_RADIUS_M + alt0_m
    e, n, u = (np.asarray(v, dtype=float)[..., None] for v in (east_m, north_m, up_m))
    pos = r0 * up + e * east + n * north + u * up
    r = np.linalg.norm(pos, axis=-1)
    lat, lon = from_unit_vector(pos / r[..., None])
    return lat, lon, r - EARTH_RADIUS_M


def wrap_pi(angle):
    """Wrap angle(s) to (-pi, pi]."""
    return -((-np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi)


def scale_position(lat, lon, lat_o, lon_o, L):
    """(xi_n, xi_e): positions (rad) in the route frame of origin (lat_o, lon_o) and central angle L (rad)."""
    return (np.asarray(lat) - lat_o) / L, wrap_pi(np.asarray(lon) - lon_o) * np.cos(lat_o) / L


def along_cross(xi_n, xi_e, dest_xi):
    """(along, cross) in route lengths of route-frame positions: along the line from the origin to the
    destination ``dest_xi`` = (xi_n, xi_e) (0 at the origin, 1 at the destination) and across it (positive
    to the right of the flight direction: the direction turned 90 deg clockwise, north to east)."""
    d = np.asarray(dest_xi, float)
    D = float(np.hypot(*d))
    ea = d / D
    return (xi_n * ea[0] + xi_e * ea[1]) / D, (-xi_n * ea[1] + xi_e * ea[0]) / D
