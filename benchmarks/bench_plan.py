#!/usr/bin/env python3
"""Planner speed, measured: ``python benchmarks/bench_plan.py [--json] [--repeat N]`` (installed env).

Every figure is a median over repeated runs with its spread (10th-90th percentile), on the NY headwind
route of Table 5 at the default mesh, printed beside the optimizer-free baseline's time in the same run
(a ratio that survives a noisy machine) and the energy error against a 4x finer mesh.

A "plan" is what a node does for a request: checks, baseline, solve, re-simulation, result assembly.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from evtol_wind_planner.mission import SPEEDS

FIRST_PLAN_SNIPPET = r"""
import time
t0 = time.perf_counter()
from evtol_wind_planner.config import load_config
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.planner import Planner
from evtol_wind_planner.wind import paper_wind
r = Planner(load_config()).plan(Mission.from_degrees((40.703869, -74.176071), (40.203523, -74.176071)), paper_wind("ny"),
                                PROFILE)
assert r.summary is not None, r.message    # profile full: INSUFFICIENT_ENERGY with the default battery
print(time.perf_counter() - t0)
"""


def first_plan_s(profile: str) -> float:
    """The first plan of the Table 5 headwind route in a fresh Python process (imports, NLP build, plan), s."""
    snippet = FIRST_PLAN_SNIPPET.replace("PROFILE", f"profile={profile!r}")
    out = subprocess.run([sys.executable, "-c", snippet], capture_output=True, text=True, check=True,
                         env={**os.environ, "PYTHONWARNINGS": "ignore"})
    return float(out.stdout.strip().splitlines()[-1])


def stats(samples_s):
    a = np.asarray(samples_s) * 1e3
    return {"median": float(np.median(a)), "p10": float(np.percentile(a, 10)), "p90": float(np.percentile(a, 90)),
            "n": int(a.size)}


def fmt(st):
    return f"{st['median']:8.2f} ms  [{st['p10']:.2f} - {st['p90']:.2f}]  n={st['n']}"


def jittered_missions(n, rng, origin=(40.703869, -74.176071), dest=(40.203523, -74.176071)):
    """The headwind route with end points moved by up to ~1 km: new end points, same NLP."""
    from evtol_wind_planner.mission import Mission

    return [Mission.from_degrees((origin[0] + rng.uniform(-0.01, 0.01), origin[1] + rng.uniform(-0.01, 0.01)),
                                 (dest[0] + rng.uniform(-0.01, 0.01), dest[1] + rng.uniform(-0.01, 0.01)))
            for _ in range(n)]


def time_plans(planner, missions, wind, speed, warm_from=None, winds=None):
    times, iters, results = [], [], []
    for i, m in enumerate(missions):
        w = winds[i] if winds is not None else wind
        t = time.perf_counter()
        r = planner.plan(m, w, "wind_optimal", speed, warm_start=warm_from)
        times.append(time.perf_counter() - t)
        assert r.ok, r.message
        iters.append(r.summary.iterations)
        results.append(r)
    return times, iters, results


def bench_cached_and_warm(planner, repeat, speed, rng):
    from evtol_wind_planner.baseline import fly_great_circle
    from evtol_wind_planner.wind import paper_wind

    ny = paper_wind("ny")
    missions = jittered_missions(repeat, rng)
    planner.plan(missions[0], ny, "wind_optimal", speed)  # build once
    cached, it_cached, _ = time_plans(planner, missions, ny, speed)
    # re-plan after a wind update: same mission, the field's coefficients perturbed (a new forecast)
    m = missions[0]
    prev = planner.plan(m, ny, "wind_optimal", speed)
    warm_t, it_warm = [], []
    for k in range(repeat):
        w = dataclasses.replace(ny, a_N=ny.a_N + rng.uniform(-1, 1), a_E=ny.a_E + rng.uniform(-1, 1))
        t = time.perf_counter()
        r = planner.plan(m, w, "wind_optimal", speed, warm_start=prev)
        warm_t.append(time.perf_counter() - t)
        assert r.ok, r.message
        it_warm.append(r.summary.iterations)
        cold = planner.plan(m, w, "wind_optimal", speed)
        assert abs(r.summary.energy_MJ - cold.summary.energy_MJ) <= 1e-6 * cold.summary.energy_MJ, \
            (r.summary.energy_MJ, cold.summary.energy_MJ)
        prev = r
    base = []
    for mm in missions:
        t = time.perf_counter()
        fly_great_circle(mm, ny, planner.config, speed)
        base.append(time.perf_counter() - t)
    return cached, warm_t, base, it_cached, it_warm


def bench_full_mission(planner, repeat, rng):
    """profile: full on the same jittered routes as cached_plan_ms (NLP built once; each plan cold-started)."""
    from evtol_wind_planner.wind import paper_wind

    ny = paper_wind("ny")
    missions = jittered_missions(repeat, rng)
    planner.plan(missions[0], ny, "wind_optimal", "fixed", profile="full")  # build once
    times, iters = [], []
    for m in missions:
        t = time.perf_counter()
        r = planner.plan(m, ny, "wind_optimal", "fixed", profile="full")
        times.append(time.perf_counter() - t)
        iters.append(r.summary.iterations)
    return times, iters


# the multi-level grid of the altitude benchmark: heights MSL (the lowest at the pads' sea level: the NLP stalls
# on the kink of a wind held below a lowest level above the pads - README, known limitations) and the shear of
# the synthetic RAP file (dW_N/dz, dW_E/dz, m/s per km) about eqs. 26-27 at 1600 ft
ALTITUDE_LEVELS_M = (0.0, 250.0, 500.0, 750.0, 1000.0)
ALTITUDE_SHEAR_MPS_PER_KM = (4.0, -2.0)


def ny_levels_grid(n=57, levels_m=ALTITUDE_LEVELS_M, shear_mps_per_km=ALTITUDE_SHEAR_MPS_PER_KM):
    """The NY field on an n x n grid (:func:`ny_square_grid`) at ``levels_m``, sheared linearly in height."""
    from evtol_wind_planner.config import load_aircraft
    from evtol_wind_planner.wind import GridWind

    g = ny_square_grid(n)
    dz_km = (np.asarray(levels_m, float) - load_aircraft().cruise_altitude_m)[:, None, None] / 1000.0
    return GridWind(g.lat_deg, g.lon_deg, g.wind_north_mps[0][None] + shear_mps_per_km[0] * dz_km,
                    g.wind_east_mps[0][None] + shear_mps_per_km[1] * dz_km, levels_m=levels_m,
                    name=f"ny-{n}x{n}x{len(levels_m)} levels")


def bench_full_mission_altitude(planner, repeat, rng):
    """profile: full with altitude: optimal next to altitude: fixed on the same jittered routes (the two plans
    interleaved, every NLP built before the clock starts): in the analytic NY field (no levels: one NLP, the
    cruise altitude a variable of it) and in :func:`ny_levels_grid` (one solve per level in the band and per
    band end). Returns {field: (optimal times, fixed times, candidates solved)}."""
    from evtol_wind_planner.wind import paper_wind

    out = {}
    for key, wind in (("no_levels", paper_wind("ny")), ("levels", ny_levels_grid())):
        missions = jittered_missions(repeat, rng)
        for altitude in ("fixed", "optimal"):                                      # build
            planner.plan(missions[0], wind, "wind_optimal", "fixed", profile="full", altitude=altitude)
        to, tf, n = [], [], 0
        for m in missions:
            t = time.perf_counter()
            r = planner.plan(m, wind, "wind_optimal", "fixed", profile="full", altitude="optimal")
            to.append(time.perf_counter() - t)
            assert r.summary is not None, r.message          # OK or INSUFFICIENT_ENERGY (the default battery)
            n = len(r.details["altitude_candidates"])
            t = time.perf_counter()
            planner.plan(m, wind, "wind_optimal", "fixed", profile="full", altitude="fixed")
            tf.append(time.perf_counter() - t)
        out[key] = (to, tf, n)
    return out


def log_altitude(alt, log):
    for key, what in (("no_levels", "NY field, no levels"), ("levels", "NY 57x57 grid, 5 levels")):
        to, tf, n = alt[key]
        log(f"[profile=full] altitude optimal, {what}: {fmt(stats(to))}   {n} candidates solved   "
            f"optimal/fixed (same routes) = {np.median(to) / np.median(tf):.2f} (target <= 3)")


def bench_full_mission_grid(planner, repeat, rng, n=201):
    """profile: full in the NY field sampled on an n x n grid (the route window in the NLP, a crop of the
    grid's spline in the re-simulation), next to the analytic field on the same routes."""
    from evtol_wind_planner.wind import paper_wind

    ny, g = paper_wind("ny"), ny_square_grid(n)
    missions = jittered_missions(repeat, rng)
    planner.plan(missions[0], g, "wind_optimal", "fixed", profile="full")     # build once
    tg, ta, it = [], [], []
    for m in missions:
        t = time.perf_counter()
        r = planner.plan(m, g, "wind_optimal", "fixed", profile="full")
        tg.append(time.perf_counter() - t)
        it.append(r.summary.iterations)
        t = time.perf_counter()
        planner.plan(m, ny, "wind_optimal", "fixed", profile="full")
        ta.append(time.perf_counter() - t)
    return tg, ta, it


def bench_full_mission_warm(config, repeat, rng):
    """profile: full with full_mission.warm_from_last: each jittered route starts from the previous route's
    solution (primal and dual). Also the largest energy difference to the cold plan of the same route."""
    from evtol_wind_planner.planner import Planner
    from evtol_wind_planner.wind import paper_wind

    ny = paper_wind("ny")
    cold = Planner(config)
    warm = Planner(config.with_planner(full_mission=dataclasses.replace(config.planner.full_mission,
                                                                        warm_from_last=True)))
    missions = jittered_missions(repeat + 1, rng)
    warm.plan(missions[0], ny, "wind_optimal", "fixed", profile="full")   # build, and the first solution
    times, iters, diff = [], [], 0.0
    for m in missions[1:]:
        t = time.perf_counter()
        r = warm.plan(m, ny, "wind_optimal", "fixed", profile="full")
        times.append(time.perf_counter() - t)
        iters.append(r.summary.iterations)
        c = cold.plan(m, ny, "wind_optimal", "fixed", profile="full")
        diff = max(diff, abs(r.summary.energy_MJ / c.summary.energy_MJ - 1))
    return times, iters, diff


def state_along(result, fraction):
    """A StartState on a plan's trajectory at its first sample ``fraction`` of its duration along (its position,
    time, airspeed and heading; the full mission: altitude, ground velocity and climb rate). Of the duration,
    not of the samples: the full mission's terminal phases hold most of its samples, so a third of them lies
    in the climbing transition, 2 minutes into a 50-minute mission."""
    from evtol_wind_planner.mission import StartState

    tr = result.trajectory
    k = min(int(np.searchsorted(tr.t_s, tr.t_s[0] + fraction * (tr.t_s[-1] - tr.t_s[0]))), tr.t_s.size - 1)
    if tr.altitude_m is None:
        return StartState(float(tr.lat_rad[k]), float(tr.lon_rad[k]), 487.68, float(tr.t_s[k]),
                          airspeed_mps=float(tr.airspeed_mps[k]), heading_rad=float(tr.heading_rad[k]))
    gv = (float(tr.ground_speed_mps[k] * math.cos(tr.course_rad[k])),
          float(tr.ground_speed_mps[k] * math.sin(tr.course_rad[k])))
    return StartState(float(tr.lat_rad[k]), float(tr.lon_rad[k]), float(tr.altitude_m[k]), float(tr.t_s[k]),
                      ground_velocity_mps=gv, climb_rate_mps=float(tr.climb_rate_mps[k]))


def bench_in_flight(planner, repeat, rng):
    """Issue 19, in-process, on the jittered NY headwind routes (each NLP built before the clock starts):
    a cruise re-plan from a state one third along the active plan, warm from it (``replan_from_state_ms``,
    against ``cached_plan_ms``); a plan to an arrival time 5 % after the free optimum's
    (``rta_plan_ms``, against ``cached_plan_free_ms``); the 9-point arrival curve (``arrival_curve_ms``,
    against one free plan of the same route)."""
    from evtol_wind_planner.arrival import arrival_curve
    from evtol_wind_planner.wind import paper_wind

    ny = paper_wind("ny")
    missions = jittered_missions(repeat, rng)
    first = planner.plan(missions[0], ny, "wind_optimal", "fixed")
    planner.plan(missions[0].from_state(state_along(first, 1 / 3)), ny, "wind_optimal", "fixed", warm_start=first)
    replan, it_replan, plans = [], [], []
    for m in missions:
        active = planner.plan(m, ny, "wind_optimal", "fixed")
        s = state_along(active, 1 / 3)
        t = time.perf_counter()
        r = planner.plan(m.from_state(s), ny, "wind_optimal", "fixed", warm_start=active)
        replan.append(time.perf_counter() - t)
        assert r.ok, r.message
        it_replan.append(r.summary.iterations)
    free0 = planner.plan(missions[0], ny, "wind_optimal", "free")
    planner.plan(missions[0].with_arrival(missions[0].departure_time_s + 1.05 * free0.summary.duration_s), ny,
                 "wind_optimal", "free")
    rta, it_rta, free_t = [], [], []
    for m in missions:
        t = time.perf_counter()
        f = planner.plan(m, ny, "wind_optimal", "free")
        free_t.append(time.perf_counter() - t)
        t = time.perf_counter()
        r = planner.plan(m.with_arrival(m.departure_time_s + 1.05 * f.summary.duration_s), ny, "wind_optimal", "free")
        rta.append(time.perf_counter() - t)
        assert r.ok, r.message
        it_rta.append(r.summary.iterations)
        plans.append(r)
    calm_m = missions[0]
    from evtol_wind_planner.wind import calm

    arrival_curve(planner, calm_m, calm())       # builds what it needs
    curve, one = [], []
    for m in missions[: max(3, repeat // 10)]:
        t = time.perf_counter()
        planner.plan(m, calm(), "wind_optimal", "free")
        one.append(time.perf_counter() - t)
        t = time.perf_counter()
        out = arrival_curve(planner, m, calm())
        curve.append(time.perf_counter() - t)
        assert all(c["status"] == "OK" for c in out["curve"]), out["curve"]
    return {"replan": replan, "it_replan": it_replan, "rta": rta, "it_rta": it_rta, "free": free_t,
            "curve": curve, "one": one}


def bench_full_in_flight(planner, repeat, rng, wind=None):
    """Issue 19 / 20: the full profile's in-flight re-plan - the rest of the mission from a state one third
    along the active plan (of its duration), warm from it - beside the cold full plan of the same route, on the
    jittered NY headwind routes with a battery that flies them (the NLP of the rest built before the clock);
    ``wind`` another field than the analytic NY one (a gridded forecast)."""
    from evtol_wind_planner.wind import paper_wind

    ny = paper_wind("ny") if wind is None else wind
    battery = dataclasses.replace(planner.config.planner.battery, usable_capacity_kWh=400.0)
    missions = jittered_missions(repeat, rng)
    first = planner.plan(missions[0], ny, "wind_optimal", "fixed", profile="full", battery=battery)
    planner.plan(missions[0].from_state(state_along(first, 1 / 3)), ny, "wind_optimal", "fixed", profile="full",
                 battery=battery, warm_start=first)
    cold, replan, it = [], [], []
    for m in missions:
        t = time.perf_counter()
        active = planner.plan(m, ny, "wind_optimal", "fixed", profile="full", battery=battery)
        cold.append(time.perf_counter() - t)
        assert active.ok, active.message
        t = time.perf_counter()
        r = planner.plan(m.from_state(state_along(active, 1 / 3)), ny, "wind_optimal", "fixed", profile="full",
                         battery=battery, warm_start=active)
        replan.append(time.perf_counter() - t)
        assert r.ok, r.message
        it.append(r.summary.iterations)
    return {"cold": cold, "replan": replan, "it_replan": it}


def bench_scaling(config, Ns, repeat):
    from evtol_wind_planner.mission import Mission
    from evtol_wind_planner.planner import Planner
    from evtol_wind_planner.wind import paper_wind

    m = Mission.from_degrees((40.703869, -74.176071), (40.203523, -74.176071))
    med = []
    for N in Ns:
        tc = dataclasses.replace(config.planner.transcription, segments=N)
        p = Planner(config.with_planner(transcription=tc))
        p.plan(m, paper_wind("ny"))
        ts = []
        for _ in range(repeat):
            t = time.perf_counter()
            r = p.plan(m, paper_wind("ny"))
            ts.append(time.perf_counter() - t)
            assert r.ok
        med.append(float(np.median(ts)))
    slope = float(np.polyfit(np.log(Ns), np.log(med), 1)[0])
    return med, slope


_WORKER = {}


def _init_worker():
    from evtol_wind_planner.config import load_config
    from evtol_wind_planner.planner import Planner

    _WORKER["planner"] = Planner(load_config())


def _plan_route(args):
    from evtol_wind_planner.mission import Mission
    from evtol_wind_planner.wind import paper_wind

    la0, lo0, la1, lo1 = args
    r = _WORKER["planner"].plan(Mission(la0, lo0, la1, lo1), paper_wind("ny"), "wind_optimal", "fixed")
    return r.status


def random_ny_routes(n, seed=7):
    from evtol_wind_planner import geodesy
    from evtol_wind_planner.config import load_aircraft

    rng = np.random.default_rng(seed)
    altitude_m = load_aircraft().cruise_altitude_m
    out = []
    for _ in range(n):
        la0 = math.radians(40.703869 + rng.uniform(-0.1, 0.1))
        lo0 = math.radians(-74.176071 + rng.uniform(-0.1, 0.1))
        la1, lo1 = geodesy.destination_point(la0, lo0, rng.uniform(0, 2 * math.pi),
                                             rng.uniform(20, 60) * geodesy.METERS_PER_NM, altitude_m)
        out.append((la0, lo0, float(la1), float(lo1)))
    return out


def bench_pool(n_routes=200, jobs=2):
    """Plans/s of bare worker processes (solvers built before the clock starts)."""
    routes = random_ny_routes(n_routes)
    with ProcessPoolExecutor(max_workers=jobs, initializer=_init_worker) as ex:
        list(ex.map(_plan_route, routes[:jobs * 2]))  # every worker built its solver
        t = time.perf_counter()
        statuses = list(ex.map(_plan_route, routes, chunksize=8))
        dt = time.perf_counter() - t
    ok = sum(s in ("OK", "OK_RETRIED") for s in statuses)
    return n_routes / dt, ok


def bench_study(config, n_routes=200, jobs=2, n_small=20):
    """Plans/s of ``evtol-wind-planner study`` itself (``run_study``, figures off; a CSV row and a
    trajectory file per plan). Returns (end-to-end rate of the n_routes study, its start-up included;
    steady rate from the difference with an n_small study; number OK)."""
    import tempfile

    from evtol_wind_planner.studies.runner import run_study
    from evtol_wind_planner.studies.spec import spec_from_mapping

    def run(n):
        spec = spec_from_mapping({
            "name": "bench", "title": f"{n} random NY routes", "wind": {"paper": "ny"},
            "routes": [{"generate": "random", "vertiport": [40.703869, -74.176071], "n": n,
                        "length_nm": [20, 60], "radius_nm": 5, "seed": 7}],
            "modes": ["wind_optimal"], "speeds": ["fixed"]})
        with tempfile.TemporaryDirectory() as out:
            t = time.perf_counter()
            rows = run_study(spec, out, config, jobs=jobs, figures=False, progress=False)
            return time.perf_counter() - t, sum(r["status"] in ("OK", "OK_RETRIED") for r in rows)

    t_small, _ = run(n_small)
    t_big, ok = run(n_routes)
    return n_routes / t_big, (n_routes - n_small) / (t_big - t_small), ok


def bench_idle_gaps(planner, repeat, gaps_s=(0.0, 0.02, 0.1)):
    """Median in-process cached plan (ms) when plans follow each other after ``gaps_s`` of idle time (a
    node's requests arrive after idle time; caches and the virtual CPU go cold meanwhile)."""
    from evtol_wind_planner.wind import paper_wind

    ny = paper_wind("ny")
    missions = jittered_missions(repeat, np.random.default_rng(5))
    out = {}
    for gap in gaps_s:
        ts = []
        for m in missions:
            if gap:
                time.sleep(gap)
            t = time.perf_counter()
            planner.plan(m, ny, "wind_optimal", "fixed")
            ts.append(time.perf_counter() - t)
        out[gap] = float(np.median(ts)) * 1e3
    return out


GRID_SIZES = (13, 57, 201)


def ny_square_grid(n, half_km=70.0, centre=(40.45, -74.176071), name=None):
    """The NY field of eqs. 26-27 sampled on an n x n grid over a 140 km square about the headwind route."""
    from evtol_wind_planner.wind import GridWind, paper_wind

    d = half_km / 111.2
    c = math.cos(math.radians(centre[0]))
    return GridWind.sample(paper_wind("ny"), np.linspace(centre[0] - d, centre[0] + d, n),
                           np.linspace(centre[1] - d / c, centre[1] + d / c, n), name=name or f"ny-{n}x{n}")


def bench_grids(planner, repeat, rng):
    """Gridded winds (issue 10): the first plan on each new grid shape and the cached plan, next to the
    analytic field in the same run (plans interleaved, so both see the same machine load)."""
    from evtol_wind_planner.wind import paper_wind

    ny = paper_wind("ny")
    first, cached, energy = {}, {"analytic": {}}, {}
    for n in GRID_SIZES:
        key = f"{n}x{n}"
        first[key], cached[key], energy[key] = {}, {}, {}
        for speed in ("fixed", "free"):
            g = ny_square_grid(n, name=f"ny-{n}-{speed}")   # a new field object: its spline fitted in the plan
            m0 = jittered_missions(1, rng)[0]
            t = time.perf_counter()
            r = planner.plan(m0, g, "wind_optimal", speed)
            first[key][speed] = time.perf_counter() - t
            assert r.ok, r.message
            ref = planner.plan(m0, ny, "wind_optimal", speed)
            energy[key][speed] = r.summary.energy_MJ / ref.summary.energy_MJ - 1
            tg, ta = [], []
            for m in jittered_missions(repeat, rng):
                t = time.perf_counter()
                r = planner.plan(m, g, "wind_optimal", speed)
                tg.append(time.perf_counter() - t)
                assert r.ok, r.message
                t = time.perf_counter()
                planner.plan(m, ny, "wind_optimal", speed)
                ta.append(time.perf_counter() - t)
            cached[key][speed] = float(np.median(tg)) * 1e3
            cached["analytic"].setdefault(speed, []).extend(ta)
    cached["analytic"] = {k: float(np.median(v)) * 1e3 for k, v in cached["analytic"].items()}
    return first, cached, energy


ENSEMBLE_T0_S = 1_737_000_000.0


def ny_ensemble(members=31, n=57, epochs=3, seed=21, name="ny-ensemble"):
    """A synthetic ensemble about the NY headwind route: the NY field of eqs. 26-27 on an n x n grid over 140 km,
    ``epochs`` epochs 3 h apart, perturbed (weather.synthetic.perturbed_ensemble: offsets of sigma 2 m/s, planes
    of sigma 1 m/s per 50 km, drifts of sigma 1 m/s per epoch; member 0 the control)."""
    from evtol_wind_planner.weather.synthetic import perturbed_ensemble

    return perturbed_ensemble(ny_square_grid(n), members, ENSEMBLE_T0_S + 3 * 3600.0 * np.arange(epochs),
                              seed=seed, name=name)


def bench_ensemble(planner, repeat, members=31):
    """Issue 21: on the NY headwind route in :func:`ny_ensemble` (57 x 57, 3 epochs): a cached plan in its
    member mean (the nominal field), the odds of that plan in every member with the members' splines fitted
    (``ensemble_eval_ms``: reflight and statistics, what a request pays after the first in the same field) and
    with the fit (``ensemble_first_eval_ms``: a new field), the whole ensemble plan (nominal) and the robust
    plan (the mean and every member planned, each flown in every member), medians in ms."""
    from evtol_wind_planner.mission import Mission
    from evtol_wind_planner.odds import odds_of

    ens = ny_ensemble(members)
    m = Mission.from_degrees((40.703869, -74.176071), (40.203523, -74.176071), departure_time_s=ENSEMBLE_T0_S)
    mean = ens.mean()
    plan = planner.plan(m, mean, "wind_optimal", "fixed")       # builds the window NLP
    assert plan.ok, plan.message
    nominal, evals, firsts, whole, robust = [], [], [], [], []
    odds_of(plan, ens, planner.config, planned_in=mean)        # the members' splines, fitted once
    for _ in range(repeat):
        t = time.perf_counter()
        plan = planner.plan(m, mean, "wind_optimal", "fixed")
        nominal.append(time.perf_counter() - t)
        t = time.perf_counter()
        o = odds_of(plan, ens, planner.config, planned_in=mean)
        evals.append(time.perf_counter() - t)
        t = time.perf_counter()
        r = planner.plan(m, ens, "wind_optimal", "fixed")
        whole.append(time.perf_counter() - t)
        assert r.ok, r.message
    for k in range(max(2, repeat // 5)):
        fresh = ny_ensemble(members, name=f"fresh-{k}")           # a new field: its splines fitted in the clock
        t = time.perf_counter()
        odds_of(plan, fresh, planner.config, planned_in=fresh.mean())
        firsts.append(time.perf_counter() - t)
    table, robust_1 = None, []
    one = ny_ensemble(members, epochs=1, name="ny-ensemble-1")   # one epoch: the baseline is a quadrature, no ODE
    for _ in range(max(2, repeat // 10)):
        t = time.perf_counter()
        r = planner.plan(m, ens, "wind_optimal", "fixed", ensemble={"plan": "robust"})
        robust.append(time.perf_counter() - t)
        assert r.ok, r.message
        table = r.details["ensemble_candidates"]
        t = time.perf_counter()
        r1 = planner.plan(m, one, "wind_optimal", "fixed", ensemble={"plan": "robust"})
        robust_1.append(time.perf_counter() - t)
        assert r1.ok, r1.message
    return {"ensemble_members": members, "ensemble_nominal_plan_ms": stats(nominal)["median"],
            "ensemble_eval_ms": stats(evals)["median"], "ensemble_first_eval_ms": stats(firsts)["median"],
            "ensemble_plan_ms": stats(whole)["median"], "ensemble_robust_ms": stats(robust)["median"],
            "ensemble_robust_eval_ms": r.details["ensemble_eval_ms"],
            "ensemble_robust_one_epoch_ms": stats(robust_1)["median"],
            "ensemble_robust_candidates": len(table), "reflight_energy_rel": o.reflight_energy_rel}


def log_ensemble(ens, cached_ms, log):
    """The ensemble figures with their ratios to one cached plan in the analytic NY field of the same run
    (``cached_plan_ms``) and to the cached plan in the ensemble's gridded mean."""
    c, g = cached_ms, ens["ensemble_nominal_plan_ms"]
    log(f"[ensemble {ens['ensemble_members']} members, 57x57x3 epochs] cached plan in the member mean {g:.2f} ms "
        f"({g / c:.1f}x cached_plan_ms {c:.2f} ms)")
    log(f"  ensemble_eval_ms {ens['ensemble_eval_ms']:.2f} ms = {ens['ensemble_eval_ms'] / c:.1f}x cached_plan_ms "
        f"(target <= 10x; {ens['ensemble_eval_ms'] / g:.1f}x the plan in the mean); with the members' splines "
        f"fitted: {ens['ensemble_first_eval_ms']:.1f} ms; whole ensemble plan {ens['ensemble_plan_ms']:.2f} ms")
    log(f"  ensemble_robust_ms {ens['ensemble_robust_ms']:.1f} ms = {ens['ensemble_robust_ms'] / c:.1f}x "
        f"cached_plan_ms (target <= 40x; {ens['ensemble_robust_ms'] / g:.1f}x the plan in the mean): "
        f"{ens['ensemble_robust_candidates']} candidates planned, their odds "
        f"{ens['ensemble_robust_eval_ms']:.1f} ms of it; one epoch (no ODE in the baseline): "
        f"{ens['ensemble_robust_one_epoch_ms']:.1f} ms = {ens['ensemble_robust_one_epoch_ms'] / c:.1f}x")


def bench_cloud_unpack(repeat, n=201, n_epochs=6):
    """(ms to unpack a n x n x n_epochs wind_field cloud in the product's layout, ms shuffled), or None
    without the ROS message packages."""
    try:
        from msg_adapters.wind_cloud import cloud_to_grid, grid_to_cloud
    except ImportError:
        return None
    from evtol_wind_planner.wind import GridWind

    g0 = ny_square_grid(n)
    t0 = 1.7e9
    g = GridWind(g0.lat_deg, g0.lon_deg, np.stack([g0.wind_north_mps[0] * (1 + 0.1 * k) for k in range(n_epochs)]),
                 np.stack([g0.wind_east_mps[0]] * n_epochs), times_s=t0 + 3600.0 * np.arange(n_epochs))
    out = []
    for shuffle in (False, True):
        m = grid_to_cloud(g, "float32")
        if shuffle:  # the same points in a random order (rows of the organized cloud and points within)
            step = m.point_step
            pts = np.frombuffer(bytes(m.data), np.uint8).reshape(-1, step)
            m.data = pts[np.random.default_rng(0).permutation(pts.shape[0])].tobytes()
            m.height, m.width, m.row_step = 1, pts.shape[0], pts.shape[0] * step
        ts = []
        for _ in range(max(5, repeat // 3)):
            t = time.perf_counter()
            back = cloud_to_grid(m)
            ts.append(time.perf_counter() - t)
        assert back.shape == g.shape
        out.append(float(np.median(ts)) * 1e3)
    return out


def airspace_zones(n):
    """Keep-out zones about the NY headwind route: ``n`` = 1, one 3 km circle on the route's midpoint; 5, that
    one and four around it (two circles 8 km off the route, a square and a non-convex L across the
    wind-optimal side)."""
    from evtol_wind_planner import geodesy
    from evtol_wind_planner.airspace import Airspace

    la0, lo0, la1, lo1 = (math.radians(v) for v in (40.703869, -74.176071, 40.203523, -74.176071))

    def at(f, off_m):  # (lon, lat) deg of the point f along the route, off_m east of it
        la, lo = geodesy.intermediate_point(la0, lo0, la1, lo1, f)
        la, lo = geodesy.destination_point(la, lo, math.pi / 2, off_m, 487.68)
        return [math.degrees(float(lo)), math.degrees(float(la))]

    def circle(name, f, off, r):
        return {"type": "Feature", "geometry": {"type": "Point", "coordinates": at(f, off)},
                "properties": {"name": name, "radius_m": r}}

    def polygon(name, pts):
        ring = [at(f, off) for f, off in pts]
        return {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [ring + ring[:1]]},
                "properties": {"name": name}}

    feats = [circle("mid", 0.5, 0.0, 3000.0)]
    if n == 5:
        feats += [circle("west", 0.3, -8000.0, 2000.0), circle("east", 0.7, 8000.0, 2000.0),
                  polygon("square", [(0.2, 2000), (0.2, 5000), (0.25, 5000), (0.25, 2000)]),
                  polygon("ell", [(0.75, -2000), (0.75, -6000), (0.85, -6000), (0.85, -5000), (0.8, -5000),
                                  (0.8, -2000)])]
    return Airspace.from_geojson({"type": "FeatureCollection", "features": feats}, f"bench zones_{n}")


def bench_airspace(planner, repeat, rng):
    """Cached plans (ms) on the jittered NY headwind route in the NY wind without zones and with
    :func:`airspace_zones` 1 and 5 (each solver built before the clock starts), and with the one zone in the
    NY field sampled on a 201 x 201 grid (``zones_1_grid201``: through the route window); and the
    candidates solved."""
    from evtol_wind_planner.wind import paper_wind

    ny = paper_wind("ny")
    grid = ny_square_grid(201)
    missions = jittered_missions(repeat, rng)
    out, cands = {}, {}
    for key, wind, zones in (("zones_0", ny, None), ("zones_1", ny, airspace_zones(1)),
                             ("zones_5", ny, airspace_zones(5)), ("zones_1_grid201", grid, airspace_zones(1))):
        r = planner.plan(missions[0], wind, "wind_optimal", "fixed", airspace=zones)   # build
        assert r.ok, r.message
        ts = []
        for m in missions:
            t = time.perf_counter()
            r = planner.plan(m, wind, "wind_optimal", "fixed", airspace=zones)
            ts.append(time.perf_counter() - t)
            assert r.ok, r.message
        out[key] = stats(ts)
        cands[key] = len(r.details.get("airspace_candidates", [])), r.details.get("zones_considered", 0)
    return out, cands


def bench_full_mission_zones(planner, repeat, rng):
    """profile: full around :func:`airspace_zones` (1) on the jittered NY headwind routes in the NY field
    (the NLP with zone slots built before the clock starts); the candidates solved, and the zone-free full
    plan on the same routes."""
    from evtol_wind_planner.wind import paper_wind

    ny, zones = paper_wind("ny"), airspace_zones(1)
    missions = jittered_missions(repeat, rng)
    planner.plan(missions[0], ny, "wind_optimal", "fixed", profile="full", airspace=zones)   # build
    tz, tf, n_c = [], [], 0
    for m in missions:
        t = time.perf_counter()
        r = planner.plan(m, ny, "wind_optimal", "fixed", profile="full", airspace=zones)
        tz.append(time.perf_counter() - t)
        assert r.summary is not None, r.message         # OK or INSUFFICIENT_ENERGY (the default battery)
        n_c = len(r.details.get("airspace_candidates", []))
        t = time.perf_counter()
        planner.plan(m, ny, "wind_optimal", "fixed", profile="full")
        tf.append(time.perf_counter() - t)
    return tz, tf, n_c


def bench_node_latency(repeat):
    """(latencies ms, the planner's reported IPOPT times ms) through the three node processes."""
    from evtol_wind_planner.nodes.bench import node_latency  # imported here: only this part needs ROS

    return node_latency(repeat)


def bench_node_replan_latency(repeat):
    """(latencies ms from an aircraft_state to the re-plan's ~/path, the planner's report figures ms): a
    planner_node with replan: on_change, each re-plan after a new wind_field (nodes/bench.py)."""
    from evtol_wind_planner.nodes.bench import node_replan_latency  # imported here: only this part needs ROS

    return node_replan_latency(repeat)


def grid_only(planner, args, rng, log) -> int:
    g_first, g_cached, g_energy = bench_grids(planner, max(5, args.repeat // 3), rng)
    unpack = bench_cloud_unpack(args.repeat)
    for speed in ("fixed", "free"):
        a = g_cached["analytic"][speed]
        log(f"[speed={speed}] cached plan, analytic {a:.2f} ms; " + ", ".join(
            f"{k}: {g_cached[k][speed]:.2f} ms ({g_cached[k][speed] / a:.2f}x), first {g_first[k][speed]:.3f} s, "
            f"energy {g_energy[k][speed]:+.1e}" for k in g_first))
    if unpack:
        log(f"cloud 201x201x6 unpack: {unpack[0]:.1f} ms, shuffled {unpack[1]:.1f} ms")
    gnode = None if args.skip_node else bench_grid_node_latency(max(5, args.repeat // 3))
    grid_latency = None
    if gnode is not None:
        lat, fig = gnode
        grid_latency = float(np.median(lat))
        log(f"node latency in a 201x201 wind_field: {grid_latency:.2f} ms (the node's plan "
            f"{np.median(fig['plan_time_ms']):.2f} ms)")
    if args.json:
        print(json.dumps({"grid_plan_ms": g_cached, "grid_first_plan_s": g_first, "grid_energy_rel": g_energy,
                          "grid_node_latency_ms": grid_latency,
                          "cloud_unpack_ms": unpack[0] if unpack else None,
                          "cloud_unpack_shuffled_ms": unpack[1] if unpack else None}))
    return 0


def altitude_only(planner, args, rng, log) -> int:
    full_t, _ = bench_full_mission(planner, max(5, args.repeat // 3), rng)
    log(f"[profile=full] cached plan: {fmt(stats(full_t))}")
    alt = bench_full_mission_altitude(planner, max(3, args.repeat // 6), rng)
    log_altitude(alt, log)
    if args.json:
        print(json.dumps({"full_mission_plan_ms": stats(full_t)["median"],
                          "full_mission_altitude_optimal_ms": stats(alt["no_levels"][0])["median"],
                          "full_mission_altitude_optimal_levels_ms": stats(alt["levels"][0])["median"],
                          "full_mission_levels_plan_ms": stats(alt["levels"][1])["median"]}))
    return 0


def full_only(planner, config, args, rng, log, full_firsts) -> int:
    """Issue 20's figures side by side in one run: the first full plan in a fresh process, the cached cruise
    plan, the full mission cold, warm from the last route and in flight, and altitude: optimal."""
    cached = stats(bench_cached_and_warm(planner, args.repeat, "fixed", rng)[0])["median"]
    log(f"[speed=fixed] cached plan : {cached:8.2f} ms")
    full_t, full_it = bench_full_mission(planner, max(5, args.repeat // 3), rng)
    log(f"[profile=full] cached plan: {fmt(stats(full_t))}   iterations median {np.median(full_it):.0f}   "
        f"full/cruise = {stats(full_t)['median'] / cached:.1f} (target <= 10)")
    fw_t, fw_it, fw_diff = bench_full_mission_warm(config, max(5, args.repeat // 3), rng)
    log(f"[profile=full] warm from the last route: {fmt(stats(fw_t))}   iterations median {np.median(fw_it):.0f}   "
        f"full/cruise = {stats(fw_t)['median'] / cached:.1f} (target <= 3)   max |energy/cold - 1| = {fw_diff:.1e}")
    fin = bench_full_in_flight(planner, max(3, args.repeat // 10), np.random.default_rng(20))
    log(f"[in flight, profile=full] re-plan of the rest from a state 1/3 along: {fmt(stats(fin['replan']))}  "
        f"iterations median {np.median(fin['it_replan']):.0f}; replan/cached cruise = "
        f"{stats(fin['replan'])['median'] / cached:.1f} (target <= 3)")
    alt = bench_full_mission_altitude(planner, max(3, args.repeat // 6), rng)
    log_altitude(alt, log)
    # what users send, beside the analytic field: a 201 x 201 forecast grid, one zone on the route
    fg_t, fa_t, fg_it = bench_full_mission_grid(planner, max(3, args.repeat // 6), rng)
    log(f"[profile=full] 201x201 grid, cold: {fmt(stats(fg_t))}   iterations median {np.median(fg_it):.0f}   "
        f"grid/cruise = {stats(fg_t)['median'] / cached:.1f}, grid/analytic (same routes) = "
        f"{np.median(fg_t) / np.median(fa_t):.2f}")
    gin = bench_full_in_flight(planner, max(3, args.repeat // 10), np.random.default_rng(21), ny_square_grid(201))
    log(f"[in flight, profile=full] 201x201 grid, the rest from 1/3 along: {fmt(stats(gin['replan']))}  "
        f"iterations median {np.median(gin['it_replan']):.0f}; replan/cached cruise = "
        f"{stats(gin['replan'])['median'] / cached:.1f}; its cold plan {fmt(stats(gin['cold']))}")
    fz_t, fzf_t, fz_c = bench_full_mission_zones(planner, max(3, args.repeat // 10), rng)
    log(f"[profile=full] one zone on the route: {fmt(stats(fz_t))}   {fz_c} candidates solved   "
        f"zones/cruise = {stats(fz_t)['median'] / cached:.1f}, zones/no zones (same routes) = "
        f"{np.median(fz_t) / np.median(fzf_t):.2f}")
    if args.json:
        print(json.dumps({"cached_plan_ms": cached, "full_mission_first_plan_s": float(np.median(full_firsts)),
                          "full_mission_grid201_plan_ms": stats(fg_t)["median"],
                          "full_mission_grid201_replan_ms": stats(gin["replan"])["median"],
                          "full_mission_zones_1_plan_ms": stats(fz_t)["median"],
                          "full_mission_plan_ms": stats(full_t)["median"],
                          "full_mission_plan_iterations": float(np.median(full_it)),
                          "full_mission_warm_ms": stats(fw_t)["median"],
                          "full_mission_replan_ms": stats(fin["replan"])["median"],
                          "full_mission_replan_reference_cold_ms": stats(fin["cold"])["median"],
                          "full_mission_altitude_optimal_ms": stats(alt["no_levels"][0])["median"],
                          "full_mission_altitude_optimal_levels_ms": stats(alt["levels"][0])["median"],
                          "full_mission_levels_plan_ms": stats(alt["levels"][1])["median"]}))
    return 0


def bench_grid_node_latency(repeat):
    """(latencies ms, the planner's report figures) of requests in a 201 x 201 wind_field, or None."""
    try:
        from evtol_wind_planner.nodes.bench import grid_node_latency
    except ImportError:
        return None
    return grid_node_latency(repeat)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--repeat", type=int, default=30)
    ap.add_argument("--skip-study", action="store_true")
    ap.add_argument("--skip-node", action="store_true")
    ap.add_argument("--grid-only", action="store_true", help="only the gridded-wind and cloud figures (issue 10)")
    ap.add_argument("--altitude-only", action="store_true",
                    help="only the full profile's fixed plan and altitude: optimal figures (issue 20)")
    ap.add_argument("--full-only", action="store_true",
                    help="only issue 20's figures: the full mission's first, cold, warm, in-flight and altitude plans "
                         "beside the cached cruise plan")
    ap.add_argument("--ensemble-only", action="store_true",
                    help="only the ensemble figures (issue 21) and the cached plan they are measured against")
    args = ap.parse_args(argv)
    log = (lambda *a: print(*a, file=sys.stderr)) if args.json else print

    runs = 0 if args.grid_only or args.altitude_only or args.ensemble_only else 3
    firsts = [first_plan_s("cruise") for _ in range(0 if args.full_only else runs)]
    full_firsts = [first_plan_s("full") for _ in range(runs)]
    if full_firsts:
        cruise = firsts or [np.nan]      # --full-only: not measured
        log(f"first plan in a fresh process (imports + NLP build + plan): {np.median(cruise):.3f} s  "
            f"[{min(cruise):.3f} - {max(cruise):.3f}]; profile full {np.median(full_firsts):.3f} s "
            f"[{min(full_firsts):.3f} - {max(full_firsts):.3f}] (target <= 2 s)")

    from evtol_wind_planner.config import load_config
    from evtol_wind_planner.mission import Mission
    from evtol_wind_planner.planner import Planner
    from evtol_wind_planner.wind import paper_wind

    config = load_config()
    rng = np.random.default_rng(0)
    planner = Planner(config)
    if args.grid_only:
        return grid_only(planner, args, rng, log)
    if args.altitude_only:
        return altitude_only(planner, args, rng, log)
    if args.full_only:
        return full_only(planner, config, args, rng, log, full_firsts)
    if args.ensemble_only:
        cached = stats(bench_cached_and_warm(planner, args.repeat, "fixed", rng)[0])["median"]
        ens = bench_ensemble(planner, max(5, args.repeat // 3))
        log_ensemble(ens, cached, log)
        if args.json:
            print(json.dumps({"cached_plan_ms": cached, **ens}))
        return 0
    fixed = bench_cached_and_warm(planner, args.repeat, "fixed", rng)
    free = bench_cached_and_warm(planner, args.repeat, "free", rng)
    N = config.planner.transcription.segments
    for name, (cached, warm, base, itc, itw) in (("fixed", fixed), ("free", free)):
        log(f"[speed={name}] cached plan : {fmt(stats(cached))}   iterations median {np.median(itc):.0f}")
        log(f"[speed={name}] warm re-plan: {fmt(stats(warm))}   iterations median {np.median(itw):.0f}")
        log(f"[speed={name}] baseline    : {fmt(stats(base))}   cached/baseline = "
            f"{np.median(cached) / np.median(base):.1f}")

    full_t, full_it = bench_full_mission(planner, max(5, args.repeat // 3), rng)
    log(f"[profile=full] cached plan: {fmt(stats(full_t))}   iterations median {np.median(full_it):.0f}   "
        f"full/cruise = {np.median(full_t) / np.median(fixed[0]):.1f}")
    alt = bench_full_mission_altitude(planner, max(3, args.repeat // 6), rng)
    log_altitude(alt, log)
    fg_t, fa_t, fg_it = bench_full_mission_grid(planner, max(3, args.repeat // 6), rng)
    log(f"[profile=full] 201x201 grid, cached plan: {fmt(stats(fg_t))}   iterations median {np.median(fg_it):.0f}   "
        f"grid/analytic (same routes) = {np.median(fg_t) / np.median(fa_t):.2f}")
    fz_t, fzf_t, fz_c = bench_full_mission_zones(planner, max(3, args.repeat // 10), rng)
    log(f"[profile=full] one zone on the route: {fmt(stats(fz_t))}   {fz_c} candidates solved   "
        f"zones/no zones (same routes) = {np.median(fz_t) / np.median(fzf_t):.2f}")
    fw_t, fw_it, fw_diff = bench_full_mission_warm(config, max(5, args.repeat // 3), rng)
    log(f"[profile=full] warm from the last route: {fmt(stats(fw_t))}   iterations median {np.median(fw_it):.0f}   "
        f"full/cruise = {np.median(fw_t) / np.median(fixed[0]):.1f}   max |energy/cold - 1| = {fw_diff:.1e}")

    inf = bench_in_flight(planner, args.repeat, np.random.default_rng(19))
    log(f"[in flight] re-plan from a state 1/3 along, warm from the active plan: {fmt(stats(inf['replan']))}  "
        f"iterations median {np.median(inf['it_replan']):.0f}  replan/cached = "
        f"{np.median(inf['replan']) / np.median(fixed[0]):.2f} (target <= 1)")
    log(f"[in flight] plan to an arrival time (free speed): {fmt(stats(inf['rta']))}  iterations median "
        f"{np.median(inf['it_rta']):.0f}  rta/cached free (same run) = {np.median(inf['rta']) / np.median(inf['free']):.2f}"
        f" (target <= 2)")
    fin = bench_full_in_flight(planner, max(3, args.repeat // 10), np.random.default_rng(20))
    log(f"[in flight, profile=full] re-plan of the rest from a state 1/3 along, warm: {fmt(stats(fin['replan']))}  "
        f"iterations median {np.median(fin['it_replan']):.0f}; the cold full plan of the same routes "
        f"{fmt(stats(fin['cold']))}: replan/cold = {np.median(fin['replan']) / np.median(fin['cold']):.2f}, "
        f"replan/cached cruise = {np.median(fin['replan']) / np.median(fixed[0]):.1f} (target <= 3)")
    log(f"[in flight] 9-point arrival curve (calm): {fmt(stats(inf['curve']))}  curve/one plan = "
        f"{np.median(inf['curve']) / np.median(inf['one']):.1f} (target <= 6)")

    # accuracy: energy at the default mesh against a 4x finer one
    m = Mission.from_degrees((40.703869, -74.176071), (40.203523, -74.176071))
    e = {}
    for speed in SPEEDS:
        fine_tc = dataclasses.replace(config.planner.transcription, segments=4 * N)
        e_def = planner.plan(m, paper_wind("ny"), "wind_optimal", speed).summary.energy_MJ
        e_fine = Planner(config.with_planner(transcription=fine_tc)).plan(m, paper_wind("ny"), "wind_optimal",
                                                                           speed).summary.energy_MJ
        e[speed] = abs(e_def - e_fine) / e_fine
    log(f"energy error vs a 4x finer mesh (N={N} vs {4 * N}): fixed {e['fixed']:.2e}, free {e['free']:.2e}")

    zones, zone_cands = bench_airspace(planner, args.repeat, np.random.default_rng(11))
    for key, st in zones.items():
        log(f"[airspace {key}] cached plan: {fmt(st)}  ({zone_cands[key][1]} zones considered, "
            f"{zone_cands[key][0]} candidates solved; x{st['median'] / zones['zones_0']['median']:.1f} the no-zone plan)")

    Ns = [20, 40, 80, 160, 320]
    med, slope = bench_scaling(config, Ns, max(5, args.repeat // 3))
    log("plan time vs mesh: " + ", ".join(f"N={n}: {t * 1e3:.1f} ms" for n, t in zip(Ns, med))
        + f"  -> exponent {slope:.2f}")

    g_first, g_cached, g_energy = bench_grids(planner, max(5, args.repeat // 3), rng)
    for speed in ("fixed", "free"):
        a = g_cached["analytic"][speed]
        log(f"[speed={speed}] gridded NY field (eqs. 26-27 sampled over 140 km), cached plan vs the analytic "
            f"field's {a:.2f} ms in the same run: " + ", ".join(
                f"{k}: {g_cached[k][speed]:.2f} ms ({g_cached[k][speed] / a:.2f}x)" for k in g_first))
        log(f"[speed={speed}]   first plan on a new grid shape: " + ", ".join(
            f"{k}: {g_first[k][speed]:.3f} s" for k in g_first) + "; energy - analytic: " + ", ".join(
            f"{k}: {g_energy[k][speed]:+.1e}" for k in g_first))
    unpack = bench_cloud_unpack(args.repeat)
    if unpack is None:
        log("cloud unpack: not measured (no ROS message packages)")
    else:
        log(f"wind_field cloud 201x201x6 epochs (float32) -> GridWind: {unpack[0]:.1f} ms; points shuffled: "
            f"{unpack[1]:.1f} ms")

    grid_latency = None
    gnode = None if args.skip_node else bench_grid_node_latency(max(5, args.repeat // 3))
    if gnode is not None:
        lat, fig = gnode
        grid_latency = float(np.median(lat))
        over = np.asarray(lat) - np.asarray(fig["plan_time_ms"])
        log(f"node latency, requests in a 201x201 wind_field cloud: {grid_latency:.2f} ms, the node's plan "
            f"{np.median(fig['plan_time_ms']):.2f} ms, latency - plan {np.median(over):.2f} ms")

    ens = bench_ensemble(planner, max(5, args.repeat // 3))
    log_ensemble(ens, stats(fixed[0])["median"], log)

    study = None
    if not args.skip_study:
        rate, steady, ok = bench_study(config)
        study = steady
        log(f"study throughput, `study --jobs 2`, 200 random 20-60 nm NY routes: {steady:.1f} plans/s once the "
            f"workers run; {rate:.1f} plans/s end to end with their start-up (imports, NLP builds) ({ok}/200 OK)")
        rate, ok = bench_pool()
        log(f"  bare worker pool, 2 processes, solvers built: {rate:.1f} plans/s ({ok}/200 OK)")

    replan = None if args.skip_node else bench_node_replan_latency(max(5, args.repeat // 3))
    replan_ms = None
    if replan is not None:
        lat, fig = replan
        replan_ms = float(np.median(lat))
        log(f"node re-plan latency (aircraft_state after a new wind_field -> ~/path, replan: on_change, in flight "
            f"in a 13 x 13 gridded NY field): {fmt(stats(np.asarray(lat) / 1e3))}; of which plan "
            f"{np.nanmedian(fig['plan_time_ms']):.2f} ms (IPOPT {np.nanmedian(fig['solve_time_ms']):.2f}), queue wait "
            f"{np.nanmedian(fig['queue_wait_ms']):.2f} ms, publish {np.nanmedian(fig['publish_ms']):.2f} ms")
    node = None if args.skip_node else bench_node_latency(args.repeat)
    latency = breakdown = None
    if node is None:
        log("node latency: not measured (the ROS shell is not installed, or --skip-node)")
    else:
        latency, fig = node
        med = {k: float(np.median(v)) for k, v in fig.items()}
        over = np.asarray(latency) - np.asarray(fig["plan_time_ms"])
        log(f"node latency (request published -> ~/path received): {fmt(stats(np.asarray(latency) / 1e3))}; "
            f"~/path_geodetic {med['geodetic_ms']:.2f} ms")
        log(f"  of which, from the planner's reports: plan {med['plan_time_ms']:.2f} ms (IPOPT "
            f"{med['solve_time_ms']:.2f}), queue wait {med['queue_wait_ms']:.2f} ms, path conversion and "
            f"publish {med['publish_ms']:.2f} ms; latency - plan: median {np.median(over):.2f} ms "
            f"[{np.percentile(over, 10):.2f} - {np.percentile(over, 90):.2f}] "
            f"(in-process cached plan {stats(fixed[0])['median']:.2f} ms)")
        gaps = bench_idle_gaps(planner, args.repeat)
        log("  in-process cached plan after idle time: " + ", ".join(f"{g * 1e3:.0f} ms idle: {v:.2f} ms"
                                                             for g, v in gaps.items()))
        breakdown = {"plan": med["plan_time_ms"], "solve": med["solve_time_ms"], "queue_wait": med["queue_wait_ms"],
                     "publish": med["publish_ms"], "latency_minus_plan": float(np.median(over)),
                     "path_geodetic": med["geodetic_ms"]}

    if args.json:
        print(json.dumps({
            "first_plan_s": float(np.median(firsts)),
            "full_mission_first_plan_s": float(np.median(full_firsts)),
            "cached_plan_ms": stats(fixed[0])["median"],
            "full_mission_plan_ms": stats(full_t)["median"],
            # altitude: optimal (issue 20): in the same field as full_mission_plan_ms (no levels), and in the
            # 5-level grid with its own fixed-altitude plan (ms, medians; same routes)
            "full_mission_altitude_optimal_ms": stats(alt["no_levels"][0])["median"],
            "full_mission_altitude_optimal_levels_ms": stats(alt["levels"][0])["median"],
            "full_mission_levels_plan_ms": stats(alt["levels"][1])["median"],
            "full_mission_warm_ms": stats(fw_t)["median"],
            "full_mission_grid201_plan_ms": stats(fg_t)["median"],
            "full_mission_zones_1_plan_ms": stats(fz_t)["median"],
            "warm_replan_ms": stats(fixed[1])["median"],
            "cached_plan_free_ms": stats(free[0])["median"],
            "warm_replan_free_ms": stats(free[1])["median"],
            "baseline_ms": stats(fixed[2])["median"],
            "scaling_exponent": slope,
            "study_plans_per_s": study,
            "node_latency_ms": float(np.median(latency)) if latency is not None else None,
            # medians (ms) of the planner's own report for the same requests: where the latency went
            "node_latency_breakdown_ms": breakdown,
            # issue 19: an aircraft_state to the re-plan's ~/path after a new wind_field (median ms)
            "node_replan_latency_ms": replan_ms,
            "iterations": {"cached": float(np.median(fixed[3])), "warm": float(np.median(fixed[4])),
                           "cached_free": float(np.median(free[3])), "warm_free": float(np.median(free[4]))},
            "energy_error_rel": e,
            # issue 10: by grid size ("13x13", ...; "analytic" = the same route in the analytic field, same
            # run) and speed
            "grid_plan_ms": g_cached,
            "grid_first_plan_s": g_first,
            "grid_energy_rel": g_energy,
            "cloud_unpack_ms": unpack[0] if unpack else None,
            "cloud_unpack_shuffled_ms": unpack[1] if unpack else None,
            "grid_node_latency_ms": grid_latency,
            "mesh_nodes": N,
            # cached plans with keep-out zones next to the same plan without (ms, medians)
            "airspace_plan_ms": {k: v["median"] for k, v in zones.items()},
            # issue 19, in flight: medians (ms) and the same-run references
            "replan_from_state_ms": stats(inf["replan"])["median"],
            "full_mission_replan_ms": stats(fin["replan"])["median"],
            "full_mission_replan_reference_cold_ms": stats(fin["cold"])["median"],
            "rta_plan_ms": stats(inf["rta"])["median"],
            "rta_reference_free_plan_ms": stats(inf["free"])["median"],
            "arrival_curve_ms": stats(inf["curve"])["median"],
            "arrival_curve_reference_plan_ms": stats(inf["one"])["median"],
            # issue 21: the odds of a plan in 31 members, the robust plan (ms, medians; ratios to cached_plan_ms)
            **ens,
        }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
