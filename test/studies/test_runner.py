"""The study runner: serial, process pool and Dask give the same table; resume skips finished rows;
wind from a file (fitted model or the grid itself)."""

import math

import numpy as np
import pytest

from evtol_wind_planner.cli import main
from evtol_wind_planner.studies import read_rows, run_study, spec_from_mapping
from evtol_wind_planner.studies import worker as worker_mod
from evtol_wind_planner.weather import synthetic

SMALL = {"name": "small", "wind": {"paper": "ny"},
         "routes": [{"generate": "random", "vertiport": [40.703869, -74.176071], "n": 2, "length_nm": [8, 12],
                     "seed": 11},
                    {"name": "ny-headwind-10", "origin": [40.703869, -74.176071], "destination": [40.54, -74.176071]}],
         "modes": ["wind_optimal", "great_circle"], "speeds": ["fixed"]}

COMPARE = ("key", "status", "energy_MJ", "duration_s", "distance_nm", "max_power_kW", "iterations")


def _same(a, b):
    assert [r["key"] for r in a] == [r["key"] for r in b]
    for ra, rb in zip(a, b):
        for k in COMPARE:
            if isinstance(ra[k], float):
                assert ra[k] == pytest.approx(rb[k], rel=1e-9), (ra["key"], k)
            else:
                assert ra[k] == rb[k], (ra["key"], k)


@pytest.fixture(scope="module")
def serial(config, tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    rows = run_study(spec_from_mapping(SMALL), out, config, jobs=1, figures=False)
    assert len(rows) == 6 and all(r["status"] in ("OK", "OK_RETRIED") for r in rows)
    return out, rows


def test_serial_values(serial):
    out, rows = serial
    by = {r["key"]: r for r in rows}
    wo, gc = by["ny-headwind-10|wind_optimal|fixed"], by["ny-headwind-10|great_circle|fixed"]
    assert wo["energy_MJ"] <= gc["energy_MJ"] * (1 + 1e-9)
    assert 9.5 < gc["distance_nm"] < 10.5
    # the CSV on disk is the returned table
    _same(read_rows(out / "results.csv"), rows)


def test_dask_localcluster_same_table(serial, config, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None,
                                  silence_logs=40) as cluster:
        rows = run_study(spec_from_mapping(SMALL), tmp_path, config, scheduler=cluster.scheduler_address,
                         figures=False)
    _same(rows, serial[1])


def test_process_pool_same_table(serial, config, tmp_path):
    rows = run_study(spec_from_mapping(SMALL), tmp_path, config, jobs=2, figures=False)
    _same(rows, serial[1])


def test_resume_after_interrupt(serial, config, tmp_path, monkeypatch):
    spec = spec_from_mapping(SMALL)
    calls = []
    real = worker_mod.solve_task

    def interrupting(task, payload, cfg):
        if len(calls) == 4:
            raise KeyboardInterrupt
        calls.append(task["key"])
        return real(task, payload, cfg)

    monkeypatch.setattr(worker_mod, "solve_task", interrupting)
    with pytest.raises(KeyboardInterrupt):
        run_study(spec, tmp_path, config, figures=False)
    assert len(read_rows(tmp_path / "results.csv")) == 4
    # simulate a half-written last line as a crash would leave it
    with open(tmp_path / "results.csv", "a") as fh:
        fh.write("small|rand-000|bogus,rand")
    calls.clear()
    monkeypatch.setattr(worker_mod, "solve_task", lambda t, p, c: (calls.append(t["key"]), real(t, p, c))[1])
    rows = run_study(spec, tmp_path, config, figures=False)
    assert calls == [t["key"] for t in spec.tasks()][4:]   # only the two missing rows were solved
    _same(rows, serial[1])
    calls.clear()
    run_study(spec, tmp_path, config, figures=False)        # complete: nothing to do
    assert calls == []


def test_wind_from_file_fit_and_grid(config, tmp_path):
    syn = synthetic.make_synthetic()
    synthetic.write_grib(tmp_path / "rap.grib2", syn)
    base = {"routes": [{"name": "south", "origin": [40.80, -74.30], "destination": [40.60, -74.30]}],
            "modes": ["wind_optimal", "great_circle"]}
    fit = spec_from_mapping({"name": "fit", "wind": {"file": "rap.grib2", "use": "fit", "region": [40.2, 41.2, -74.9, -73.5]},
                             **base}, "fit.yaml", str(tmp_path))
    wind, data, analysis = fit.wind.build(config.aircraft.cruise_altitude_m)
    assert analysis.epoch_s == syn.truth["strongest_epoch_s"] and analysis.model == "linear"
    assert wind.b_N == pytest.approx(-691.3, rel=0.05)
    rows_fit = run_study(fit, tmp_path / "fit", config, figures=True)
    grid = spec_from_mapping({"name": "grid", "wind": {"file": str(tmp_path / "rap.grib2"), "use": "grid",
                                                       "region": [40.2, 41.2, -74.9, -73.5]}, **base})
    rows_grid = run_study(grid, tmp_path / "grid", config, figures=False)
    for rows in (rows_fit, rows_grid):
        assert all(r["status"] in ("OK", "OK_RETRIED") for r in rows)
    # the grid (planted plane + 0.6 m/s noise) and its fitted plane give energies within 1 %
    for a, b in zip(rows_fit, rows_grid):
        assert a["energy_MJ"] == pytest.approx(b["energy_MJ"], rel=0.01)
    for name in ("routes_map.png", "bars.png", "timeseries_south.png", "wind_map.png", "wind_fit.png",
                 "mean_speed.png"):
        assert (tmp_path / "fit" / name).stat().st_size > 10_000


def test_cli_study(tmp_path, capsys):
    p = tmp_path / "s.yaml"
    p.write_text("name: cli\nwind: {uniform: {north_mps: -16.92, east_mps: 10.83}}\n"
                 "routes:\n  - {name: r1, origin: [32.901767, -97.193954], destination: [33.0, -97.0]}\n")
    assert main(["study", str(p), "--out", str(tmp_path / "o"), "--no-figures"]) == 0
    rows = read_rows(tmp_path / "o" / "results.csv")
    assert [r["key"] for r in rows] == ["r1|wind_optimal|fixed", "r1|great_circle|fixed"]
    # uniform wind: wind-optimal = great circle (the paper's DFW finding)
    assert rows[0]["energy_MJ"] == pytest.approx(rows[1]["energy_MJ"], rel=5e-4)
    assert math.isnan(rows[0]["paper_energy_MJ"])
    assert (tmp_path / "o" / "results.json").is_file()
    assert np.isfinite(rows[0]["resim_miss_m"])


def test_time_varying_grid_wind(config, tmp_path):
    """A gridded file used with all its epochs: the plan's wind depends on the departure time."""
    syn = synthetic.make_synthetic()
    synthetic.write_netcdf(tmp_path / "rap.nc", syn)
    rows = {}
    for dep in ("2019-01-24T13:00Z", "2019-01-24T13:45Z"):
        spec = spec_from_mapping({"name": "tv", "departure": dep,
                                  "wind": {"file": "rap.nc", "use": "grid", "epoch": "all",
                                           "region": [40.2, 41.2, -74.9, -73.5]},
                                  "routes": [{"name": "south", "origin": [40.80, -74.30], "destination": [40.60, -74.30]}],
                                  "modes": ["great_circle"]}, "tv.yaml", str(tmp_path))
        wind, _, _ = spec.wind.build(config.aircraft.cruise_altitude_m)
        assert wind.n_time == 5
        rows[dep] = run_study(spec, tmp_path / dep.replace(":", ""), config, figures=False)[0]
        assert rows[dep]["status"] in ("OK", "OK_RETRIED")
    # flying south into the wind: at the strongest epoch (scale 1.0 vs 0.55) the headwind costs more
    assert rows["2019-01-24T13:45Z"]["energy_MJ"] > 1.3 * rows["2019-01-24T13:00Z"]["energy_MJ"]
