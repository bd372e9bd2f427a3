"""``reproduce`` through the study machinery reproduces the core issue's checks of the paper."""

import pytest

from evtol_wind_planner.cli import main
from evtol_wind_planner.studies.reproduce import reproduce, savings


@pytest.fixture(scope="module")
def rows(config, tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    r = reproduce(out, config, figures=True)
    r_out = {(x["case"], x["route"], x["speed"], x["mode"]): x for x in r}
    return out, r_out


def _get(rows, case, route, mode, speed="fixed"):
    return rows[1][(case, route, speed, mode)]


def test_all_ok(rows):
    assert len(rows[1]) == 32 and all(r["status"] in ("OK", "OK_RETRIED") for r in rows[1].values())


def test_table7(rows):
    wo = _get(rows, "dfw-simulated", "dfw-simulated", "wind_optimal")
    gc = _get(rows, "dfw-simulated", "dfw-simulated", "great_circle")
    assert gc["duration_s"] == pytest.approx(1430.02, rel=0.005)
    assert wo["duration_s"] == pytest.approx(1413.76, rel=0.005)
    assert gc["energy_MJ"] == pytest.approx(223.12, rel=0.015)
    assert wo["energy_MJ"] == pytest.approx(220.54, rel=0.015)
    saving = (gc["energy_MJ"] - wo["energy_MJ"]) / gc["energy_MJ"]
    assert 0.010 <= saving <= 0.014
    assert wo["paper_energy_MJ"] == 220.54 and abs(wo["energy_diff_pct"]) < 1.5


def test_dfw_uniform_wind_optimal_equals_great_circle(rows):
    for sc in ("crosswind", "headwind", "tailwind"):
        wo = _get(rows, "dfw", f"dfw-{sc}", "wind_optimal")
        gc = _get(rows, "dfw", f"dfw-{sc}", "great_circle")
        assert wo["energy_MJ"] == pytest.approx(gc["energy_MJ"], rel=5e-4)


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
    assert (out / "all_cases_bars.png").stat().st_size > 10_000
    for case in ("dfw", "ny", "ny-headwind-50nm", "dfw-simulated"):
        assert (out / case / "routes_map.png").is_file() and (out / case / "results.csv").is_file()


def test_cli_reproduce_resumes_and_prints(rows, capsys):
    assert main(["reproduce", "--out", str(rows[0]), "--no-figures"]) == 0   # all rows present: no solves
    text = capsys.readouterr().out
    assert "dfw-simulated" in text and "220.54" in text and "1430.0" in text
