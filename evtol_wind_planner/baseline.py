"""The optimizer-free great-circle baseline: fly the geodesic, solve the wind triangle, integrate.

Along the great circle from origin to destination (sampled at ``checks.baseline_samples`` points),
the course chi is the geodesic's tangent, the heading solves the wind triangle
    V sin(psi - chi) = -W_cross,   V_GS = V cos(psi - chi) + W_along,
and time and energy follow from  dt/ds = 1 / V_GS,  dE/ds = P / V_GS  (Simpson's rule; an ODE in s
with ``solve_ivp`` when the wind varies in time). Power is the quasi-steady model of
:mod:`evtol_wind_planner.power`, including the (tiny) bank needed to follow the geodesic's turn and the
crab-angle changes.

``speed=fixed`` holds the airspeed; ``speed=free`` picks, at each point, the airspeed in the configured
bounds that minimises energy per ground distance P(V) / V_GS(V) with P <= P_max (exact for a wind that
does not vary in time, since nothing then couples one point of the path to another).

Nothing here uses an optimizer over the trajectory: it is the independent truth the collocation's
``great_circle`` mode is checked against, and the yardstick of the local-optimum guard.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import cumulative_simpson, solve_ivp

from . import geodesy
from .atmosphere import density_kgpm3
from .config import Config
from .mission import Mission
from .power import NUMPY, cruise_power_W, wind_rate_along_across
from .result import PlanResult, Summary, Trajectory
from .wind import WindField

COARSE_STEP_MPS = 5.0  # the best-airspeed search: first grid over [V_min, V_max] ...
REFINE = 4             # ... then grids of 2 REFINE + 1 points across the last one's +-1 step
BASELINE_TIME_RTOL = 1e-10  # time-varying winds: the flight time as an ODE in s; the guard compares to 1e-6


class BaselineInfeasible(ValueError):
    """The wind triangle has no solution on the geodesic (crosswind or headwind too strong)."""


def geodesic_samples(mission: Mission, n: int):
    """Fractions, (lat, lon) and the course (rad) of the great-circle tangent at ``n`` points."""
    f = np.linspace(0.0, 1.0, n)
    lat, lon = geodesy.intermediate_point(mission.origin_lat, mission.origin_lon,
                                          mission.destination_lat, mission.destination_lon, f)
    normal = geodesy.great_circle_normal(mission.origin_lat, mission.origin_lon, mission.destination_lat,
                                         mission.destination_lon)
    tangent = np.cross(normal, geodesy.unit_vector(lat, lon))
    north, east = geodesy.north_east_basis(lat, lon)
    course = np.arctan2(np.sum(tangent * east, -1), np.sum(tangent * north, -1))
    return f, lat, lon, course


def wind_triangle(V, wn, we, course):
    """Heading (rad) and ground speed (m/s) that keep the ground track on ``course``."""
    w_along = wn * np.cos(course) + we * np.sin(course)
    w_cross = -wn * np.sin(course) + we * np.cos(course)
    ratio = w_cross / V
    if np.any(np.abs(ratio) >= 1.0):
        i = int(np.argmax(np.abs(ratio)))
        raise BaselineInfeasible(f"crosswind {w_cross.flat[i]:.2f} m/s exceeds airspeed {np.ravel(V)[i % np.size(V)]:.2f} m/s")
    crab = -np.arcsin(ratio)
    vgs = V * np.cos(crab) + w_along
    if np.any(vgs <= 0.0):
        i = int(np.argmin(vgs))
        raise BaselineInfeasible(f"headwind {-w_along.flat[i]:.2f} m/s leaves no ground speed at airspeed "
                                 f"{np.ravel(V)[i % np.size(V)]:.2f} m/s")
    return course + crab, vgs


def _best_airspeed(wn, we, course, rho, config: Config, tolerance_mps: float = 1e-4):
    """Per point: the airspeed minimising P/V_GS in [V_min, V_max] with P <= P_max.

    Nested grids, each one vectorised evaluation over all points: ``COARSE_STEP_MPS`` steps over the whole
    range, then ``2 REFINE + 1`` points across the +-1 step around the best so far (the step shrinks by
    ``REFINE``), until the step is below ``tolerance_mps``. The minimum found is within one final step of
    the true one (the cost is unimodal in V where it is feasible); the energy is flat there, so 1e-4 m/s
    leaves an O(1e-10) relative error (O(1e-7) where P_max bounds the airspeed). A golden-section search
    takes ~30 sequential evaluations for the same bracket; the grids take 5-9, which halves the search at
    the 17 points of an initial guess.
    """
    ac, lim = config.aircraft, config.planner.limits
    w_cross = -wn * np.sin(course) + we * np.cos(course)
    w_along = wn * np.cos(course) + we * np.sin(course)

    def cost(V):  # V: (m, n) candidate airspeeds for the n points
        with np.errstate(invalid="ignore", divide="ignore"):
            vgs = np.sqrt(np.maximum(V ** 2 - w_cross ** 2, 0.0)) + w_along
            p = cruise_power_W(V, 0.0, rho, ac, NUMPY)[0].total_W
            c = p / vgs
        bad = (vgs <= 0) | (np.abs(w_cross) >= V) | ~(p <= ac.max_power_W) | ~np.isfinite(c)
        return np.where(bad, np.inf, c)

    lo, hi = lim.min_airspeed_mps, lim.max_airspeed_mps
    step = min(COARSE_STEP_MPS, hi - lo)
    grid = np.linspace(lo, hi, int(np.ceil((hi - lo) / step)) + 1)[:, None] + np.zeros_like(wn)
    while True:
        best = grid[np.argmin(cost(grid), axis=0), np.arange(grid.shape[1])]
        if step <= tolerance_mps * (1 + 1e-9):
            return best
        grid = np.clip(best + step * np.linspace(-1.0, 1.0, 2 * REFINE + 1)[:, None], lo, hi)
        step /= REFINE


def fastest_airspeed_mps(config: Config, rho_kgpm3: float) -> float:
    """The fastest level flight within ``limits.max_airspeed_mps`` and P_max (eq. 19): the airspeed where the
    level-flight power of eq. 16 reaches P_max (it grows with V beyond the best-endurance speed), or V_max."""
    ac, lim = config.aircraft, config.planner.limits
    over = lambda V: float(cruise_power_W(V, 0.0, rho_kgpm3, ac, NUMPY)[0].total_W) - ac.max_power_W  # noqa: E731
    if over(lim.max_airspeed_mps) <= 0:
        return lim.max_airspeed_mps
    lo, hi = lim.min_airspeed_mps, lim.max_airspeed_mps
    for _ in range(60):                     # bisection to ~1e-16 of the range
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if over(mid) <= 0 else (lo, mid)
    return lo


def fly_great_circle(mission: Mission, wind: WindField, config: Config, speed: str = "fixed",
                     samples: int | None = None, speed_tolerance_mps: float = 1e-4) -> PlanResult:
    """The baseline plan (mode ``baseline``) of ``mission`` in ``wind``, at ``samples`` points along the
    geodesic (default ``checks.baseline_samples``), the ``speed=free`` airspeed found to
    ``speed_tolerance_mps``. An initial guess needs far fewer samples and a coarser airspeed."""
    t_start = time.perf_counter()
    ac, checks = config.aircraft, config.planner.checks
    h = ac.cruise_altitude_m
    rho = density_kgpm3(h)
    V0 = mission.airspeed_mps or ac.cruise_airspeed_mps
    n = samples or checks.baseline_samples
    f, lat, lon, course = geodesic_samples(mission, n)
    L = mission.distance_m(h)
    s = f * L
    t0 = mission.departure_time_s

    def airspeed_at(wn, we):
        return _best_airspeed(wn, we, course, rho, config, speed_tolerance_mps) if speed == "free" \
            else np.full_like(wn, V0)

    try:
        if wind.varies_in_time:
            def rhs(si, y):
                fi = np.clip(si / L, 0, 1)
                la, lo = geodesy.intermediate_point(mission.origin_lat, mission.origin_lon,
                                                    mission.destination_lat, mission.destination_lon, fi)
                chi = np.interp(fi, f, np.unwrap(course))
                wn, we = wind.wind_mps(la, lo, t0 + y[0])
                Vs = _best_airspeed(np.atleast_1d(wn), np.atleast_1d(we), np.atleast_1d(chi), rho, config,
                                    speed_tolerance_mps) if speed == "free" else V0
                _, vg = wind_triangle(Vs, wn, we, chi)
                return [1.0 / float(np.ravel(vg)[0])]

            # the elapsed time, not the epoch: rtol on ~1.7e9 s would allow minutes of error per step
            sol = solve_ivp(rhs, (0.0, L), [0.0], t_eval=s, rtol=BASELINE_TIME_RTOL, atol=1e-6)
            t = t0 + sol.y[0]
        else:
            t = None
        wn, we = wind.wind_mps(lat, lon, t0 if t is None else t)
        V = airspeed_at(wn, we)
        heading, vgs = wind_triangle(V, wn, we, course)
    except BaselineInfeasible as exc:
        return PlanResult.failure("WIND_INFEASIBLE", f"great circle not flyable: {exc}", "baseline", speed,
                                  wind.describe(), mission.request_id)
    if t is None:
        t = t0 + np.concatenate([[0.0], cumulative_simpson(1.0 / vgs, x=s)])
    heading = np.unwrap(heading)
    turn_rate = np.gradient(heading, t)
    along = across = 0.0
    if config.planner.model.include_wind_rate_terms:
        ev = wind.evaluate(lat, lon, t)
        R = geodesy.EARTH_RADIUS_M + h
        lat_dot = vgs * np.cos(course) / R
        lon_dot = vgs * np.sin(course) / (R * np.cos(lat))
        dwn = ev[2] * lat_dot + ev[3] * lon_dot + ev[4]
        dwe = ev[5] * lat_dot + ev[6] * lon_dot + ev[7]
        along, across = wind_rate_along_across(dwn, dwe, heading, NUMPY)
    terms, trim = cruise_power_W(V, turn_rate, rho, ac, NUMPY, along, across)
    p = terms.total_W
    energy = float(np.trapezoid(p, t)) if wind.varies_in_time else float(
        cumulative_simpson(p / vgs, x=s)[-1])
    duration = float(t[-1] - t[0])
    traj = Trajectory(t_s=t, lat_rad=lat, lon_rad=lon, airspeed_mps=V, heading_rad=heading,
                      course_rad=geodesy.wrap_pi(course), ground_speed_mps=vgs, wind_north_mps=wn,
                      wind_east_mps=we, thrust_N=trim.thrust_N, pitch_rad=trim.pitch_rad,
                      roll_rad=trim.roll_rad, power_induced_W=terms.induced_W,
                      power_parasite_W=terms.parasite_W,
                      power_profile_W=np.broadcast_to(terms.profile_W, t.shape).copy())
    summary = Summary(energy_MJ=energy / 1e6, duration_s=duration, distance_nm=L / geodesy.METERS_PER_NM,
                      max_power_kW=float(np.max(p)) / 1e3, solver_status="OK", iterations=0,
                      solve_time_ms=(time.perf_counter() - t_start) * 1e3, resim_miss_m=0.0,
                      resim_energy_rel=0.0)
    if np.max(p) > ac.max_power_W:
        return PlanResult("INFEASIBLE", f"great circle needs {np.max(p) / 1e3:.1f} kW > P_max", "baseline", speed,
                          wind.describe(), summary, traj, mission.request_id, L)
    return PlanResult("OK", "great circle flown without optimisation", "baseline", speed, wind.describe(),
                      summary, traj, mission.request_id, L)
