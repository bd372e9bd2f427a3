"""Readers: GRIB2 (eccodes, as NCEP's Rapid Refresh files) and NetCDF (xarray, CF conventions).

``read_wind(source, ...)`` detects the format from the first bytes and returns a :class:`.data.WindData` at
1600 ft MSL on a regular lat/lon grid. Every unreadable or unsuitable file raises
:class:`~evtol_wind_planner.wind.WindError` whose one-line message names the file and what is missing.

``read_wind_levels(path, region_deg, levels_m, ...)`` returns every epoch at several heights MSL
(:class:`.data.WindLevels`, arrays (time, level, lat, lon)).

GRIB (editions 1 and 2): messages ``u`` / ``v`` (paramId 131 / 132; and ``gh`` geopotential height 156, or
``z`` geopotential 129, for isobaric levels) on ``isobaricInhPa`` / ``isobaricInPa`` / ``heightAboveSea``
levels. Without gh on isobaric levels the heights are the ISA pressure altitudes (:mod:`.isa`), said in the
``level`` description. Grids ``regular_ll``, ``regular_gg``, ``lambert``, ``polar_stereographic`` and
``mercator`` (the projection from the grid description through pyproj, :mod:`.projection`; grid-relative
u/v, ``uvRelativeToGrid = 1``, rotated by the meridian convergence); spherical harmonics, reduced and
unstructured grids are refused with one line.

Ensembles (issue 21): GRIB messages of several member numbers (``number``, i.e. ``perturbationNumber`` of
product definition template 1 "individual ensemble forecast", control 0) and NetCDF variables with a
``member`` / ``realization`` / ``number`` dimension (or a coordinate of standard_name ``realization``) are
read with a member axis, every member through the same levels, rotation, crop and resampling;
:func:`read_wind_levels` and :func:`~.forecast.read_forecast` keep every member (:class:`.data.WindLevels`
``members``, an :class:`~evtol_wind_planner.ensemble.EnsembleWind`), :func:`read_wind` (one field, for the
analyses) the control, said in the notes. A file of one member reads as it always did, without the axis.

Sources: every reader takes one path, or for an ensemble written one file per member (GEFS ``gep01``...,
ECMWF ``pf``/``cf`` files) a list of paths, a directory (its GRIB/NetCDF files by name, other files such
as ``.idx`` skipped) or a glob pattern (``"gefs/*.grib2"``): :func:`source_paths`. The members of several
files must differ in member number and share grid, epochs, levels and height source; a file or member
that does not is refused naming the member, its file and what differs.

NetCDF: u/v found by CF ``standard_name`` (``eastward_wind``/``northward_wind`` earth-relative,
``x_wind``/``y_wind`` grid-relative) or by name (u, v, ugrd, vgrd; then a ``uvRelativeToGrid`` attribute
decides, default earth-relative on lat/lon grids); vertical coordinate in hPa/Pa (with geopotential height
``gh``/``z``/``hgt``) or in m above mean sea level (``standard_name: altitude``); 1-D or 2-D
latitude/longitude; a CF ``grid_mapping`` (any that ``pyproj.CRS.from_cf`` reads: Lambert conformal,
polar stereographic, Mercator, ...) for projected grids. Without gh on pressure levels: ISA, as for GRIB.
"""

from __future__ import annotations

import calendar
import glob
import os

import numpy as np

from ..wind import WindError
from .data import (CRUISE_ALTITUDE_M, NativeWind, WindData, WindLevels, finish, finish_levels, iso_utc,
                   stack_members)
from .isa import pressure_altitude_m
from .projection import from_cf, from_grib, grid_spacing_error

G0 = 9.80665  # m/s^2, standard gravity: geopotential (m^2/s^2) -> geopotential height (m)

__all__ = ["read_wind", "read_wind_levels", "read_native", "read_grib", "read_netcdf", "detect_format",
           "source_paths"]


_GRIB_SEARCH_BYTES = 1024   # a WMO abbreviated heading before the first message is ~20-40 bytes


def detect_format(path) -> str:
    path = os.fspath(path)
    try:
        with open(path, "rb") as fh:
            head = fh.read(_GRIB_SEARCH_BYTES)
    except OSError as exc:
        raise WindError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    if b"GRIB" in head:     # at the start, or after a WMO bulletin header (eccodes skips such bytes)
        return "grib"
    if head[:4] == b"\x89HDF" or head[:3] == b"CDF":
        return "netcdf"
    raise WindError(f"{path}: not a GRIB2 or NetCDF file (first bytes {head[:4]!r})")


def _is_weather_file(path: str) -> bool:
    try:
        detect_format(path)
    except WindError:
        return False
    return True


def source_paths(source) -> list[str]:
    """The files of a wind source: a path; a directory (its GRIB/NetCDF files, sorted by name; files that
    are neither, such as ``.idx`` indexes, skipped); a glob pattern matching no existing file name; or a
    list/tuple of those (an ensemble written one file per member)."""
    if isinstance(source, (list, tuple)):
        if not source:
            raise WindError("wind source: an empty list of files")
        return [p for s in source for p in source_paths(s)]
    path = os.fspath(source)
    if os.path.isdir(path):
        files = [os.path.join(path, n) for n in sorted(os.listdir(path))
                 if not n.startswith(".") and os.path.isfile(os.path.join(path, n))]
        found = [f for f in files if _is_weather_file(f)]
        if not found:
            raise WindError(f"{path}: a directory with no GRIB2 or NetCDF file ({len(files)} other files)")
        return found
    if not os.path.exists(path) and any(c in path for c in "*?["):
        found = sorted(f for f in glob.glob(path) if os.path.isfile(f))
        if not found:
            raise WindError(f"{path}: no file matches this pattern")
        return found
    return [path]


def _source_name(source, paths) -> str:
    if len(paths) == 1:
        return paths[0]
    if isinstance(source, (list, tuple)):
        return f"{paths[0]} and {len(paths) - 1} more files"
    return os.fspath(source)


def _read_members(path, start_s, end_s) -> NativeWind:
    """One file with a member axis (an ensemble of one when the file has one member)."""
    return (_grib_members if detect_format(path) == "grib" else _netcdf_members)(path, start_s, end_s)


def read_native(source, start_s: float | None = None, end_s: float | None = None) -> NativeWind:
    """The native grid of a file (or of one file per member, :func:`source_paths`): an ensemble with a
    member axis, one member without."""
    paths = source_paths(source)
    parts = [_read_members(p, start_s, end_s) for p in paths]
    nw = parts[0] if len(parts) == 1 else stack_members(parts, _source_name(source, paths))
    if len(nw.members) > 1:
        note = f"ensemble of {len(nw.members)} members ({_numbers_text(nw.members)})"
        if len(parts) > 1:
            note += f" from {len(parts)} files"
        nw.notes = "; ".join(x for x in (note, nw.notes) if x)
    return nw.without_single_member()


def _numbers_text(numbers) -> str:
    n = list(numbers)
    run = n == list(range(n[0], n[0] + len(n)))
    return f"numbers {n[0]}..{n[-1]}" if run and len(n) > 2 else "numbers " + ", ".join(map(str, n))


def read_wind(path, region_deg=None, start_s: float | None = None, end_s: float | None = None,
              altitude_m: float = CRUISE_ALTITUDE_M, resolution_km: float = 10.0) -> WindData:
    """Winds of a GRIB2 or NetCDF file at ``altitude_m`` MSL, earth-relative, on a regular lat/lon grid
    ``resolution_km`` apart over ``region_deg`` = (lat0, lat1, lon0, lon1) (default: all the data covers),
    for the epochs in [start_s, end_s] (UNIX s, inclusive; default all). Of an ensemble: the control (the
    lowest member number), said in ``notes["reader"]``; :func:`read_wind_levels` keeps every member."""
    return finish(read_native(path, start_s, end_s), region_deg, altitude_m, resolution_km)


def read_wind_levels(path, region_deg=None, levels_m=None, start_s: float | None = None,
                     end_s: float | None = None, resolution_km: float = 10.0,
                     half_size_m: float | None = None, span_m: tuple[float, float] | None = None) -> WindLevels:
    """Every epoch in [start_s, end_s] of a GRIB2/NetCDF file at the heights ``levels_m`` (m MSL, ascending;
    default: the file's own levels whose mean height lies where every column brackets it), earth-relative,
    on a regular lat/lon grid ``resolution_km`` apart over ``region_deg`` = (lat0, lat1, lon0, lon1) deg
    (default: a square of ``half_size_m`` about the data's centre, or all the data covers). Arrays (time,
    level, lat, lon) in :class:`.data.WindLevels` - (member, time, level, lat, lon) for an ensemble, with
    ``members`` its member numbers; :meth:`~.data.WindLevels.wind` makes it a GridWind (an EnsembleWind).
    ``path``: a file, or one file per member (:func:`source_paths`). ``span_m``: the file's own levels over
    (lowest, highest) m MSL and one beyond each end, with ``levels_m`` among them (:func:`.data.finish_levels`)."""
    return finish_levels(read_native(path, start_s, end_s), region_deg, levels_m, resolution_km, half_size_m,
                         span_m)


def _in_window(t, start_s, end_s) -> bool:
    return (start_s is None or t >= start_s - 1e-6) and (end_s is None or t <= end_s + 1e-6)


def _orient(lat, lon, *arrays):
    """Rows south->north and columns west->east; the same reordering applied to ``arrays`` (last two axes).

    On a lat/lon grid (one longitude per column) the columns are sorted by longitude in [-180, 180), so a
    global 0..360 grid starts at -180; a meridian given twice (0 and 360 deg) is kept once."""
    flip_r = lat[-1].mean() < lat[0].mean()
    if np.allclose(lon, lon[:1], atol=1e-9):
        order = np.argsort(lon[0], kind="stable")
        keep = np.concatenate([[True], np.diff(lon[0][order]) > 1e-9])
        cols = order[keep]
    else:
        cols = slice(None, None, -1) if lon[:, -1].mean() < lon[:, 0].mean() else slice(None)

    def f(a):
        a = a[..., cols]
        return np.ascontiguousarray(a[..., ::-1, :] if flip_r else a)
    return (f(lat), f(lon), *(f(a) for a in arrays))


def _wrap_lon(lon):
    return (np.asarray(lon, float) + 180.0) % 360.0 - 180.0


# -- GRIB2 -------------------------------------------------------------------------------------------------
_LEVELS = {"isobaricInhPa": ("isobaric", "hPa"), "isobaricInPa": ("isobaric", "Pa"),
           "heightAboveSea": ("height_msl", "m")}
# what the readers look for, by GRIB shortName, with the paramId (ECMWF/WMO) named in errors
_WANTED = {"u": "u-wind (u / 131 / eastward or grid-x component)",
           "v": "v-wind (v / 132 / northward or grid-y component)",
           "gh": "geopotential height (gh / 156)", "z": "geopotential (z / 129)"}
_WIND_PARAMS = {131: "u", 132: "v", 156: "gh", 129: "z"}


class _Message:
    """Key access of one eccodes handle: ``get(key)`` -> value, or None when the key is not defined."""

    def __init__(self, ec, h, path):
        self.ec, self.h, self.path = ec, h, path

    def get(self, key):
        ec = self.ec
        if not ec.codes_is_defined(self.h, key):
            return None
        try:
            return ec.codes_get(self.h, key)
        except ec.GribInternalError as exc:
            raise WindError(f"{self.path}: GRIB key {key} cannot be read ({exc})") from None

    def need(self, key):
        v = self.get(key)
        if v is None:
            raise WindError(f"{self.path}: GRIB key {key} missing in a {self.get('shortName')} message "
                            f"(gridType {self.get('gridType')})")
        return v


def _inventory(seen) -> str:
    """'u, t on isobaricInhPa; 10u, 10v on heightAboveGround' of {(shortName, typeOfLevel)}."""
    by_level: dict = {}
    for short, tol in sorted(seen):
        by_level.setdefault(tol, []).append(short)
    return "; ".join(f"{', '.join(v)} on {k}" for k, v in by_level.items()) or "no GRIB messages"


def _grib_grid(msg: _Message) -> dict:
    """Grid of a message: its projection, shape, latitudes/longitudes (ny, nx) in [-180, 180)."""
    ec, h = msg.ec, msg.h
    gtype = str(msg.get("gridType"))
    try:
        proj = from_grib(msg.get)
    except WindError as exc:
        raise type(exc)(f"{msg.path}: {exc}") from None
    nx = msg.get("Ni") or msg.get("Nx")
    ny = msg.get("Nj") or msg.get("Ny")
    if not nx or not ny or int(nx) * int(ny) != int(msg.need("numberOfPoints")):
        raise WindError(f"{msg.path}: gridType {gtype}: Ni x Nj ({nx} x {ny}) does not match numberOfPoints "
                        f"{msg.get('numberOfPoints')}")
    nx, ny = int(nx), int(ny)
    lat = ec.codes_get_array(h, "latitudes").astype(float)
    lon = _wrap_lon(ec.codes_get_array(h, "longitudes"))
    consecutive = bool(msg.get("jPointsAreConsecutive"))
    g = {"gridType": gtype, "ny": ny, "nx": nx, "consecutive": consecutive, "projection": proj,
         "md5": msg.get("md5GridSection"), "lat": _shape(lat, ny, nx, consecutive),
         "lon": _shape(lon, ny, nx, consecutive)}
    if not proj.is_latlon:
        dx, dy = msg.get("DxInMetres"), msg.get("DyInMetres")
        if dx and dy:
            err = grid_spacing_error(proj, g["lat"], g["lon"], float(dx), float(dy))
            if err > 1e-3:
                raise WindError(f"{msg.path}: the {proj.describe()} projection does not reproduce the grid's points "
                                f"(spacing off by {100 * err:.2g} % of Dx/Dy)")
    return g


def _shape(a, ny, nx, consecutive):
    return a.reshape(nx, ny).T if consecutive else a.reshape(ny, nx)


def read_grib(path, start_s=None, end_s=None) -> NativeWind:
    """One GRIB file: a member axis when it holds several member numbers."""
    return _grib_members(path, start_s, end_s).without_single_member()


def _grib_members(path, start_s=None, end_s=None) -> NativeWind:
    import eccodes as ec

    path = os.fspath(path)
    fields: dict[tuple, np.ndarray] = {}   # (shortName, typeOfLevel, level, time, member) -> values (ny, nx)
    seen: set = set()            # (shortName, typeOfLevel) of every message, for the errors
    members: dict = {}           # member number -> numberOfForecastsInEnsemble (None: not said)
    # NCEP packs u and v as two fields of one GRIB2 message: read every field as its own message
    ec.codes_grib_multi_support_on()
    try:
        grid = _scan_grib(ec, path, start_s, end_s, fields, seen, members)
    finally:
        ec.codes_grib_multi_support_off()
    numbers = sorted(members)
    if len(numbers) <= 1:
        nw = _assemble_grib(path, start_s, end_s, {k[:4]: v for k, v in fields.items()}, seen, grid)
        return nw.with_member_axis(numbers[0] if numbers else 0)
    # an ensemble: each member assembled alone (the same rules), then stacked with every difference named
    parts = [_assemble_grib(path, start_s, end_s, {k[:4]: v for k, v in fields.items() if k[4] == m}, seen, grid,
                            member=m).with_member_axis(m) for m in numbers]
    nw = stack_members(parts, path)
    sizes = sorted({n for n in members.values() if n})
    if sizes:
        nw.notes = "; ".join(x for x in (nw.notes, f"numberOfForecastsInEnsemble {'/'.join(map(str, sizes))}") if x)
    return nw


def _scan_grib(ec, path, start_s, end_s, fields, seen, members):
    """Every u/v/gh/z message on a supported level type into ``fields``; returns the first one's grid.
    ``members``: every member number seen (GRIB ``number``; 0 when the message has none) -> the
    ensemble's size (``numberOfForecastsInEnsemble``) or None."""
    grid = None
    with open(path, "rb") as fh:
        while True:
            try:
                h = ec.codes_grib_new_from_file(fh)
            except Exception as exc:  # noqa: BLE001 - eccodes raises its own hierarchy
                raise WindError(f"{path}: corrupt GRIB message ({exc})") from None
            if h is None:
                break
            msg = _Message(ec, h, path)
            try:
                short, tol = str(msg.get("shortName")), str(msg.get("typeOfLevel"))
                seen.add((short, tol))
                pid = msg.get("paramId")
                short = _WIND_PARAMS.get(int(pid), short) if pid is not None else short
                if short not in _WANTED or tol not in _LEVELS:
                    continue
                date, hhmm = int(msg.need("validityDate")), int(msg.need("validityTime"))
                t = float(calendar.timegm((date // 10000, date // 100 % 100, date % 100,
                                           hhmm // 100, hhmm % 100, 0)))
                if not _in_window(t, start_s, end_s):
                    continue
                number = msg.get("number")
                member = int(number or 0)
                members.setdefault(member, msg.get("numberOfForecastsInEnsemble"))
                level = float(msg.need("level"))
                if grid is None:
                    grid = _grib_grid(msg)
                    grid["first"] = (short, member)
                elif (msg.get("gridType") != grid["gridType"] or msg.get("md5GridSection") != grid["md5"]
                      or int(msg.need("numberOfPoints")) != grid["ny"] * grid["nx"]):
                    who = f" of member {member}" if number is not None else ""
                    first = f"the first {grid['first'][0]}'s" + (f" (member {grid['first'][1]})" if len(members) > 1
                                                                 or number is not None else "")
                    raise WindError(f"{path}: {short} messages on different grids: {short}{who} on "
                                    f"{msg.get('gridType')} {msg.get('numberOfPoints')} points vs {first} "
                                    f"{grid['gridType']} {grid['ny'] * grid['nx']}; the readers take one grid per "
                                    f"file")
                if short in ("u", "v"):
                    grid.setdefault("uvrel", set()).add(int(msg.get("uvRelativeToGrid") or 0))
                vals = ec.codes_get_values(h).astype(float)
                if msg.get("bitmapPresent"):
                    vals[vals == float(msg.need("missingValue"))] = np.nan
                if short == "z":
                    short, vals = "gh", vals / G0
                key = (short, tol, level, t, member)
                if key in fields:
                    raise WindError(f"{path}: two {short} messages for {tol} {level:g} at {iso_utc(t)} "
                                    f"(member {member}); expected one per level and epoch")
                fields[key] = _shape(vals, grid["ny"], grid["nx"], grid["consecutive"])
            finally:
                ec.codes_release(h)
    return grid


def _assemble_grib(path, start_s, end_s, fields, seen, grid, member: int | None = None) -> NativeWind:
    """One field of ``fields`` ((shortName, typeOfLevel, level, time) -> values); ``member``: the member
    number these are of, in an ensemble (named in the errors)."""
    window = " in the time window" if start_s is not None or end_s is not None else ""
    notes = []
    where = path if member is None else f"{path}: member {member}"
    have = {k[0] for k in fields}
    if not have & {"u", "v"}:
        raise WindError(f"{where}: no wind: neither {_WANTED['u']} nor {_WANTED['v']} on isobaric or "
                        f"heightAboveSea levels{window} (found: {_inventory(seen)})")
    for a, b in (("u", "v"), ("v", "u")):
        if a not in have:
            tols = sorted({k[1] for k in fields if k[0] == b})
            raise WindError(f"{where}: {_WANTED[a]} missing{window}: {b} on {', '.join(tols)} but no {a} "
                            f"(found: {_inventory(seen)})")
    # the level type with the most u messages
    tol = max(sorted({k[1] for k in fields if k[0] == "u"}), key=lambda s: sum(k[1] == s and k[0] == "u" for k in fields))
    kind, units = _LEVELS[tol]
    times = sorted({k[3] for k in fields if k[1] == tol and k[0] == "u"})
    u_levels = sorted({k[2] for k in fields if k[1] == tol and k[0] == "u"})
    levels = [lv for lv in u_levels if all((s, tol, lv, t) in fields for s in ("u", "v") for t in times)]
    if not levels:
        v_levels = sorted({k[2] for k in fields if k[1] == tol and k[0] == "v"})
        raise WindError(f"{where}: no {tol} level has both u and v at every epoch{window} (u at "
                        f"{_fmt_levels(u_levels)}, v at {_fmt_levels(v_levels)} {units}; {len(times)} epochs)")
    if len(levels) < len(u_levels):
        notes.append(f"u without v at every epoch skipped at {_fmt_levels(sorted(set(u_levels) - set(levels)))} {units}")
    stack = lambda s: np.array([[fields[(s, tol, lv, t)] for lv in levels] for t in times])  # noqa: E731
    u, v = stack("u"), stack("v")
    z, vertical = None, "heights MSL"
    if kind == "isobaric":
        if all(("gh", tol, lv, t) in fields for lv in levels for t in times):
            z, vertical = stack("gh"), "geopotential height (gh)"
        else:
            n_gh = sum(("gh", tol, lv, t) in fields for lv in levels for t in times)
            z = _isa_heights(levels, units, u.shape)
            vertical = ("ISA pressure altitude (no gh)" if n_gh == 0 else
                        f"ISA pressure altitude (gh on {n_gh} of {len(levels) * len(times)} level-epochs only)")
    uvrel = grid.get("uvrel", {0})
    if len(uvrel) > 1:
        raise WindError(f"{path}: u/v messages disagree on uvRelativeToGrid ({sorted(uvrel)})")
    proj = grid["projection"]
    rel = bool(next(iter(uvrel))) and not proj.is_latlon
    lat, lon, u, v, *zz = _orient(grid["lat"], grid["lon"], u, v, *([z] if z is not None else []))
    return NativeWind(path, np.array(times), lat, lon, kind, np.array(levels), units, u, v,
                      zz[0] if zz else None, rel, proj, grid["gridType"], vertical=vertical, level_type=tol,
                      notes="; ".join(notes))


def _fmt_levels(levels) -> str:
    return ", ".join(f"{lv:g}" for lv in levels) or "none"


def _isa_heights(levels, units, shape) -> np.ndarray:
    """Heights (m) of isobaric ``levels`` (``units`` hPa or Pa) from ISA pressure altitude, broadcast to ``shape``."""
    p_Pa = np.asarray(levels, float) * (100.0 if units in ("hPa", "mbar", "millibar") else 1.0)
    try:
        z = pressure_altitude_m(p_Pa)
    except ValueError as exc:
        raise WindError(f"isobaric levels {_fmt_levels(levels)} {units}: {exc}") from None
    return np.broadcast_to(np.asarray(z)[None, :, None, None], shape).copy()


# -- NetCDF ------------------------------------------------------------------------------------------------
_U_NAMES = ("u", "U", "ugrd", "UGRD", "u_wind", "uwnd")
_V_NAMES = ("v", "V", "vgrd", "VGRD", "v_wind", "vwnd")
_Z_NAMES = ("gh", "z", "hgt", "HGT", "geopotential_height", "zg")


def _find(ds, std_names, names):
    for name, var in ds.data_vars.items():
        if var.attrs.get("standard_name") in std_names:
            return name, var.attrs["standard_name"]
    for n in names:
        if n in ds.data_vars:
            return n, None
    return None, None


def _one_line(exc) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


_NC_U = "u-wind (standard_name eastward_wind / x_wind, or a variable u, ugrd, uwnd)"
_NC_V = "v-wind (standard_name northward_wind / y_wind, or a variable v, vgrd, vwnd)"


_MEMBER_DIMS = ("member", "realization", "number")


def _member_dim(ds, dims):
    """The ensemble dimension among ``dims``: named member / realization / number, or whose coordinate has
    standard_name realization; None."""
    for d in dims:
        if d in _MEMBER_DIMS or (d in ds.variables and ds[d].attrs.get("standard_name") == "realization"):
            return d
    return None


def _member_numbers(path, ds, mdim, n) -> tuple:
    if mdim not in ds.variables:
        return tuple(range(n))         # a dimension without a coordinate: the members by position
    vals = np.asarray(ds[mdim].values)
    if vals.dtype.kind not in "iuf" or not np.all(np.isfinite(vals)) or np.any(vals != np.round(vals)) \
            or np.any(vals < 0):
        raise WindError(f"{path}: member coordinate {mdim!r} {vals.tolist()!r}: expected integer member numbers >= 0")
    if len(set(vals.tolist())) != vals.size:
        raise WindError(f"{path}: member coordinate {mdim!r} {vals.tolist()!r} repeats a member number")
    return tuple(int(x) for x in vals)


def _scalar_member(path, ds) -> int:
    """The member number of a file of one member: a scalar member / realization / number coordinate
    (as cfgrib writes), else 0."""
    for c in _MEMBER_DIMS:
        if c in ds.coords and ds[c].ndim == 0:
            return _check_number(path, c, ds[c].values)
    return 0


def _check_number(path, name, value) -> int:
    v = float(value)
    if not np.isfinite(v) or v != round(v) or v < 0:
        raise WindError(f"{path}: member coordinate {name!r} {value!r}: expected an integer member number >= 0")
    return int(v)


def read_netcdf(path, start_s=None, end_s=None) -> NativeWind:
    """One NetCDF file: a member axis when a variable has a member dimension of several members."""
    return _netcdf_members(path, start_s, end_s).without_single_member()


def _netcdf_members(path, start_s=None, end_s=None) -> NativeWind:
    import xarray as xr

    path = os.fspath(path)
    try:
        ds = xr.open_dataset(path)
    except Exception as exc:  # noqa: BLE001 - netCDF4/h5py raise many kinds
        raise WindError(f"{path}: cannot be opened as NetCDF ({_one_line(exc)})") from None
    with ds:
        un, ustd = _find(ds, ("eastward_wind", "x_wind", "grid_eastward_wind"), _U_NAMES)
        vn, vstd = _find(ds, ("northward_wind", "y_wind", "grid_northward_wind"), _V_NAMES)
        found = f"variables: {', '.join(sorted(map(str, ds.data_vars))) or 'none'}"
        if un is None and vn is None:
            raise WindError(f"{path}: no wind: neither {_NC_U} nor {_NC_V} ({found})")
        if un is None or vn is None:
            have, miss = (vn, _NC_U) if un is None else (un, _NC_V)
            raise WindError(f"{path}: {miss} missing: found {have} but not its partner ({found})")
        U, V = ds[un], ds[vn]
        if U.dims != V.dims:
            raise WindError(f"{path}: {un} has dims {U.dims} but {vn} {V.dims}; expected the same")
        lat = next((ds[c] for c in ("latitude", "lat", "gridlat_0") if c in ds.variables), None)
        lon = next((ds[c] for c in ("longitude", "lon", "gridlon_0") if c in ds.variables), None)
        if lat is None or lon is None:
            raise WindError(f"{path}: no latitude/longitude coordinates (latitude, lat, longitude, lon)")
        if U.ndim < 3:
            raise WindError(f"{path}: {un} has dims {U.dims}; expected (time, level, y, x) or (level, y, x)")
        tdim = next((d for d in U.dims if d in ds.variables and np.issubdtype(ds[d].dtype, np.datetime64)), None)
        hdims = U.dims[-2:]
        mdim = _member_dim(ds, U.dims[:-2])
        vdims = [d for d in U.dims if d not in hdims and d not in (tdim, mdim)]
        if len(vdims) != 1:
            raise WindError(f"{path}: {un} has dims {U.dims}; expected ([member,] time, level, y, x) with one "
                            f"vertical dimension")
        vd = vdims[0]
        vcoord = ds[vd] if vd in ds.variables else None
        vunits = (vcoord.attrs.get("units", "") if vcoord is not None else "").strip()
        vstdn = vcoord.attrs.get("standard_name", "") if vcoord is not None else ""
        vertical = "heights MSL"
        if vunits in ("hPa", "Pa", "mbar", "millibar") or vstdn == "air_pressure":
            kind = "isobaric"
            zn = next((n for n, var in ds.data_vars.items()
                       if var.attrs.get("standard_name") in ("geopotential_height", "geopotential")), None)
            zn = zn or next((n for n in _Z_NAMES if n in ds.data_vars), None)
            Z = ds[zn] if zn is not None else None
            if Z is not None and Z.dims != U.dims:
                raise WindError(f"{path}: geopotential {zn} has dims {Z.dims} but {un} {U.dims}")
            zscale = 1 / G0 if Z is not None and (
                Z.attrs.get("standard_name") == "geopotential"
                or Z.attrs.get("units", "").replace(" ", "") in ("m2s-2", "m**2s**-2", "m^2/s^2")) else 1.0
            vertical = f"geopotential height ({zn})" if Z is not None else "ISA pressure altitude (no gh)"
        elif vunits in ("m", "metre", "meters") and (vstdn == "altitude" or "sea level" in vcoord.attrs.get("long_name", "")
                                                     or vd in ("heightAboveSea", "altitude")):
            kind, Z, zscale = "height_msl", None, 1.0
        elif vunits in ("m", "metre", "meters"):
            raise WindError(f"{path}: vertical coordinate {vd!r} is a height but not above mean sea level "
                            f"(standard_name altitude); heights above ground need the terrain height")
        else:
            raise WindError(f"{path}: vertical coordinate {vd!r} has units {vunits!r}; expected hPa/Pa or m MSL")
        order = [d for d in (mdim, tdim, vd, *hdims) if d is not None]
        sel = {}
        if tdim is not None:
            t_all = ds[tdim].values.astype("datetime64[ns]").astype(np.int64) / 1e9
            keep = np.array([_in_window(t, start_s, end_s) for t in t_all])
            sel[tdim] = np.nonzero(keep)[0]
            times = t_all[keep]
        else:
            t_attr = U.attrs.get("valid_time_s", 0.0)
            times = np.array([float(t_attr)])

        def arr(var):  # (member, time, level, y, x)
            a = var.transpose(*[d for d in order if d in var.dims]).isel({k: v for k, v in sel.items() if k in var.dims})
            a = np.asarray(a.values, float)
            if tdim is None:
                a = np.expand_dims(a, 1 if mdim is not None else 0)
            return a if mdim is not None else a[None]
        u, v = arr(U), arr(V)
        members = (_member_numbers(path, ds, mdim, u.shape[0]) if mdim is not None else (_scalar_member(path, ds),))
        levels = np.asarray(vcoord.values, float) if vcoord is not None else np.arange(u.shape[-3], dtype=float)
        if kind == "isobaric":
            z = arr(Z) * zscale if Z is not None else _isa_heights(levels, vunits or "Pa", u.shape)
        else:
            z = None
        la, lo = np.asarray(lat.values, float), _wrap_lon(lon.values)
        if la.ndim == 1:
            if not (lat.dims[0] == hdims[0] and lon.dims[0] == hdims[1]):
                raise WindError(f"{path}: latitude/longitude dims {lat.dims + lon.dims} do not match {un}'s {hdims}")
            la, lo = np.meshgrid(la, lo, indexing="ij")
        elif la.shape != u.shape[-2:]:
            raise WindError(f"{path}: latitude {lat.dims} does not match {un}'s {hdims}")
        # grid-relative?
        gm = ds[U.attrs["grid_mapping"]] if U.attrs.get("grid_mapping") in ds.variables else None
        if ustd in ("x_wind", "grid_eastward_wind"):
            rel = True
        elif ustd == "eastward_wind":
            rel = False
        else:
            flag = U.attrs.get("uvRelativeToGrid", U.attrs.get("GRIB_uvRelativeToGrid"))
            if flag is None and lat.ndim == 2:
                raise WindError(f"{path}: cannot tell whether {un}/{vn} are grid-relative on this projected grid: "
                                f"set standard_name (x_wind or eastward_wind) or attribute uvRelativeToGrid")
            rel = bool(int(flag or 0))
        proj = None
        if gm is not None:
            try:
                proj = from_cf(gm.attrs)
            except WindError as exc:
                raise type(exc)(f"{path}: {exc}") from None
        if rel and lat.ndim == 2 and (proj is None or proj.is_latlon):
            raise WindError(f"{path}: grid-relative u/v ({un}, {vn}) need a projected grid_mapping "
                            f"(found {gm.attrs.get('grid_mapping_name', '?') if gm is not None else 'none'})")
        if lat.ndim == 1 and (proj is None or proj.is_latlon):
            rel = False  # on a lat/lon grid the grid axes are east and north
        grid_name = proj.kind if proj is not None else ("regular_ll" if lat.ndim == 1 else "curvilinear")
        la, lo, u, v, *zz = _orient(la, lo, u, v, *([z] if z is not None else []))
        return NativeWind(path, times, la, lo, kind, levels, vunits, u, v, zz[0] if zz else None, rel, proj,
                          grid_name, vertical=vertical, level_type=vd, members=members)
