"""Readers: GRIB2 (eccodes, as NCEP's Rapid Refresh files) and NetCDF (xarray, CF conventions).

``read_wind(path, ...)`` detects the format from the first bytes and returns a :class:`.data.WindData` at
1600 ft MSL on a regular lat/lon grid. Every unreadable or unsuitable file raises
:class:`~evtol_wind_planner.wind.WindError` whose one-line message names the file and what is missing.

GRIB2: messages ``u``, ``v`` (and ``gh`` geopotential height, or ``z`` geopotential, for isobaric levels)
on ``isobaricInhPa`` / ``isobaricInPa`` / ``heightAboveSea`` levels; grids ``regular_ll`` or ``lambert``
(with ``uvRelativeToGrid`` honoured and the rotation computed from ``LoV``, ``Latin1``, ``Latin2``).

NetCDF: u/v found by CF ``standard_name`` (``eastward_wind``/``northward_wind`` earth-relative,
``x_wind``/``y_wind`` grid-relative) or by name (u, v, ugrd, vgrd; then a ``uvRelativeToGrid`` attribute
decides, default earth-relative on lat/lon grids); vertical coordinate in hPa/Pa (with geopotential height
``gh``/``z``/``hgt``) or in m above mean sea level (``standard_name: altitude``); 1-D or 2-D
latitude/longitude; a ``lambert_conformal_conic`` grid mapping for projected grids.
"""

from __future__ import annotations

import calendar
import os

import numpy as np

from ..wind import WindError
from .data import CRUISE_ALTITUDE_M, NativeWind, WindData, finish
from .lambert import LambertConformal

G0 = 9.80665  # m/s^2, standard gravity: geopotential (m^2/s^2) -> geopotential height (m)

__all__ = ["read_wind", "read_native", "read_grib", "read_netcdf", "detect_format"]


def detect_format(path) -> str:
    path = os.fspath(path)
    try:
        with open(path, "rb") as fh:
            head = fh.read(8)
    except OSError as exc:
        raise WindError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    if head[:4] == b"GRIB":
        return "grib"
    if head[:4] == b"\x89HDF" or head[:3] == b"CDF":
        return "netcdf"
    raise WindError(f"{path}: not a GRIB2 or NetCDF file (first bytes {head[:4]!r})")


def read_native(path, start_s: float | None = None, end_s: float | None = None) -> NativeWind:
    fmt = detect_format(path)
    return (read_grib if fmt == "grib" else read_netcdf)(path, start_s, end_s)


def read_wind(path, region_deg=None, start_s: float | None = None, end_s: float | None = None,
              altitude_m: float = CRUISE_ALTITUDE_M, resolution_km: float = 10.0) -> WindData:
    """Winds of a GRIB2 or NetCDF file at ``altitude_m`` MSL, earth-relative, on a regular lat/lon grid
    ``resolution_km`` apart over ``region_deg`` = (lat0, lat1, lon0, lon1) (default: all the data covers),
    for the epochs in [start_s, end_s] (UNIX s, inclusive; default all)."""
    return finish(read_native(path, start_s, end_s), region_deg, altitude_m, resolution_km)


def _in_window(t, start_s, end_s) -> bool:
    return (start_s is None or t >= start_s - 1e-6) and (end_s is None or t <= end_s + 1e-6)


def _orient(lat, lon, *arrays):
    """Rows south->north and columns west->east; the same flips applied to ``arrays`` (last two axes)."""
    flip_r = lat[-1].mean() < lat[0].mean()
    flip_c = lon[:, -1].mean() < lon[:, 0].mean()
    def f(a):
        if flip_r:
            a = a[..., ::-1, :]
        if flip_c:
            a = a[..., :, ::-1]
        return np.ascontiguousarray(a)
    return (f(lat), f(lon), *(f(a) for a in arrays))


def _wrap_lon(lon):
    return (np.asarray(lon, float) + 180.0) % 360.0 - 180.0


# -- GRIB2 -------------------------------------------------------------------------------------------------
_LEVELS = {"isobaricInhPa": ("isobaric", "hPa"), "isobaricInPa": ("isobaric", "Pa"),
           "heightAboveSea": ("height_msl", "m")}


def read_grib(path, start_s=None, end_s=None) -> NativeWind:
    import eccodes as ec

    path = os.fspath(path)
    fields: dict[tuple, np.ndarray] = {}   # (shortName, typeOfLevel, level, time) -> values (ny, nx)
    grid = None
    seen_levels: set = set()
    with open(path, "rb") as fh:
        while True:
            try:
                h = ec.codes_grib_new_from_file(fh)
            except Exception as exc:  # noqa: BLE001 - eccodes raises its own hierarchy
                raise WindError(f"{path}: corrupt GRIB message ({exc})") from None
            if h is None:
                break
            try:
                short = ec.codes_get(h, "shortName")
                tol = ec.codes_get(h, "typeOfLevel")
                seen_levels.add(tol)
                if short not in ("u", "v", "gh", "z") or tol not in _LEVELS:
                    continue
                date, hhmm = ec.codes_get(h, "validityDate"), ec.codes_get(h, "validityTime")
                t = float(calendar.timegm((date // 10000, date // 100 % 100, date % 100,
                                           hhmm // 100, hhmm % 100, 0)))
                if not _in_window(t, start_s, end_s):
                    continue
                level = float(ec.codes_get_double(h, "level"))
                gtype = ec.codes_get(h, "gridType")
                if grid is None:
                    ny = ec.codes_get(h, "Ny" if gtype == "lambert" else "Nj")
                    nx = ec.codes_get(h, "Nx" if gtype == "lambert" else "Ni")
                    g = {"gridType": gtype, "ny": ny, "nx": nx,
                         "lat": ec.codes_get_array(h, "latitudes").reshape(ny, nx),
                         "lon": _wrap_lon(ec.codes_get_array(h, "longitudes")).reshape(ny, nx)}
                    if gtype == "lambert":
                        g.update({k: ec.codes_get_double(h, k + "InDegrees") for k in ("LoV", "Latin1", "Latin2", "LaD")})
                        g["radius"] = ec.codes_get_double(h, "radius") if ec.codes_is_defined(h, "radius") else 6371229.0
                    grid = g
                elif gtype != grid["gridType"] or ec.codes_get(h, "numberOfPoints") != grid["ny"] * grid["nx"]:
                    raise WindError(f"{path}: messages on different grids ({gtype} vs {grid['gridType']})")
                if short in ("u", "v"):
                    rel = int(ec.codes_get(h, "uvRelativeToGrid")) if ec.codes_is_defined(h, "uvRelativeToGrid") else 0
                    grid.setdefault("uvrel", set()).add(rel)
                vals = ec.codes_get_values(h).astype(float)
                if ec.codes_get(h, "bitmapPresent"):
                    vals[vals == ec.codes_get_double(h, "missingValue")] = np.nan
                if short == "z":
                    short, vals = "gh", vals / G0
                fields[(short, tol, level, t)] = vals.reshape(grid["ny"], grid["nx"])
            finally:
                ec.codes_release(h)
    if grid is None or not any(k[0] == "u" for k in fields):
        what = f"typeOfLevel {sorted(seen_levels)}" if seen_levels else "no GRIB messages"
        raise WindError(f"{path}: no u/v wind messages on isobaric or heightAboveSea levels "
                        f"{'in the time window ' if start_s is not None or end_s is not None else ''}({what})")
    # the level type with the most u messages
    tols = sorted({k[1] for k in fields if k[0] == "u"}, key=lambda s: -sum(k[1] == s and k[0] == "u" for k in fields))
    tol = tols[0]
    kind, units = _LEVELS[tol]
    need = ("u", "v", "gh") if kind == "isobaric" else ("u", "v")
    times = sorted({k[3] for k in fields if k[1] == tol and k[0] == "u"})
    levels = sorted({k[2] for k in fields if k[1] == tol and k[0] == "u"})
    levels = [lv for lv in levels if all((s, tol, lv, t) in fields for s in need for t in times)]
    if not levels:
        missing = "geopotential height (gh) for the isobaric levels" if kind == "isobaric" else "v beside u"
        raise WindError(f"{path}: {missing} missing: no level has {', '.join(need)} at every epoch")
    stack = lambda s: np.array([[fields[(s, tol, lv, t)] for lv in levels] for t in times])  # noqa: E731
    u, v = stack("u"), stack("v")
    z = stack("gh") if kind == "isobaric" else None
    uvrel = grid.get("uvrel", {0})
    if len(uvrel) > 1:
        raise WindError(f"{path}: u/v messages disagree on uvRelativeToGrid ({sorted(uvrel)})")
    rel = bool(uvrel.pop()) and grid["gridType"] != "regular_ll"
    proj = None
    if grid["gridType"] == "lambert":
        proj = LambertConformal(np.radians(grid["LoV"]), np.radians(grid["Latin1"]), np.radians(grid["Latin2"]),
                                np.radians(grid["LaD"]), grid["radius"])
    elif grid["gridType"] != "regular_ll" and rel:
        raise WindError(f"{path}: grid-relative u/v on a {grid['gridType']} grid; only lambert and regular_ll are "
                        f"supported")
    lat, lon, u, v, *zz = _orient(grid["lat"], grid["lon"], u, v, *([z] if z is not None else []))
    return NativeWind(path, np.array(times), lat, lon, kind, np.array(levels), units, u, v,
                      zz[0] if zz else None, rel, proj, grid["gridType"])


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


def read_netcdf(path, start_s=None, end_s=None) -> NativeWind:
    import xarray as xr

    path = os.fspath(path)
    try:
        ds = xr.open_dataset(path)
    except Exception as exc:  # noqa: BLE001 - netCDF4/h5py raise many kinds
        raise WindError(f"{path}: cannot be opened as NetCDF ({exc})") from None
    with ds:
        un, ustd = _find(ds, ("eastward_wind", "x_wind", "grid_eastward_wind"), _U_NAMES)
        vn, vstd = _find(ds, ("northward_wind", "y_wind", "grid_northward_wind"), _V_NAMES)
        if un is None or vn is None:
            raise WindError(f"{path}: no {'u' if un is None else 'v'} wind variable (standard_name "
                            f"eastward_wind/x_wind or a name like u, ugrd; found {sorted(ds.data_vars)})")
        U, V = ds[un], ds[vn]
        # coordinates
        lat = next((ds[c] for c in ("latitude", "lat", "gridlat_0") if c in ds.variables), None)
        lon = next((ds[c] for c in ("longitude", "lon", "gridlon_0") if c in ds.variables), None)
        if lat is None or lon is None:
            raise WindError(f"{path}: no latitude/longitude coordinates (latitude, lat)")
        tdim = next((d for d in U.dims if np.issubdtype(ds[d].dtype, np.datetime64)), None) if U.dims else None
        hdims = U.dims[-2:]
        vdims = [d for d in U.dims if d not in hdims and d != tdim]
        if len(vdims) != 1:
            raise WindError(f"{path}: {un} has dims {U.dims}; expected (time, level, y, x) with one vertical "
                            f"dimension")
        vd = vdims[0]
        vcoord = ds[vd] if vd in ds.variables else None
        vunits = (vcoord.attrs.get("units", "") if vcoord is not None else "").strip()
        vstdn = vcoord.attrs.get("standard_name", "") if vcoord is not None else ""
        if vunits in ("hPa", "Pa", "mbar", "millibar") or vstdn == "air_pressure":
            kind = "isobaric"
            zn = next((n for n, var in ds.data_vars.items()
                       if var.attrs.get("standard_name") in ("geopotential_height", "geopotential")), None)
            zn = zn or next((n for n in _Z_NAMES if n in ds.data_vars), None)
            if zn is None:
                raise WindError(f"{path}: isobaric levels ({vd}) but no geopotential height variable (gh, z, hgt)")
            Z = ds[zn]
            zscale = 1 / G0 if (Z.attrs.get("standard_name") == "geopotential"
                                or Z.attrs.get("units", "").replace(" ", "") in ("m2s-2", "m**2s**-2", "m^2/s^2")) else 1.0
        elif vunits in ("m", "metre", "meters") and (vstdn == "altitude" or "sea level" in vcoord.attrs.get("long_name", "")
                                                     or vd in ("heightAboveSea", "altitude")):
            kind, Z, zscale = "height_msl", None, 1.0
        elif vunits in ("m", "metre", "meters"):
            raise WindError(f"{path}: vertical coordinate {vd!r} is a height but not above mean sea level "
                            f"(standard_name altitude); heights above ground need the terrain height")
        else:
            raise WindError(f"{path}: vertical coordinate {vd!r} has units {vunits!r}; expected hPa/Pa or m MSL")
        order = [d for d in (tdim, vd, *hdims) if d is not None]
        sel = {}
        if tdim is not None:
            t_all = ds[tdim].values.astype("datetime64[ns]").astype(np.int64) / 1e9
            keep = np.array([_in_window(t, start_s, end_s) for t in t_all])
            sel[tdim] = np.nonzero(keep)[0]
            times = t_all[keep]
        else:
            t_attr = U.attrs.get("valid_time_s", 0.0)
            times = np.array([float(t_attr)])
        def arr(var):
            a = var.transpose(*[d for d in order if d in var.dims]).isel({k: v for k, v in sel.items() if k in var.dims})
            a = np.asarray(a.values, float)
            return a if tdim is not None else a[None]
        u, v = arr(U), arr(V)
        z = arr(Z) * zscale if Z is not None else None
        levels = np.asarray(vcoord.values, float) if vcoord is not None else np.arange(u.shape[1], dtype=float)
        la, lo = np.asarray(lat.values, float), _wrap_lon(lon.values)
        if la.ndim == 1:
            la, lo = np.meshgrid(la, lo, indexing="ij")
            if not (lat.dims[0] == hdims[0] and lon.dims[0] == hdims[1]):
                raise WindError(f"{path}: latitude/longitude dims {lat.dims + lon.dims} do not match {un}'s {hdims}")
        # grid-relative?
        gm = ds[U.attrs["grid_mapping"]] if U.attrs.get("grid_mapping") in ds.variables else None
        gm_name = gm.attrs.get("grid_mapping_name", "") if gm is not None else ("regular_ll" if lat.ndim == 1 else "")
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
        if rel and lat.ndim == 2:
            if gm_name != "lambert_conformal_conic":
                raise WindError(f"{path}: grid-relative u/v need a lambert_conformal_conic grid_mapping "
                                f"(found {gm_name or 'none'})")
            sp = np.atleast_1d(np.asarray(gm.attrs["standard_parallel"], float))
            proj = LambertConformal(np.radians(float(gm.attrs["longitude_of_central_meridian"])),
                                    np.radians(sp[0]), np.radians(sp[-1]),
                                    np.radians(float(gm.attrs.get("latitude_of_projection_origin", sp[0]))),
                                    float(gm.attrs.get("earth_radius", 6371229.0)))
        elif lat.ndim == 1:
            rel = False  # on a lat/lon grid the grid axes are east and north
        la, lo, u, v, *zz = _orient(la, lo, u, v, *([z] if z is not None else []))
        return NativeWind(path, times, la, lo, kind, levels, vunits, u, v, zz[0] if zz else None, rel, proj,
                          "lambert" if proj is not None else (gm_name or "curvilinear"))
