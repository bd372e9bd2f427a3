"""Ensembles in (issue 21 part 1): GRIB2 members (one file, or one file per member) and NetCDF member /
realization dimensions read into an EnsembleWind; ``plan --wind ENSEMBLE`` plans in the member mean and flies
the plan in every member (part 2: the odds); wind_field_node publishes every member.

Files are written here (:mod:`ensemble_files`, eccodes and xarray) in the ECMWF ENS / NCEP GEFS layouts.
Truth: (1) the same files decoded independently (cfgrib's ``number`` dimension via xarray, eccodes message
by message); (2) the planted fields: member n has, at every level, a plane in latitude/longitude plus a
linear shear in ITS OWN geopotential height (gh shifted by 12 m per member number), so linear
interpolation in height at any altitude z gives A_n + B (lat - 40) + C (lon + 74) + s (z - 487.68 m) +
0.5 m/s per 3 h exactly, and the linear resampling reproduces a plane: a member interpolated with another
member's heights would be off by s x 12 m x n (0.19 m/s for n = 4)."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import ensemble_files as E
from evtol_wind_planner.ensemble import EnsembleWind
from evtol_wind_planner.weather import read_native, read_wind, read_wind_levels
from evtol_wind_planner.weather.forecast import read_forecast
from evtol_wind_planner.wind import GridWind, WindError

EXE = str(Path(sys.executable).with_name("evtol-wind-planner"))
LAT = np.round(39.0 + 0.25 * np.arange(11), 6)          # 39 .. 41.5 N
LON = np.round(-75.5 + 0.25 * np.arange(13), 6)         # 75.5 .. 72.5 W
BASE = E.utc(2025, 1, 16, 0)
STEPS_H = (0, 3, 6)
LEVELS_HPA = (1000.0, 925.0, 850.0)
NUMBERS = (0, 1, 2, 3, 4)
A_N = {0: 5.0, 1: -10.0, 2: -5.0, 3: 0.0, 4: 10.0}      # m/s, the members' offsets (mean 0); others 0.75 n - 4
B_N, C_N, B_E, C_E = 3.0, -2.0, -1.5, 4.0               # m/s per degree
SHEAR = (4.0, -2.5)                                     # m/s per km, north and east
REGION = (39.6, 40.9, -74.8, -73.2)
Z_REF = 487.68


def planted(n, z_m, step_i, lat=LAT, lon=LON):
    """(north, east) of member n at height z_m (m MSL), epoch index step_i, on the grid (lat, lon)."""
    la, lo = np.meshgrid(lat, lon, indexing="ij")
    a = A_N.get(n, 0.75 * n - 4.0)
    wn = a + B_N * (la - 40) + C_N * (lo + 74) + SHEAR[0] * (z_m - Z_REF) / 1000 + 0.5 * step_i
    we = -0.5 * a + B_E * (la - 40) + C_E * (lo + 74) + SHEAR[1] * (z_m - Z_REF) / 1000 - 0.25 * step_i
    return wn, we


def member_fields(n, lat=LAT, lon=LON, steps=STEPS_H):
    """u, v, gh (step, level, lat, lon) of member n: its gh is ISA + 12 m x n + a slope in latitude."""
    la = np.meshgrid(lat, lon, indexing="ij")[0]
    gh = np.array([[E.isa_height_m(p) + 12.0 * n + 20.0 * (la - 40) for p in LEVELS_HPA] for _ in steps])
    u = np.empty_like(gh)
    v = np.empty_like(gh)
    for i in range(len(steps)):
        for j in range(len(LEVELS_HPA)):
            wn, we = planted(n, gh[i, j], i, lat, lon)     # the plane + shear at this sample's own height
            u[i, j], v[i, j] = we, wn
    return {"u": u, "v": v, "gh": gh}


@pytest.fixture(scope="module")
def grib(tmp_path_factory):
    d = tmp_path_factory.mktemp("ens")
    members = {n: member_fields(n) for n in NUMBERS}
    out = {}
    for layout in ("ecmwf", "gefs"):
        out[layout] = E.write_grib_ensemble(d / f"{layout}.grib2", LAT, LON, BASE, STEPS_H, LEVELS_HPA, members,
                                            layout=layout)[0]
    per = d / "gefs_members"
    per.mkdir()
    out["per_member"] = E.write_grib_ensemble(per, LAT, LON, BASE, STEPS_H, LEVELS_HPA, members, per_member=True)
    (per / "gec00.grib2.idx").write_text("1:0:d=2025011600:UGRD:1000 mb:anl:ENS=low-res ctl\n")  # as NOMADS ships
    out["dir"] = str(per)
    return out


def cfgrib_u(path, layout):
    """u by member number with cfgrib (xarray): (number, step, isobaricInhPa, latitude, longitude), latitudes
    ascending. ECMWF's control (dataType cf) and perturbed members (pf) are two cfgrib datasets, as with the
    real ENS files."""
    import xarray as xr

    filters = [{"dataType": "cf"}, {"dataType": "pf"}] if layout == "ecmwf" else [{}]
    parts = []
    for f in filters:
        ds = xr.open_dataset(path, engine="cfgrib", backend_kwargs={"indexpath": "", "filter_by_keys": f})
        u = ds["u"]
        if "number" not in u.dims:
            u = u.expand_dims(number=[int(ds["number"])])
        parts.append(u)
    u = xr.concat(parts, "number").sortby("number").sortby("latitude").sortby("isobaricInhPa")
    return u


@pytest.mark.parametrize("layout", ["ecmwf", "gefs"])
def test_every_member_of_a_grib_file_as_cfgrib_decodes_it(grib, layout):
    nw = read_native(grib[layout])
    assert nw.members == NUMBERS
    assert nw.u.shape == (5, 3, 3, LAT.size, LON.size)
    assert list(nw.level_values) == [850.0, 925.0, 1000.0]
    np.testing.assert_array_equal(nw.times_s, BASE + 3600.0 * np.array(STEPS_H))
    ref = cfgrib_u(grib[layout], layout)
    np.testing.assert_array_equal(ref["number"].values, NUMBERS)
    np.testing.assert_array_equal(ref["latitude"].values, nw.lat_deg[:, 0])
    np.testing.assert_array_equal(nw.u.astype(np.float32), ref.values)   # the same decoded values (cfgrib: float32)
    assert "ensemble of 5 members (numbers 0..4)" in nw.notes and "numberOfForecastsInEnsemble" in nw.notes


def test_per_member_files_read_as_eccodes_decodes_them(grib):
    nw = read_native(grib["per_member"])      # a list of paths, one file per member
    ref = E.decode_with_eccodes(grib["per_member"], "gh")
    assert nw.members == NUMBERS and len(ref) == 5 * 3 * 3
    for (n, t, p), vals in ref.items():
        k, i, j = NUMBERS.index(n), list(nw.times_s).index(t), list(nw.level_values).index(p)
        np.testing.assert_array_equal(nw.heights_m[k, i, j], vals)
    assert "from 5 files" in nw.notes


@pytest.mark.parametrize("layout", ["ecmwf", "gefs"])
def test_read_forecast_gives_every_member_at_its_own_heights(grib, layout):
    ens = read_forecast(grib[layout], REGION, [300.0, Z_REF, 700.0])
    assert isinstance(ens, EnsembleWind) and ens.numbers == NUMBERS and ens.control_index == 0
    np.testing.assert_array_equal(ens.levels_m, [300.0, Z_REF, 700.0])
    np.testing.assert_array_equal(ens.epochs_s, BASE + 3600.0 * np.array(STEPS_H))
    assert ens.lat_deg[0] == pytest.approx(REGION[0]) and ens.lon_deg[0] == pytest.approx(REGION[2])
    worst = 0.0
    for k, n in enumerate(NUMBERS):
        m = ens.member(k)
        for i in range(3):
            for j, z in enumerate((300.0, Z_REF, 700.0)):
                wn, we = planted(n, z, i, m.lat_deg, m.lon_deg)
                worst = max(worst, np.abs(m.wind_north_mps[i, j] - wn).max(), np.abs(m.wind_east_mps[i, j] - we).max())
    assert worst < 2e-4      # 24-bit packing of u/v (~2e-6 m/s) and gh (~1e-4 m); measured ~1e-5
    wn, we = planted(3, Z_REF, 1, ens.lat_deg, ens.lon_deg)   # A_3 = 0 = the mean of the offsets
    np.testing.assert_allclose(ens.mean().wind_north_mps[1, 1], wn, rtol=0, atol=2e-4)
    np.testing.assert_allclose(ens.mean().wind_east_mps[1, 1], we, rtol=0, atol=2e-4)


def test_one_file_per_member_as_a_list_a_directory_or_a_glob(grib):
    one = read_forecast(grib["gefs"], REGION)
    for source in (grib["per_member"], grib["dir"], grib["dir"] + "/gep0[1-4].grib2", grib["dir"] + "/*.grib2"):
        ens = read_forecast(source, REGION)
        want = NUMBERS[1:] if isinstance(source, str) and "[" in source else NUMBERS
        assert ens.numbers == want, source
        for n in want:
            np.testing.assert_array_equal(ens.member(ens.numbers.index(n)).wind_north_mps,
                                          one.member(n).wind_north_mps)
            np.testing.assert_array_equal(ens.member(ens.numbers.index(n)).wind_east_mps,
                                          one.member(n).wind_east_mps)
    assert read_forecast(grib["dir"] + "/gep0[1-4].grib2", REGION).control_index is None


def test_a_file_of_one_member_reads_as_before(tmp_path):
    path = E.write_grib_ensemble(tmp_path / "gep03.grib2", LAT, LON, BASE, STEPS_H, LEVELS_HPA,
                                 {3: member_fields(3)})[0]
    g = read_forecast(path, REGION)
    assert isinstance(g, GridWind) and read_native(path).members == ()
    wn, we = planted(3, Z_REF, 2, g.lat_deg, g.lon_deg)
    np.testing.assert_allclose(g.wind_north_mps[2], wn, rtol=0, atol=2e-4)


def test_read_wind_keeps_one_member_and_says_so(grib):
    d = read_wind(grib["gefs"], REGION)
    assert d.notes["reader"].endswith("ensemble member 0 of 5 (WindData holds one member)")
    wn, _ = planted(0, Z_REF, 0, d.lat_deg, d.lon_deg)
    np.testing.assert_allclose(d.wind_north_mps[0], wn, rtol=0, atol=2e-4)
    with pytest.raises(WindError, match=r"an ensemble of 5 members is not one GridWind; WindLevels\.wind\(\)"):
        read_wind_levels(grib["gefs"], REGION, [Z_REF]).grid_wind()


# -- NetCDF ------------------------------------------------------------------------------------------------
def write_nc(path, dim="member", numbers=NUMBERS, order=None, coord=True, nan_member=None):
    """eastward/northward_wind on altitude levels (m MSL) with a member dimension ``dim`` in ``order``."""
    import pandas as pd
    import xarray as xr

    order = order or (dim, "time", "altitude", "lat", "lon")
    alts = np.array([150.0, 400.0, 650.0, 900.0])
    wn = np.empty((len(numbers), 3, alts.size, LAT.size, LON.size))
    we = np.empty_like(wn)
    for k, n in enumerate(numbers):
        for i in range(3):
            for j, z in enumerate(alts):
                wn[k, i, j], we[k, i, j] = planted(n, z, i)
    if nan_member is not None:
        wn[numbers.index(nan_member), 1, 2, 5, 6] = np.nan
    dims = tuple(order)               # dimension names, ``dim`` among them
    perm = [("member", "time", "altitude", "lat", "lon").index("member" if d == dim else d) for d in order]
    coords = {"time": pd.to_datetime((BASE + 3600.0 * np.array(STEPS_H)) * 1e9),
              "altitude": ("altitude", alts, {"units": "m", "standard_name": "altitude"}),
              "lat": ("lat", LAT, {"units": "degrees_north"}), "lon": ("lon", LON, {"units": "degrees_east"})}
    if coord:
        coords[dim] = (dim, np.asarray(numbers), {"standard_name": "realization"} if dim == "realization" else {})
    ds = xr.Dataset({"northward_wind": (dims, wn.transpose(perm), {"standard_name": "northward_wind", "units": "m s-1"}),
                     "eastward_wind": (dims, we.transpose(perm), {"standard_name": "eastward_wind", "units": "m s-1"})},
                    coords=coords)
    ds.to_netcdf(path)
    return str(path)


@pytest.mark.parametrize("dim, order", [
    ("member", ("member", "time", "altitude", "lat", "lon")),
    ("realization", ("time", "realization", "altitude", "lat", "lon")),   # not the leading dimension
    ("number", ("time", "altitude", "number", "lat", "lon")),
])
def test_netcdf_member_dimension(tmp_path, dim, order):
    import xarray as xr

    numbers = (0, 3, 7, 11, 12)
    path = write_nc(tmp_path / f"{dim}.nc", dim, numbers, order)
    # the file holds the planted values (decoded with xarray, independent of the readers)
    with xr.open_dataset(path) as ds:
        wn4 = ds["northward_wind"].sel({dim: 7}).isel(time=2).sel(altitude=650.0).values
    np.testing.assert_allclose(wn4, planted(7, 650.0, 2)[0], rtol=0, atol=1e-12)
    ens = read_forecast(path, REGION, [400.0, 700.0])
    assert isinstance(ens, EnsembleWind) and ens.numbers == numbers and ens.control_index == 0
    for k, n in enumerate(numbers):
        for j, z in enumerate((400.0, 700.0)):
            wn, we = planted(n, z, 2, ens.lat_deg, ens.lon_deg)
            np.testing.assert_allclose(ens.member(k).wind_north_mps[2, j], wn, rtol=0, atol=1e-10)
            np.testing.assert_allclose(ens.member(k).wind_east_mps[2, j], we, rtol=0, atol=1e-10)


def test_netcdf_one_file_per_member_with_a_scalar_member_coordinate(tmp_path):
    """cfgrib writes a member's file with a scalar ``number`` coordinate; each such file is one member."""
    import xarray as xr

    path = write_nc(tmp_path / "all.nc", "number", (0, 1, 2))
    paths = []
    with xr.open_dataset(path) as ds:
        for n in (2, 0, 1):
            p = tmp_path / f"m{n}.nc"
            ds.sel(number=n).to_netcdf(p)            # keeps number as a scalar coordinate
            paths.append(str(p))
    ens = read_forecast(paths, REGION)
    assert ens.numbers == (0, 1, 2)
    wn, _ = planted(2, Z_REF, 1, ens.lat_deg, ens.lon_deg)
    np.testing.assert_allclose(ens.member(2).wind_north_mps[1], wn, rtol=0, atol=1e-10)
    with pytest.raises(WindError, match=r"m0\.nc: member number 0 again \(already in .*m0\.nc\)"):
        read_forecast([paths[1], paths[1]], REGION)


def test_netcdf_member_rejections(tmp_path):
    with pytest.raises(WindError, match=r"missing values inside the region .* \(member 3\)"):
        read_forecast(write_nc(tmp_path / "nan.nc", nan_member=3), REGION)
    import xarray as xr
    path = write_nc(tmp_path / "frac.nc")
    with xr.open_dataset(path) as ds:
        ds = ds.load().assign_coords(member=[0.0, 1.0, 2.5, 3.0, 4.0])
    ds.to_netcdf(tmp_path / "frac2.nc")
    with pytest.raises(WindError, match=r"frac2\.nc: member coordinate 'member' \[0\.0, 1\.0, 2\.5, 3\.0, 4\.0\]: "
                                        r"expected integer member numbers >= 0"):
        read_forecast(tmp_path / "frac2.nc", REGION)
    # no coordinate variable: the members by position
    ens = read_forecast(write_nc(tmp_path / "nocoord.nc", coord=False, numbers=(0, 1, 2)), REGION)
    assert ens.numbers == (0, 1, 2)


# -- bad ensembles: each names the member and what differs -------------------------------------------------
def _per_member(tmp_path, overrides):
    """One file per member; ``overrides``: number -> dict(lat=, lon=, steps=, fields=) for that member."""
    d = tmp_path / "members"
    d.mkdir()
    for n in NUMBERS:
        o = overrides.get(n, {})
        lat, lon, steps = o.get("lat", LAT), o.get("lon", LON), o.get("steps", STEPS_H)
        E.write_grib_ensemble(d, lat, lon, BASE, steps, LEVELS_HPA, {n: member_fields(n, lat, lon, steps)},
                              per_member=True)
    return str(d)


def test_a_member_file_on_another_grid_is_named(tmp_path):
    d = _per_member(tmp_path, {2: {"lat": LAT + 0.25}})
    with pytest.raises(WindError, match=r"gep02\.grib2: member 2: grid points differ from member 0 "
                                        r"\(.*gec00\.grib2\)'s by up to 0\.25 deg"):
        read_forecast(d, REGION)


def test_a_member_file_with_other_dimensions_is_named(tmp_path):
    d = _per_member(tmp_path, {4: {"lon": LON[:-1]}})
    with pytest.raises(WindError, match=r"gep04\.grib2: member 4: grid regular_ll 11x12 differs from member 0 "
                                        r"\(.*gec00\.grib2\)'s regular_ll 11x13"):
        read_forecast(d, REGION)


def test_a_member_file_missing_an_epoch_is_named(tmp_path):
    d = _per_member(tmp_path, {3: {"steps": (0, 3)}})
    with pytest.raises(WindError, match=r"gep03\.grib2: member 3: epochs differ from member 0 \(.*\)'s: 2 epochs "
                                        r"vs 3, missing 2025-01-16T06:00:00Z"):
        read_forecast(d, REGION)


def _one_file(tmp_path, drop):
    """All members in one file, without the messages ``drop(number, short, step_h, level_hPa)`` is true for."""
    import eccodes as ec

    full = E.write_grib_ensemble(tmp_path / "full.grib2", LAT, LON, BASE, STEPS_H, LEVELS_HPA,
                                 {n: member_fields(n) for n in NUMBERS})[0]
    out = tmp_path / "cut.grib2"
    with open(full, "rb") as src, open(out, "wb") as dst:
        while (h := ec.codes_grib_new_from_file(src)) is not None:
            key = (ec.codes_get(h, "number"), ec.codes_get(h, "shortName"), ec.codes_get(h, "forecastTime"),
                   ec.codes_get(h, "level"))
            if not drop(*key):
                ec.codes_write(h, dst)
            ec.codes_release(h)
    return str(out)


@pytest.mark.parametrize("drop, pattern", [
    (lambda n, s, t, p: n == 1 and t == 6, r"cut\.grib2: member 1: epochs differ from member 0's: 2 epochs vs 3, "
                                           r"missing 2025-01-16T06:00:00Z"),
    (lambda n, s, t, p: n == 4 and s == "v" and p == 850, r"cut\.grib2: member 4: levels isobaricInhPa 925, 1000 hPa "
                                                          r"differ from member 0's isobaricInhPa 850, 925, 1000 hPa"),
    (lambda n, s, t, p: n == 2 and s == "gh", r"cut\.grib2: member 2: heights from ISA pressure altitude \(no gh\) "
                                              r"differ from member 0's geopotential height \(gh\)"),
    (lambda n, s, t, p: n == 3 and s == "v", r"cut\.grib2: member 3: v-wind .* missing: u on isobaricInhPa but no v"),
])
def test_a_member_missing_a_field_or_an_epoch_is_named(tmp_path, drop, pattern):
    with pytest.raises(WindError, match=pattern):
        read_forecast(_one_file(tmp_path, drop), REGION)


def test_members_on_different_grids_in_one_file_are_named(tmp_path, grib):
    other = E.write_grib_ensemble(tmp_path / "m2.grib2", LAT[:-1], LON, BASE, STEPS_H, LEVELS_HPA,
                                  {2: member_fields(2, LAT[:-1])})[0]
    mixed = tmp_path / "mixed.grib2"
    keep = Path(grib["gefs"]).read_bytes()
    mixed.write_bytes(keep + Path(other).read_bytes())    # members 0-4, then member 2 again on 10 x 13 points
    with pytest.raises(WindError, match=r"mixed\.grib2: u messages on different grids: u of member 2 on regular_ll "
                                        r"130 points vs the first u's \(member 0\) regular_ll 143"):
        read_native(mixed)


def test_a_member_number_given_by_two_files_is_named(tmp_path, grib):
    with pytest.raises(WindError, match=r"gefs\.grib2: member number 0 again \(already in .*gec00\.grib2\)"):
        read_native([grib["per_member"][0], grib["gefs"]])


def test_sources_that_name_no_file(tmp_path):
    (tmp_path / "notes.txt").write_text("no forecast here")
    with pytest.raises(WindError, match=r"a directory with no GRIB2 or NetCDF file \(1 other files\)"):
        read_native(tmp_path)
    with pytest.raises(WindError, match=r"gep\*\.grib2: no file matches this pattern"):
        read_native(str(tmp_path / "gep*.grib2"))
    with pytest.raises(WindError, match="an empty list of files"):
        read_native([])


# -- plan --wind ENSEMBLE and the wind_field node --------------------------------------------------------
@pytest.fixture(scope="module")
def uniform_grib(tmp_path_factory):
    """Members with uniform north winds of +5 (the control), -10, -5, 0, +10 m/s: their mean is calm."""
    shape = (3, 3, LAT.size, LON.size)
    gh = np.broadcast_to(E.isa_height_m(np.array(LEVELS_HPA))[None, :, None, None], shape)
    members = {n: {"u": np.zeros(shape), "v": np.full(shape, w), "gh": gh}
               for n, w in zip(NUMBERS, (5.0, -10.0, -5.0, 0.0, 10.0))}
    return E.write_grib_ensemble(tmp_path_factory.mktemp("uniform") / "uniform.grib2", LAT, LON, BASE, STEPS_H,
                                 LEVELS_HPA, members)[0]


def _plan_json(path, *extra):
    r = subprocess.run([EXE, "plan", "--origin", "40.0,-74.0", "--destination", "40.5,-74.0", "--wind", path,
                        "--mode", "great_circle", "--json", *extra], capture_output=True, text=True, timeout=300)
    assert r.returncode in (0, 1), r.stderr
    return r.returncode, json.loads(r.stdout)


def test_plan_in_a_uniform_ensemble_gives_every_members_odds(uniform_grib):
    """The route due north flies in the member mean (calm: d / V), then in every member: d / (V + W_N) and
    P(V) d / (V + W_N) each (P by momentum theory, test/core/independent_flight.py), so the keys follow by hand:
    N = 5 makes the p95 (the ceil(4.75) = 5th) and the CVaR the largest; the state of charge of the p95
    energy against planner.yaml's 150 kWh battery."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "core"))
    from independent_flight import level_power_W

    from evtol_wind_planner.atmosphere import density_kgpm3
    from evtol_wind_planner.config import load_config

    ac = load_config().aircraft
    rc, out = _plan_json(uniform_grib)
    assert rc == 0 and out["solver_status"] == "OK" and "warnings" not in out
    V = ac.cruise_airspeed_mps
    d_m = 0.5 * np.pi / 180 * (6371008.8 + Z_REF)     # the meridian arc at the cruise altitude
    assert out["duration_s"] == pytest.approx(d_m / V, rel=1e-6)
    P = float(level_power_W(ac, density_kgpm3(Z_REF), np.array([V]))[0])
    T = np.array([d_m / (V + w) for w in (5.0, -10.0, -5.0, 0.0, 10.0)])
    E_MJ = P * T / 1e6
    assert out["ensemble_members"] == 5 and out["ensemble_members_failed"] == 0
    assert out["energy_mean_MJ"] == pytest.approx(E_MJ.mean(), rel=1e-6)
    for k in ("energy_p95_MJ", "energy_max_MJ", "energy_cvar95_MJ", "energy_risk_MJ"):
        assert out[k] == pytest.approx(E_MJ.max(), rel=1e-6), k
    assert out["duration_p95_s"] == pytest.approx(T.max(), rel=1e-6)
    assert out["soc_at_landing_p05"] == pytest.approx(1 - E_MJ.max() / 3.6 / 150.0, rel=1e-6)
    assert out["reserve_held_members"] == 5
    assert out["ensemble_nominal"] == "mean" and out["ensemble_risk"] == "p95" and out["ensemble_plan"] == "nominal"
    assert abs(out["reflight_energy_rel"]) < 1e-8


def test_a_battery_between_the_mean_and_the_worst_member_flips_the_verdict(uniform_grib):
    """--battery-kWh between the mean member's need + reserve and the worst's: OK under --ensemble-risk mean,
    INSUFFICIENT_ENERGY (exit 1) under worst. Reserve (planner.yaml): 20 min at the best-endurance power,
    the minimum of the level-flight power over the airspeed limits (bounded search here)."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "core"))
    from independent_flight import level_power_W
    from scipy.optimize import minimize_scalar

    from evtol_wind_planner.atmosphere import density_kgpm3
    from evtol_wind_planner.config import load_config

    cfg = load_config()
    ac, lim = cfg.aircraft, cfg.planner.limits
    rho, V = density_kgpm3(Z_REF), ac.cruise_airspeed_mps
    d_m = 0.5 * np.pi / 180 * (6371008.8 + Z_REF)
    P = float(level_power_W(ac, rho, np.array([V]))[0])
    E_kWh = np.array([P * d_m / (V + w) for w in (5.0, -10.0, -5.0, 0.0, 10.0)]) / 3.6e6
    best = minimize_scalar(lambda v: float(level_power_W(ac, rho, np.array([v]))[0]),
                           bounds=(lim.min_airspeed_mps, lim.max_airspeed_mps), method="bounded",
                           options={"xatol": 1e-8})
    reserve_kWh = best.fun * 20 * 60 / 3.6e6
    battery = 0.5 * (E_kWh.mean() + E_kWh.max()) + reserve_kWh
    rc, out = _plan_json(uniform_grib, "--battery-kWh", f"{battery:.6f}", "--ensemble-risk", "mean")
    assert rc == 0 and out["solver_status"] == "OK"
    failing = int(np.sum(E_kWh + reserve_kWh > battery))
    assert failing == 1 and out["reserve_held_members"] == 4
    assert out["warnings"] == [f"1 of 5 ensemble members land below the reserve (short by up to "
                               f"{E_kWh.max() + reserve_kWh - battery:.2f} kWh; ensemble.risk mean)"]
    rc, out = _plan_json(uniform_grib, "--battery-kWh", f"{battery:.6f}", "--ensemble-risk", "worst")
    assert rc == 1 and out["solver_status"] == "INSUFFICIENT_ENERGY"
    assert out["energy_risk_MJ"] == pytest.approx(E_kWh.max() * 3.6, rel=1e-6)


def test_plan_ensemble_flags(uniform_grib):
    """--ensemble-nominal control plans in member 0 (+5 m/s: d / (V + 5)); --ensemble-plan robust lists the
    mean and every member as candidates; a bad choice or an index beyond the members is one line, exit 2."""
    d_m = 0.5 * np.pi / 180 * (6371008.8 + Z_REF)
    rc, out = _plan_json(uniform_grib, "--ensemble-nominal", "control")
    assert rc == 0 and out["duration_s"] == pytest.approx(d_m / (50.41 + 5.0), rel=1e-6)
    assert out["ensemble_nominal"] == "control (member 0)"
    rc, out = _plan_json(uniform_grib, "--ensemble-plan", "robust")
    assert rc == 0 and [c["candidate"] for c in out["ensemble_candidates"]] == ["mean"] + [f"member {n}" for n in NUMBERS]
    for args, pattern in ((("--ensemble-nominal", "median"), "ensemble.nominal: value 'median' not allowed"),
                          (("--ensemble-nominal", "5"), "member index 5 out of range: 5 members"),
                          (("--ensemble-risk", "p99"), "argument --ensemble-risk: invalid choice: 'p99'")):
        r = subprocess.run([EXE, "plan", "--origin", "40.0,-74.0", "--destination", "40.5,-74.0", "--wind",
                            uniform_grib, *args], capture_output=True, text=True, timeout=300)
        assert r.returncode == 2 and pattern in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_wind_field_node_publishes_every_member(grib):
    pytest.importorskip("rclpy")
    from evtol_wind_planner.nodes.wind_field_node import PARAMS, build_cloud
    from msg_adapters.wind_cloud import cloud_to_grid

    p = {k: v[0] for k, v in PARAMS.items()}
    p.update(file=grib["ecmwf"], region=list(REGION), levels=[300.0, 700.0], grid_spacing_m=20_000.0)
    m = build_cloud(p)
    assert {f.name for f in m.fields} >= {"time", "altitude", "member"}
    ens = cloud_to_grid(m)
    assert isinstance(ens, EnsembleWind) and ens.numbers == NUMBERS
    np.testing.assert_array_equal(ens.levels_m, [300.0, 700.0])
    for k, n in enumerate(NUMBERS):
        wn, we = planted(n, 700.0, 2, ens.lat_deg, ens.lon_deg)
        np.testing.assert_allclose(ens.member(k).wind_north_mps[2, 1], wn, rtol=0, atol=2e-4)
        np.testing.assert_allclose(ens.member(k).wind_east_mps[2, 1], we, rtol=0, atol=2e-4)
    p.update(file=grib["dir"])                  # one file per member: the same cloud
    assert bytes(build_cloud(p).data) == bytes(m.data)


def test_plan_wind_takes_a_directory_or_a_glob_of_member_files(grib):
    import argparse

    from evtol_wind_planner.cli import WindFile, parse_wind

    assert isinstance(parse_wind(grib["dir"]), WindFile)
    assert isinstance(parse_wind(grib["dir"] + "/gep*.grib2"), WindFile)
    with pytest.raises(argparse.ArgumentTypeError, match=r"--wind: '.*/nothing\*\.grib2' unknown"):
        parse_wind(grib["dir"] + "/nothing*.grib2")


def test_perturbed_ensemble_is_the_base_plus_planes_and_drifts():
    """weather.synthetic.perturbed_ensemble: member 0 is the base field; every other member minus the base is,
    per component and epoch, a plane in north/east distance (least squares here: residual at rounding), the
    planes' intercepts growing linearly with the epoch (the drift); over 200 members the offsets' spread is the
    sigma asked for (2 m/s, within 15 %)."""
    from evtol_wind_planner.weather.synthetic import perturbed_ensemble

    lat, lon = np.linspace(40.0, 41.0, 9), np.linspace(-74.5, -73.5, 11)
    la, lo = np.meshgrid(lat, lon, indexing="ij")
    base = GridWind(lat, lon, np.sin(la) * 10, np.cos(lo) * 5)
    times = BASE + 3 * 3600.0 * np.arange(3)
    ens = perturbed_ensemble(base, 200, times, seed=5)
    np.testing.assert_array_equal(ens.member(0).wind_north_mps[1], base.wind_north_mps[0])
    A = np.column_stack([np.ones(la.size), la.ravel(), lo.ravel()])
    offsets = []
    for k in range(1, 200):
        m = ens.member(k)
        fits = []
        for w, b in ((m.wind_north_mps, base.wind_north_mps[0]), (m.wind_east_mps, base.wind_east_mps[0])):
            per_epoch = []
            for e in range(3):
                coef, res, *_ = np.linalg.lstsq(A, (w[e] - b).ravel(), rcond=None)
                assert np.max(np.abs(A @ coef - (w[e] - b).ravel())) < 1e-10
                per_epoch.append(coef)
            c = np.array(per_epoch)
            np.testing.assert_allclose(c[2, 0] - c[1, 0], c[1, 0] - c[0, 0], atol=1e-9)   # linear drift
            np.testing.assert_allclose(c[:, 1:], c[:1, 1:].repeat(3, 0), atol=1e-9)        # one plane
            fits.append(c[0, 0] + c[0, 1] * lat.mean() + c[0, 2] * lon.mean())             # offset at the centre
        offsets.append(fits)
    assert np.std(np.array(offsets), axis=0) == pytest.approx([2.0, 2.0], rel=0.15)
