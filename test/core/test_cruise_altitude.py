"""altitude: optimal - the cruise altitude that minimises the mission energy, climb included."""

import dataclasses

import numpy as np
import pytest

from evtol_wind_planner.config import load_config
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.planner import Planner
from evtol_wind_planner.wind import GridWind, LinearWind, calm, uniform

KEWR = (40.703869, -74.176071)
SOUTH = (40.203523, -74.176071)      # 30 nm due south
LOW, HIGH = 304.8, 914.4             # 1000 ft and 3000 ft MSL: the default band's ends


@dataclasses.dataclass(frozen=True, eq=False)
class TwoLevelWind(LinearWind):
    """Calm at and below 1000 ft, a uniform wind at 3000 ft; between them the level below (piecewise constant)."""

    aloft: LinearWind | None = None
    levels_m = (LOW, HIGH)

    def at_altitude(self, altitude_m):
        return self.aloft if altitude_m >= HIGH else calm()


@pytest.fixture(scope="module")
def planner():
    return Planner(load_config())


def test_strong_tailwind_aloft_is_worth_the_climb(planner):
    m = Mission.from_degrees(KEWR, SOUTH)
    field = TwoLevelWind(0, 0, 0, 0, 0, 0, name="two-level", aloft=uniform(-15.0, 0.0))   # 15 m/s toward south
    fixed = planner.plan(m, field, "wind_optimal", "fixed", profile="full", altitude="fixed")
    best = planner.plan(m, field, "wind_optimal", "fixed", profile="full", altitude="optimal")
    assert fixed.ok and best.ok, (fixed.message, best.message)
    assert fixed.summary_dict()["cruise_altitude_m"] == pytest.approx(487.68)   # calm there (level below)
    assert best.summary_dict()["cruise_altitude_m"] == pytest.approx(HIGH)
    saving = 1 - best.summary.energy_MJ / fixed.summary.energy_MJ
    # the climb to 3000 ft costs m g 427 m = 12.3 MJ more; a 15 m/s tailwind at V = 50.41 m/s cuts the cruise
    # time by 15 / 65.41 = 23 %: about 20 % of the mission energy net (measured: see the README)
    assert 0.10 < saving < 0.30
    # every altitude tried (the band's ends, the field's two levels), each converged; the cheapest is the plan
    cands = best.details["altitude_candidates"]
    assert [c["altitude_m"] for c in cands] == pytest.approx([LOW, HIGH]) and {c["status"] for c in cands} == {"OK"}
    assert min(c["energy_MJ"] for c in cands) == pytest.approx(best.summary.energy_MJ, rel=1e-12)
    assert not best.warnings and "altitude_candidates" not in fixed.details      # two levels: no warning


@pytest.mark.slow
def test_without_levels_density_alone_decides(planner):
    m = Mission.from_degrees(KEWR, SOUTH)
    best = planner.plan(m, calm(), "wind_optimal", "fixed", profile="full", altitude="optimal")
    assert best.ok, best.message
    h = best.summary_dict()["cruise_altitude_m"]
    assert LOW - 1e-6 <= h <= HIGH + 1e-6
    # no altitude of the band does better: fixed-altitude missions at both ends and at 1600 ft
    for h_fixed in (LOW, 487.68, HIGH):
        c = load_config()
        c = dataclasses.replace(c, aircraft=dataclasses.replace(c.aircraft, cruise_altitude_m=h_fixed))
        r = Planner(c).plan(m, calm(), "wind_optimal", "fixed", profile="full", altitude="fixed")
        assert r.ok
        assert best.summary.energy_MJ <= r.summary.energy_MJ * (1 + 1e-6), h_fixed


def test_a_multi_level_grid_forecast_is_flown_at_its_levels(planner):
    # main's 4-D GridWind: a field with levels is only evaluated through at_altitude(); the full mission
    # takes each phase's height from it (calm at 1000 ft and below, 15 m/s toward south at 3000 ft)
    lat, lon = np.linspace(39.9, 41.0, 12), np.linspace(-74.6, -73.7, 10)
    wn = np.stack([np.zeros((12, 10)), np.full((12, 10), -15.0)])
    grid = GridWind(lat, lon, wn, np.zeros_like(wn), levels_m=[LOW, HIGH], name="two-level grid")
    m = Mission.from_degrees(KEWR, SOUTH)
    r = planner.plan(m, grid, "wind_optimal", "fixed", profile="full", altitude="optimal")
    assert r.ok, r.message
    assert r.summary_dict()["cruise_altitude_m"] == pytest.approx(HIGH)
    # the same winds per phase from an analytic field (pads calm: below the lowest level, clamped)
    ref = planner.plan(m, TwoLevelWind(0, 0, 0, 0, 0, 0, name="two-level", aloft=uniform(-15.0, 0.0)),
                       "wind_optimal", "fixed", profile="full", altitude="optimal")
    assert r.summary.energy_MJ == pytest.approx(ref.summary.energy_MJ, rel=1e-5)


def test_the_climb_and_descent_fly_the_wind_between_the_pads_and_the_cruise_level(planner):
    # a two-level grid: calm at 1000 ft, 15 m/s toward the south at 3000 ft; GridWind is linear in height
    # between its levels and held below the lowest, so the cruise at 1600 ft (487.68 m) sees
    # -15 (487.68 - 304.8) / (914.4 - 304.8) = -4.5 m/s north and the pads (0 m) calm. The climbing transition
    # and the descent fly the grid's own profile (the full mission's HeightBlend has a knot at the 1000 ft
    # level): calm up to 304.8 m, then -15 (h - 304.8) / 609.6 - computed here from the grid's definition.
    # (With the pad's and the cruise's fields alone it was the straight line -4.5 h / 487.68, 2.8 m/s
    # off at 1000 ft.)
    lat, lon = np.linspace(39.9, 41.0, 12), np.linspace(-74.6, -73.7, 10)
    wn = np.stack([np.zeros((12, 10)), np.full((12, 10), -15.0)])
    grid = GridWind(lat, lon, wn, np.zeros_like(wn), levels_m=[LOW, HIGH], name="two-level grid")
    r = planner.plan(Mission.from_degrees(KEWR, SOUTH), grid, "wind_optimal", "fixed", profile="full")
    assert r.summary is not None and r.trajectory is not None, r.message
    from evtol_wind_planner.result import PHASES

    tr = r.trajectory
    w_cruise = -15.0 * (487.68 - LOW) / (HIGH - LOW)
    for name in ("transition_climb", "descent"):
        k = tr.phase_index == PHASES.index(name)
        expected = -15.0 * np.clip((tr.altitude_m[k] - LOW) / (HIGH - LOW), 0.0, 1.0)
        assert np.allclose(tr.wind_north_mps[k], expected, atol=1e-9), name
        assert np.ptp(tr.wind_north_mps[k]) > 3.0            # it varies along the climb (the check can fail)
    k = tr.phase_index == PHASES.index("cruise")
    assert np.allclose(tr.wind_north_mps[k], w_cruise, atol=1e-9)


def test_a_low_level_jet_between_the_pad_and_the_cruise_is_flown_through(planner):
    # calm at 100 m and at the cruise (487.68 m), 12 m/s toward the east at 250 m: a straight line between the
    # pad's and the cruise's field would be calm all the way; the climb and the descent must see the jet, with
    # the grid's own profile (linear between levels, held below the lowest) - computed here from its definition
    lat, lon = np.linspace(39.9, 41.0, 12), np.linspace(-74.6, -73.7, 10)
    levels = np.array([100.0, 250.0, 487.68])
    we = np.stack([np.zeros((12, 10)), np.full((12, 10), 12.0), np.zeros((12, 10))])
    grid = GridWind(lat, lon, np.zeros_like(we), we, levels_m=levels, name="low-level jet")
    r = planner.plan(Mission.from_degrees(KEWR, SOUTH), grid, "wind_optimal", "fixed", profile="full")
    assert r.ok, r.message
    from evtol_wind_planner.result import PHASES

    tr = r.trajectory
    for name in ("transition_climb", "descent"):
        k = tr.phase_index == PHASES.index(name)
        expected = np.interp(tr.altitude_m[k], levels, [0.0, 12.0, 0.0])
        assert np.allclose(tr.wind_east_mps[k], expected, atol=1e-9), name
        assert tr.wind_east_mps[k].max() > 6.0, name            # the climb passes through the jet
    assert np.allclose(tr.wind_east_mps[tr.phase_index == PHASES.index("cruise")], 0.0, atol=1e-9)
