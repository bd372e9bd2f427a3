"""Strongest-epoch search, fit with R^2, uniform-vs-linear decision, and the wind-analyze CLI."""

import json

import numpy as np
import pytest

from evtol_wind_planner.cli import main
from evtol_wind_planner.weather import analyze, read_wind, synthetic
from evtol_wind_planner.weather.data import iso_utc


@pytest.mark.parametrize("fmt", ["grib", "nc"])
def test_planted_epoch_and_fit_recovered(files, syn, fmt):
    res = analyze(read_wind(files[fmt]))
    assert res.epoch_s == syn.truth["strongest_epoch_s"] and res.index == 3
    for comp, fit in (("north", res.north), ("east", res.east)):
        a, b, c = syn.truth[comp]
        # gradients: within 5 % (b, c ~ -691/539 and -254/154 m/s per rad; noise 0.6 m/s on ~250 samples)
        assert fit.b == pytest.approx(b, rel=0.05) and fit.c == pytest.approx(c, rel=0.05)
        # the plane itself (a is ~1000 m/s and correlated with b, c): within 0.3 m/s over the region
        la, lo = np.meshgrid(np.radians(res.region_deg[:2]), np.radians(res.region_deg[2:]), indexing="ij")
        assert np.abs((fit.a + fit.b * la + fit.c * lo) - (a + b * la + c * lo)).max() < 0.3
        # R^2: at least the native R^2 of the noisy samples (-0.005); interpolation onto the 10 km grid
        # averages neighbouring noise (variance x4/9 for bilinear weights) so R^2 rises, but not beyond
        # 1 - (1 - R^2_native)/4
        r2n = syn.truth["r2_native"][comp]
        assert r2n - 0.005 <= fit.r2 <= 1 - (1 - r2n) / 4
    assert res.model == "linear"
    assert res.north.mean_mps == pytest.approx(28.35, abs=0.3)


def test_window_moves_the_strongest_epoch(files, syn):
    d = read_wind(files["grib"])
    res = analyze(d, start_s=syn.times_s[0], end_s=syn.times_s[2])
    assert res.index == 2  # scale 0.8 is the largest in the first three epochs
    assert res.mean_speed_mps == pytest.approx(d.mean_speed_mps()[2])


def test_uniform_decision_threshold(tmp_path):
    """DFW-like field (Table 2: std 0.27/0.25 m/s): uniform at the default 1 m/s threshold, linear at 0.1."""
    spec = synthetic.SyntheticSpec(center_deg=(32.901767, -97.193954), north=(-16.92, 0.0, 0.0),
                                   east=(10.83, 0.0, 0.0), noise_mps=0.3)
    s = synthetic.make_synthetic(spec)
    d = read_wind(synthetic.write_netcdf(tmp_path / "dfw.nc", s))
    res = analyze(d)
    assert res.model == "uniform" and max(res.north.std_mps, res.east.std_mps) < 0.3
    assert analyze(d, std_threshold_mps=0.1).model == "linear"
    w = res.wind_field()
    assert w.is_uniform and w.a_N == pytest.approx(-16.92, abs=0.1) and w.a_E == pytest.approx(10.83, abs=0.1)


def test_wind_analyze_cli_json(files, syn, capsys):
    assert main(["wind-analyze", str(files["grib"]), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert set(d) == {"epoch", "mean_speed_mps", "level", "wind_north", "wind_east", "model"}
    assert d["epoch"] == iso_utc(syn.truth["strongest_epoch_s"]) == "2019-01-24T13:45:00Z"
    for k in ("wind_north", "wind_east"):
        assert set(d[k]) == {"mean", "std", "a", "b", "c", "r2"}
    assert d["wind_north"]["b"] == pytest.approx(-691.3, rel=0.05) and d["model"] == "linear"
    assert main(["wind-analyze", str(files["nc"]), "--json", "--start", "2019-01-24T13:00Z",
                 "--end", "2019-01-24T13:20Z", "--region", "40.3,41.1,-74.8,-73.6"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["epoch"] == "2019-01-24T13:15:00Z"


def test_wind_analyze_cli_errors(tmp_path, files, capsys):
    bad = tmp_path / "empty.nc"
    bad.write_bytes(b"CDF\x01" + b"\0" * 10)
    assert main(["wind-analyze", str(bad), "--json"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "empty.nc" in err
    assert main(["wind-analyze", str(files["grib"]), "--region", "0,1,2,3"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "rap.grib2" in err and "not covered" in err
    with pytest.raises(SystemExit) as e:
        main(["wind-analyze", str(files["grib"]), "--region", "1,2"])
    assert e.value.code == 2
