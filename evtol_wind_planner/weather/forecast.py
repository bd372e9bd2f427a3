"""A whole forecast file as one :class:`~evtol_wind_planner.wind.GridWind`: every epoch, several altitudes.

A thin conversion of :func:`.readers.read_wind_levels` (which interpolates the file's native levels to each
altitude MSL, rotates to earth-relative components and resamples to one regular lat/lon grid) through
:meth:`.data.WindLevels.grid_wind`, defaulting to the cruise altitude. Used by ``evtol-wind-planner plan
--wind FILE`` (the cruise level over the route) and by ``wind_field_node`` (``file``, ``region``,
``levels``: the 4-D cloud).
"""

from __future__ import annotations

import numpy as np

from ..wind import GridWind
from .data import CRUISE_ALTITUDE_M, region_around
from .readers import read_wind_levels

__all__ = ["read_forecast", "region_around"]


def read_forecast(path, region_deg=None, levels_m=(CRUISE_ALTITUDE_M,), resolution_km: float = 10.0,
                  half_size_m: float | None = None, name: str | None = None) -> GridWind:
    """Every epoch of a GRIB2/NetCDF file at the altitudes ``levels_m`` (m MSL, any order) over
    ``region_deg`` (default: a square of ``half_size_m`` about the data's centre, or all the data covers) as
    one GridWind (multi-level when more than one altitude is asked for). Raises WindError naming the file
    and the reason (levels not distinct and finite, epochs not evenly spaced, region not covered, ...)."""
    levels = np.sort(np.atleast_1d(np.asarray(levels_m, float)))
    return read_wind_levels(path, region_deg, levels, resolution_km=resolution_km,
                            half_size_m=half_size_m).grid_wind(name or str(path))
