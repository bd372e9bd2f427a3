"""profiles/__init__.py: what a profile's Plan and Attempt give - the interface the shared loops rely on.

``prepare(request).solve()`` is one NLP solve (an :class:`Attempt`: ``ok``, ``start``, ``path()``, the window the
NLP saw); ``assemble`` makes the :class:`PlanResult` whose ``details`` carry ``structure``, ``raw`` and
``start``; the warm-start gate (``usable_warm_start``, ``solve_started``) decides how a solve starts. Truth in
calm air at a fixed airspeed: the plan is the great circle (pyproj's geodesic on the sphere R + h), its energy
P(V) D / V with P of level flight by momentum theory (test/core/independent_flight.py).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from independent_flight import level_power_W
from independent_mission import isa_density
from pyproj import Geod

from evtol_wind_planner.mission import Mission
from evtol_wind_planner.profiles import Attempt, Request, solve_started, usable_warm_start
from evtol_wind_planner.result import PlanResult
from evtol_wind_planner.solver import RawSolution
from evtol_wind_planner.wind import GridWind, LinearWind, calm, uniform
from evtol_wind_planner.wind_window import RouteWindow

ORIGIN, DEST = (40.70, -74.18), (40.35, -73.80)
T0 = 1.7e9


def _mission():
    return Mission.from_degrees(ORIGIN, DEST, departure_time_s=T0)


def _raw(status="OK", iterations=5, solve_time_s=0.25, w=(1.0, 2.0)):
    w = np.asarray(w, float)
    return RawSolution(w=w, lam_x=np.zeros_like(w), lam_g=np.zeros(1), objective=1.0, status=status,
                       ipopt_status="x", iterations=iterations, solve_time_s=solve_time_s, p=np.zeros(2))


def _unit(lat_deg, lon_deg):
    la, lo = np.radians(lat_deg), np.radians(lon_deg)
    return np.stack([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)], axis=-1)


def test_the_cruise_plan_solves_to_the_great_circle_and_assembles_its_result(config, planner):
    prof = planner.profiles["cruise"]
    plan = prof.prepare(Request(_mission(), calm(), "wind_optimal", "fixed"))
    att = plan.solve()
    assert isinstance(att, Attempt) and att.ok and att.start == "cold" and att.window is None
    lat, lon = att.path()
    assert lat.size == 2 * config.planner.transcription.segments + 1
    assert (lat[0], lon[0]) == pytest.approx((math.radians(ORIGIN[0]), math.radians(ORIGIN[1])), abs=1e-12)
    assert (lat[-1], lon[-1]) == pytest.approx((math.radians(DEST[0]), math.radians(DEST[1])), abs=1e-12)
    R = 6371008.8 + config.aircraft.cruise_altitude_m
    n = np.cross(_unit(*ORIGIN), _unit(*DEST))
    n /= np.linalg.norm(n)
    p = _unit(np.degrees(lat), np.degrees(lon))
    assert np.max(np.abs(p @ n)) * R < 0.05                   # on the great circle's plane: measured 6 mm
    res = plan.assemble(att)
    assert res.status == "OK" and res.ok
    assert res.details["raw"] is att.raw and res.details["start"] == "cold"
    assert res.details["structure"] == prof.solvers.structure(res.details["spec"])
    D = Geod(a=R, b=R).inv(ORIGIN[1], ORIGIN[0], DEST[1], DEST[0])[2]
    V = config.aircraft.cruise_airspeed_mps
    P = float(level_power_W(config.aircraft, float(isa_density(config.aircraft.cruise_altitude_m)), V))
    assert res.summary.duration_s == pytest.approx(D / V, rel=1e-9)                     # measured 8e-11
    assert res.summary.energy_MJ == pytest.approx(P * D / V / 1e6, rel=2e-9)            # measured 2e-10
    assert res.trajectory.t_s[0] == T0 and res.summary.iterations == att.raw.iterations


@pytest.mark.parametrize("profile", ["cruise", pytest.param("full", marks=pytest.mark.slow)])
def test_a_warm_start_of_the_same_structure_is_used_and_a_broken_one_is_re_solved_cold(planner, profile):
    prof = planner.profiles[profile]
    cold_plan = prof.prepare(Request(_mission(), calm(), "wind_optimal", "fixed"))
    cold = cold_plan.solve()
    first = cold_plan.assemble(cold)
    assert first.ok and cold.start == "cold"
    warm_plan = prof.prepare(Request(_mission(), calm(), "wind_optimal", "fixed", warm_start=first))
    warm = warm_plan.solve()
    assert warm.ok and warm.start == "warm_start"
    assert warm_plan.assemble(warm).details["start"] == "warm_start"      # the report names how it started
    # measured 1 (cruise), 4 (full) against 7, 49: the full NLP's cold solve starts its barrier at
    # full_mission.mu_init and the warm one at 1e-6 with another barrier strategy, so it re-converges in a few
    assert warm.raw.iterations <= 5 < cold.raw.iterations
    assert warm.raw.objective == pytest.approx(cold.raw.objective, rel=1e-7)
    # the same structure with a NaN primal: the warm solve fails, the cold start decides, the report says both
    raw = first.details["raw"]
    broken = dataclasses.replace(first, details={**first.details, "raw": dataclasses.replace(raw, w=raw.w * np.nan)})
    again = prof.prepare(Request(_mission(), calm(), "wind_optimal", "fixed", warm_start=broken)).solve()
    assert again.ok and again.start == "warm_start, failed; cold"
    assert again.raw.objective == pytest.approx(cold.raw.objective, rel=1e-9)
    if profile == "full":     # the rest is the same code for both profiles (and 10 s of full solves)
        return
    # a failed plan is no warm start; nor one of another structure (another speed policy)
    failed = dataclasses.replace(first, status="MAX_ITERATIONS")
    assert prof.prepare(Request(_mission(), calm(), "wind_optimal", "fixed", warm_start=failed)).solve().start == "cold"
    other = prof.prepare(Request(_mission(), calm(), "wind_optimal", "free", warm_start=first)).solve()
    assert other.start == "cold" and other.ok
    # a given guess starts cold from it: the cold start's own guess gives the cold solution
    given = cold_plan.solve(guess=cold_plan.initial_guess())
    assert given.start == "cold (given guess)" and given.raw.objective == pytest.approx(cold.raw.objective, rel=1e-12)
    # warm from an attempt of the plan (the loops' re-solve)
    again = cold_plan.solve(warm=cold)
    assert again.ok and again.start.startswith("warm") and again.raw.iterations <= 3


def test_usable_warm_start_gate():
    raw = _raw()
    ok = PlanResult("OK", "m", "wind_optimal", "fixed", "calm", details={"structure": ("s", 1), "raw": raw})
    assert usable_warm_start(ok, ("s", 1)) is raw
    assert usable_warm_start(None, ("s", 1)) is None
    assert usable_warm_start(ok, ("s", 2)) is None
    assert usable_warm_start(dataclasses.replace(ok, status="OK_RETRIED"), ("s", 1)) is raw
    for status in ("MAX_ITERATIONS", "RESIM_MISS", "AIRSPACE_VIOLATION"):
        assert usable_warm_start(dataclasses.replace(ok, status=status), ("s", 1)) is None
    assert usable_warm_start(dataclasses.replace(ok, details={"raw": raw}), ("s", 1)) is None


def test_solve_started_gate():
    calls = []

    def cold():
        calls.append("cold")
        return _raw(iterations=40, solve_time_s=2.0)

    def warm_ok():
        calls.append("warm")
        return _raw(iterations=3, solve_time_s=0.1)

    def warm_bad():
        calls.append("warm")
        return _raw(status="INFEASIBLE", iterations=12, solve_time_s=0.5)

    raw, start = solve_started(None, cold, "cold")
    assert calls == ["cold"] and start == "cold" and raw.iterations == 40
    calls.clear()
    raw, start = solve_started(warm_ok, cold, "warm_start")
    assert calls == ["warm"] and start == "warm_start" and raw.iterations == 3
    calls.clear()
    raw, start = solve_started(warm_bad, cold, "warm_start")
    assert calls == ["warm", "cold"] and start == "warm_start, failed; cold"
    assert raw.status == "OK" and raw.iterations == 52 and raw.solve_time_s == pytest.approx(2.5, abs=1e-15)


def test_attempt_ok_follows_the_raw_status():
    path = lambda: (np.zeros(1), np.zeros(1))  # noqa: E731
    assert Attempt(_raw("OK"), None, path).ok and Attempt(_raw("OK"), None, path).start == "cold"
    for status in ("MAX_ITERATIONS", "INFEASIBLE", "TIMEOUT", "SOLVER_ERROR"):
        assert not Attempt(_raw(status), None, path).ok


def test_a_gridded_field_attempt_carries_the_route_window_the_nlp_saw(config, planner):
    lat_c, lon_c = math.radians(40.5), math.radians(-74.0)     # a few m/s on the route, varying in lat and lon
    lin = LinearWind(4.0 - 40.0 * lat_c + 25.0 * lon_c, 40.0, -25.0, -2.0 - 15.0 * lat_c - 30.0 * lon_c, 15.0, 30.0)
    grid = GridWind.sample(lin, np.linspace(39.9, 41.2, 14), np.linspace(-74.9, -73.1, 15))
    prof = planner.profiles["cruise"]
    att = prof.prepare(Request(_mission(), grid, "wind_optimal", "fixed")).solve()
    assert att.ok and isinstance(att.window, RouteWindow)
    ww = config.planner.wind_window
    assert (att.window.n_a, att.window.n_c) == (ww.along_points, ww.cross_points)
    assert att.window.geometry.half_width == ww.half_width
    lat, lon = att.path()
    why, c_max, _ = att.window.outgrown(lat, lon, ww.edge_fraction)
    assert why == "" and c_max < ww.edge_fraction * ww.half_width
    # the window is the field (linear: reproduced exactly) where the path went
    wn, we = att.window.wind_mps(lat, lon)
    tn, te = lin.wind_mps(lat, lon)
    np.testing.assert_allclose(wn, tn, atol=1e-9)
    np.testing.assert_allclose(we, te, atol=1e-9)


@pytest.mark.slow
def test_the_full_profiles_plan_gives_the_same_interface(planner):
    prof = planner.profiles["full"]
    plan = prof.prepare(Request(_mission(), calm(), "wind_optimal", "fixed"))
    att = plan.solve()
    assert att.ok and att.start == "cold" and att.window is None
    lat, lon = att.path()
    assert (lat[0], lon[0]) == pytest.approx((math.radians(ORIGIN[0]), math.radians(ORIGIN[1])), abs=1e-9)
    assert (lat[-1], lon[-1]) == pytest.approx((math.radians(DEST[0]), math.radians(DEST[1])), abs=1e-9)
    res = plan.assemble(att)
    assert res.ok and res.details["raw"] is att.raw and res.details["start"] == "cold"
    assert isinstance(res.details["structure"], tuple)
    assert res.trajectory.altitude_m is not None and res.trajectory.phase_index is not None


def test_a_cruise_plan_whose_great_circle_cannot_be_flown_says_so(planner, config):
    # a 2x the cruise airspeed headwind along the whole route: the great circle (the cold start's guess) cannot
    # be flown; the planner refuses this as WIND_INFEASIBLE before any solve, the profile itself names why
    V = config.aircraft.cruise_airspeed_mps
    g = Geod(ellps="WGS84")
    az = math.radians(g.inv(ORIGIN[1], ORIGIN[0], DEST[1], DEST[0])[0])
    plan = planner.profiles["cruise"].prepare(Request(_mission(), uniform(-2 * V * math.cos(az), -2 * V * math.sin(az)),
                                                      "wind_optimal", "fixed"))
    with pytest.raises(ValueError, match="great circle cannot be flown"):
        plan.solve()
