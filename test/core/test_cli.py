"""The command-line entry point, run as a user would (the installed console script)."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

EXE = str(Path(sys.executable).with_name("evtol-wind-planner"))
KEYS = {"energy_MJ", "duration_s", "distance_nm", "max_power_kW", "solver_status", "iterations", "solve_time_ms",
        "resim_miss_m", "mode", "speed", "zones_considered", "min_zone_clearance_m",
        "arrival_time_s", "earliest_arrival_s", "latest_arrival_s", "start_state"}     # in flight (issue 19)


def run(*args, cwd="/"):
    return subprocess.run([EXE, *args], capture_output=True, text=True, cwd=cwd, timeout=120)


def test_plan_json_table_7_from_any_directory():
    r = run("plan", "--origin", "32.901767,-97.193954", "--destination", "32.897850,-96.204208",
            "--wind", "dfw-simulated", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert set(out) == KEYS
    assert out["mode"] == "wind_optimal" and out["speed"] == "fixed" and out["solver_status"] == "OK"
    assert out["duration_s"] == pytest.approx(1413.76, rel=2e-3)   # the paper's Table 7; measured -0.10 %


def test_plan_baseline_uniform_wind_by_hand():
    # due north 30 nm... in a uniform 10 m/s tailwind: ground speed 60.41 m/s, power 157.34 kW
    r = run("plan", "--origin", "40.0,-74.0", "--destination", "40.5,-74.0", "--wind", "uniform:10,0",
            "--mode", "baseline", "--json")
    out = json.loads(r.stdout)
    d_m = 0.5 * 3.141592653589793 / 180 * (6371008.8 + 1600 * 0.3048)   # cruise at 1600 ft (Section II)
    assert out["duration_s"] == pytest.approx(d_m / 60.41, rel=1e-12)   # measured 5e-15
    # 157337.4913 W: momentum theory at V_cruise (test_power); the output has 17 digits, the quadrature is
    # exact for a constant power: measured 2.9e-10 off (the hand value's rounding)
    assert out["energy_MJ"] == pytest.approx(157337.4913 * d_m / 60.41 / 1e6, rel=3e-9)


@pytest.mark.parametrize("args, needle", [
    (["plan", "--origin", "95,1", "--destination", "40,-74"], "--origin: latitude 95.0 outside [-90, 90]"),
    (["plan", "--origin", "40,-74", "--destination", "40.5"], "--destination: expected LAT,LON"),
    (["plan", "--origin", "40,-74", "--destination", "40.5,-74", "--wind", "breezy"], "--wind: 'breezy' unknown"),
    (["plan", "--origin", "40,-74", "--destination", "40.5,-74", "--mode", "fast"], "--mode"),
    (["--config", "/nonexistent.yaml", "plan", "--origin", "40,-74", "--destination", "40.5,-74"],
     "/nonexistent.yaml: cannot read"),
])
def test_bad_arguments_one_line_exit_2(args, needle):
    r = run(*args)
    assert r.returncode == 2
    assert needle in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr


def test_plan_full_profile_json_keys_and_battery(tmp_path):
    args = ["plan", "--origin", "40.0,-74.0", "--destination", "40.15,-74.0", "--profile", "full", "--json"]
    r = run(*args, "--trajectory", str(tmp_path / "tr.json"))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert set(out) >= KEYS | {"mission_energy_MJ", "cruise_altitude_m", "phases", "battery_used_kWh", "reserve_kWh",
                               "soc_at_landing"}
    assert out["battery_used_kWh"] == pytest.approx(out["mission_energy_MJ"] / 3.6, rel=1e-12)
    # each printed phase against the time series written beside it (not against their sum, which holds by
    # construction): Simpson's rule per (node, midpoint, node) of the phase's power samples is the
    # collocation's quadrature (measured 7e-14 relative on the 30 nm route, test_full_mission), its first to
    # last time stamp its duration
    tr = json.loads((tmp_path / "tr.json").read_text())
    phase, t, P = (np.asarray(tr[k], float) for k in ("phase_index", "t_s", "power_W"))
    assert len(out["phases"]) == int(phase.max()) + 1 == 7
    total = 0.0
    for k, ph in enumerate(out["phases"]):
        i = np.flatnonzero(phase == k)
        tk, Pk = t[i], P[i]
        e = sum((tk[j + 2] - tk[j]) / 6 * (Pk[j] + 4 * Pk[j + 1] + Pk[j + 2]) for j in range(0, i.size - 1, 2))
        assert e / 1e6 == pytest.approx(ph["energy_MJ"], rel=1e-12), ph["name"]
        assert tk[-1] - tk[0] == pytest.approx(ph["duration_s"], abs=2e-12), ph["name"]
        total += e
    assert total / 1e6 == pytest.approx(out["mission_energy_MJ"], rel=1e-12)
    # a battery that cannot hold energy + reserve: exit 1, INSUFFICIENT_ENERGY
    small = out["battery_used_kWh"] + 1.0
    r = run(*args, "--battery-kWh", str(small))
    assert r.returncode == 1
    assert json.loads(r.stdout)["solver_status"] == "INSUFFICIENT_ENERGY"


def test_plan_with_airspace_file_goes_around_and_reports_the_zone_keys(tmp_path):
    # due north 30 nm; a 2 km circle on the midpoint (40.25, -74.0)
    doc = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [-74.0, 40.25]},
         "properties": {"name": "stadium", "radius_m": 2000}}]}
    f = tmp_path / "zones.geojson"
    f.write_text(json.dumps(doc))
    args = ["plan", "--origin", "40.0,-74.0", "--destination", "40.5,-74.0", "--airspace", str(f), "--json"]
    out = json.loads(run(*args).stdout)
    assert out["solver_status"] == "OK" and out["zones_considered"] == 1
    assert 0 < out["min_zone_clearance_m"] < 200
    assert {c["label"] for c in out["airspace_candidates"]} == {"stadium:left", "stadium:right"}
    r = run(*args[:-1], "--mode", "great_circle")
    assert r.returncode == 1 and r.stdout.startswith("AIRSPACE_CONFLICT") and "'stadium'" in r.stdout
    plain = json.loads(run(*args[:5], "--json").stdout)
    assert plain["zones_considered"] == 0 and plain["min_zone_clearance_m"] is None


def test_plan_with_malformed_airspace_one_line_exit_2(tmp_path):
    f = tmp_path / "bad.geojson"
    f.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [-74.0, 40.25]},
         "properties": {"name": "stadium", "radius_m": -1}}]}))
    r = run("plan", "--origin", "40.0,-74.0", "--destination", "40.5,-74.0", "--airspace", str(f))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "features[0] ('stadium')" in r.stderr and "radius_m -1" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_plan_from_a_state_to_an_arrival_time(tmp_path):
    # due north 30 nm in calm air from a state heading east at 45 m/s, to arrive 15 min after its time (given in
    # ISO 8601): the first sample is the state, the arrival within 1 s, the airspeed free (the warning says so)
    t0 = 1_766_000_000.0
    import datetime as dt
    iso = dt.datetime.fromtimestamp(t0 + 900.0, tz=dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    traj = tmp_path / "t.json"
    r = run("plan", "--origin", "40.0,-74.0", "--destination", "40.5,-74.0", "--start-heading", "90",
            "--start-airspeed", "45", "--start-time", str(t0), "--start-soc", "0.9", "--arrival-time", iso,
            "--json", "--trajectory", str(traj))
    assert r.returncode == 0, r.stdout + r.stderr
    out = json.loads(r.stdout)
    assert abs(out["arrival_time_s"] - (t0 + 900.0)) <= 1.0 and out["speed"] == "free"
    assert out["start_state"]["heading_deg"] == pytest.approx(90.0) and out["start_state"]["soc"] == 0.9
    assert any("speed: fixed became free" in w for w in out["warnings"])
    tr = json.loads(traj.read_text())
    assert tr["t_s"][0] == t0 and tr["heading_rad"][0] == pytest.approx(np.pi / 2, abs=1e-9)
    assert tr["airspeed_mps"][0] == pytest.approx(45.0, abs=1e-9)


def test_an_unreachable_arrival_is_refused_with_the_window():
    r = run("plan", "--origin", "40.0,-74.0", "--destination", "40.5,-74.0", "--arrival-time", "120", "--json")
    out = json.loads(r.stdout)
    assert r.returncode == 1 and out["solver_status"] == "RTA_INFEASIBLE"
    assert 120.0 < out["earliest_arrival_s"] < out["latest_arrival_s"]


def test_arrival_window_curve_and_figure(tmp_path):
    png = tmp_path / "curve.png"
    r = run("arrival-window", "--origin", "40.0,-74.0", "--destination", "40.5,-74.0", "--json", "--plot", str(png))
    assert r.returncode == 0, r.stdout + r.stderr
    out = json.loads(r.stdout)
    curve = out["curve"]
    assert len(curve) >= 9 and all(c["status"] == "OK" for c in curve)
    t = [c["arrival_time_s"] for c in curve]
    assert out["earliest_arrival_s"] < t[0] < t[-1] < out["latest_arrival_s"] and t == sorted(t)
    # one minimum: the energy falls to the energy-optimal arrival and rises after it
    e = np.array([c["energy_MJ"] for c in curve])
    k = int(np.argmin(e))
    assert np.all(np.diff(e[:k + 1]) < 0) and np.all(np.diff(e[k:]) > 0)
    assert abs(t[k] - out["optimal_arrival_s"]) <= (t[1] - t[0])
    assert png.stat().st_size > 10_000
