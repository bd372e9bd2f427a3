"""Synthetic RAP-like wind files with a known answer (no data can be downloaded where the tests run).

:class:`SyntheticSpec` plants, at 1600 ft MSL, the earth-relative plane W = s_k * (a + b*lat + c*lon)
(lat, lon radians; s_k = 1 at the planted strongest epoch, smaller at the others) plus Gaussian noise,
with a linear vertical shear so that linear interpolation in height recovers the 1600 ft value exactly.
The file looks like NCEP's Rapid Refresh: a Lambert conformal grid (LoV 265 deg, standard parallel 25 deg,
13.545 km), isobaric levels with geopotential height, grid-relative u/v (``uvRelativeToGrid = 1``).

The grid-relative components are computed *numerically* here (finite differences of the projection along
the local meridian and parallel, with a pyproj transformer of the same Lambert grid), not with the reader's
meridian convergence, so the read-back test checks the rotation against an independent construction.

Writers: :func:`write_grib` (eccodes, from the ``GRIB2`` sample), :func:`write_netcdf` (xarray; the same
Lambert grid with CF ``x_wind``/``y_wind`` and a ``lambert_conformal_conic`` grid mapping, or with
``grid='latlon'`` a regular lat/lon grid of earth-relative winds on altitude levels).

``python -m evtol_wind_planner.weather.synthetic OUT.grib2 OUT.nc`` writes the default pair.

:func:`perturbed_ensemble` makes an ensemble of a gridded field (issue 21; no real ensemble with winds could be
found to ship, test/weather/data/README.md): member 0, the control, is the field itself; every other member
adds a uniform offset, a plane and a drift in time, each Gaussian with the spreads given.
"""

from __future__ import annotations

import datetime as _dt
import os
import sys
from dataclasses import dataclass, field

import numpy as np

from .data import CRUISE_ALTITUDE_M, iso_utc, parse_iso
import pyproj

__all__ = ["SyntheticSpec", "Synthetic", "make_synthetic", "write_grib", "write_netcdf", "perturbed_ensemble"]


def standard_height_m(p_hPa):
    """Height (m) of pressure ``p_hPa`` in the ICAO standard atmosphere troposphere."""
    return 44330.77 * (1.0 - (np.asarray(p_hPa, float) / 1013.25) ** 0.190263)


@dataclass(frozen=True)
class SyntheticSpec:
    center_deg: tuple[float, float] = (40.703869, -74.176071)   # KEWR
    nx: int = 16
    ny: int = 14
    dx_m: float = 13545.0                                      # RAP 13 km grid
    lov_deg: float = -95.0                                     # RAP: LoV 265 deg
    latin_deg: tuple[float, float] = (25.0, 25.0)
    start_iso: str = "2019-01-24T13:00:00Z"
    n_epochs: int = 5
    step_s: float = 900.0
    strongest_index: int = 3
    epoch_scale: tuple = (0.55, 0.7, 0.8, 1.0, 0.9)           # s_k; 1 at the strongest epoch
    levels_hPa: tuple = (1000.0, 975.0, 950.0, 925.0, 900.0)
    # the plane at the strongest epoch: (value at centre m/s, b m/s/rad, c m/s/rad); NY-like (eqs. 26-27)
    north: tuple = (28.35, -691.3, 539.4)
    east: tuple = (0.54, -253.5, 153.9)
    shear_mps_per_km: tuple = (4.0, -2.0)                      # dW_N/dz, dW_E/dz
    noise_mps: float = 0.6
    seed: int = 0

    def coefficients(self, which: str) -> tuple[float, float, float]:
        """(a, b, c) of the planted plane W = a + b*lat + c*lon (rad) at the strongest epoch."""
        w0, b, c = self.north if which == "north" else self.east
        lat0, lon0 = np.radians(self.center_deg)
        return (w0 - b * lat0 - c * lon0, b, c)


@dataclass
class Synthetic:
    spec: SyntheticSpec
    projection: "_Lambert"
    times_s: np.ndarray
    lat_deg: np.ndarray          # (ny, nx)
    lon_deg: np.ndarray
    x_m: np.ndarray              # (nx,)
    y_m: np.ndarray              # (ny,)
    u_grid: np.ndarray           # (nt, nl, ny, nx)
    v_grid: np.ndarray
    u_east: np.ndarray           # earth-relative, same shape
    v_north: np.ndarray
    gh_m: np.ndarray
    truth: dict = field(default_factory=dict)


class _Lambert:
    """The synthetic grid's spherical Lambert conformal projection (pyproj): radians in, metres out."""

    def __init__(self, lov_deg: float, latin_deg: tuple[float, float], radius_m: float = 6371229.0):
        self.crs = pyproj.CRS.from_proj4(f"+proj=lcc +lat_1={latin_deg[0]} +lat_2={latin_deg[1]} +lat_0={latin_deg[0]} "
                                         f"+lon_0={lov_deg} +x_0=0 +y_0=0 +R={radius_m} +units=m +no_defs")
        self._fwd = pyproj.Transformer.from_crs(self.crs.geodetic_crs, self.crs, always_xy=True)

    def forward(self, lat_rad, lon_rad):
        return self._fwd.transform(np.degrees(lon_rad), np.degrees(lat_rad))

    def inverse(self, x_m, y_m):
        lon, lat = self._fwd.transform(x_m, y_m, direction="INVERSE")
        return np.radians(lat), np.radians(lon)


def _local_axes(proj: _Lambert, lat, lon, d=1e-6):
    """Unit vectors of true north and true east in grid (x, y) coordinates, by finite differences."""
    x, y = proj.forward(lat, lon)
    xn, yn = proj.forward(lat + d, lon)
    xe, ye = proj.forward(lat, lon + d)
    north = np.stack([xn - x, yn - y])
    east = np.stack([xe - x, ye - y])
    return north / np.linalg.norm(north, axis=0), east / np.linalg.norm(east, axis=0)


def make_synthetic(spec: SyntheticSpec = SyntheticSpec()) -> Synthetic:
    if len(spec.epoch_scale) != spec.n_epochs or max(spec.epoch_scale) != spec.epoch_scale[spec.strongest_index]:
        raise ValueError("epoch_scale: one factor per epoch, the largest at strongest_index")
    proj = _Lambert(spec.lov_deg, spec.latin_deg)
    cx, cy = proj.forward(*np.radians(spec.center_deg))
    x = cx + spec.dx_m * (np.arange(spec.nx) - (spec.nx - 1) / 2)
    y = cy + spec.dx_m * (np.arange(spec.ny) - (spec.ny - 1) / 2)
    X, Y = np.meshgrid(x, y)
    lat, lon = proj.inverse(X, Y)
    times = parse_iso(spec.start_iso) + spec.step_s * np.arange(spec.n_epochs)
    rng = np.random.default_rng(spec.seed)
    nt = spec.n_epochs
    # geopotential heights: standard atmosphere + a spatial wave + a drift per epoch
    wave = 25.0 * np.sin((X - cx) / 150e3) * np.cos((Y - cy) / 200e3)
    gh = (standard_height_m(spec.levels_hPa)[None, :, None, None] + wave[None, None]
          + 8.0 * np.arange(nt)[:, None, None, None])
    aN, bN, cN = spec.coefficients("north")
    aE, bE, cE = spec.coefficients("east")
    planeN = aN + bN * lat + cN * lon
    planeE = aE + bE * lat + cE * lon
    s = np.asarray(spec.epoch_scale, float)[:, None, None]
    noiseN = spec.noise_mps * rng.standard_normal((nt, spec.ny, spec.nx))
    noiseE = spec.noise_mps * rng.standard_normal((nt, spec.ny, spec.nx))
    wn_cruise = s * planeN + noiseN      # (nt, ny, nx) the planted 1600 ft field
    we_cruise = s * planeE + noiseE
    dz_km = (gh - CRUISE_ALTITUDE_M) / 1000.0
    v_north = wn_cruise[:, None] + spec.shear_mps_per_km[0] * dz_km
    u_east = we_cruise[:, None] + spec.shear_mps_per_km[1] * dz_km
    north_g, east_g = _local_axes(proj, lat, lon)
    u_grid = v_north * north_g[0] + u_east * east_g[0]
    v_grid = v_north * north_g[1] + u_east * east_g[1]
    # R^2 of the planted plane against the noisy native samples at the strongest epoch
    k = spec.strongest_index
    r2 = {}
    for name, w, plane in (("north", wn_cruise[k], planeN), ("east", we_cruise[k], planeE)):
        ss_tot = np.sum((w - w.mean()) ** 2)
        r2[name] = float(1.0 - np.sum((w - plane) ** 2) / ss_tot) if ss_tot > 0 else 1.0
    truth = {"strongest_epoch_s": float(times[k]), "strongest_index": k,
             "north": spec.coefficients("north"), "east": spec.coefficients("east"),
             "r2_native": r2, "wind_north_1600ft": wn_cruise, "wind_east_1600ft": we_cruise}
    return Synthetic(spec, proj, times, np.degrees(lat), np.degrees(lon), x, y, u_grid, v_grid, u_east,
                     v_north, gh, truth)


def _ymdhm(t_s: float) -> tuple[int, int]:
    d = _dt.datetime.fromtimestamp(float(t_s), tz=_dt.timezone.utc)
    return d.year * 10000 + d.month * 100 + d.day, d.hour * 100 + d.minute


def latlon_fields(syn: Synthetic, resolution_deg: float = 0.1):
    """The noise-free planted field on a regular lat/lon grid inside the Lambert grid's footprint:
    (lat axis, lon axis, u_east, v_north, gh) with arrays (time, level, lat, lon), isobaric levels of the spec."""
    spec = syn.spec
    lat0, lon0 = spec.center_deg
    half = 0.4 * spec.nx * spec.dx_m / 111e3  # deg
    lat = np.arange(lat0 - half, lat0 + half + 1e-9, resolution_deg)
    lon = np.arange(lon0 - half / np.cos(np.radians(lat0)), lon0 + half / np.cos(np.radians(lat0)) + 1e-9,
                    resolution_deg)
    la, lo = np.meshgrid(np.radians(lat), np.radians(lon), indexing="ij")
    nt = spec.n_epochs
    gh = (standard_height_m(spec.levels_hPa)[None, :, None, None] + 20.0 * np.sin(5 * (lo - lo.mean()))[None, None]
          + 8.0 * np.arange(nt)[:, None, None, None])
    s = np.asarray(spec.epoch_scale, float)[:, None, None, None]
    dz = (gh - CRUISE_ALTITUDE_M) / 1000.0
    aN, bN, cN = spec.coefficients("north")
    aE, bE, cE = spec.coefficients("east")
    vn = s * (aN + bN * la + cN * lo)[None, None] + spec.shear_mps_per_km[0] * dz
    ue = s * (aE + bE * la + cE * lo)[None, None] + spec.shear_mps_per_km[1] * dz
    return lat, lon, ue, vn, gh


def write_grib(path, syn: Synthetic, grid: str = "lambert", with_gh: bool = True) -> str:
    """GRIB2 messages u, v, gh per epoch and isobaric level: ``grid='lambert'`` (grid-relative u/v, as RAP)
    or ``'latlon'`` (a regular 0.1 deg grid, earth-relative, noise-free; see :func:`latlon_fields`).
    ``with_gh=False`` leaves out the geopotential height (an unsuitable file, for the error path)."""
    import eccodes as ec

    spec = syn.spec
    path = os.fspath(path)
    tmpl = ec.codes_grib_new_from_samples("GRIB2")
    try:
        if grid == "lambert":
            ec.codes_set(tmpl, "gridDefinitionTemplateNumber", 30)  # Lambert conformal
            ec.codes_set(tmpl, "shapeOfTheEarth", 6)                 # sphere, R = 6371229 m
            for k, v in dict(Nx=spec.nx, Ny=spec.ny,
                             latitudeOfFirstGridPointInDegrees=float(syn.lat_deg[0, 0]),
                             longitudeOfFirstGridPointInDegrees=float(syn.lon_deg[0, 0]) % 360.0,
                             LaDInDegrees=spec.latin_deg[0], LoVInDegrees=spec.lov_deg % 360.0,
                             Latin1InDegrees=spec.latin_deg[0], Latin2InDegrees=spec.latin_deg[1],
                             DxInMetres=spec.dx_m, DyInMetres=spec.dx_m).items():
                ec.codes_set(tmpl, k, v)
            ec.codes_set(tmpl, "jScansPositively", 1)   # rows south -> north, as RAP (scanning mode 64)
            ec.codes_set(tmpl, "resolutionAndComponentFlags", 8)  # bit: u/v relative to the grid
            u, v, gh = syn.u_grid, syn.v_grid, syn.gh_m
        elif grid == "latlon":
            lat, lon, u, v, gh = latlon_fields(syn)
            # scan north -> south (the usual GRIB order), to exercise the reader's re-orientation
            u, v, gh = u[..., ::-1, :], v[..., ::-1, :], gh[..., ::-1, :]
            ec.codes_set(tmpl, "shapeOfTheEarth", 6)
            for k, val in dict(Ni=lon.size, Nj=lat.size, latitudeOfFirstGridPointInDegrees=float(lat[-1]),
                               longitudeOfFirstGridPointInDegrees=float(lon[0]) % 360.0,
                               latitudeOfLastGridPointInDegrees=float(lat[0]),
                               longitudeOfLastGridPointInDegrees=float(lon[-1]) % 360.0,
                               iDirectionIncrementInDegrees=float(lon[1] - lon[0]),
                               jDirectionIncrementInDegrees=float(lat[1] - lat[0])).items():
                ec.codes_set(tmpl, k, val)
            ec.codes_set(tmpl, "jScansPositively", 0)
        else:
            raise ValueError(f"grid: {grid!r}; choose 'lambert' or 'latlon'")
        ec.codes_set(tmpl, "typeOfFirstFixedSurface", 100)
        ec.codes_set(tmpl, "packingType", "grid_simple")
        ec.codes_set(tmpl, "bitsPerValue", 24)
        fields = [((2, 2), u), ((2, 3), v)] + ([((3, 5), gh)] if with_gh else [])
        with open(path, "wb") as fh:
            for it, t in enumerate(syn.times_s):
                date, hhmm = _ymdhm(t)
                for il, p in enumerate(spec.levels_hPa):
                    for (cat, num), data in fields:
                        h = ec.codes_clone(tmpl)
                        ec.codes_set(h, "dataDate", date)
                        ec.codes_set(h, "dataTime", hhmm)
                        ec.codes_set(h, "parameterCategory", cat)
                        ec.codes_set(h, "parameterNumber", num)
                        ec.codes_set(h, "scaleFactorOfFirstFixedSurface", 0)
                        ec.codes_set(h, "scaledValueOfFirstFixedSurface", int(round(p * 100)))
                        ec.codes_set_values(h, np.ascontiguousarray(data[it, il]).ravel())
                        ec.codes_write(h, fh)
                        ec.codes_release(h)
    finally:
        ec.codes_release(tmpl)
    return path


def write_netcdf(path, syn: Synthetic, grid: str = "lambert", resolution_deg: float = 0.1) -> str:
    """NetCDF of the same field: ``grid='lambert'`` (CF x_wind/y_wind, isobaric + gh) or ``'latlon'``
    (eastward_wind/northward_wind on a regular grid at altitude levels 150, 400, 650, 900 m MSL)."""
    import pandas as pd
    import xarray as xr

    spec = syn.spec
    times = pd.to_datetime(np.asarray(syn.times_s) * 1e9).values
    if grid == "lambert":
        ds = xr.Dataset(
            {"x_wind": (("time", "isobaric", "y", "x"), syn.u_grid,
                        {"standard_name": "x_wind", "units": "m s-1", "grid_mapping": "lambert"}),
             "y_wind": (("time", "isobaric", "y", "x"), syn.v_grid,
                        {"standard_name": "y_wind", "units": "m s-1", "grid_mapping": "lambert"}),
             "gh": (("time", "isobaric", "y", "x"), syn.gh_m,
                    {"standard_name": "geopotential_height", "units": "m"}),
             "lambert": ((), 0, {"grid_mapping_name": "lambert_conformal_conic",
                                 "standard_parallel": list(spec.latin_deg),
                                 "longitude_of_central_meridian": spec.lov_deg,
                                 "latitude_of_projection_origin": spec.latin_deg[0],
                                 "earth_radius": 6371229.0})},
            coords={"time": times, "isobaric": ("isobaric", np.asarray(spec.levels_hPa), {"units": "hPa"}),
                    "y": ("y", syn.y_m, {"units": "m"}), "x": ("x", syn.x_m, {"units": "m"}),
                    "latitude": (("y", "x"), syn.lat_deg, {"units": "degrees_north"}),
                    "longitude": (("y", "x"), syn.lon_deg, {"units": "degrees_east"})})
    elif grid == "latlon":
        lat0, lon0 = spec.center_deg
        half = 0.4 * spec.nx * spec.dx_m / 111e3  # deg, inside the Lambert grid's footprint
        lat = np.arange(lat0 - half, lat0 + half + 1e-9, resolution_deg)
        lon = np.arange(lon0 - half / np.cos(np.radians(lat0)), lon0 + half / np.cos(np.radians(lat0)) + 1e-9,
                        resolution_deg)
        la, lo = np.meshgrid(np.radians(lat), np.radians(lon), indexing="ij")
        alts = np.array([150.0, 400.0, 650.0, 900.0])
        s = np.asarray(spec.epoch_scale, float)[:, None, None, None]
        dz = (alts[None, :, None, None] - CRUISE_ALTITUDE_M) / 1000.0
        aN, bN, cN = spec.coefficients("north")
        aE, bE, cE = spec.coefficients("east")
        vn = s * (aN + bN * la + cN * lo)[None, None] + spec.shear_mps_per_km[0] * dz
        ue = s * (aE + bE * la + cE * lo)[None, None] + spec.shear_mps_per_km[1] * dz
        ds = xr.Dataset(
            {"u": (("time", "altitude", "latitude", "longitude"), ue, {"standard_name": "eastward_wind", "units": "m s-1"}),
             "v": (("time", "altitude", "latitude", "longitude"), vn, {"standard_name": "northward_wind", "units": "m s-1"})},
            coords={"time": times, "altitude": ("altitude", alts, {"units": "m", "standard_name": "altitude"}),
                    "latitude": ("latitude", lat, {"units": "degrees_north"}),
                    "longitude": ("longitude", lon, {"units": "degrees_east"})})
    else:
        raise ValueError(f"grid: {grid!r}; choose 'lambert' or 'latlon'")
    ds.attrs["title"] = "synthetic RAP-like winds (evtol_wind_planner.weather.synthetic)"
    path = os.fspath(path)
    ds.to_netcdf(path)
    return path


def perturbed_ensemble(base, members: int = 31, times_s=None, offset_sigma_mps: float = 2.0,
                       gradient_sigma_mps_per_km: float = 0.02, drift_sigma_mps_per_epoch: float = 1.0,
                       seed: int = 21, name: str = "perturbed ensemble"):
    """An EnsembleWind of ``members`` GridWinds on ``base``'s grid (a single-epoch, single-level GridWind) at the
    epochs ``times_s`` (UNIX s; default: base's valid time, one epoch): member k (number k) is base plus, per
    component, a uniform offset (sigma ``offset_sigma_mps``), a plane in north/east distance from the grid's
    centre (sigma ``gradient_sigma_mps_per_km`` per km each way) and a drift of sigma
    ``drift_sigma_mps_per_epoch`` per epoch; member 0 (the control) is unperturbed."""
    from ..ensemble import EnsembleWind
    from ..geodesy import EARTH_RADIUS_M
    from ..wind import GridWind

    times = np.atleast_1d(np.asarray(times_s if times_s is not None else [base.valid_time_s or 0.0], float))
    la, lo = np.meshgrid(base.lat_deg - base.lat_deg.mean(), base.lon_deg - base.lon_deg.mean(), indexing="ij")
    north_km = np.radians(la) * EARTH_RADIUS_M / 1e3
    east_km = np.radians(lo) * EARTH_RADIUS_M * np.cos(np.radians(base.lat_deg.mean())) / 1e3
    rng = np.random.default_rng(seed)
    out = []
    for k in range(members):
        s = 0.0 if k == 0 else 1.0
        off = s * rng.normal(0.0, offset_sigma_mps, 2)
        grad = s * rng.normal(0.0, gradient_sigma_mps_per_km, (2, 2))
        drift = s * rng.normal(0.0, drift_sigma_mps_per_epoch, 2)
        comp = []
        for q, w in enumerate((base.wind_north_mps[0], base.wind_east_mps[0])):
            field = w + off[q] + grad[q, 0] * north_km + grad[q, 1] * east_km
            comp.append(np.stack([field + drift[q] * e for e in range(times.size)]))
        one = times.size == 1
        out.append(GridWind(base.lat_deg, base.lon_deg, comp[0][0] if one else comp[0], comp[1][0] if one else comp[1],
                            times_s=None if one else times, valid_time_s=float(times[0]) if one else None,
                            name=f"{name} member {k}"))
    return EnsembleWind(tuple(out), tuple(range(members)), name=name)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2:
        print("usage: python -m evtol_wind_planner.weather.synthetic OUT.grib2 OUT.nc", file=sys.stderr)
        return 2
    syn = make_synthetic()
    write_grib(argv[0], syn)
    write_netcdf(argv[1], syn)
    print(f"wrote {argv[0]} and {argv[1]}; planted strongest epoch {iso_utc(syn.truth['strongest_epoch_s'])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
