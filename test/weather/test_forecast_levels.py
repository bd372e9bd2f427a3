"""Every level of a forecast for the full profile (issue 20 item 3): ``plan --wind FILE --profile full`` and the
``wind_field_node``'s default ``levels`` read the file's own levels from the lower pad to the top of the
altitude band, and one level beyond each end; the cruise profile keeps reading the cruise altitude.

The file is written HERE with eccodes, as NCEP distributes its isobaric winds: u, v and geopotential height gh
on 1000, 975, 950, 925, 900 and 850 hPa (gh 30 m above the ISA heights: a warm day, so that heights from the
ISA pressure altitude would be wrong), a regular lat/lon grid scanned north to south. The wind turns with
height on the route due south from KEWR: 15 m/s toward the north (a headwind) at 950 hPa and below, 15 m/s
toward the south (a tailwind) at 925 hPa and above. The file is decoded again in the test with eccodes; the
expected levels, winds and the saving come from that decode and from hand formulas (momentum-theory power,
ISA density: test/core/independent_flight.py, package-free)."""

import io
import json
import math
import sys
from contextlib import redirect_stdout
from pathlib import Path

import numpy as np
import pytest

from evtol_wind_planner.cli import forecast_over_route, main
from evtol_wind_planner.profiles.full import heights_flown_m
from evtol_wind_planner.wind import WindError

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "core"))
from independent_flight import G_MPS2, level_power_W  # noqa: E402

KEWR = (40.703869, -74.176071)
SOUTH = (40.203523, -74.176071)              # 30 nm due south
LEVELS_HPA = (1000.0, 975.0, 950.0, 925.0, 900.0, 850.0)
WARM_M = 30.0                                # gh above the ISA height of each level
V_HEAD_MPS = 15.0                            # toward the north at 950 hPa and below: a headwind flying south
LAT = np.round(np.arange(39.5, 41.5001, 0.1), 6)
LON = np.round(np.arange(-75.2, -73.1999, 0.1), 6)


def isa_height_m(p_hPa):
    """ICAO standard atmosphere height (m) of a pressure (troposphere)."""
    return 44330.77 * (1.0 - (np.asarray(p_hPa, float) / 1013.25) ** 0.190263)


def isa_density_kgpm3(h_m):
    """ICAO troposphere: rho0 (1 - L h / T0)^(g / (R L) - 1)."""
    L, T0, R = 0.0065, 288.15, 287.05287
    return 1.225 * (1.0 - L * h_m / T0) ** (G_MPS2 / (R * L) - 1.0)


def write_turning_grib(path, levels_hPa=LEVELS_HPA):
    """u = 0, v = +15 m/s (p >= 950 hPa) / -15 m/s (p <= 925 hPa), gh = ISA + 30 m, one epoch."""
    import eccodes as ec

    tmpl = ec.codes_grib_new_from_samples("GRIB2")
    try:
        ec.codes_set(tmpl, "shapeOfTheEarth", 6)
        for k, val in dict(Ni=LON.size, Nj=LAT.size, latitudeOfFirstGridPointInDegrees=float(LAT[-1]),
                           longitudeOfFirstGridPointInDegrees=float(LON[0]) % 360.0,
                           latitudeOfLastGridPointInDegrees=float(LAT[0]),
                           longitudeOfLastGridPointInDegrees=float(LON[-1]) % 360.0,
                           iDirectionIncrementInDegrees=0.1, jDirectionIncrementInDegrees=0.1).items():
            ec.codes_set(tmpl, k, val)
        ec.codes_set(tmpl, "jScansPositively", 0)
        ec.codes_set(tmpl, "typeOfFirstFixedSurface", 100)          # isobaric
        ec.codes_set(tmpl, "scaleFactorOfFirstFixedSurface", 0)
        ec.codes_set(tmpl, "packingType", "grid_simple")
        ec.codes_set(tmpl, "bitsPerValue", 24)
        ec.codes_set(tmpl, "dataDate", 20240315)
        ec.codes_set(tmpl, "dataTime", 1200)
        with open(path, "wb") as fh:
            for p in levels_hPa:
                v = V_HEAD_MPS if p >= 950.0 else -V_HEAD_MPS
                for (cat, num), val in (((2, 2), 0.0), ((2, 3), v), ((3, 5), float(isa_height_m(p)) + WARM_M)):
                    h = ec.codes_clone(tmpl)
                    ec.codes_set(h, "parameterCategory", cat)
                    ec.codes_set(h, "parameterNumber", num)
                    ec.codes_set(h, "scaledValueOfFirstFixedSurface", int(round(p * 100)))
                    ec.codes_set_values(h, np.full(LAT.size * LON.size, val))
                    ec.codes_write(h, fh)
                    ec.codes_release(h)
    finally:
        ec.codes_release(tmpl)
    return str(path)


def decode(path):
    """{level hPa: {shortName: values}} of every message, decoded with eccodes directly."""
    import eccodes as ec

    out = {}
    with open(path, "rb") as fh:
        while (h := ec.codes_grib_new_from_file(fh)) is not None:
            try:
                out.setdefault(float(ec.codes_get(h, "level")), {})[ec.codes_get(h, "shortName")] = \
                    ec.codes_get_values(h)
            finally:
                ec.codes_release(h)
    return out


@pytest.fixture(scope="module")
def turning(tmp_path_factory):
    return write_turning_grib(tmp_path_factory.mktemp("turn") / "turning.grib2")


@pytest.fixture(scope="module")
def decoded(turning):
    """(level hPa ascending in height, their gh m, their v m/s) as the file holds them."""
    d = decode(turning)
    p = sorted(d, reverse=True)
    gh = np.array([float(np.mean(d[k]["gh"])) for k in p])
    v = np.array([float(np.mean(d[k]["v"])) for k in p])
    assert all(np.ptp(d[k]["gh"]) == 0 and np.ptp(d[k]["v"]) == 0 for k in p)     # uniform per level
    return np.array(p), gh, v


def test_the_full_profile_reads_every_level_from_the_pad_to_the_band_top(turning, decoded, config):
    p, gh, v = decoded
    lo, hi = heights_flown_m(config)                       # pads at 0 m MSL: 0 .. 914.4 m
    assert (lo, hi) == (0.0, config.planner.full_mission.max_cruise_altitude_m)
    g = forecast_over_route(turning, KEWR, SOUTH, config, 10.0, (lo, hi))
    # the file's levels inside [0, 914.4] m (1000 .. 925 hPa), the first beyond the top (900 hPa; 850 hPa is
    # not needed: linear in height needs the two levels that bracket), none below the pad (1000 hPa is the
    # lowest), and the cruise altitude itself (read there as the cruise profile reads it)
    inside = [z for z in gh if lo <= z <= hi]
    above = [z for z in gh if z > hi][:1]
    cruise = config.aircraft.cruise_altitude_m
    want = np.sort(inside + above + [cruise])
    np.testing.assert_allclose(g.levels_m, want, rtol=0, atol=1e-3)     # gh is float32 in the reader's decode
    assert g.levels_m[-1] == pytest.approx(isa_height_m(900.0) + WARM_M, abs=1e-3)   # gh, not ISA
    # each level's wind: the file's own at its levels; at 487.68 m between 975 and 950 hPa (both +15 m/s);
    # 24-bit packing of +-15 m/s resolves 30 / 2^24 = 1.8e-6 m/s (the decode here gives the same values)
    expect = np.interp(g.levels_m, gh, v)
    for k in range(g.levels_m.size):
        assert np.abs(g.wind_north_mps[0, k] - expect[k]).max() < 1e-5, g.levels_m[k]
        assert np.abs(g.wind_east_mps[0, k]).max() < 1e-5
    # the cruise profile's read is unchanged: the cruise altitude alone
    c = forecast_over_route(turning, KEWR, SOUTH, config, 10.0)
    assert c.levels_m is None
    assert np.abs(c.wind_north_mps - V_HEAD_MPS).max() < 1e-5


def _plan(args):
    out = io.StringIO()
    with redirect_stdout(out):
        code = main(["plan", "--origin", f"{KEWR[0]},{KEWR[1]}", "--destination", f"{SOUTH[0]},{SOUTH[1]}",
                     "--profile", "full", "--json", *args])
    return code, json.loads(out.getvalue())


@pytest.mark.slow
def test_a_wind_that_turns_with_height_gives_the_saving_its_levels_imply(turning, decoded, config):
    p, gh, v = decoded
    code_f, fixed = _plan(["--wind", turning, "--altitude", "fixed"])
    code_o, best = _plan(["--wind", turning, "--altitude", "optimal"])
    assert code_f == 0 and code_o == 0, (fixed, best)
    h_f, h_b = fixed["cruise_altitude_m"], best["cruise_altitude_m"]
    assert h_f == pytest.approx(config.aircraft.cruise_altitude_m)
    # the plan tried every level of the file in the band and the band's ends (the decode's gh), and the
    # cruise altitude; it chose one with the full tailwind (925 hPa and above) - the cheapest that converged
    fm = config.planner.full_mission
    cands = best["altitude_candidates"]
    tried = sorted({fm.min_cruise_altitude_m, fm.max_cruise_altitude_m, config.aircraft.cruise_altitude_m,
                    *(z for z in gh if fm.min_cruise_altitude_m <= z <= fm.max_cruise_altitude_m)})
    np.testing.assert_allclose([c["altitude_m"] for c in cands], tried, rtol=0, atol=1e-3)
    ok = [c for c in cands if c["status"] == "OK"]
    assert best["energy_MJ"] == pytest.approx(min(c["energy_MJ"] for c in ok), rel=1e-12)
    gh925 = gh[list(p).index(925.0)]
    assert gh925 - 1e-3 <= h_b <= fm.max_cruise_altitude_m + 1e-3
    # Hand estimate of the saving (MJ): the route's length D flown at V_cruise in each level's wind, against
    # the headwind at h_f and with the tailwind at h_b: P(rho(h_f)) D / (V - W) - P(rho(h_b)) D / (V + W),
    # P by momentum theory in level flight at each height's ISA density, less the climb's extra m g (h_b - h_f)
    # (hovers and vertical phases are alike in both plans). It counts the whole route as cruise: the climbing
    # transition and the descent (each up to 4-5 min, ~8 km each) fly part of it slower and partly in the
    # other level's wind, so the planner saves less. Measured: 97.9 MJ against 104.3 MJ (0.94). Band: 0.80 to
    # 1.02 of the estimate (the transitions' share of the route, ~30 %, at most halves their part).
    ac, V, W = config.aircraft, config.aircraft.cruise_airspeed_mps, V_HEAD_MPS
    D = fixed["distance_nm"] * 1852.0
    P_f = float(level_power_W(ac, isa_density_kgpm3(h_f), np.array([V]))[0])
    P_b = float(level_power_W(ac, isa_density_kgpm3(h_b), np.array([V]))[0])
    estimate_MJ = (P_f * D / (V - W) - P_b * D / (V + W) - ac.mass_kg * G_MPS2 * (h_b - h_f)) / 1e6
    saving_MJ = fixed["energy_MJ"] - best["energy_MJ"]
    assert 0.80 * estimate_MJ < saving_MJ < 1.02 * estimate_MJ, (saving_MJ, estimate_MJ)
    assert saving_MJ / fixed["energy_MJ"] > 0.3         # ~38 % (read at the cruise level alone: 0.6 %)
    assert "warnings" not in best                       # a field of several levels
    # every level the phases flew was one of the file's (or the cruise altitude): none held beyond the data
    assert set(np.round(best["wind_levels_used_m"], 3)) <= set(np.round(tried + list(gh), 3))


def test_wind_field_node_publishes_the_levels_a_full_mission_flies(turning, decoded, config):
    pytest.importorskip("rclpy")
    from evtol_wind_planner.nodes.wind_field_node import PARAMS, build_cloud
    from msg_adapters.wind_cloud import cloud_to_grid

    p, gh, v = decoded
    params = {k: val[0] for k, val in PARAMS.items()}
    assert len(params["levels"]) == 1 and math.isnan(params["levels"][0])          # the default: the file's
    assert params["levels_top_m"] == config.planner.full_mission.max_cruise_altitude_m
    params.update(file=turning, region=[40.0, 41.0, -74.7, -73.6])
    g = cloud_to_grid(build_cloud(params))
    # the node knows no pad: every level up to the band's top (1000 .. 925 hPa), the first above it
    # (900 hPa), and altitude_m (the cruise profile's wind, read there as before)
    top = params["levels_top_m"]
    want = np.sort([z for z in gh if z <= top] + [z for z in gh if z > top][:1] + [params["altitude_m"]])
    np.testing.assert_allclose(g.levels_m, want, rtol=0, atol=1e-3)
    for k, z in enumerate(g.levels_m):
        assert np.abs(g.wind_north_mps[0, k] - np.interp(z, gh, v)).max() < 1e-5, z
    # a lower top: the levels up to it and the next above (950 hPa, 570 m MSL, for a top of 500 m)
    params.update(levels_top_m=500.0)
    g = cloud_to_grid(build_cloud(params))
    np.testing.assert_allclose(g.levels_m, np.sort([*gh[:2], params["altitude_m"], gh[2]]), rtol=0, atol=1e-3)
    # explicit levels are published as given
    params.update(levels=[300.0, 600.0])
    np.testing.assert_array_equal(cloud_to_grid(build_cloud(params)).levels_m, [300.0, 600.0])
    params.update(levels=[math.nan], levels_top_m=math.inf)
    with pytest.raises(WindError, match="levels_top_m"):
        build_cloud(params)


def test_a_real_files_lowest_level_is_kept_inside_the_heights_every_column_reaches(config):
    """NCEP NAM (test/weather/data: 1000, 950, 900, 850 hPa with gh): the 1000 hPa level's heights vary over
    the region, so its mean height is below some columns' lowest sample; the read takes it at the highest of
    its heights (the lowest height every column brackets), the others at their mean heights (decoded here by
    cfgrib), the cruise altitude among them, and 850 hPa not at all (900 hPa already lies above 914.4 m)."""
    import xarray as xr

    from evtol_wind_planner.weather.forecast import read_forecast

    path = str(Path(__file__).resolve().parent / "data" / "nam_awp211_uvgh_1000-850hPa.grib2")
    region = (40.2, 41.2, -74.6, -73.6)
    g = read_forecast(path, region, (config.aircraft.cruise_altitude_m,), span_m=heights_flown_m(config))
    ds = xr.open_dataset(path, engine="cfgrib", backend_kwargs={"indexpath": ""})
    gh = ds.gh.sel(isobaricInhPa=[1000.0, 950.0, 900.0])
    lat, lon = ds.latitude.values, (ds.longitude.values + 180.0) % 360.0 - 180.0
    # the native points the reader keeps: the region and 2.5 native cells around it (its crop), every column
    step = 2.5 * max(np.abs(np.diff(lat, axis=0)).max(), np.abs(np.diff(lon, axis=1)).max())
    near = ((lat >= region[0] - step) & (lat <= region[1] + step) & (lon >= region[2] - step)
            & (lon <= region[3] + step))
    rows, cols = np.nonzero(near.any(axis=1))[0], np.nonzero(near.any(axis=0))[0]
    z = gh.values[:, rows[0]:rows[-1] + 1, cols[0]:cols[-1] + 1].astype(float)
    want = [z[0].max(), config.aircraft.cruise_altitude_m, z[1].mean(), z[2].mean()]
    np.testing.assert_allclose(g.levels_m, want, rtol=0, atol=1e-3)
