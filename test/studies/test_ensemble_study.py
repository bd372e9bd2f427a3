"""Ensemble studies (issue 21): a spec's ``ensemble:`` section, routes x departures x members run serially and on
Dask alike, the odds in every row, members.csv, the fan chart and the state-of-charge histogram.

Truth: a GRIB2 ensemble written here with eccodes (test/weather/ensemble_files.py, the ECMWF layout) whose five
members blow uniformly toward north, W_N = w0 + beta (t - t0) with w0 = -6, -2, 0, 2, 6 m/s and beta = 1.5 m/s
per 3 h (linear in time, so the epochs' linear blend is exact). Due north at the fixed airspeed V the arc d is
flown in T with d = (V + W_N(t_dep)) T + beta T^2 / 2, at the power P(V) of level flight (momentum theory,
test/core/independent_flight.py): energy P(V) T, member by member and departure by departure."""

import csv
import math
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "weather"))
sys.path.insert(0, str(HERE.parent / "core"))

import ensemble_files as E  # noqa: E402
from independent_flight import EARTH_RADIUS_M, level_power_W  # noqa: E402

from evtol_wind_planner.atmosphere import density_kgpm3  # noqa: E402
from evtol_wind_planner.studies import SpecError, read_rows, run_study, spec_from_mapping  # noqa: E402

LAT = np.round(39.0 + 0.25 * np.arange(11), 6)
LON = np.round(-75.5 + 0.25 * np.arange(13), 6)
BASE = E.utc(2025, 1, 16, 0)
STEPS_H = (0, 3, 6)
LEVELS_HPA = (1000.0, 925.0, 850.0)
W0 = (-6.0, -2.0, 0.0, 2.0, 6.0)
STEP_INCREMENT = 1.5                        # m/s per 3 h, every member
BETA = STEP_INCREMENT / (3 * 3600.0)
ORIGIN, DESTINATION = (40.0, -74.0), (40.5, -74.0)
DEPARTURES = (BASE, BASE + 3 * 3600.0)


@pytest.fixture(scope="module")
def ens_file(tmp_path_factory):
    shape = (len(STEPS_H), len(LEVELS_HPA), LAT.size, LON.size)
    gh = np.broadcast_to(E.isa_height_m(np.array(LEVELS_HPA))[None, :, None, None], shape)
    members = {n: {"u": np.zeros(shape), "gh": gh,
                   "v": np.broadcast_to((w + STEP_INCREMENT * np.arange(len(STEPS_H)))[:, None, None, None], shape)}
               for n, w in enumerate(W0)}
    d = tmp_path_factory.mktemp("ens")
    E.write_grib_ensemble(d / "ens.grib2", LAT, LON, BASE, STEPS_H, LEVELS_HPA, members, layout="ecmwf")
    return d


def spec(d, **ensemble):
    return spec_from_mapping({
        "name": "ens", "title": "uniform members", "wind": {"file": "ens.grib2"},
        "routes": [{"name": "north", "origin": list(ORIGIN), "destination": list(DESTINATION)}],
        "modes": ["great_circle"], "speeds": ["fixed"],
        "ensemble": {"departures": ["2025-01-16T00:00Z", BASE + 3 * 3600.0], "risk": "worst", **ensemble}},
        str(d / "ens.yaml"), str(d))


def hand(config, t_dep):
    ac = config.aircraft
    V = ac.cruise_airspeed_mps
    d = math.radians(DESTINATION[0] - ORIGIN[0]) * (EARTH_RADIUS_M + ac.cruise_altitude_m)
    P = float(level_power_W(ac, density_kgpm3(ac.cruise_altitude_m), np.array([V]))[0])
    T = []
    for w0 in W0:
        a = V + w0 + BETA * (t_dep - BASE)
        T.append((-a + math.sqrt(a * a + 2 * BETA * d)) / BETA)
    return np.array(T), P * np.array(T)


@pytest.fixture(scope="module")
def serial(ens_file, config, tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    return out, run_study(spec(ens_file), out, config, figures=True)


def test_every_row_carries_the_odds_by_hand(serial, config):
    out, rows = serial
    assert [r["key"] for r in rows] == ["north|2025-01-16T00:00:00Z|great_circle|fixed",
                                        "north|2025-01-16T03:00:00Z|great_circle|fixed"]
    for r, t_dep in zip(rows, DEPARTURES):
        T, E_J = hand(config, t_dep)
        assert r["status"] == "OK", r["message"]
        assert r["departure_time_s"] == t_dep and r["ensemble_members"] == 5
        assert r["energy_mean_MJ"] == pytest.approx(E_J.mean() / 1e6, rel=1e-6)
        assert r["energy_max_MJ"] == pytest.approx(E_J.max() / 1e6, rel=1e-6)
        assert r["energy_risk_MJ"] == pytest.approx(E_J.max() / 1e6, rel=1e-6)     # risk: worst
        assert r["duration_p95_s"] == pytest.approx(T.max(), rel=1e-6)
        assert r["ensemble_risk"] == "worst" and r["ensemble_nominal"] == "mean"
    # the CSV on disk is the returned table, numbers parsed
    back = read_rows(out / "results.csv")
    assert [b["energy_p95_MJ"] for b in back] == pytest.approx([r["energy_p95_MJ"] for r in rows], rel=1e-12)
    # members.csv: every member of every task, by hand
    with open(out / "members.csv") as fh:
        members = list(csv.DictReader(fh))
    assert len(members) == 2 * len(W0)
    for m in members:
        T, E_J = hand(config, float(m["departure_time_s"]))
        i = int(m["member"])
        assert int(m["number"]) == i and m["failure"] == "" and m["reserve_held"] == "True"
        assert float(m["duration_s"]) == pytest.approx(T[i], rel=1e-6)
        assert float(m["energy_MJ"]) == pytest.approx(E_J[i] / 1e6, rel=1e-6)


def test_the_figures_exist(serial):
    out, _ = serial
    for name in ("ensemble_fan_north.png", "ensemble_soc_north.png", "routes_map.png"):
        assert (out / name).stat().st_size > 10_000, name


def test_dask_gives_the_same_rows(serial, ens_file, config, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None,
                                  silence_logs=40) as cluster:
        rows = run_study(spec(ens_file), tmp_path, config, scheduler=cluster.scheduler_address, figures=False)
    for a, b in zip(rows, serial[1]):
        assert a["key"] == b["key"] and a["status"] == b["status"]
        for k in ("energy_MJ", "energy_mean_MJ", "energy_p95_MJ", "energy_cvar95_MJ", "duration_p95_s",
                  "soc_at_landing_p05"):
            assert a[k] == pytest.approx(b[k], rel=1e-9), k


@pytest.mark.parametrize("change, pattern", [
    ({"wind": {"paper": "ny"}}, r"ensemble: the wind must be an ensemble forecast \(wind: file: \.\.\.\), got wind paper"),
    ({"ensemble": {"risk": "p99"}}, r"ensemble: ensemble\.risk: value 'p99' not allowed"),
    ({"ensemble": {"departures": [0, 0.0]}}, r"ensemble\.departures: a departure is listed twice"),
    ({"ensemble": {"battery_kWh": -1}}, r"ensemble\.battery_kWh: expected a positive number \(kWh\), got -1"),
    ({"ensemble": {"profile": "hop"}}, r"ensemble\.profile: 'hop'; choose one of \['cruise', 'full'\]"),
    ({"ensemble": {"members": 3}}, r"ensemble: unknown keys \['members'\]"),
])
def test_a_bad_ensemble_section_is_named(change, pattern):
    base = {"name": "x", "wind": {"file": "ens.grib2"},
            "routes": [{"name": "north", "origin": list(ORIGIN), "destination": list(DESTINATION)}],
            "ensemble": {}}
    with pytest.raises(SpecError, match=pattern):
        spec_from_mapping({**base, **change}, "x.yaml")


def test_a_single_field_file_is_not_an_ensemble(tmp_path, config):
    from evtol_wind_planner.weather import synthetic

    synthetic.write_grib(tmp_path / "rap.grib2", synthetic.make_synthetic())
    s = spec_from_mapping({"name": "x", "wind": {"file": "rap.grib2"},
                           "routes": [{"name": "south", "origin": [40.80, -74.30], "destination": [40.60, -74.30]}],
                           "ensemble": {}}, str(tmp_path / "x.yaml"), str(tmp_path))
    with pytest.raises(SpecError, match=r"rap\.grib2 holds one field, not an ensemble"):
        run_study(s, tmp_path / "out", config, figures=False)
