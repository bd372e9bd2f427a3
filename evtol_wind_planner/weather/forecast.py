"""A whole forecast file as one :class:`~evtol_wind_planner.wind.GridWind`: every epoch, several altitudes -
or, for an ensemble, as one :class:`~evtol_wind_planner.ensemble.EnsembleWind` of every member.

A thin conversion of :func:`.readers.read_wind_levels` (which interpolates the file's native levels to each
altitude MSL, rotates to earth-relative components and resamples to one regular lat/lon grid) through
:meth:`.data.WindLevels.grid_wind`, defaulting to the cruise altitude. Used by ``evtol-wind-planner plan
--wind FILE`` (the cruise level over the route; ``--profile full``: the file's levels from the lower pad to
the top of the altitude band) and by ``wind_field_node`` (``file``, ``region``, ``levels``: the 4-D cloud,
with a ``member`` field for an ensemble).
"""

from __future__ import annotations

import numpy as np

from ..ensemble import EnsembleWind
from ..wind import GridWind
from .data import CRUISE_ALTITUDE_M, region_around
from .readers import read_wind_levels

__all__ = ["read_forecast", "region_around"]


def read_forecast(path, region_deg=None, levels_m=(CRUISE_ALTITUDE_M,), resolution_km: float = 10.0,
                  half_size_m: float | None = None, name: str | None = None,
                  span_m: tuple[float, float] | None = None) -> GridWind | EnsembleWind:
    """Every epoch of a GRIB2/NetCDF file at the altitudes ``levels_m`` (m MSL, any order) - or, with
    ``span_m`` = (lowest, highest) height flown (m MSL; -inf / inf open), at the file's own levels over it
    and one level beyond each end, ``levels_m`` among them (:func:`.data.finish_levels`) - over
    ``region_deg`` (default: a square of ``half_size_m`` about the data's centre, or all the data covers) as
    one GridWind (multi-level when more than one altitude is asked for); an ensemble (a file of several
    members, or one file per member: ``path`` a list, a directory or a glob, :func:`.readers.source_paths`)
    as an EnsembleWind of such GridWinds. Raises WindError naming the file and the reason (levels not
    distinct and finite, epochs not evenly spaced, region not covered, members that differ, ...)."""
    levels = np.sort(np.atleast_1d(np.asarray(levels_m, float)))
    label = name or (str(path) if not isinstance(path, (list, tuple)) else None)
    return read_wind_levels(path, region_deg, levels, resolution_km=resolution_km,
                            half_size_m=half_size_m, span_m=span_m).wind(label)
