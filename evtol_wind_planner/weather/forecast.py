"""A whole forecast file as one :class:`~evtol_wind_planner.wind.GridWind`: every epoch, several altitudes.

A thin layer over the readers' public functions (:func:`.readers.read_native` once, :func:`.data.finish`
per altitude): the file's native levels are interpolated to each requested altitude MSL (linear in height,
as for the cruise level), rotated to earth-relative components and resampled to one regular lat/lon grid.
Used by ``evtol-wind-planner plan --wind FILE`` (the cruise level over the route) and by
``wind_field_node`` (``file``, ``region``, ``levels``: the 4-D cloud).
"""

from __future__ import annotations

import math

import numpy as np

from ..geodesy import EARTH_RADIUS_M
from ..wind import GridWind, WindError
from .data import CRUISE_ALTITUDE_M, finish, inner_region_deg
from .readers import read_native

__all__ = ["read_forecast", "region_around"]


def region_around(center_deg, half_size_m: float) -> tuple[float, float, float, float]:
    """(lat0, lat1, lon0, lon1) deg of a square of side 2 ``half_size_m`` centred on ``center_deg``."""
    lat, lon = center_deg
    dlat = math.degrees(half_size_m / EARTH_RADIUS_M)
    dlon = math.degrees(half_size_m / (EARTH_RADIUS_M * math.cos(math.radians(lat))))
    return (lat - dlat, lat + dlat, lon - dlon, lon + dlon)


def read_forecast(path, region_deg=None, levels_m=(CRUISE_ALTITUDE_M,), resolution_km: float = 10.0,
                  half_size_m: float | None = None, name: str | None = None) -> GridWind:
    """Every epoch of a GRIB2/NetCDF file at the altitudes ``levels_m`` (m MSL) over ``region_deg``
    (default: a square of ``half_size_m`` about the data's centre, or all the data covers) as one GridWind
    (multi-level when more than one altitude is asked for). Raises WindError naming the file and the reason."""
    levels = sorted(float(z) for z in np.atleast_1d(levels_m))
    if not levels or any(not math.isfinite(z) for z in levels) or len(set(levels)) != len(levels):
        raise WindError(f"{path}: levels {list(np.atleast_1d(levels_m))!r} must be distinct finite altitudes (m MSL)")
    native = read_native(path)
    if region_deg is None and half_size_m is not None:
        inner = inner_region_deg(native.lat_deg, native.lon_deg)
        region_deg = region_around((0.5 * (inner[0] + inner[1]), 0.5 * (inner[2] + inner[3])), half_size_m)
    data = [finish(native, region_deg, z, resolution_km) for z in levels]
    d0 = data[0]
    if d0.n_time > 1 and np.ptp(np.diff(d0.times_s)) > 1e-3:
        raise WindError(f"{path}: epochs {d0.times_s.tolist()} are not evenly spaced; the planner blends "
                        f"regular epochs")
    wn = np.stack([d.wind_north_mps for d in data], axis=1)       # (time, level, lat, lon)
    we = np.stack([d.wind_east_mps for d in data], axis=1)
    multi = len(levels) > 1
    if not multi:
        wn, we = wn[:, 0], we[:, 0]
    times = d0.times_s if d0.n_time > 1 else None
    return GridWind(d0.lat_deg, d0.lon_deg, wn if d0.n_time > 1 or multi else wn[0],
                    we if d0.n_time > 1 or multi else we[0], times_s=times,
                    valid_time_s=None if times is not None else float(d0.times_s[0]),
                    name=name or str(path), levels_m=np.asarray(levels) if multi else None)
