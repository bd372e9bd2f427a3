"""Forecast files straight in (issue 10): every epoch and level as one GridWind, ``plan --wind FILE``, and the
wind_field_node's ``file`` parameters.

Independent truth, as in test_real_files.py: the files are decoded IN THE TEST by cfgrib (GRIB2) or xarray
(NetCDF), each native column is interpolated linearly in its geopotential height to the asked altitude, the
grid-relative winds are rotated to earth-relative by n (lon - LoV) (Lambert conformal, tangent at 25 deg: n =
sin 25 deg, the angle NCEP states for its Lambert grids), and the result is interpolated linearly onto the
reader's regular axes on either triangulation of each native cell (the reader's Delaunay triangulation may cut
a cell along either diagonal); the reader's value must equal one of the two. Epochs: the files' own valid
times, decoded here."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyproj
import pytest
import xarray as xr

from evtol_wind_planner.weather.forecast import read_forecast
from test_real_files import _assert_matches, _column_interp

EXE = str(Path(sys.executable).with_name("evtol-wind-planner"))
REGION = (40.3, 41.1, -74.7, -73.6)


def _decode(path, fmt):
    """(valid times UNIX s, lat2d, lon2d, gh, u_grid, v_grid, native x, native y) of a synthetic file, decoded
    here: cfgrib for GRIB2, xarray's NetCDF backend for NetCDF; the Lambert grid's (x, y) from pyproj with the
    projection the file states (GRIB: LaD/Latin/LoV keys and the first grid point + Dx; CF: its grid mapping)."""
    if fmt == "grib":
        ds = xr.open_dataset(path, engine="cfgrib", backend_kwargs={"indexpath": ""})
        a = ds.u.attrs
        assert a["GRIB_gridType"] == "lambert" and a["GRIB_uvRelativeToGrid"] == 1
        assert a["GRIB_Latin1InDegrees"] == a["GRIB_Latin2InDegrees"] == 25.0 and a["GRIB_LoVInDegrees"] == 265.0
        u, v = ds.u.values.astype(float), ds.v.values.astype(float)
        times = ds.valid_time.values
    else:
        ds = xr.open_dataset(path)
        gm = ds[ds.x_wind.attrs["grid_mapping"]].attrs
        assert gm["grid_mapping_name"] == "lambert_conformal_conic"
        assert list(gm["standard_parallel"]) == [25.0, 25.0] and gm["longitude_of_central_meridian"] == -95.0
        u, v = ds.x_wind.values, ds.y_wind.values
        times = ds.time.values
    t_s = (times - np.datetime64("1970-01-01T00:00:00")) / np.timedelta64(1, "s")
    lat, lon = ds.latitude.values, (ds.longitude.values + 180.0) % 360.0 - 180.0
    return np.asarray(t_s, float), lat, lon, ds.gh.values.astype(float), u, v


def _independent_level(path, fmt, altitude_m, d):
    """(W_N, W_E) per epoch at ``altitude_m`` on the axes of ``d`` (lat_deg, lon_deg), as the two
    triangulations bracket them, checked against d's fields inside _assert_matches."""
    t_s, lat, lon, gh, u, v = _decode(path, fmt)
    lcc = pyproj.Proj("+proj=lcc +lat_1=25 +lat_2=25 +lat_0=25 +lon_0=265 +R=6371229")
    x, y = lcc(lon, lat)
    dx, dy = x[0, 1] - x[0, 0], y[1, 0] - y[0, 0]
    assert dx == pytest.approx(13545.0, abs=0.5) and dy == pytest.approx(13545.0, abs=0.5)   # the stated spacing
    fi = lambda la, lo: (lcc(lo, la)[0] - x[0, 0]) / dx  # noqa: E731
    fj = lambda la, lo: (lcc(lo, la)[1] - y[0, 0]) / dy  # noqa: E731
    g = np.radians(np.sin(np.radians(25.0)) * (lon - (265.0 - 360.0)))   # n (lon - LoV), + east of LoV
    out = []
    for k in range(t_s.size):
        ug, vg = (_column_interp(gh[k], f[k], altitude_m) for f in (u, v))
        out.append((-np.sin(g) * ug + np.cos(g) * vg, np.cos(g) * ug + np.sin(g) * vg, lat, lon, fj, fi))
    return t_s, out


@pytest.mark.parametrize("fmt", ["grib", "nc"])
def test_every_epoch_and_level_of_a_file(files, syn, fmt):
    levels = [300.0, 487.68, 700.0]
    g = read_forecast(files[fmt], REGION, levels)
    np.testing.assert_array_equal(g.levels_m, levels)
    assert g.wind_north_mps.shape[:2] == (5, 3)
    # every level of every epoch against the file decoded here (measured: 1.2e-6 m/s GRIB, cfgrib decodes
    # to float32; 6e-11 m/s NetCDF, the two triangulations' arithmetic): tolerances 1e-5 and 5e-10
    tol = {"grib": 1e-5, "nc": 5e-10}[fmt]
    for k, z in enumerate(levels):
        t_s, per_epoch = _independent_level(files[fmt], fmt, z, g)
        # all 5 epochs, at the valid times the file states (decoded here)
        np.testing.assert_array_equal(g.times_s, t_s)
        for i, (wn, we, lat, lon, fj, fi) in enumerate(per_epoch):
            _assert_matches(g.wind_north_mps[i, k], lat, lon, wn, fj, fi, g, tol)
            _assert_matches(g.wind_east_mps[i, k], lat, lon, we, fj, fi, g, tol)
    # the planted shear (dW_N/dz = 4 m/s per km, dW_E/dz = -2) between 300 and 700 m, away from the noise
    dn = np.mean(g.wind_north_mps[:, 2] - g.wind_north_mps[:, 0]) / 0.4
    de = np.mean(g.wind_east_mps[:, 2] - g.wind_east_mps[:, 0]) / 0.4
    assert dn == pytest.approx(syn.spec.shear_mps_per_km[0], abs=0.05)
    assert de == pytest.approx(syn.spec.shear_mps_per_km[1], abs=0.05)


def test_plan_with_a_forecast_file_uses_its_epochs(files, syn):
    r = subprocess.run([EXE, "plan", "--origin", "40.703869,-74.176071", "--destination", "40.45,-74.0",
                        "--wind", files["grib"], "--json"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["solver_status"] == "OK"
    # The README's rules, evaluated here: the flight departs at the file's first epoch (no --departure), the
    # wind is linear in time between epochs and held beyond the ends, and wind_epochs_used_s lists the epochs
    # whose weight is non-zero during the flight. The weights are those of linear interpolation (np.interp
    # of each epoch's indicator: linear between, held beyond), sampled densely over the flight; the epochs
    # are the file's valid times decoded by cfgrib
    t, *_ = _decode(files["grib"], "grib")
    t0, t1 = t[0], t[0] + out["duration_s"]
    flight = np.linspace(t0, t1, 20001)
    weight = np.array([np.interp(flight, t, np.eye(t.size)[i]) for i in range(t.size)])
    want = [float(t[i]) for i in range(t.size) if weight[i].max() > 0]
    assert out["wind_epochs_used_s"] == want and 2 <= len(want) < t.size
    assert "warnings" not in out


def test_wind_field_node_publishes_a_file_as_one_4d_cloud(files, syn):
    pytest.importorskip("rclpy")
    from evtol_wind_planner.nodes.wind_field_node import PARAMS, build_cloud
    from msg_adapters.wind_cloud import cloud_to_grid

    p = {k: v[0] for k, v in PARAMS.items()}
    p.update(file=files["nc"], region=list(REGION), levels=[300.0, 600.0])
    m = build_cloud(p)
    assert {f.name for f in m.fields} >= {"time", "altitude"}
    g = cloud_to_grid(m)
    np.testing.assert_array_equal(g.levels_m, [300.0, 600.0])
    # both levels of every epoch against the file decoded here (as above; measured 5.9e-11 m/s, 5e-10)
    for k, z in enumerate((300.0, 600.0)):
        t_s, per_epoch = _independent_level(files["nc"], "nc", z, g)
        np.testing.assert_array_equal(g.times_s, t_s)
        for i, (wn, we, lat, lon, fj, fi) in enumerate(per_epoch):
            _assert_matches(g.wind_north_mps[i, k], lat, lon, wn, fj, fi, g, 5e-10)
            _assert_matches(g.wind_east_mps[i, k], lat, lon, we, fj, fi, g, 5e-10)
