"""Forecast files straight in (issue 10): every epoch and level as one GridWind, ``plan --wind FILE``, and the
wind_field_node's ``file`` parameters."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from evtol_wind_planner.weather import read_wind
from evtol_wind_planner.weather.forecast import read_forecast

EXE = str(Path(sys.executable).with_name("evtol-wind-planner"))
REGION = (40.3, 41.1, -74.7, -73.6)


@pytest.mark.parametrize("fmt", ["grib", "nc"])
def test_every_epoch_and_level_of_a_file(files, syn, fmt):
    g = read_forecast(files[fmt], REGION, [300.0, 487.68, 700.0])
    np.testing.assert_array_equal(g.times_s, syn.times_s)                 # all 5 epochs
    np.testing.assert_array_equal(g.levels_m, [300.0, 487.68, 700.0])
    assert g.wind_north_mps.shape[:2] == (5, 3)
    # each level is what the readers' own single-altitude pipeline gives at that altitude
    for k, z in enumerate((300.0, 487.68, 700.0)):
        d = read_wind(files[fmt], REGION, altitude_m=z)
        np.testing.assert_array_equal(g.wind_north_mps[:, k], d.wind_north_mps)
        np.testing.assert_array_equal(g.wind_east_mps[:, k], d.wind_east_mps)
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
    # departs at the first epoch (the default with a file); epoch i weighs on (t_i-1, t_i+1) (linear in time),
    # so it is used when that interval meets the flight [t0, t1]
    t = syn.times_s
    t0, t1 = t[0], t[0] + out["duration_s"]
    want = [float(t[i]) for i in range(t.size) if (i == 0 or t[i - 1] < t1) and (i + 1 == t.size or t[i + 1] > t0)]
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
    np.testing.assert_array_equal(g.times_s, syn.times_s)
    np.testing.assert_array_equal(g.levels_m, [300.0, 600.0])
    d = read_wind(files["nc"], REGION, altitude_m=600.0, resolution_km=p["grid_spacing_m"] / 1000.0)
    np.testing.assert_array_equal(g.wind_north_mps[:, 1], d.wind_north_mps)
