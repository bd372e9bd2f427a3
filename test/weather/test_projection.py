"""Projections from the GRIB grid description / CF grid_mapping, the meridian convergence and the wind
rotation, against independent references: ecCodes' own PROJ string of each real grid (``projString``),
the grid spacing Dx/Dy, finite differences of a pyproj projection built here, and the analytic Lambert
angle n (lon - LoV) with n from Snyder (1987) eq. 15-3."""

import os

import eccodes as ec
import numpy as np
import pyproj
import pytest

from evtol_wind_planner.weather.isa import pressure_altitude_m
from evtol_wind_planner.weather.projection import UnsupportedGrid, earth_to_grid, from_cf, from_grib, grid_to_earth

DATA = os.path.join(os.path.dirname(__file__), "data")


def _first_message(name):
    with open(os.path.join(DATA, name), "rb") as fh:
        h = ec.codes_grib_new_from_file(fh)
    keys = {}
    for k in ("edition", "gridType", "shapeOfTheEarth", "earthIsOblate", "radius", "earthMajorAxisInMetres",
              "earthMinorAxisInMetres", "Latin1InDegrees", "Latin2InDegrees", "LaDInDegrees", "LoVInDegrees",
              "orientationOfTheGridInDegrees", "projectionCentreFlag", "projString", "Nx", "Ny",
              "DxInMetres", "DyInMetres"):
        if ec.codes_is_defined(h, k):
            try:
                keys[k] = ec.codes_get(h, k)
            except ec.GribInternalError:   # e.g. no projString for a rotated grid
                pass
    lat, lon = ec.codes_get_array(h, "latitudes"), ec.codes_get_array(h, "longitudes")
    ec.codes_release(h)
    return keys, lat, lon


PROJECTED = ["nam_awp211_uvgh_1000-850hPa.grib2",            # Lambert, GRIB2, sphere 6371229 m
             "lambert_grid.grib",                            # Lambert, GRIB1, sphere 6367470 m
             "CMC_reg_WIND_ISBL_300_ps60km_2010052400_P012.grib",   # polar stereographic, GRIB1
             "polar_stereo.grib2",                           # polar stereographic, GRIB2 (iris sample data)
             "dspr.temp.bin",                                # Mercator, GRIB2, sphere 6371200 m
             "no-radius-shapeOfEarth-7.grb2"]                # Lambert secant 46/49, ellipsoid (shape 7)


@pytest.mark.parametrize("name", PROJECTED)
def test_crs_reproduces_eccodes_grid(name):
    keys, lat, lon = _first_message(name)
    gp = from_grib(keys.get)
    ref = pyproj.Proj(keys["projString"])       # ecCodes' own description of the grid
    mine = pyproj.Proj(gp.crs)
    x, y = mine(lon, lat)
    xr, yr = ref(lon, lat)
    assert np.abs(x - xr).max() < 1e-6 and np.abs(y - yr).max() < 1e-6
    # and the grid points eccodes computed sit Dx, Dy apart on it
    X, Y = x.reshape(keys["Ny"], keys["Nx"]), y.reshape(keys["Ny"], keys["Nx"])
    assert np.abs(np.diff(X, axis=1) - keys["DxInMetres"]).max() < 1e-3
    assert np.abs(np.abs(np.diff(Y, axis=0)) - keys["DyInMetres"]).max() < 1e-3


@pytest.mark.parametrize("name", PROJECTED)
def test_convergence_is_the_meridian_direction(name):
    """gamma = angle of the grid's +y axis east of true north: from finite differences along the meridian."""
    keys, lat, lon = _first_message(name)
    gp = from_grib(keys.get)
    p = pyproj.Proj(keys["projString"])
    lat, lon = lat[::97], lon[::97]
    x0, y0 = p(lon, lat)
    x1, y1 = p(lon, lat + 1e-5)
    gamma_fd = np.degrees(np.arctan2(-(x1 - x0), y1 - y0))   # true north leans toward -x where gamma > 0
    assert np.abs(gp.convergence_deg(lat, lon) - gamma_fd).max() < 1e-4


def test_lambert_convergence_is_n_times_lon_minus_lov():
    keys, lat, lon = _first_message("nam_awp211_uvgh_1000-850hPa.grib2")
    gp = from_grib(keys.get)
    dlon = (lon - keys["LoVInDegrees"] + 180) % 360 - 180
    assert np.abs(gp.convergence_deg(lat, lon) - np.sin(np.radians(25.0)) * dlon).max() < 1e-9
    # secant cone on a sphere (Snyder eq. 15-3; his worked example 15a: 33/45 deg -> n = 0.6304777)
    attrs = {"grid_mapping_name": "lambert_conformal_conic", "standard_parallel": [33.0, 45.0],
             "longitude_of_central_meridian": -96.0, "latitude_of_projection_origin": 23.0,
             "earth_radius": 6371229.0}
    p1, p2 = np.radians(33.0), np.radians(45.0)
    n = np.log(np.cos(p1) / np.cos(p2)) / np.log(np.tan(np.pi / 4 + p2 / 2) / np.tan(np.pi / 4 + p1 / 2))
    assert n == pytest.approx(0.6304777, abs=1e-7)
    cf = from_cf(attrs)
    assert cf.kind == "lambert"
    assert cf.convergence_deg(40.0, -70.0) == pytest.approx(n * 26.0, abs=1e-9)
    assert cf.convergence_deg(40.0, -120.0) == pytest.approx(-n * 24.0, abs=1e-9)


def test_polar_stereographic_and_mercator_convergence():
    ps = from_cf({"grid_mapping_name": "polar_stereographic", "straight_vertical_longitude_from_pole": -111.0,
                  "latitude_of_projection_origin": 90.0, "standard_parallel": 60.0, "earth_radius": 6367470.0})
    assert ps.convergence_deg(50.0, -100.0) == pytest.approx(11.0, abs=1e-9)   # north pole: lon - lon0
    merc = from_cf({"grid_mapping_name": "mercator", "standard_parallel": 20.0,
                    "longitude_of_projection_origin": 0.0, "earth_radius": 6371200.0})
    assert merc.convergence_deg(18.0, -70.0) == pytest.approx(0.0, abs=1e-12)
    assert from_cf({"grid_mapping_name": "latitude_longitude"}).is_latlon


def test_cf_stereographic_reproduces_the_files_coordinates():
    """Met Office/EUMETSAT MSG image (iris sample data): CF ``stereographic`` grid_mapping, x/y axes and 2-D
    lat/lon in the file; the CRS from the grid_mapping maps the file's lat/lon onto its x/y."""
    import xarray as xr
    with xr.open_dataset(os.path.join(DATA, "toa_brightness_stereographic.nc")) as ds:
        gp = from_cf(ds["stereographic"].attrs)
        X, Y = np.meshgrid(ds.x.values.astype(float), ds.y.values.astype(float))
        x, y = pyproj.Proj(gp.crs)(ds.lon.values.astype(float), ds.lat.values.astype(float))
    # lat/lon are float32 in the file (~4e-6 deg, ~0.5 m); measured 1.2 m max
    assert np.abs(x - X).max() < 3.0 and np.abs(y - Y).max() < 3.0
    assert gp.convergence_deg(60.0, -35.0 + 20.0) == pytest.approx(20.0, abs=1e-6)  # north pole: lon - lon0


def test_cf_rotated_pole_refused():
    import xarray as xr
    with xr.open_dataset(os.path.join(DATA, "rotated_pole.nc")) as ds:
        with pytest.raises(UnsupportedGrid, match="rotated lat/lon"):
            from_cf(ds["rotated_latitude_longitude"].attrs)


def test_cf_lambert_matches_a_hand_written_proj_string():
    cf = from_cf({"grid_mapping_name": "lambert_conformal_conic", "standard_parallel": [25.0, 25.0],
                  "longitude_of_central_meridian": -95.0, "latitude_of_projection_origin": 25.0,
                  "earth_radius": 6371229.0})
    ref = pyproj.Proj("+proj=lcc +lat_1=25 +lat_2=25 +lat_0=25 +lon_0=-95 +R=6371229")
    lon, lat = np.array([-120.0, -95.0, -74.2]), np.array([30.0, 40.7, 47.0])
    assert np.allclose(pyproj.Proj(cf.crs)(lon, lat), ref(lon, lat), atol=1e-6, rtol=0)


@pytest.mark.parametrize("name,what", [("spherical_harmonics.grib", "spherical harmonics"),
                                       ("reduced_gg.grib", "reduced Gaussian"),
                                       ("tiggelam_cnmc_sfc.grib2", "rotated lat/lon")])
def test_unsupported_grids_named(name, what):
    keys, _, _ = _first_message(name) if name != "spherical_harmonics.grib" else ({"gridType": "sh"}, 0, 0)
    with pytest.raises(UnsupportedGrid, match=what):
        from_grib(keys.get)


def test_rotation_roundtrip_and_due_north():
    a = np.radians(np.sin(np.radians(25)) * 20.82)         # ~8.80 deg at KEWR on the RAP grid
    ug, vg = earth_to_grid(0.0, 20.0, a)                  # due north 20 m/s
    assert ug == pytest.approx(-20 * np.sin(a)) and vg == pytest.approx(20 * np.cos(a))
    ue, vn = grid_to_earth(ug, vg, a)
    assert ue == pytest.approx(0.0, abs=1e-12) and vn == pytest.approx(20.0, abs=1e-12)


# ICAO Doc 7488/3 (Manual of the ICAO Standard Atmosphere) table values, pressure (hPa) -> altitude (m)
ICAO_TABLE = [(1013.25, 0.0), (1000.0, 111.0), (850.0, 1457.0), (700.0, 3012.0), (500.0, 5574.0),
              (300.0, 9164.0), (250.0, 10363.0), (200.0, 11784.0), (100.0, 16180.0), (50.0, 20576.0),
              (10.0, 31055.0)]


def test_isa_pressure_altitude_against_the_icao_table():
    p, h = np.array(ICAO_TABLE).T
    # the table rounds to whole metres
    assert np.abs(pressure_altitude_m(p * 100.0) - h).max() <= 0.5
    assert pressure_altitude_m(101325.0) == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(ValueError, match="pressure_Pa"):
        pressure_altitude_m(0.01)
