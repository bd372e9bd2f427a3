"""Known vertiports and their pads' settings (``profile: full``): a YAML file the planner node reads at configure
(its ``pads_file`` parameter; README "Full mission"). An end point of a request within ``match_radius_m`` of a
listed pad flies that pad's FATO radius, surface and published bearing; what the request gives itself (a
pose's orientation: the bearing) wins over the file, the file over ``full_mission``'s defaults.

The file::

    match_radius_m: 50.0            # optional (default MATCH_RADIUS_M)
    pads:
      - name: kewr-1                # for the messages
        lat_deg: 40.703869
        lon_deg: -74.176071
        fato_radius_m: 20.0         # each of these optional (absent: full_mission's)
        surface_slope: 8.0
        surface_extent_m: 1219.2
        bearing_deg: 180.0          # the published bearing (deg true, the course flown out of / into the pad)
        sector_half_width_deg: 30.0

Degrees here (the edge), radians in :class:`~evtol_wind_planner.mission.PadSettings`. A malformed file is a
:class:`~evtol_wind_planner.mission.MissionError` naming the pad and the key.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import yaml

from . import geodesy
from .mission import Mission, MissionError, PadSettings

__all__ = ["MATCH_RADIUS_M", "PadTable", "load_pads"]

MATCH_RADIUS_M = 50.0     # an end point this close (m) to a listed pad is at that pad (assumption)
_KEYS = {"fato_radius_m": 1.0, "surface_slope": 1.0, "surface_extent_m": 1.0,
         "bearing_deg": math.pi / 180.0, "sector_half_width_deg": math.pi / 180.0}   # key -> factor to SI


@dataclass(frozen=True)
class PadTable:
    """Pads as (name, lat rad, lon rad, PadSettings); see the module docstring."""

    pads: tuple = ()
    match_radius_m: float = MATCH_RADIUS_M

    def at(self, lat_rad: float, lon_rad: float) -> PadSettings | None:
        """The settings of the nearest listed pad within ``match_radius_m`` (None: none)."""
        best = None
        for _, la, lo, settings in self.pads:
            d = float(geodesy.distance_m(lat_rad, lon_rad, la, lo))
            if d <= self.match_radius_m and (best is None or d < best[0]):
                best = (d, settings)
        return None if best is None else best[1]

    def apply(self, mission: Mission) -> Mission:
        """``mission`` with each end's PadSettings filled in from its listed pad where the mission gives none."""
        out = {}
        for key, lat, lon in (("origin_pad", mission.origin_lat, mission.origin_lon),
                              ("destination_pad", mission.destination_lat, mission.destination_lon)):
            listed = self.at(lat, lon)
            if listed is None:
                continue
            own = getattr(mission, key)
            given = {} if own is None else {f.name: getattr(own, f.name) for f in dataclasses.fields(own)
                                            if getattr(own, f.name) is not None}
            out[key] = dataclasses.replace(listed, **given)
        return dataclasses.replace(mission, **out) if out else mission


def load_pads(path: str | None) -> PadTable:
    """The pads of the YAML file ``path`` (empty or None: no pads); MissionError naming what is malformed."""
    if not path:
        return PadTable()
    try:
        with open(path) as fh:
            data = yaml.safe_load(fh)
    except (OSError, yaml.YAMLError) as e:
        raise MissionError(f"pads file {path!r}: {e}") from e
    if not isinstance(data, dict) or not isinstance(data.get("pads"), list):
        raise MissionError(f"pads file {path!r}: expected a mapping with a list 'pads'")
    unknown = sorted(set(data) - {"pads", "match_radius_m"})
    if unknown:
        raise MissionError(f"pads file {path!r}: unknown key(s) {unknown}; allowed: ['match_radius_m', 'pads']")
    radius = data.get("match_radius_m", MATCH_RADIUS_M)
    if isinstance(radius, bool) or not isinstance(radius, (int, float)) or not (math.isfinite(radius) and radius > 0):
        raise MissionError(f"pads file {path!r}: match_radius_m: {radius!r} must be a positive number (m)")
    return PadTable(tuple(_pad(entry, k) for k, entry in enumerate(data["pads"])), float(radius))


def _pad(entry, k: int) -> tuple:
    """(name, lat rad, lon rad, PadSettings) of the file's pad ``k``."""
    if not isinstance(entry, dict):
        raise MissionError(f"pads[{k}]: expected a mapping, got {entry!r}")
    name = str(entry.get("name", f"pads[{k}]"))
    unknown = sorted(set(entry) - {"name", "lat_deg", "lon_deg", *_KEYS})
    if unknown:
        raise MissionError(f"pad {name}: unknown key(s) {unknown}; allowed: {sorted(['name', 'lat_deg', 'lon_deg', *_KEYS])}")
    pos = []
    for key, lim in (("lat_deg", 90.0), ("lon_deg", 180.0)):
        v = entry.get(key)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or abs(v) > lim:
            raise MissionError(f"pad {name}: {key}: {v!r} must be a number in [-{lim:g}, {lim:g}]")
        pos.append(math.radians(v))
    values = {}
    for key, factor in _KEYS.items():
        v = entry.get(key)
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))):
            raise MissionError(f"pad {name}: {key}: {v!r} is not a number")
        values[key.replace("_deg", "_rad")] = None if v is None else float(v) * factor
    try:
        return name, pos[0], pos[1], PadSettings(**values)
    except MissionError as e:
        raise MissionError(f"pad {name}: {e} (the file's {'/'.join(_KEYS)} in m or deg)") from e
