"""The wind_field_node's sampling grid: a square of ``extent_m`` with ``spacing_m`` between samples, centred on
a point, latitudes and longitudes evenly spaced in degrees (spacing measured on the sphere R_Earth at the
centre's latitude). Shared by the node and its tests, so both build the very same grid.
"""

from __future__ import annotations

import math

import numpy as np

from evtol_wind_planner import geodesy
from evtol_wind_planner.paper import KEWR, KKEG, routes
from evtol_wind_planner.wind import PAPER_WINDS, GridWind, WindError, paper_wind, uniform

FIELDS = (*PAPER_WINDS, "calm", "uniform")

# The paper's grid is 10 km over 10^4 km^2 (100 km square) centred on the origin vertiport. Its own 30 nm
# (55.6 km) routes reach beyond a 100 km square centred there, so the default square is 120 km (13 x 13
# samples), and the dfw-simulated field (a 50 nm route due east of KKEG) is centred on its route's midpoint.
_SIM = routes("dfw-simulated")[0]
DEFAULT_CENTER_DEG = {
    "ny": KEWR,
    "dfw": KKEG,
    "dfw-simulated": ((_SIM.origin_deg[0] + _SIM.destination_deg[0]) / 2,
                      (_SIM.origin_deg[1] + _SIM.destination_deg[1]) / 2),
    "calm": KEWR,
    "uniform": KEWR,
}
DEFAULT_SPACING_M = 10_000.0
DEFAULT_EXTENT_M = 120_000.0


def grid_axes(center_deg, spacing_m: float, extent_m: float):
    """(lat_deg, lon_deg) axes of the square grid."""
    if not (spacing_m > 0 and extent_m >= spacing_m):
        raise WindError(f"grid: spacing {spacing_m!r} m and extent {extent_m!r} m need 0 < spacing <= extent")
    n = int(math.floor(extent_m / spacing_m + 1e-9)) + 1
    lat0, lon0 = center_deg
    dlat = math.degrees(spacing_m / geodesy.EARTH_RADIUS_M)
    dlon = math.degrees(spacing_m / (geodesy.EARTH_RADIUS_M * math.cos(math.radians(lat0))))
    k = np.arange(n) - (n - 1) / 2
    return lat0 + dlat * k, lon0 + dlon * k


def field_model(field: str, uniform_north_mps: float = 0.0, uniform_east_mps: float = 0.0):
    if field == "uniform":
        return uniform(uniform_north_mps, uniform_east_mps)
    if field not in FIELDS:
        raise WindError(f"field: {field!r} unknown; one of {list(FIELDS)}")
    return paper_wind(field)


def sample_field(field: str, center_deg=None, spacing_m: float = DEFAULT_SPACING_M,
                 extent_m: float = DEFAULT_EXTENT_M, uniform_north_mps: float = 0.0,
                 uniform_east_mps: float = 0.0, valid_time_s: float | None = None) -> GridWind:
    """The named field sampled on the grid (the wind_field_node's message content)."""
    model = field_model(field, uniform_north_mps, uniform_east_mps)
    lat, lon = grid_axes(center_deg or DEFAULT_CENTER_DEG[field], spacing_m, extent_m)
    g = GridWind.sample(model, lat, lon, name=field)
    if valid_time_s:
        g = GridWind(g.lat_deg, g.lon_deg, g.wind_north_mps, g.wind_east_mps, valid_time_s=valid_time_s, name=field)
    return g
