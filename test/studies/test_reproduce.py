"""``reproduce`` through the study machinery reproduces the core issue's checks of the paper."""

import csv
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from evtol_wind_planner.cli import main
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.paper import routes
from evtol_wind_planner.planner import Planner
from evtol_wind_planner.studies import worker
from evtol_wind_planner.studies.reproduce import reproduce, savings
from evtol_wind_planner.wind import paper_wind


@pytest.fixture(scope="module")
def rows(config, tmp_path_factory):
    """The reproduce run, and every figure it saved (path -> the Figure object, recorded at savefig)."""
    out = tmp_path_factory.mktemp("reproduce")
    saved = {}
    real_savefig = Figure.savefig

    def recording_savefig(self, fname, *args, **kwargs):
        saved[Path(fname).resolve()] = self
        return real_savefig(self, fname, *args, **kwargs)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(Figure, "savefig", recording_savefig)
        r = reproduce(out, config, figures=True)
    r_out = {(x["case"], x["route"], x["speed"], x["mode"]): x for x in r}
    return out, r_out, saved


def _get(rows, case, route, mode, speed="fixed"):
    return rows[1][(case, route, speed, mode)]


def test_all_ok(rows):
    assert len(rows[1]) == 32 and all(r["status"] in ("OK", "OK_RETRIED") for r in rows[1].values())


def test_table7(rows):
    # against the paper as printed: measured +0.75 % / +0.76 % in energy (unexplained and never tuned, see
    # the README), -0.09 % / -0.10 % in duration, saving 1.15 % vs 1.16 %; bounds ~1.3 x, 2 x, 10 x those
    wo = _get(rows, "dfw-simulated", "dfw-simulated", "wind_optimal")
    gc = _get(rows, "dfw-simulated", "dfw-simulated", "great_circle")
    assert gc["duration_s"] == pytest.approx(1430.02, rel=2e-3)
    assert wo["duration_s"] == pytest.approx(1413.76, rel=2e-3)
    assert gc["energy_MJ"] == pytest.approx(223.12, rel=1e-2)
    assert wo["energy_MJ"] == pytest.approx(220.54, rel=1e-2)
    saving = (gc["energy_MJ"] - wo["energy_MJ"]) / gc["energy_MJ"]
    assert saving == pytest.approx(1 - 220.54 / 223.12, abs=1e-3)
    assert wo["paper_energy_MJ"] == 220.54
    assert wo["energy_diff_pct"] == pytest.approx(100 * (wo["energy_MJ"] / 220.54 - 1), rel=1e-12)


def test_dfw_uniform_wind_optimal_equals_great_circle(rows):
    for sc in ("crosswind", "headwind", "tailwind"):
        wo = _get(rows, "dfw", f"dfw-{sc}", "wind_optimal")
        gc = _get(rows, "dfw", f"dfw-{sc}", "great_circle")
        assert wo["energy_MJ"] == pytest.approx(gc["energy_MJ"], rel=2e-6)   # measured 1.7e-7


def test_headwind_tailwind_ratios(rows):
    ny = _get(rows, "ny", "ny-headwind", "wind_optimal")["duration_s"] / _get(rows, "ny", "ny-tailwind", "wind_optimal")["duration_s"]
    dfw = _get(rows, "dfw", "dfw-headwind", "wind_optimal")["duration_s"] / _get(rows, "dfw", "dfw-tailwind", "wind_optimal")["duration_s"]
    assert 4.0 <= ny <= 5.0
    assert 2.0 <= dfw <= 3.0


def test_ny_headwind_saving_and_free_speed(rows):
    s = {(x["case"], x["route"], x["speed"]): x for x in savings(list(rows[1].values()))}
    assert 1.0 < s[("ny", "ny-headwind", "fixed")]["energy_saving_pct"] < 2.5   # paper: 1.2 %
    # optimised airspeed never costs energy against the fixed-speed plan of the same mode
    for (case, route, speed, mode), r in rows[1].items():
        if speed == "free":
            assert r["energy_MJ"] <= rows[1][(case, route, "fixed", mode)]["energy_MJ"] * (1 + 1e-6)


def test_outputs_written(rows):
    out = rows[0]
    assert (out / "comparison.md").read_text().count("|") > 100
    assert (out / "all_cases_bars.png").is_file() and (out / "all_cases_bars.png").resolve() in rows[2]
    for case in ("dfw", "ny", "ny-headwind-50nm", "dfw-simulated"):
        assert (out / case / "routes_map.png").resolve() in rows[2] and (out / case / "results.csv").is_file()


@pytest.fixture(scope="module")
def table7_plans(config):
    """The Table 7 plans made here, by a planner of our own (not read back from the study's files)."""
    (route,) = routes("dfw-simulated")
    m, w, p = Mission.from_degrees(route.origin_deg, route.destination_deg), paper_wind(route.wind), Planner(config)
    return {(mode, speed): p.plan(m, w, mode, speed) for mode in ("wind_optimal", "great_circle")
            for speed in ("fixed", "free")}


def _lines(ax):
    return [ln for ln in ax.get_lines() if len(ln.get_xydata()) > 1]


def test_route_map_draws_the_planned_tracks(rows, table7_plans):
    fig = rows[2][(rows[0] / "dfw-simulated" / "routes_map.png").resolve()]
    (ax,) = [a for a in fig.axes if a.get_xlabel() == "longitude (deg)"]
    tracks = _lines(ax)
    assert len(tracks) == len(table7_plans) == 4    # one line per plan, nothing else drawn as a line
    for (mode, speed), plan in table7_plans.items():
        expected = np.column_stack([np.degrees(plan.trajectory.lon_rad), np.degrees(plan.trajectory.lat_rad)])
        # the same deterministic solve: measured identical to the last bit
        match = [ln for ln in tracks if ln.get_xydata().shape == expected.shape
                 and np.allclose(ln.get_xydata(), expected, rtol=0, atol=1e-12)]
        assert len(match) == 1, (mode, speed)


def test_timeseries_draws_the_planned_power_and_airspeed(rows, table7_plans):
    fig = rows[2][(rows[0] / "dfw-simulated" / "timeseries_dfw-simulated.png").resolve()]
    speed_ax, power_ax = fig.axes[0], fig.axes[3]
    assert power_ax.get_ylabel() == "power (kW)" and speed_ax.get_ylabel() == "airspeed (m/s)"
    assert len(_lines(power_ax)) == len(_lines(speed_ax)) == 4
    for plan in table7_plans.values():
        tr = plan.trajectory
        minutes = (tr.t_s - tr.t_s[0]) / 60
        for ax, y in ((power_ax, tr.power_W / 1e3), (speed_ax, tr.airspeed_mps)):
            expected = np.column_stack([minutes, y])
            assert sum(ln.get_xydata().shape == expected.shape
                       and np.allclose(ln.get_xydata(), expected, rtol=1e-12, atol=1e-12) for ln in _lines(ax)) == 1


def test_bars_are_the_energies_and_durations_of_the_rows(rows):
    fig = rows[2][(rows[0] / "dfw-simulated" / "bars.png").resolve()]
    energy_ax, duration_ax = fig.axes[:2]
    rs = [r for r in rows[1].values() if r["case"] == "dfw-simulated"]
    assert sorted(p.get_height() for p in energy_ax.patches) == pytest.approx(sorted(r["energy_MJ"] for r in rs), rel=1e-12)
    assert sorted(p.get_height() for p in duration_ax.patches) == pytest.approx(
        sorted(r["duration_s"] / 60 for r in rs), rel=1e-12)


def test_cli_reproduce_resumes_without_solving_and_prints(rows, capsys, monkeypatch):
    solved = []
    real_solve = worker.solve_task

    def counting_solve(task, *args, **kwargs):
        solved.append(task["key"])
        return real_solve(task, *args, **kwargs)

    plans = []
    real_plan = Planner.plan
    monkeypatch.setattr(worker, "solve_task", counting_solve)
    monkeypatch.setattr(Planner, "plan", lambda self, *a, **kw: plans.append(a) or real_plan(self, *a, **kw))
    assert main(["reproduce", "--out", str(rows[0]), "--no-figures"]) == 0   # all rows present: no solves
    assert solved == [] and plans == []
    text = capsys.readouterr().out
    assert "dfw-simulated" in text and "220.54" in text and "1430.0" in text
    # the counters do see a solve: drop one row and resume, exactly that task runs again
    path = rows[0] / "dfw-simulated" / "results.csv"
    with open(path, newline="") as fh:
        kept = list(csv.DictReader(fh))
    dropped = kept.pop()
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(dropped))
        w.writeheader()
        w.writerows(kept)
    assert main(["reproduce", "--out", str(rows[0]), "--no-figures"]) == 0
    assert solved == [dropped["key"]] and len(plans) == 1


def _reserve_kWh(config, altitude_m):
    """The configured reserve (planner.yaml: best_endurance_minutes) written out here: reserve_minutes at the
    minimum over the airspeed limits of level-flight momentum theory (test/core/independent_flight.py, ISA
    density written out), minimised by scipy's bounded Brent - not battery.best_endurance."""
    import sys

    from scipy.optimize import minimize_scalar

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "core"))
    from independent_flight import level_power_W

    b, lim = config.planner.battery, config.planner.limits
    assert b.reserve_policy == "best_endurance_minutes"
    T_K = 288.15 - 0.0065 * altitude_m
    rho = 101325.0 * (T_K / 288.15) ** (9.80665 / (287.05287 * 0.0065)) / (287.05287 * T_K)
    best = minimize_scalar(lambda V: float(level_power_W(config.aircraft, rho, V)),
                           bounds=(lim.min_airspeed_mps, lim.max_airspeed_mps), method="bounded",
                           options={"xatol": 1e-8})
    return best.fun * 60.0 * b.reserve_minutes / 3.6e6


def test_reproduce_full_mission_table_per_route(rows, config, tmp_path):
    from evtol_wind_planner.paper import ROUTES
    from evtol_wind_planner.studies.reproduce import reproduce_full_mission

    ny_cross = [r for r in ROUTES if (r.case, r.scenario) == ("ny", "crosswind")]
    (row,) = reproduce_full_mission(tmp_path, config, routes=ny_cross)
    # the cruise-only energy is the study's (the worker's plan of the same route)
    assert row["cruise_MJ"] == pytest.approx(_get(rows, "ny", "ny-crosswind", "wind_optimal")["energy_MJ"], rel=1e-9)
    assert row["status"] == "OK"
    # the mission energy is that of a full plan made here (the same deterministic solve: measured identical)
    rt = ny_cross[0]
    full = Planner(config).plan(Mission.from_degrees(rt.origin_deg, rt.destination_deg), paper_wind(rt.wind),
                                "wind_optimal", "fixed", profile="full")
    assert row["mission_MJ"] == pytest.approx(full.summary.energy_MJ, rel=1e-12)
    assert row["extra_MJ"] == pytest.approx(full.summary.energy_MJ - row["cruise_MJ"], rel=1e-12)
    used_kWh = full.summary.energy_MJ / 3.6                                               # 1 kWh = 3.6 MJ
    assert row["battery_used_kWh"] == pytest.approx(used_kWh, rel=1e-12)
    # the reserve and the margin by hand: 20 min at the best-endurance power at 1600 ft (41.47 kWh), what the
    # battery holds at departure minus the mission and that reserve. The reserve measured equal to 2e-16
    # (relative); two minimisers on a flat minimum may differ at second order in xatol (< 1e-12): 1e-11
    b = config.planner.battery
    reserve = _reserve_kWh(config, config.aircraft.cruise_altitude_m)
    assert row["reserve_kWh"] == pytest.approx(reserve, rel=1e-11)
    # the margin (46.2 kWh) measured equal to 2e-16 (relative): 1e-11 as the reserve
    assert row["margin_kWh"] == pytest.approx(b.usable_capacity_kWh * b.initial_soc - used_kWh - reserve, rel=1e-11)
    assert row["margin_kWh"] > 0 and row["soc_at_landing"] > 0
    text = (tmp_path / "full_mission.md").read_text().splitlines()
    assert text[0].startswith("| case | scenario | cruise_MJ | mission_MJ") and text[2].startswith("| ny | crosswind |")
