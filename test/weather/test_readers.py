"""Readers: GRIB2 and NetCDF, Lambert and regular grids, 1600 ft interpolation, rotation, resampling.

Truth is the synthetic generator's planted field (``evtol_wind_planner.weather.synthetic``), whose
grid-relative winds are built by finite differences of the projection, not with the reader's angle."""

import numpy as np
import pyproj
import pytest

from evtol_wind_planner.weather import read_native, read_wind, synthetic
from evtol_wind_planner.wind import GridWind, WindError


def test_grib_grid_matches_projection(files, syn):
    """eccodes' latitudes/longitudes of the Lambert grid agree with our projection (to < 1e-5 deg)."""
    nw = read_native(files["grib"])
    assert nw.grid_name == "lambert" and nw.grid_relative
    assert np.abs(nw.lat_deg - syn.lat_deg).max() < 1e-5
    assert np.abs(nw.lon_deg - syn.lon_deg).max() < 1e-5
    # the reader's CRS is the synthetic grid's Lambert (LoV -95, tangent at 25 N, R 6371229 m): same x, y
    ref = pyproj.Proj("+proj=lcc +lat_1=25 +lat_2=25 +lat_0=25 +lon_0=-95 +R=6371229")
    mine = pyproj.Proj(nw.projection.crs)
    assert np.allclose(mine(nw.lon_deg, nw.lat_deg), ref(nw.lon_deg, nw.lat_deg), atol=1e-6, rtol=0)
    assert nw.u.shape == (5, 5, 14, 16) and list(nw.level_values) == [900, 925, 950, 975, 1000]


@pytest.mark.parametrize("fmt", ["grib", "nc", "latlon", "grib-latlon"])
def test_read_back_planted_field(files, syn, fmt):
    """At 1600 ft the read field equals the planted plane + noise, to the resampling error."""
    d = read_wind(files[fmt])
    assert d.wind_north_mps.shape[0] == 5 and np.allclose(np.diff(d.lat_deg), 10 / 111.195, rtol=1e-3)
    k = syn.truth["strongest_index"]
    la, lo = np.meshgrid(np.radians(d.lat_deg), np.radians(d.lon_deg), indexing="ij")
    aN, bN, cN = syn.truth["north"]
    aE, bE, cE = syn.truth["east"]
    errN = d.wind_north_mps[k] - (aN + bN * la + cN * lo)
    errE = d.wind_east_mps[k] - (aE + bE * la + cE * lo)
    exact = fmt in ("latlon", "grib-latlon")    # noise-free lat/lon files: a plane is interpolated exactly
    tol = 1e-3 if exact else 3 * syn.spec.noise_mps
    assert np.abs(errN).max() < tol and np.abs(errE).max() < tol
    assert abs(errN.mean()) < 0.2 and abs(errE.mean()) < 0.2   # no bias from level or rotation
    assert "1600 ft MSL (487.68 m)" in d.level
    assert ("975-950 hPa" in d.level) if fmt != "latlon" else ("400-650 m" in d.level)
    assert ("rotated" in d.notes["rotation"]) == (fmt in ("grib", "nc"))


def test_grib_and_netcdf_agree(files):
    g, n = read_wind(files["grib"]), read_wind(files["nc"])
    assert np.allclose(g.wind_north_mps, n.wind_north_mps, atol=1e-3)  # 24-bit GRIB packing
    assert np.allclose(g.wind_east_mps, n.wind_east_mps, atol=1e-3)


@pytest.mark.parametrize("fmt", ["grib", "nc"])
def test_due_north_comes_back_due_north(tmp_path, fmt):
    """Earth-relative 20 m/s due north, planted through grid-relative u/v ~9 deg rotated."""
    spec = synthetic.SyntheticSpec(north=(20.0, 0.0, 0.0), east=(0.0, 0.0, 0.0), noise_mps=0.0, n_epochs=1,
                                   strongest_index=0, epoch_scale=(1.0,), shear_mps_per_km=(0.0, 0.0))
    s = synthetic.make_synthetic(spec)
    assert np.abs(s.u_grid).min() > 2.5      # the file really holds grid-relative, rotated components
    path = (synthetic.write_grib if fmt == "grib" else synthetic.write_netcdf)(tmp_path / f"north.{fmt}", s)
    d = read_wind(path)
    assert np.abs(d.wind_east_mps).max() < 2e-3
    assert np.abs(d.wind_north_mps - 20.0).max() < 2e-3
    assert "rotated to earth-relative" in d.notes["rotation"]


def test_region_crop_and_time_window(files, syn):
    d = read_wind(files["grib"], region_deg=(40.4, 41.0, -74.6, -73.7), start_s=syn.times_s[1], end_s=syn.times_s[3])
    assert d.n_time == 3 and np.allclose(d.times_s, syn.times_s[1:4])
    assert d.lat_deg[0] == pytest.approx(40.4) and d.lat_deg[-1] <= 41.0
    assert d.lon_deg[0] == pytest.approx(-74.6) and d.lon_deg[-1] <= -73.7
    g = d.grid_wind()
    assert isinstance(g, GridWind) and g.n_time == 3
    wn, we = g.wind_mps(np.radians(40.7), np.radians(-74.18), syn.times_s[3])
    k = syn.truth["strongest_index"]
    i, j = np.argmin(np.abs(d.lat_deg - 40.7)), np.argmin(np.abs(d.lon_deg + 74.18))
    assert float(wn) == pytest.approx(d.wind_north_mps[k - 1, i, j], abs=1.5)


def test_errors_name_the_file(tmp_path, files):
    bad = tmp_path / "junk.grib2"
    bad.write_bytes(b"hello world")
    with pytest.raises(WindError, match="junk.grib2: not a GRIB2 or NetCDF"):
        read_wind(bad)
    with pytest.raises(WindError, match="cannot be read"):
        read_wind(tmp_path / "missing.nc")
    with pytest.raises(WindError, match="not covered"):
        read_wind(files["grib"], region_deg=(30, 31, -100, -99))
    import xarray as xr
    ds = xr.open_dataset(files["nc"]).drop_vars("gh")
    ds.to_netcdf(tmp_path / "nogh.nc")
    # without gh: ISA pressure altitude, said in the level. The synthetic gh is ISA + a wave of <= 25 m + 8 m
    # per epoch (<= 57 m), times the 4 m/s/km shear: <= 0.23 m/s apart; measured 0.18 m/s
    d_isa, d_gh = read_wind(tmp_path / "nogh.nc"), read_wind(files["nc"])
    assert "via ISA pressure altitude (no gh)" in d_isa.level
    assert np.abs(d_isa.wind_north_mps - d_gh.wind_north_mps).max() < 0.25
    nogh = synthetic.write_grib(tmp_path / "nogh.grib2", synthetic.make_synthetic(), with_gh=False)
    assert "isobaricInhPa levels 975-950 hPa via ISA pressure altitude (no gh)" in read_wind(nogh).level
    with pytest.raises(WindError, match="no epochs"):
        read_wind(files["nc"], start_s=0, end_s=10)


def test_incomplete_gh_falls_back_to_isa_and_says_so(tmp_path):
    """gh on some levels only: ISA for all, and the level text says how many gh fields there were."""
    import eccodes as ec
    full = synthetic.write_grib(tmp_path / "full.grib2", synthetic.make_synthetic())
    part = tmp_path / "part.grib2"
    dropped = 0
    with open(full, "rb") as src, open(part, "wb") as dst:
        while (h := ec.codes_grib_new_from_file(src)) is not None:
            if ec.codes_get(h, "shortName") == "gh" and ec.codes_get(h, "level") == 950:
                dropped += 1           # 950 hPa gh left out at every epoch
            else:
                ec.codes_write(h, dst)
            ec.codes_release(h)
    assert dropped == 5
    d = read_wind(part)
    assert "via ISA pressure altitude (gh on 20 of 25 level-epochs only)" in d.level


def test_read_wind_levels_on_altitude_levels(files, syn):
    """NetCDF on altitude levels 150/400/650/900 m MSL (noise-free planted plane + linear shear): by default
    the file's own four heights, each read directly; values at 400 and 700 m equal the planted field there."""
    from evtol_wind_planner.weather import read_wind_levels
    wl = read_wind_levels(files["latlon"])
    assert np.array_equal(wl.altitudes_m, [150.0, 400.0, 650.0, 900.0])
    assert wl.wind_north_mps.shape[:2] == (5, 4)
    wl = read_wind_levels(files["latlon"], levels_m=[400.0, 700.0])
    k = syn.truth["strongest_index"]
    la, lo = np.meshgrid(np.radians(wl.lat_deg), np.radians(wl.lon_deg), indexing="ij")
    aN, bN, cN = syn.truth["north"]
    for j, z in enumerate((400.0, 700.0)):
        planted = aN + bN * la + cN * lo + syn.spec.shear_mps_per_km[0] * (z - 487.68) / 1000.0
        assert np.abs(wl.wind_north_mps[k, j] - planted).max() < 1e-11  # a plane is interpolated exactly (3e-13)
    with pytest.raises(WindError, match="levels_m"):
        read_wind_levels(files["latlon"], levels_m=[700.0, 400.0])
