"""Wind data as read from a file: the native grid (:class:`NativeWind`) and the cruise-level product on a
regular latitude/longitude grid (:class:`WindData`) that the planner and the analyses use.

The pipeline (``read_wind`` in :mod:`.readers`): native levels -> the cruise altitude (linear in height,
per column and epoch, between the two levels that bracket it) -> earth-relative components (rotation of
grid-relative u/v by the projection's meridian convergence, :mod:`.projection`) -> crop to the region -> resample to a regular lat/lon grid (10 km by
default, as the paper) by linear interpolation on a Delaunay triangulation of the native points.

An ensemble (issue 21) keeps a leading member axis through the whole pipeline: :class:`NativeWind` and
:class:`WindLevels` arrays are (member, time, level, y, x) when ``members`` names the member numbers, and
every step (level interpolation per column, rotation, crop, one triangulation for the resampling) applies
to every member alike. :meth:`WindLevels.wind` makes it an :class:`~evtol_wind_planner.ensemble.EnsembleWind`.

Units: m/s toward north/east, degrees at the edges (axes), seconds since the UNIX epoch for times.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.interpolate import LinearNDInterpolator
from scipy.spatial import Delaunay

from ..config import load_aircraft
from ..geodesy import EARTH_RADIUS_M
from ..times import iso_utc, parse_iso_s
from ..wind import GridWind, WindError
from .projection import GridProjection, grid_to_earth

# the installed config/aircraft.yaml's cruise level (1600 ft MSL, the paper's): the one source of that number
CRUISE_ALTITUDE_M = load_aircraft().cruise_altitude_m
KM_PER_DEG = EARTH_RADIUS_M * np.pi / 180 / 1000.0


def parse_iso(text: str, what: str = "time") -> float:
    """UNIX seconds of an ISO 8601 time (:func:`~evtol_wind_planner.times.parse_iso_s`); a WindError."""
    try:
        return parse_iso_s(text, what)
    except ValueError as e:
        raise WindError(str(e)) from None


@dataclass
class NativeWind:
    """Winds on the file's own grid, all levels: arrays (time, level, y, x), rows ordered south to north.

    ``members``: the ensemble's member numbers (GRIB ``perturbationNumber``/``number``, control 0) when the
    arrays carry a leading member axis, (member, time, level, y, x); empty for one field.
    ``heights_m`` holds the height MSL of every sample (geopotential height for isobaric levels, or their
    ISA pressure altitude when the file has no gh) or is None when the levels are heights MSL themselves
    (``level_values`` in m); ``vertical`` says which. ``grid_relative``: u/v along the grid axes (rotated
    with ``projection``). ``level_type``: the file's name of the levels (GRIB typeOfLevel or the NetCDF
    vertical dimension); ``notes``: what the reader chose (ensemble member, levels skipped)."""

    source: str
    times_s: np.ndarray
    lat_deg: np.ndarray        # (ny, nx)
    lon_deg: np.ndarray        # (ny, nx), in [-180, 180)
    level_kind: str            # 'isobaric' | 'height_msl'
    level_values: np.ndarray   # (nl,) hPa or m
    level_units: str
    u: np.ndarray              # (nt, nl, ny, nx), m/s
    v: np.ndarray
    heights_m: np.ndarray | None
    grid_relative: bool
    projection: GridProjection | None = None
    grid_name: str = "regular_ll"
    vertical: str = ""
    level_type: str = ""
    notes: str = ""
    members: tuple = ()

    def select_member(self, index: int) -> "NativeWind":
        """The one field of member ``index`` (no member axis); self when there is no member axis."""
        if not self.members:
            return self
        sub = lambda a: None if a is None else a[index]  # noqa: E731
        return replace(self, u=sub(self.u), v=sub(self.v), heights_m=sub(self.heights_m), members=())

    def with_member_axis(self, number: int = 0) -> "NativeWind":
        """This field as an ensemble of one member numbered ``number`` (self when it already has the axis)."""
        if self.members:
            return self
        add = lambda a: None if a is None else a[None]  # noqa: E731
        return replace(self, u=add(self.u), v=add(self.v), heights_m=add(self.heights_m), members=(int(number),))

    def without_single_member(self) -> "NativeWind":
        """One member: its field without the member axis (what a file of one member gives); else self."""
        return self.select_member(0) if len(self.members) == 1 else self


def _times_text(times) -> str:
    return ", ".join(iso_utc(t) for t in times) or "none"


def stack_members(parts: list[NativeWind], source: str) -> NativeWind:
    """One ensemble (member axis, members sorted by number) of the member-axis fields ``parts`` (a file's
    members, or one file per member). Raises WindError naming the member, its file and what differs when
    the parts do not share the grid, the projection, the epochs, the levels or how the heights were
    obtained, or when a member number repeats."""
    parts = [p.with_member_axis() for p in parts]
    ref, n0 = parts[0], parts[0].members[0]
    seen: dict = {}
    for p in parts:
        for n in p.members:
            if n in seen:
                raise WindError(f"{p.source}: member number {n} again (already in {seen[n]}); the members of an "
                                f"ensemble need distinct numbers (GRIB perturbationNumber / number, a NetCDF "
                                f"member / realization / number coordinate)")
            seen[n] = p.source
    for p in parts[1:]:
        who = f"{p.source}: member {p.members[0]}"
        base = f"member {n0}" + (f" ({ref.source})" if ref.source != p.source else "")
        if p.lat_deg.shape != ref.lat_deg.shape:
            raise WindError(f"{who}: grid {p.grid_name} {p.lat_deg.shape[0]}x{p.lat_deg.shape[1]} differs from "
                            f"{base}'s {ref.grid_name} {ref.lat_deg.shape[0]}x{ref.lat_deg.shape[1]}")
        d = max(float(np.nanmax(np.abs(p.lat_deg - ref.lat_deg))),
                float(np.nanmax(np.abs(_wrap180(p.lon_deg - ref.lon_deg)))))
        if d > 1e-6:
            raise WindError(f"{who}: grid points differ from {base}'s by up to {d:.6g} deg "
                            f"(same shape {p.lat_deg.shape[0]}x{p.lat_deg.shape[1]})")
        pa = p.projection.describe() if p.projection is not None else p.grid_name
        pb = ref.projection.describe() if ref.projection is not None else ref.grid_name
        if pa != pb or p.grid_relative != ref.grid_relative:
            raise WindError(f"{who}: projection {pa} (grid-relative u/v {p.grid_relative}) differs from {base}'s "
                            f"{pb} (grid-relative {ref.grid_relative})")
        if p.times_s.size != ref.times_s.size or np.max(np.abs(p.times_s - ref.times_s), initial=0.0) > 1e-3:
            lack = [t for t in ref.times_s if not np.any(np.abs(p.times_s - t) <= 1e-3)]
            extra = [t for t in p.times_s if not np.any(np.abs(ref.times_s - t) <= 1e-3)]
            raise WindError(f"{who}: epochs differ from {base}'s: {p.times_s.size} epochs vs {ref.times_s.size}"
                            + (f", missing {_times_text(lack)}" if lack else "")
                            + (f", extra {_times_text(extra)}" if extra else ""))
        if (p.level_kind, p.level_units, p.level_type) != (ref.level_kind, ref.level_units, ref.level_type) or \
                p.level_values.shape != ref.level_values.shape or not np.allclose(p.level_values, ref.level_values):
            fmt = lambda w: f"{w.level_type or w.level_kind} {', '.join(f'{x:g}' for x in w.level_values)} {w.level_units}"  # noqa: E731
            raise WindError(f"{who}: levels {fmt(p)} differ from {base}'s {fmt(ref)}")
        if (p.heights_m is None) != (ref.heights_m is None) or p.vertical != ref.vertical:
            raise WindError(f"{who}: heights from {p.vertical or p.level_kind} differ from {base}'s "
                            f"{ref.vertical or ref.level_kind} (the members must share how heights are obtained)")
    numbers = [n for p in parts for n in p.members]
    order = np.argsort(numbers, kind="stable")
    cat = lambda name: np.concatenate([getattr(p, name) for p in parts])[order]  # noqa: E731
    notes = list(dict.fromkeys(x for p in parts for x in p.notes.split("; ") if x))
    return replace(ref, source=source, u=cat("u"), v=cat("v"),
                   heights_m=None if ref.heights_m is None else cat("heights_m"),
                   members=tuple(int(numbers[i]) for i in order), notes="; ".join(notes))


def _wrap180(d):
    return (np.asarray(d, float) + 180.0) % 360.0 - 180.0


@dataclass(frozen=True, eq=False)
class WindData:
    """Cruise-level winds on a regular lat/lon grid: ``wind_*_mps`` of shape (time, lat, lon)."""

    source: str
    level: str
    times_s: np.ndarray
    lat_deg: np.ndarray
    lon_deg: np.ndarray
    wind_north_mps: np.ndarray
    wind_east_mps: np.ndarray
    notes: dict = field(default_factory=dict)

    @property
    def n_time(self) -> int:
        return int(self.times_s.size)

    def speed_mps(self) -> np.ndarray:
        return np.hypot(self.wind_north_mps, self.wind_east_mps)

    def mean_speed_mps(self) -> np.ndarray:
        """Spatial mean wind speed per epoch (the paper's strongest-wind criterion), shape (time,)."""
        return self.speed_mps().reshape(self.n_time, -1).mean(axis=1)

    def region_deg(self) -> tuple[float, float, float, float]:
        return (float(self.lat_deg[0]), float(self.lat_deg[-1]), float(self.lon_deg[0]), float(self.lon_deg[-1]))

    def index_of(self, epoch_s: float) -> int:
        i = int(np.argmin(np.abs(self.times_s - epoch_s)))
        if abs(self.times_s[i] - epoch_s) > 0.5:
            raise WindError(f"{self.source}: no epoch {iso_utc(epoch_s)}; the file has "
                            f"{iso_utc(self.times_s[0])} .. {iso_utc(self.times_s[-1])} ({self.n_time} epochs)")
        return i

    def grid_wind(self, index: int | None = None, name: str | None = None) -> GridWind:
        """A :class:`GridWind` of one epoch (``index``), or of all epochs (then the times must be regular)."""
        name = name or "wind-data"
        if index is not None:
            return GridWind(self.lat_deg, self.lon_deg, self.wind_north_mps[index], self.wind_east_mps[index],
                            valid_time_s=float(self.times_s[index]), name=name)
        if self.n_time == 1:
            return self.grid_wind(0, name)
        return GridWind(self.lat_deg, self.lon_deg, self.wind_north_mps, self.wind_east_mps,
                        times_s=self.times_s, name=name)


# -- the pipeline ----------------------------------------------------------------------------------------
def to_altitude(nw: NativeWind, altitude_m: float) -> tuple[np.ndarray, np.ndarray, str]:
    """u, v (..., y, x) at ``altitude_m`` MSL, linear in height between bracketing levels, and a description.
    The leading axes (time; member, time for an ensemble) are interpolated alike, column by column."""
    lead, (nl, ny, nx) = nw.u.shape[:-3], nw.u.shape[-3:]
    if nw.heights_m is None:
        z = np.broadcast_to(nw.level_values[:, None, None].astype(float), nw.u.shape)
    else:
        z = nw.heights_m
    n = int(np.prod(lead, dtype=np.int64))
    z, u, v = z.reshape(n, nl, ny, nx), nw.u.reshape(n, nl, ny, nx), nw.v.reshape(n, nl, ny, nx)
    out = lambda a: a.reshape(*lead, ny, nx)  # noqa: E731
    alt_ft = altitude_m / 0.3048
    exact = np.isclose(z, altitude_m, atol=1e-6).all(axis=(0, 2, 3))
    if exact.any():
        k = int(np.argmax(exact))
        return out(u[:, k]), out(v[:, k]), (f"{alt_ft:.0f} ft MSL ({altitude_m:.2f} m): level "
                                            f"{nw.level_values[k]:g} {nw.level_units} read directly")
    if nl < 2:
        raise WindError(f"{nw.source}: one vertical level only ({nw.level_values[0]:g} {nw.level_units}); "
                        f"need levels bracketing {altitude_m:.2f} m MSL")
    order = np.argsort(z.reshape(n, nl, -1).mean(axis=(0, 2)))  # ascending height
    z, u, v, lev = z[:, order], u[:, order], v[:, order], nw.level_values[order]
    below = (z <= altitude_m).sum(axis=1) - 1  # index of the level at or below, per column
    ok = (below >= 0) & (below < nl - 1)
    if not ok.all():
        bad = int((~ok).sum())
        zmin, zmax = float(np.nanmin(z[:, 0])), float(np.nanmax(z[:, -1]))
        where = ""
        if nw.members:
            first = np.unravel_index(int(np.argmax(~ok.reshape(*lead, ny, nx))), (*lead, ny, nx))
            where = f" (first in member {nw.members[first[0]]})"
        raise WindError(f"{nw.source}: the levels ({lev[0]:g}..{lev[-1]:g} {nw.level_units}, heights "
                        f"{zmin:.0f}..{zmax:.0f} m) do not bracket {altitude_m:.2f} m MSL in {bad} columns{where}")
    k0 = below[:, None]
    take = lambda a, k: np.take_along_axis(a, k, axis=1)[:, 0]  # noqa: E731
    z0, z1 = take(z, k0), take(z, k0 + 1)
    w = (altitude_m - z0) / (z1 - z0)
    ui = (1 - w) * take(u, k0) + w * take(u, k0 + 1)
    vi = (1 - w) * take(v, k0) + w * take(v, k0 + 1)
    pairs = sorted({(float(lev[a]), float(lev[a + 1])) for a in np.unique(below)})
    pair_txt = ", ".join(f"{a:g}-{b:g}" for a, b in pairs)
    if nw.heights_m is not None:
        how = (f"linear in height between {nw.level_type or nw.level_kind} levels {pair_txt} {nw.level_units} "
               f"via {nw.vertical or 'geopotential height'} (their heights {float(z0.min()):.0f}.."
               f"{float(z1.max()):.0f} m)")
    else:
        how = f"linear in height between levels {pair_txt} {nw.level_units} MSL"
    return out(ui), out(vi), f"{alt_ft:.0f} ft MSL ({altitude_m:.2f} m): {how}"


# the largest regular grid a read produces (points per epoch and level): a continental file at 10 km
# would be ~1e7 points and gigabytes of interpolated values - ask for a region or a coarser grid instead
MAX_GRID_POINTS = 1_000_000


def regular_axes(region_deg, resolution_km: float) -> tuple[np.ndarray, np.ndarray]:
    """Latitude and longitude axes (deg) from the region's south-west corner, ``resolution_km`` apart
    (longitude spacing at the region's middle latitude)."""
    lat0, lat1, lon0, lon1 = region_deg
    dlat = resolution_km / KM_PER_DEG
    dlon = resolution_km / (KM_PER_DEG * np.cos(np.radians(0.5 * (lat0 + lat1))))
    nlat = int(np.floor((lat1 - lat0) / dlat + 1e-9)) + 1
    nlon = int(np.floor((lon1 - lon0) / dlon + 1e-9)) + 1
    if nlat < 2 or nlon < 2:
        raise WindError(f"region {region_deg}: smaller than two {resolution_km:g} km grid cells")
    if nlat * nlon > MAX_GRID_POINTS:
        raise WindError(f"region {lat0:.4g},{lat1:.4g},{lon0:.4g},{lon1:.4g} deg at {resolution_km:g} km is "
                        f"{nlat} x {nlon} grid points (more than {MAX_GRID_POINTS:.0e}): give a smaller region "
                        f"(--region) or a coarser grid (--resolution-km)")
    return lat0 + dlat * np.arange(nlat), lon0 + dlon * np.arange(nlon)


def inner_region_deg(lat2d: np.ndarray, lon2d: np.ndarray) -> tuple[float, float, float, float]:
    """The largest lat/lon box inside a (rows south->north, columns west->east) grid."""
    return (float(np.max(lat2d[0])), float(np.min(lat2d[-1])), float(np.max(lon2d[:, 0])), float(np.min(lon2d[:, -1])))


def region_around(center_deg, half_size_m: float) -> tuple[float, float, float, float]:
    """(lat0, lat1, lon0, lon1) deg of a square of side 2 ``half_size_m`` centred on ``center_deg``."""
    lat, lon = center_deg
    dlat = float(np.degrees(half_size_m / EARTH_RADIUS_M))
    dlon = float(np.degrees(half_size_m / (EARTH_RADIUS_M * np.cos(np.radians(lat)))))
    return (lat - dlat, lat + dlat, lon - dlon, lon + dlon)


def _crop(nw: NativeWind, region_deg, half_size_m: float | None = None
          ) -> tuple[NativeWind, tuple[float, float, float, float]]:
    """The native grid cut to the region plus a margin of two native cells, and the region (checked).
    No region: a square of ``half_size_m`` about the data's centre, or (None) all the data covers."""
    if nw.times_s.size == 0:
        raise WindError(f"{nw.source}: no epochs with u and v (in the time window)")
    inner = inner_region_deg(nw.lat_deg, nw.lon_deg)
    if region_deg is None and half_size_m is not None:
        region_deg = region_around((0.5 * (inner[0] + inner[1]), 0.5 * (inner[2] + inner[3])), half_size_m)
    if region_deg is None:
        region_deg = inner
    lat0, lat1, lon0, lon1 = map(float, region_deg)
    if not (lat0 < lat1 and lon0 < lon1):
        raise WindError(f"region {region_deg}: expected LAT0 < LAT1 and LON0 < LON1 (deg)")
    tol = 1e-6
    if lat0 < inner[0] - tol or lat1 > inner[1] + tol or lon0 < inner[2] - tol or lon1 > inner[3] + tol:
        raise WindError(f"{nw.source}: region {lat0:g},{lat1:g},{lon0:g},{lon1:g} deg is not covered by the data "
                        f"(covered: {inner[0]:.4f},{inner[1]:.4f},{inner[2]:.4f},{inner[3]:.4f})")
    margin = 2.5 * max(np.nanmax(np.abs(np.diff(nw.lat_deg, axis=0))), np.nanmax(np.abs(np.diff(nw.lon_deg, axis=1))))
    inside = ((nw.lat_deg >= lat0 - margin) & (nw.lat_deg <= lat1 + margin)
              & (nw.lon_deg >= lon0 - margin) & (nw.lon_deg <= lon1 + margin))
    rows, cols = np.nonzero(inside.any(axis=1))[0], np.nonzero(inside.any(axis=0))[0]
    rs, cs = slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1)
    sub = lambda a: a[..., rs, cs]  # noqa: E731
    return (replace(nw, lat_deg=nw.lat_deg[rs, cs], lon_deg=nw.lon_deg[rs, cs], u=sub(nw.u), v=sub(nw.v),
                    heights_m=None if nw.heights_m is None else sub(nw.heights_m)), (lat0, lat1, lon0, lon1))


def _to_earth(nw: NativeWind, u, v) -> tuple[np.ndarray, np.ndarray, str]:
    """Earth-relative u, v (..., y, x) of the cropped grid's winds, and how."""
    if not nw.grid_relative:
        return u, v, "earth-relative u/v in the file"
    if nw.projection is None or nw.projection.is_latlon:
        raise WindError(f"{nw.source}: grid-relative u/v on a {nw.grid_name} grid without its projection")
    gamma = nw.projection.convergence_deg(nw.lat_deg, nw.lon_deg)
    if not np.all(np.isfinite(gamma)):
        raise WindError(f"{nw.source}: the {nw.projection.describe()} projection is undefined at some grid points")
    ue, vn = grid_to_earth(u, v, np.radians(gamma))
    return ue, vn, (f"grid-relative u/v rotated to earth-relative ({nw.projection.kind}, meridian convergence "
                    f"{gamma.min():.2f}..{gamma.max():.2f} deg from PROJ)")


def _resample(nw: NativeWind, region, resolution_km: float, *fields):
    """Each field (..., y, x) of the cropped grid linearly interpolated onto the regular axes of ``region``
    (on one Delaunay triangulation of the native points in a local equirectangular plane, so that triangles
    are not stretched by the longitude convergence). Returns (lat axis, lon axis, fields (..., lat, lon))."""
    lat0, lat1, lon0, lon1 = region
    lat_ax, lon_ax = regular_axes(region, resolution_km)
    c = np.cos(np.radians(0.5 * (lat0 + lat1)))
    tri = Delaunay(np.column_stack([nw.lon_deg.ravel() * c, nw.lat_deg.ravel()]))
    qlat, qlon = np.meshgrid(lat_ax, lon_ax, indexing="ij")
    q = np.column_stack([qlon.ravel() * c, qlat.ravel()])
    out = []
    for f in fields:
        lead = f.shape[:-2]
        vals = f.reshape(-1, f.shape[-2] * f.shape[-1]).T            # (points, n)
        r = LinearNDInterpolator(tri, vals)(q)                       # (queries, n)
        if not np.all(np.isfinite(r)):
            where = ""
            if nw.members and len(lead) >= 1 and lead[0] == len(nw.members):
                bad = ~np.isfinite(r).all(axis=0).reshape(lead)
                where = f" (member {nw.members[int(np.argwhere(bad)[0][0])]})"
            raise WindError(f"{nw.source}: missing values inside the region {lat0:g},{lat1:g},{lon0:g},{lon1:g}"
                            f"{where}")
        out.append(np.moveaxis(r.reshape(lat_ax.size, lon_ax.size, -1), -1, 0).reshape(*lead, lat_ax.size, lon_ax.size))
    return lat_ax, lon_ax, out


def _notes(nw: NativeWind, rotation: str, resolution_km: float) -> dict:
    notes = {"rotation": rotation, "native_grid": f"{nw.grid_name} {nw.lat_deg.shape[0]}x{nw.lat_deg.shape[1]}",
             "resolution_km": resolution_km, "vertical": nw.vertical or nw.level_kind}
    if nw.notes:
        notes["reader"] = nw.notes
    return notes


def finish(nw: NativeWind, region_deg=None, altitude_m: float = CRUISE_ALTITUDE_M,
           resolution_km: float = 10.0) -> WindData:
    """Cruise level, earth-relative, cropped, resampled: the :class:`WindData` of a :class:`NativeWind`.
    WindData holds one field: of an ensemble, the control (the lowest member number), said in the notes
    (:func:`finish_levels` keeps every member)."""
    if nw.members:
        k = int(np.argmin(nw.members))
        note = f"ensemble member {nw.members[k]} of {len(nw.members)} (WindData holds one member)"
        nw = replace(nw.select_member(k), notes="; ".join(x for x in (nw.notes, note) if x))
    nw_c, region = _crop(nw, region_deg)
    regular_axes(region, resolution_km)      # refuse an oversized grid before any heavy work
    u, v, level = to_altitude(nw_c, altitude_m)
    u, v, rotation = _to_earth(nw_c, u, v)
    lat_ax, lon_ax, (wn, we) = _resample(nw_c, region, resolution_km, v, u)
    return WindData(source=nw.source, level=level, times_s=np.asarray(nw.times_s, float), lat_deg=lat_ax,
                    lon_deg=lon_ax, wind_north_mps=wn, wind_east_mps=we, notes=_notes(nw, rotation, resolution_km))


@dataclass(frozen=True, eq=False)
class WindLevels:
    """Winds at several heights MSL on a regular lat/lon grid: ``wind_*_mps`` of shape
    (time, level, lat, lon), m/s toward north/east (earth-relative); ``altitudes_m`` ascending, m MSL;
    ``times_s`` UNIX s; ``level`` one line saying how the heights were obtained. An ensemble: ``members``
    names the member numbers and the arrays are (member, time, level, lat, lon)."""

    source: str
    level: str
    times_s: np.ndarray
    altitudes_m: np.ndarray
    lat_deg: np.ndarray
    lon_deg: np.ndarray
    wind_north_mps: np.ndarray
    wind_east_mps: np.ndarray
    notes: dict = field(default_factory=dict)
    members: tuple = ()

    def _grid(self, wn: np.ndarray, we: np.ndarray, name: str) -> GridWind:
        multi = self.altitudes_m.size > 1
        if not multi:
            wn, we = wn[:, 0], we[:, 0]
        several = self.times_s.size > 1
        return GridWind(self.lat_deg, self.lon_deg, wn if several else wn[0], we if several else we[0],
                        times_s=self.times_s if several else None,
                        valid_time_s=None if several else float(self.times_s[0]), name=name,
                        levels_m=self.altitudes_m if multi else None)

    def grid_wind(self, name: str | None = None) -> GridWind:
        """One :class:`GridWind` of every epoch (regular times) and height: multi-level with more than one
        height, time-varying with more than one epoch (else valid at its one epoch). An ensemble raises
        WindError (:meth:`wind` keeps its members)."""
        if self.members:
            raise WindError(f"{self.source}: an ensemble of {len(self.members)} members is not one GridWind; "
                            f"WindLevels.wind() gives the EnsembleWind")
        return self._grid(self.wind_north_mps, self.wind_east_mps, name or self.source)

    def wind(self, name: str | None = None):
        """:meth:`grid_wind`, or for an ensemble the :class:`~evtol_wind_planner.ensemble.EnsembleWind` of
        one such GridWind per member (named ``<name> member <number>``)."""
        if not self.members:
            return self.grid_wind(name)
        from ..ensemble import EnsembleWind

        name = name or self.source
        return EnsembleWind(tuple(self._grid(self.wind_north_mps[k], self.wind_east_mps[k], f"{name} member {n}")
                                  for k, n in enumerate(self.members)), self.members, name=name)


def default_levels_m(nw: NativeWind) -> np.ndarray:
    """The native levels' mean heights (m MSL) that every column and epoch (and member) brackets."""
    z = (np.broadcast_to(nw.level_values[:, None, None].astype(float), nw.u.shape)
         if nw.heights_m is None else nw.heights_m)
    lo, hi = float(np.nanmax(np.nanmin(z, axis=-3))), float(np.nanmin(np.nanmax(z, axis=-3)))
    mean = np.sort(np.nanmean(np.moveaxis(z, -3, 0).reshape(z.shape[-3], -1), axis=1))
    return mean[(mean >= lo) & (mean <= hi)]


def native_heights_m(nw: NativeWind) -> np.ndarray:
    """One height (m MSL, ascending) per native level, inside the range every column and epoch (and member)
    brackets: the level's mean height, the lowest and the highest levels' moved in to that range's ends (their
    mean heights are outside it wherever the level's height varies: :func:`default_levels_m` drops them)."""
    z = (np.broadcast_to(nw.level_values[:, None, None].astype(float), nw.u.shape)
         if nw.heights_m is None else nw.heights_m)
    lo, hi = float(np.nanmax(np.nanmin(z, axis=-3))), float(np.nanmin(np.nanmax(z, axis=-3)))
    if not lo <= hi:
        return np.zeros(0)
    mean = np.nanmean(np.moveaxis(z, -3, 0).reshape(z.shape[-3], -1), axis=1)
    return _merged(np.clip(mean, lo, hi))


def levels_over(native_m, lo_m: float, hi_m: float) -> np.ndarray:
    """The heights of ``native_m`` (m MSL, ascending: :func:`native_heights_m`) inside [``lo_m``, ``hi_m``]
    and the nearest one beyond each end, where the file has one (``lo_m`` may be -inf, ``hi_m`` inf).

    The margin of one native level each side: a field read this way is linear in height between the file's
    own levels at every height of [lo_m, hi_m] - the ends included; without the level beyond an end, the wind
    between the last level inside and that end would be held at the last level (``GridWind.at_altitude``
    holds beyond its levels). One level is enough (linear interpolation needs the two that bracket)."""
    z = np.asarray(native_m, float).ravel()
    below, above = z[z < lo_m], z[z > hi_m]
    inside = z[(z >= lo_m) & (z <= hi_m)]
    return np.concatenate([below[-1:], inside, above[:1]])


def _merged(heights_m, tol_m: float = 1e-3) -> np.ndarray:
    """Ascending heights with any within ``tol_m`` of the one before dropped (a millimetre: the same level)."""
    z = np.sort(np.asarray(heights_m, float).ravel())
    return z[np.concatenate([[True], np.diff(z) > tol_m])] if z.size else z


def finish_levels(nw: NativeWind, region_deg=None, levels_m=None, resolution_km: float = 10.0,
                  half_size_m: float | None = None, span_m: tuple[float, float] | None = None) -> WindLevels:
    """Every epoch at ``levels_m`` (m MSL; default :func:`default_levels_m` of the cropped grid),
    earth-relative, cropped (no region: ``half_size_m`` about the data's centre, or all of it) and
    resampled: the :class:`WindLevels` of a :class:`NativeWind`.

    ``span_m`` = (lowest, highest) height a flight meets (m MSL; -inf / inf: open): the file's own levels
    over it and one beyond each end (:func:`levels_over`), together with those of ``levels_m`` that every
    column brackets (read exactly there, per column: e.g. the cruise altitude); a file with no level of its
    own inside its columns' common range is read at ``levels_m`` alone (their errors as without a span)."""
    nw_c, region = _crop(nw, region_deg, half_size_m)
    regular_axes(region, resolution_km)
    if span_m is not None:
        lo, hi = (float(v) for v in span_m)
        if math.isnan(lo) or math.isnan(hi) or lo > hi:
            raise WindError(f"{nw.source}: span_m {span_m!r}: expected (lowest, highest) heights m MSL, lowest "
                            f"<= highest")
        native = native_heights_m(nw_c)
        extra = [] if levels_m is None else [float(z) for z in np.ravel(levels_m)
                                             if native.size and native[0] <= z <= native[-1]]
        over = _merged(np.concatenate([levels_over(native, lo, hi), extra]))
        if over.size:
            levels_m = over
    alts = default_levels_m(nw_c) if levels_m is None else np.asarray(levels_m, float).ravel()
    if alts.size == 0 or not np.all(np.isfinite(alts)) or np.any(np.diff(alts) <= 0):
        raise WindError(f"{nw.source}: levels_m {levels_m if levels_m is not None else list(alts)}: expected "
                        f"finite heights (m MSL), ascending, at least one")
    pairs = [to_altitude(nw_c, float(a)) for a in alts]
    u = np.stack([p[0] for p in pairs], axis=-3)                    # ([member,] time, level, y, x)
    v = np.stack([p[1] for p in pairs], axis=-3)
    u, v, rotation = _to_earth(nw_c, u, v)
    lat_ax, lon_ax, (wn, we) = _resample(nw_c, region, resolution_km, v, u)
    level = (f"{alts.size} heights {alts[0]:.0f}..{alts[-1]:.0f} m MSL, linear in height between "
             f"{nw.level_type or nw.level_kind} levels {nw.level_values.min():g}..{nw.level_values.max():g} "
             f"{nw.level_units} via {nw.vertical or 'their heights'}")
    return WindLevels(source=nw.source, level=level, times_s=np.asarray(nw.times_s, float), altitudes_m=alts,
                      lat_deg=lat_ax, lon_deg=lon_ax, wind_north_mps=wn, wind_east_mps=we,
                      notes=_notes(nw, rotation, resolution_km), members=tuple(nw.members))
