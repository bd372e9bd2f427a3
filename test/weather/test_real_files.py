"""``wind-analyze`` and the readers on real GRIB/NetCDF files that no one here wrote (test/weather/data/README.md
names each file's source, version and licence).

Analysed files are checked against an independent read IN THE TEST: cfgrib/xarray decode the file, the test
interpolates to 1600 ft itself (gh, or the ISA troposphere formula written out here), rotates NAM's
grid-relative winds by n (lon - LoV) (NCEP's stated rotation for its Lambert grids, n = sin 25 deg), and
interpolates linearly onto the reader's regular axes on the two possible triangulations of each native cell
(a Delaunay triangulation of a regular grid may cut a cell along either diagonal): the reader's value must
equal one of the two. Refused files: exit code 2 and one line on stderr naming the problem."""

import os

import numpy as np
import pyproj
import pytest
import xarray as xr

from evtol_wind_planner.cli import main
from evtol_wind_planner.weather import read_wind, read_wind_levels

DATA = os.path.join(os.path.dirname(__file__), "data")
ALT_M = 487.68   # 1600 ft
REGION = (38.0, 42.0, -78.0, -72.0)


def data(name):
    return os.path.join(DATA, name)


def _cfgrib(name, **filter_by_keys):
    kw = {"indexpath": ""}
    if filter_by_keys:
        kw["filter_by_keys"] = filter_by_keys
    return xr.open_dataset(data(name), engine="cfgrib", backend_kwargs=kw)


def _column_interp(z, f, alt):
    """f (level, ny, nx) at height alt, linear in z per column (z need not be sorted)."""
    out = np.empty(z.shape[1:])
    for j in range(z.shape[1]):
        for i in range(z.shape[2]):
            o = np.argsort(z[:, j, i])
            out[j, i] = np.interp(alt, z[o, j, i], f[o, j, i])
    return out


def _two_triangulations(lat2d, lon2d, f2d, qlat, qlon, fj, fi, c):
    """Linear interpolation of f at the queries on each of the two triangulations of the native cell that
    holds them, in the plane (lon * c, lat). The cell is looked for around the fractional row fj / column fi
    (the neighbours too: a projected grid's lines are curved in that plane, so a query near a cell edge may
    sit in the next cell). Returns (value_diag_a, value_diag_b)."""
    q = np.stack([qlon * c, qlat], -1)
    corners = {"00": (0, 0), "10": (0, 1), "01": (1, 0), "11": (1, 1)}
    best = [(np.full(qlat.shape, -np.inf), np.zeros(qlat.shape)) for _ in range(2)]
    for oj in (-1, 0, 1):
        for oi in (-1, 0, 1):
            j0 = np.clip(np.floor(fj).astype(int) + oj, 0, lat2d.shape[0] - 2)
            i0 = np.clip(np.floor(fi).astype(int) + oi, 0, lat2d.shape[1] - 2)
            P = {k: np.stack([lon2d[j0 + dj, i0 + di] * c, lat2d[j0 + dj, i0 + di]], -1)
                 for k, (dj, di) in corners.items()}
            F = {k: f2d[j0 + dj, i0 + di] for k, (dj, di) in corners.items()}

            def tri(a, b, d):
                v0, v1, v2 = P[b] - P[a], P[d] - P[a], q - P[a]
                den = v0[..., 0] * v1[..., 1] - v0[..., 1] * v1[..., 0]
                wb = (v2[..., 0] * v1[..., 1] - v2[..., 1] * v1[..., 0]) / den
                wd = (v0[..., 0] * v2[..., 1] - v0[..., 1] * v2[..., 0]) / den
                wa = 1 - wb - wd
                return np.minimum(np.minimum(wa, wb), wd), wa * F[a] + wb * F[b] + wd * F[d]

            for k, tris in enumerate(((("00", "10", "11"), ("00", "11", "01")),
                                      (("00", "10", "01"), ("10", "11", "01")))):
                for t in tris:
                    m, f = tri(*t)
                    better = m > best[k][0]      # the triangle that holds the query has min weight >= 0
                    best[k] = (np.where(better, m, best[k][0]), np.where(better, f, best[k][1]))
    return best[0][1], best[1][1]


def _assert_matches(d_field, lat2d, lon2d, f2d, fj, fi, d, tol):
    qlat, qlon = np.meshgrid(d.lat_deg, d.lon_deg, indexing="ij")
    c = np.cos(np.radians(0.5 * (d.lat_deg[0] + d.lat_deg[-1])))
    fa, fb = _two_triangulations(lat2d, lon2d, f2d, qlat, qlon, fj(qlat, qlon), fi(qlat, qlon), c)
    err = np.minimum(np.abs(d_field - fa), np.abs(d_field - fb))
    assert err.max() < tol, err.max()
    return err.max()


def test_nam_lambert_grid_relative_with_gh():
    """NCEP NAM 80 km (grid 211, Lambert, grid-relative u/v packed two fields per message, gh)."""
    d = read_wind(data("nam_awp211_uvgh_1000-850hPa.grib2"), region_deg=REGION)
    assert "via geopotential height (gh)" in d.level and "1000-950 hPa" in d.level
    assert "rotated to earth-relative (lambert" in d.notes["rotation"]
    ds = _cfgrib("nam_awp211_uvgh_1000-850hPa.grib2")
    lat, lon = ds.latitude.values, (ds.longitude.values + 180) % 360 - 180
    ug = _column_interp(ds.gh.values, ds.u.values.astype(float), ALT_M)
    vg = _column_interp(ds.gh.values, ds.v.values.astype(float), ALT_M)
    assert ds.u.attrs["GRIB_uvRelativeToGrid"] == 1 and ds.u.attrs["GRIB_LoVInDegrees"] == 265.0
    n = np.sin(np.radians(25.0))                 # tangent cone at 25 deg (Latin1 = Latin2 = 25)
    g = np.radians(n * (lon - (265.0 - 360.0)))  # NCEP: rotation angle n (lon - LoV), + east of LoV
    ue, vn = np.cos(g) * ug + np.sin(g) * vg, -np.sin(g) * ug + np.cos(g) * vg
    # native cell of each query: the grid's own (x, y) from pyproj, 81.271 km apart from the first point
    lcc = pyproj.Proj("+proj=lcc +lat_1=25 +lat_2=25 +lat_0=25 +lon_0=265 +R=6371229")
    x0, y0 = lcc(lon[0, 0], lat[0, 0])
    fi = lambda la, lo: (lcc(lo, la)[0] - x0) / 81271.0  # noqa: E731
    fj = lambda la, lo: (lcc(lo, la)[1] - y0) / 81271.0  # noqa: E731
    # measured 3.3e-7 m/s (cfgrib decodes to float32); 3e-6 ~ 10x
    _assert_matches(d.wind_north_mps[0], lat, lon, vn, fj, fi, d, 3e-6)
    _assert_matches(d.wind_east_mps[0], lat, lon, ue, fj, fi, d, 3e-6)
    # without the rotation the east component would be off by ~|v| sin(gamma): gamma here is 8-10 deg
    assert np.abs(ue - ug).max() > 1.0


def test_gfs_global_latlon_wraps_the_antimeridian():
    """NCEP GFS 2.5 deg (regular_ll 0..357.5 E, rows north->south): the region 78-72 W is columns 282.5-290 E."""
    d = read_wind(data("gfs_2p5deg_uvgh_1000-850hPa.grib2"), region_deg=REGION)
    assert "via geopotential height (gh)" in d.level and d.notes["rotation"] == "earth-relative u/v in the file"
    ds = _cfgrib("gfs_2p5deg_uvgh_1000-850hPa.grib2")
    lat1, lon1 = ds.latitude.values, ds.longitude.values
    lat, lon = np.meshgrid(lat1, lon1 - 360.0, indexing="ij")   # west longitudes; only the west half is used
    u = _column_interp(ds.gh.values, ds.u.values.astype(float), ALT_M)
    v = _column_interp(ds.gh.values, ds.v.values.astype(float), ALT_M)
    assert lat1[0] == 90.0 and lon1[0] == 0.0   # the file scans north->south from 0 E
    # flipped here to rows south->north so that the cell (j0, j0 + 1) spans the query
    lat_f, lon_f, u_f, v_f = lat[::-1], lon[::-1], u[::-1], v[::-1]
    fj = lambda la, lo: (la + 90.0) / 2.5  # noqa: E731
    fi = lambda la, lo: (lo + 360.0) / 2.5  # noqa: E731
    # measured 2.5e-7 m/s (float32 decode); 2e-6 ~ 10x
    _assert_matches(d.wind_north_mps[0], lat_f, lon_f, v_f, fj, fi, d, 2e-6)
    _assert_matches(d.wind_east_mps[0], lat_f, lon_f, u_f, fj, fi, d, 2e-6)


def _isa_troposphere_m(p_hPa):
    """ICAO troposphere, written out here: H = T0/L (1 - (p/p0)^(R L/g0)), T0 288.15 K, L 6.5 K/km,
    R 287.05287 J/(kg K), g0 9.80665 m/s^2."""
    return 288.15 / 0.0065 * (1 - (np.asarray(p_hPa, float) / 1013.25) ** (287.05287 * 0.0065 / 9.80665))


def test_uv_on_different_levels_without_gh_uses_isa():
    """ECMWF 5 deg global, u on 1000/850/700/500/400 hPa but v only on 1000/700/500, no gh: the levels with
    both are used, heights from ISA pressure altitude (1000 hPa 111 m, 700 hPa 3012 m)."""
    d = read_wind(data("uv_on_different_levels.grib"), region_deg=REGION)
    assert "via ISA pressure altitude (no gh)" in d.level and "1000-700 hPa" in d.level
    assert "u without v at every epoch skipped at 400, 850 hPa" in d.notes["reader"]
    assert d.n_time == 2
    h = _isa_troposphere_m([1000.0, 700.0])
    assert h == pytest.approx([110.9, 3012.2], abs=0.1)   # ICAO Doc 7488 table: 111 m, 3012 m
    w = (ALT_M - h[0]) / (h[1] - h[0])
    U = _cfgrib("uv_on_different_levels.grib", shortName="u").u
    V = _cfgrib("uv_on_different_levels.grib", shortName="v").v
    lat, lon = np.meshgrid(U.latitude.values[::-1], U.longitude.values - 360.0, indexing="ij")
    fj = lambda la, lo: (la + 90.0) / 5.0  # noqa: E731
    fi = lambda la, lo: (lo + 360.0) / 5.0  # noqa: E731
    for k in range(2):
        lev = lambda A, p: A.isel(step=k).sel(isobaricInhPa=p).values[::-1].astype(float)  # noqa: E731
        u = (1 - w) * lev(U, 1000) + w * lev(U, 700)
        v = (1 - w) * lev(V, 1000) + w * lev(V, 700)
        # measured 8e-15 m/s (this file's values decode exactly in float32 and float64)
        _assert_matches(d.wind_east_mps[k], lat, lon, u, fj, fi, d, 1e-12)
        _assert_matches(d.wind_north_mps[k], lat, lon, v, fj, fi, d, 1e-12)


def test_read_wind_levels_on_nam():
    """All epochs and several heights: the 1600 ft slice equals read_wind, other heights follow gh."""
    path = data("nam_awp211_uvgh_1000-850hPa.grib2")
    wl = read_wind_levels(path, region_deg=REGION, levels_m=[300.0, ALT_M, 1200.0])
    d = read_wind(path, region_deg=REGION)
    assert wl.wind_north_mps.shape == (1, 3, d.lat_deg.size, d.lon_deg.size)
    assert np.array_equal(wl.lat_deg, d.lat_deg) and np.array_equal(wl.altitudes_m, [300.0, ALT_M, 1200.0])
    assert np.allclose(wl.wind_north_mps[:, 1], d.wind_north_mps, atol=1e-12)
    assert np.allclose(wl.wind_east_mps[:, 1], d.wind_east_mps, atol=1e-12)
    assert "3 heights 300..1200 m MSL" in wl.level and "geopotential height (gh)" in wl.level
    # default heights: the native levels' mean gh that every column brackets
    wd = read_wind_levels(path, region_deg=REGION)
    gh = _cfgrib("nam_awp211_uvgh_1000-850hPa.grib2").gh.values
    assert wd.altitudes_m.size >= 2 and np.all(np.diff(wd.altitudes_m) > 0)
    assert wd.altitudes_m.min() >= gh.min() and wd.altitudes_m.max() <= gh.max()


def _refused(args, capsys):
    assert main(["wind-analyze", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    return err


@pytest.mark.parametrize("name,expect", [
    ("spherical_harmonics.grib", "grid sh: spherical harmonics"),
    ("multi_param_on_multi_dims.grib", "v-wind (v / 132 / northward or grid-y component) missing"),
    ("reduced_gg.grib", "no wind: neither u-wind (u / 131"),
    ("CMC_reg_WIND_ISBL_300_ps60km_2010052400_P012.grib", "(found: ws on isobaricInhPa)"),
    ("tiggelam_cnmc_sfc.grib2", "10u, 10v, 2t on heightAboveGround"),
    ("lambert_grid.grib", "(found: nlwrs on heightAboveGround)"),
    ("dspr.temp.bin", "(found: tmax on surface)"),
    ("no-radius-shapeOfEarth-7.grb2", "no wind"),
    ("era5-levels-corrupted.grib", "corrupt GRIB message"),
    ("bears.nc", "no wind: neither u-wind (standard_name eastward_wind"),
    ("example_1.nc", "(variables: rh, temp)"),
    ("polar_stereo.grib2", "(found: t on isobaricInhPa)"),
    ("toa_brightness_stereographic.nc", "(variables: data, stereographic)"),
    ("rotated_pole.nc", "no wind"),
])
def test_refused_with_one_line(name, expect, capsys):
    err = _refused([data(name)], capsys)
    assert name in err and expect in err, err


def test_global_file_without_region_is_refused_not_exhausted(capsys):
    err = _refused([data("gfs_2p5deg_uvgh_1000-850hPa.grib2")], capsys)
    assert "grid points" in err and "--region" in err


@pytest.mark.parametrize("name", ["nam_awp211_uvgh_1000-850hPa.grib2", "gfs_2p5deg_uvgh_1000-850hPa.grib2",
                                  "uv_on_different_levels.grib"])
def test_analysed_by_the_cli(name, capsys):
    assert main(["wind-analyze", data(name), "--region", "38,42,-78,-72", "--json"]) == 0
    import json
    out = json.loads(capsys.readouterr().out)
    assert out["level"].startswith("1600 ft MSL (487.68 m)") and np.isfinite(out["mean_speed_mps"])


def test_unforeseen_library_error_is_one_line(monkeypatch, capsys):
    """Whatever a decoding library raises that no reader check foresaw still ends in one line, exit 2."""
    import evtol_wind_planner.weather as weather

    def boom(*a, **k):
        raise KeyError("some GRIB key")
    monkeypatch.setattr(weather, "read_wind", boom)
    err = _refused([data("bears.nc")], capsys)
    assert "bears.nc: cannot be analysed (KeyError: 'some GRIB key')" in err
