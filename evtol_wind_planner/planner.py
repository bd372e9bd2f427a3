"""The one entry point of the core: ``Planner(config).plan(mission, wind, mode, speed) -> PlanResult``.

A plan is: checks of the mission and the wind (explicit failure results, never exceptions), the
optimizer-free great-circle baseline (the initial guess and the yardstick), the collocation solve (NLP
built once per structure, cached), the independent re-simulation, and the result assembly. In
``wind_optimal`` mode a *local-optimum guard* compares the optimum with the baseline: a naive
transcription can converge to a path worse than the great circle, which is feasible for the same problem;
if that happens the solve is repeated from the converged ``great_circle`` collocation solution, and the
better of the two is returned (status ``OK_RETRIED``).

Not thread-safe by design: one Planner (one CasADi solver thread) per process.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from . import geodesy
from .airspace import Airspace, Candidate, MissionAirspace
from .baseline import BaselineInfeasible, fly_great_circle, geodesic_samples
from .baseline import _triangle as _wind_triangle
from .config import Config, load_config
from .mission import MODES, PROFILES, SPEEDS, Mission
from .ocp import ACCEL_REF_MPS2, OMEGA_REF_RADPS, P, P_REF_W, OcpSpec
from .result import PlanResult, Summary, Trajectory, track_length_m
from .simulate import Resimulator
from .solver import RawSolution, SolverCache
from .times import iso_utc
from .wind import GridWind, WindField
from .wind_window import RouteWindow, grid_crop, route_window


class Planner:
    def __init__(self, config: Config | None = None):
        self.config = config or load_config()
        self.solvers = SolverCache(self.config)
        self._resims: dict = {}

    # -- checks -------------------------------------------------------------------------------------
    def check(self, mission: Mission, wind: WindField, mode: str, speed: str) -> PlanResult | None:
        """A failure result if the request cannot be planned, else None."""
        fail = lambda status, msg, **d: PlanResult.failure(status, msg, mode, speed, wind.describe(),  # noqa: E731
                                                           mission.request_id, **d)
        if mode not in MODES:
            return fail("INVALID_MISSION", f"mode: {mode!r} unknown; choose one of {list(MODES)}")
        if speed not in SPEEDS:
            return fail("INVALID_MISSION", f"speed: {speed!r} unknown; choose one of {list(SPEEDS)}")
        lim = self.config.planner.limits
        d = mission.distance_m(self.config.aircraft.cruise_altitude_m)
        if d < lim.min_route_length_m:
            return fail("INVALID_MISSION", f"end points {d:.1f} m apart: origin and destination are (nearly) "
                                           f"identical (minimum {lim.min_route_length_m:g} m)")
        if d > lim.max_route_length_m:
            return fail("INVALID_MISSION", f"route length {d / geodesy.METERS_PER_NM:.1f} nm exceeds the maximum "
                                           f"{lim.max_route_length_m / geodesy.METERS_PER_NM:.1f} nm")
        for label, la, lo in (("origin", mission.origin_lat, mission.origin_lon),
                              ("destination", mission.destination_lat, mission.destination_lon)):
            if not wind.contains(la, lo):
                return fail("WIND_COVERAGE", f"{label} ({math.degrees(la):.5f}, {math.degrees(lo):.5f}) deg lies "
                                             f"outside the wind field {wind.describe()}")
        V = mission.airspeed_mps or self.config.aircraft.cruise_airspeed_mps
        v_bound = lim.max_airspeed_mps if speed == "free" else V
        # the wind along the route (a field may be strong far away from it)
        _, lat, lon, _ = geodesic_samples(mission, 33)
        wn, we = wind.wind_mps(lat, lon, mission.departure_time_s)
        speed_w = np.hypot(wn, we)
        k = int(np.argmax(speed_w))
        if speed_w[k] >= v_bound:
            return fail("WIND_INFEASIBLE", f"wind speed {speed_w[k]:.1f} m/s at ({math.degrees(lat[k]):.4f}, "
                                           f"{math.degrees(lon[k]):.4f}) deg on the route is at or above the "
                                           f"airspeed bound {v_bound:.1f} m/s: the mission is infeasible")
        if speed == "fixed" and mission.airspeed_mps is not None and not (
                lim.min_airspeed_mps <= mission.airspeed_mps <= lim.max_airspeed_mps):
            return fail("INVALID_MISSION", f"airspeed_mps: {mission.airspeed_mps!r} outside "
                                           f"[{lim.min_airspeed_mps}, {lim.max_airspeed_mps}] m/s")
        return None

    # -- planning -----------------------------------------------------------------------------------
    def plan(self, mission: Mission, wind: WindField, mode: str = "wind_optimal", speed: str = "fixed",
             warm_start: PlanResult | None = None, max_wall_time_s: float | None = None,
             airspace: Airspace | None = None, profile: str = "cruise", altitude: str | None = None,
             battery=None) -> PlanResult:
        """``airspace``: keep-out zones (:mod:`evtol_wind_planner.airspace`); None plans as if there were none.
        ``profile`` cruise (the paper's problem) or full (vertiport to vertiport, :mod:`phases`; keep-out
        zones at the cruise altitude are routed around with wind_optimal and a fixed altitude, and every plan
        is checked in 3-D: AIRSPACE_VIOLATION); ``altitude`` fixed | optimal (full only; None: the config's);
        ``battery`` a BatteryConfig
        to check the plan against (full: the config's when None; cruise: no check when None).

        A multi-level forecast is taken at the cruise altitude; a cruise altitude outside its levels (the wind
        held at the nearest level) makes an OK plan a warning."""
        if profile != "cruise" or battery is not None:
            return self._plan_profile(mission, wind, mode, speed, warm_start, max_wall_time_s, profile,
                                      altitude, battery, airspace)
        h = self.config.aircraft.cruise_altitude_m
        levels = wind.levels_m
        result = self._plan(mission, wind.at_altitude(h), mode, speed, warm_start, max_wall_time_s, airspace)
        if levels is not None and len(levels) and result.ok and not (levels[0] - 1e-6 <= h <= levels[-1] + 1e-6):
            result = result.with_warning(
                f"the cruise altitude {h:g} m lies outside the forecast's levels ({levels[0]:g} .. {levels[-1]:g} m "
                f"MSL): the wind is held at the nearest level")
        return result

    def _plan(self, mission: Mission, wind: WindField, mode: str, speed: str, warm_start: PlanResult | None,
              max_wall_time_s: float | None, airspace: Airspace | None) -> PlanResult:
        t_start = time.perf_counter()
        failure = self.check(mission, wind, mode, speed)
        if failure is not None:
            return failure
        if airspace is not None and len(airspace) == 0:   # an empty set (the node's default): nothing to check
            result = self.plan(mission, wind, mode, speed, warm_start, max_wall_time_s)
            return dataclasses.replace(result, details={**result.details, "zones_considered": 0})
        if airspace is not None:
            return self._forecast_span(self._plan_in_airspace(mission, wind, mode, speed, warm_start, max_wall_time_s,
                                                              airspace, t_start), mission, wind)
        if mode == "baseline":
            return self._forecast_span(fly_great_circle(mission, wind, self.config, speed), mission, wind)
        # the guard's yardstick: the great circle at the held airspeed is feasible for every mode and policy
        yardstick = fly_great_circle(mission, wind, self.config, "fixed")
        field = wind                  # the original field: the baseline, the bounds and the re-simulation
        wind = self._nlp_wind(field, mission, yardstick)  # what the NLP sees (a gridded field: its window)
        spec = OcpSpec(mode, speed, wind.structure_key(), self.config.planner.model.include_wind_rate_terms)
        solver = self.solvers.get(spec, wind, max_wall_time_s)
        warm = self._usable_warm_start(warm_start, self.solvers.structure(spec))
        guess_base = None

        def guess():  # the baseline at the plan's own speed policy; only needed for a cold start
            nonlocal guess_base
            if guess_base is None:
                guess_base = yardstick if speed == "fixed" else fly_great_circle(
                    mission, field, self.config, speed, samples=solver.sample_s.size // 2 + 1, speed_tolerance_mps=0.05)
            return guess_base

        if warm is None and guess().trajectory is None:
            return dataclasses.replace(guess(), mode=mode)
        raw = self._solve(solver, mission, wind, None if warm is not None else guess(), warm)
        retried = False
        if (mode == "wind_optimal" and raw.status == "OK" and yardstick.ok
                and self._energy_J(raw) > yardstick.summary.energy_MJ * 1e6
                * (1 + self.config.planner.checks.local_optimum_tolerance)
                and guess().trajectory is not None):
            gc_solver = self.solvers.get(OcpSpec("great_circle", speed, spec.wind_key, spec.wind_rate_terms),
                                         wind, max_wall_time_s)
            gc = self._solve(gc_solver, mission, wind, guess(), None)
            if gc.status == "OK":
                again = solver.solve(gc.p, gc.w, *self._bounds(solver, mission, wind, gc.p))
                retried = True
                if again.status == "OK" and self._energy_J(again) < self._energy_J(raw):
                    again.iterations += raw.iterations + gc.iterations
                    again.solve_time_s += raw.solve_time_s + gc.solve_time_s
                    raw = again
        window_report = None
        if wind is not field:
            raw, wind, window_report = self._fit_window(
                solver, raw, mission, field, wind, yardstick,
                lambda w: self._solve(solver, mission, w, None if warm is not None else guess(), warm))
        result = self._assemble(solver, raw, mission, field, mode, speed, yardstick, retried, t_start)
        if window_report is not None:
            result.details["wind_window"] = window_report
            if window_report.get("warning"):
                result = result.with_warning(window_report["warning"])
        return self._forecast_span(result, mission, field)

    # -- gridded winds: the window the NLP sees, its edges, the forecast's span -----------------------
    def _nlp_wind(self, field: WindField, mission: Mission, yardstick: PlanResult,
                  half_width: float | None = None, along_margin: float | None = None) -> WindField:
        """A gridded field's route window (fixed NLP structure); any other field as it is."""
        if not isinstance(field, GridWind):
            return field
        ww = self.config.planner.wind_window
        span = (yardstick.summary.duration_s if yardstick.ok else mission.distance_m(
            self.config.aircraft.cruise_altitude_m) / self.config.aircraft.cruise_airspeed_mps) * ww.span_factor
        return route_window(field, mission, span, ww.along_points, ww.cross_points, ww.min_epochs,
                            ww.along_margin if along_margin is None else along_margin,
                            ww.half_width if half_width is None else half_width, ww.oversample)

    def _widened(self, g, c_max: float, beyond: float) -> tuple[float, float]:
        """(half width, along margin) of a window that holds a path reaching ``c_max`` route lengths across
        the track and ``beyond`` past an end point with room to spare: what is pressed (beyond
        ``edge_fraction`` of it) grows by ``widen_factor``, or at once to where the path went."""
        ww = self.config.planner.wind_window
        room = ww.widen_factor / ww.edge_fraction
        half_width = max(g.half_width * ww.widen_factor, c_max * room) \
            if c_max > ww.edge_fraction * g.half_width else g.half_width
        margin = max(g.along_margin * ww.widen_factor, beyond * room) \
            if beyond > ww.edge_fraction * g.along_margin else g.along_margin
        return half_width, margin

    def _window_for_path(self, field: GridWind, mission: Mission, yardstick: PlanResult, lat, lon) -> RouteWindow:
        """The route window (the zone-free plan's size and structure) widened until a path (rad) - e.g. a
        candidate's detour around a zone - lies inside it, clear of the edges."""
        window = self._nlp_wind(field, mission, yardstick)
        _, c_max, beyond = window.outgrown(lat, lon, self.config.planner.wind_window.edge_fraction)
        half_width, margin = self._widened(window.geometry, c_max, beyond)
        if (half_width, margin) == (window.geometry.half_width, window.geometry.along_margin):
            return window
        return self._nlp_wind(field, mission, yardstick, half_width, margin)

    def _fit_window(self, solver, raw: RawSolution, mission: Mission, field: GridWind, window: RouteWindow,
                    yardstick: PlanResult, cold, tail: np.ndarray | None = None):
        """Re-solve in a wider window (same NLP, new parameters) while the path presses on the window's
        edge - warm from a converged solution, else cold (``cold(window)``) - and report what was done.
        ``tail``: parameters after the wind's (the keep-out zones'), kept as they are."""
        ww = self.config.planner.wind_window
        tail = np.zeros(0) if tail is None else np.asarray(tail, float)
        report = {"size": [window.n_a, window.n_c, window.n_k], "widenings": 0,
                  "half_width": window.geometry.half_width, "along_margin": window.geometry.along_margin}
        for _ in range(ww.max_widenings + 1):
            X, U, z = solver.unpack(raw.w)
            out = np.asarray(solver.outputs(X.T, U.T, z, raw.p, solver.sample_s[None, :]))  # rows: lat, lon, ...
            why, c_max, beyond = window.outgrown(out[0], out[1], ww.edge_fraction)
            report["reason"] = why
            if not why:
                return raw, window, report
            if report["widenings"] == ww.max_widenings:
                report["warning"] = (f"the path still presses on the wind window's edge after "
                                     f"{ww.max_widenings} widenings ({why}); the wind beyond it is held")
                return raw, window, report
            half_width, margin = self._widened(window.geometry, c_max, beyond)
            wider = self._nlp_wind(field, mission, yardstick, half_width, margin)
            if wider.structure_key() != window.structure_key():
                report["warning"] = f"the wind window cannot be widened in place ({why})"
                return raw, window, report
            if raw.status == "OK":
                p = np.concatenate([solver.ocp.parameters(mission, wider, float(raw.p[P["t_ref"]]),
                                                          float(raw.p[P["V_ref"]])), tail])
                again = solver.solve(p, raw.w, *self._bounds(solver, mission, wider, p), raw.lam_x, raw.lam_g)
            else:  # a failed solve (e.g. stalled on the wind held beyond the edge) is no starting point
                again = cold(wider)
            report["widenings"] += 1
            report["half_width"], report["along_margin"] = wider.geometry.half_width, wider.geometry.along_margin
            if again.status != "OK" and raw.status == "OK":
                report["warning"] = f"the re-solve in a wider wind window failed ({again.ipopt_status}; {why})"
                return raw, window, report
            again.iterations += raw.iterations
            again.solve_time_s += raw.solve_time_s
            raw, window = again, wider
        return raw, window, report

    def _forecast_span(self, result: PlanResult, mission: Mission, field: WindField) -> PlanResult:
        """Which epochs and levels the plan used; a flight outside a multi-epoch forecast's span is a
        warning or a WIND_COVERAGE failure (``checks.outside_forecast``)."""
        levels = list(field.levels_used_m())
        result.details["wind_levels_used_m"] = levels
        epochs = getattr(field, "epochs_s", None)
        if epochs is None or result.trajectory is None:
            result.details["wind_epochs_used_s"] = [] if epochs is None else [float(e) for e in epochs]
            return result
        t = result.trajectory.t_s
        t0, t1 = float(t[0]), float(t[-1])
        if epochs.size == 1:
            used = [float(epochs[0])]
        else:  # the epochs whose weight (linear in time, held beyond the ends) is non-zero during the flight
            i0 = int(np.clip(np.searchsorted(epochs, t0 + 1e-9, side="right") - 1, 0, epochs.size - 1))
            i1 = int(np.clip(np.searchsorted(epochs, t1 - 1e-9, side="left"), 0, epochs.size - 1))
            used = [float(e) for e in epochs[i0: max(i0, i1) + 1]]
        result.details["wind_epochs_used_s"] = used
        if epochs.size < 2 or (t0 >= epochs[0] - 1e-6 and t1 <= epochs[-1] + 1e-6):
            return result
        why = (f"the flight ({iso_utc(t0)} .. {iso_utc(t1)}) lies partly outside the forecast's time span "
               f"({iso_utc(float(epochs[0]))} .. {iso_utc(float(epochs[-1]))})")
        if self.config.planner.checks.outside_forecast == "error" and result.ok:
            return PlanResult.failure("WIND_COVERAGE", f"{why} (checks.outside_forecast: error)", result.mode,
                                      result.speed, result.wind_source, result.request_id, **result.details)
        if result.ok:
            return result.with_warning(f"{why}: the wind is held at the first/last epoch")
        return result

    @staticmethod
    def _usable_warm_start(warm_start: PlanResult | None, structure: tuple) -> RawSolution | None:
        """The previous solution, if it was a valid plan of an NLP of the same structure (problem, mesh,
        scheme); a failed solve's last iterate and multipliers are no starting point."""
        if warm_start is None or not warm_start.ok or warm_start.details.get("structure") != structure:
            return None
        return warm_start.details.get("raw")

    def _energy_J(self, raw: RawSolution) -> float:
        return raw.objective * P_REF_W * raw.p[P["t_ref"]]

    def _bounds(self, solver, mission: Mission, wind: WindField, p):
        xi = mission.scale_position(mission.destination_lat, mission.destination_lon)
        lbx, ubx = solver.bounds((float(xi[0]), float(xi[1])), float(p[P["V_ref"]]))
        b = wind.bounds_rad()
        if b is not None:  # keep the path inside the wind grid
            lo = mission.scale_position(np.array([b[0]]), np.array([b[2]]))
            hi = mission.scale_position(np.array([b[1]]), np.array([b[3]]))
            ix = solver.tr.x_index
            inner = np.ones(ix.shape[0], bool)
            inner[[0, -1]] = False
            for k in (0, 1):
                lbx[ix[inner, k]] = np.maximum(lbx[ix[inner, k]], lo[k][0])
                ubx[ix[inner, k]] = np.minimum(ubx[ix[inner, k]], hi[k][0])
        return lbx, ubx

    def _solve(self, solver, mission: Mission, wind: WindField, base: PlanResult | None,
               warm: RawSolution | None) -> RawSolution:
        """Cold from ``base`` (the baseline trajectory), or warm from a previous solution with multipliers."""
        V_ref = mission.airspeed_mps or self.config.aircraft.cruise_airspeed_mps
        # t_ref only scales t_f; a warm start keeps the previous one so that its z stays valid
        t_ref = warm.p[P["t_ref"]] if warm is not None else base.summary.duration_s
        p = solver.ocp.parameters(mission, wind, t_ref, V_ref)
        lbx, ubx = self._bounds(solver, mission, wind, p)
        if warm is not None:
            return solver.solve(p, warm.w, lbx, ubx, warm.lam_x, warm.lam_g)
        return solver.solve(p, self._guess(solver, mission, base, V_ref), lbx, ubx)

    def _guess(self, solver, mission: Mission, base: PlanResult, V_ref: float) -> np.ndarray:
        """Time-consistent guess: the baseline's state at the same fraction of its flight time."""
        tr = base.trajectory
        el = tr.t_s - tr.t_s[0]
        tq = solver.sample_s * el[-1]
        lat, lon = np.interp(tq, el, tr.lat_rad), np.interp(tq, el, tr.lon_rad)
        xi_n, xi_e = mission.scale_position(lat, lon)
        psi = np.interp(tq, el, np.unwrap(tr.heading_rad))
        omega = np.interp(tq, el, np.gradient(np.unwrap(tr.heading_rad), tr.t_s))
        U = [omega / OMEGA_REF_RADPS]
        X = [xi_n, xi_e, psi]
        if solver.ocp.nx == 4:
            # the baseline's pointwise-best airspeed, reached from and returned to the pinned end values
            # at the acceleration limit, so the guess satisfies the end conditions and the bounds
            a = self.config.planner.limits.max_acceleration_mps2
            ramp = np.minimum(tq, tq[-1] - tq) * a
            V = np.clip(np.interp(tq, el, tr.airspeed_mps), V_ref - ramp, V_ref + ramp)
            X.append(V / V_ref)
            U.append(np.gradient(V, tq) / ACCEL_REF_MPS2)
        return solver.pack(np.column_stack(X), np.column_stack(U), 1.0)

    def _resimulator(self, solver, wind: WindField, points_per_interval: int = 1) -> Resimulator:
        key = (tuple(solver.sample_s), wind.structure_key()) + ((points_per_interval,) if points_per_interval > 1 else ())
        r = self._resims.get(key)
        if r is None:
            r = self._resims[key] = Resimulator(solver.sample_s, solver.scheme.sample_groups(), wind, self.config,
                                                points_per_interval)
        return r

    def _assemble(self, solver, raw: RawSolution, mission: Mission, wind: WindField, mode: str, speed: str,
                  yardstick: PlanResult, retried: bool, t_start: float, resim_points: int = 1) -> PlanResult:
        X, U, z = solver.unpack(raw.w)
        out = np.asarray(solver.outputs(X.T, U.T, z, raw.p, solver.sample_s[None, :]))
        names = solver.ocp.OUTPUT_NAMES
        o = {k: out[i] for i, k in enumerate(names)}
        vn = o["V"] * np.cos(o["psi"]) + o["wn"]
        ve = o["V"] * np.sin(o["psi"]) + o["we"]
        traj = Trajectory(t_s=o["t"], lat_rad=o["lat"], lon_rad=o["lon"], airspeed_mps=o["V"],
                          heading_rad=o["psi"], course_rad=np.arctan2(ve, vn), ground_speed_mps=np.hypot(vn, ve),
                          wind_north_mps=o["wn"], wind_east_mps=o["we"], thrust_N=o["thrust"], pitch_rad=o["pitch"],
                          roll_rad=o["roll"], power_induced_W=o["p_induced"], power_parasite_W=o["p_parasite"],
                          power_profile_W=o["p_profile"])
        energy = self._energy_J(raw)
        duration = float(o["t"][-1] - o["t"][0])
        h = self.config.aircraft.cruise_altitude_m
        route = mission.distance_m(h)
        status, message = raw.status, f"IPOPT: {raw.ipopt_status}"
        resim = None
        if raw.status == "OK":
            flown = wind
            if isinstance(wind, GridWind):  # the original field where the plan goes, in pure SX
                flown = grid_crop(wind, o["lat"], o["lon"], float(o["t"][0]), float(o["t"][-1])) or wind
            resim = self._resimulator(solver, flown, resim_points).run(
                o["thrust"], o["pitch"], o["roll"], mission.departure_time_s, duration, mission.origin_lat,
                mission.origin_lon, float(o["V"][0]), float(o["psi"][0]), flown,
                mission.destination_lat, mission.destination_lon, energy)
            checks = self.config.planner.checks
            tol_m = checks.max_resim_miss_fraction * route
            if not math.isfinite(resim.miss_m) or resim.miss_m > tol_m:
                status = "RESIM_MISS"
                message = (f"re-simulation misses the destination by {resim.miss_m:.1f} m "
                           f"(tolerance {tol_m:.1f} m); plan rejected")
            elif not math.isfinite(resim.energy_rel) or abs(resim.energy_rel) > checks.max_resim_energy_rel:
                status = "RESIM_MISS"
                message = (f"re-simulation energy differs from the plan's by {100 * resim.energy_rel:+.3f} % "
                           f"(tolerance {100 * checks.max_resim_energy_rel:g} %); plan rejected")
            else:
                status = "OK_RETRIED" if retried else "OK"
                message = (f"{mode}/{speed}: {energy / 1e6:.2f} MJ in {duration:.1f} s; re-simulation miss "
                           f"{resim.miss_m:.2f} m" + (" (re-solved from the great-circle solution)" if retried else ""))
        summary = Summary(energy_MJ=energy / 1e6, duration_s=duration, distance_nm=route / geodesy.METERS_PER_NM,
                          max_power_kW=float(np.max(traj.power_W)) / 1e3, solver_status=status,
                          iterations=raw.iterations, solve_time_ms=raw.solve_time_s * 1e3,
                          resim_miss_m=resim.miss_m if resim else float("nan"),
                          resim_energy_rel=resim.energy_rel if resim else float("nan"))
        ys = yardstick.summary
        details = {"raw": raw, "spec": solver.spec, "structure": self.solvers.structure(solver.spec),
                   "baseline_energy_MJ": ys.energy_MJ if ys else float("nan"),
                   "baseline_duration_s": ys.duration_s if ys else float("nan"),
                   "plan_time_ms": (time.perf_counter() - t_start) * 1e3, "ipopt_status": raw.ipopt_status,
                   "resim": resim}
        # a failed solve keeps its last iterate for diagnosis; ``ok`` is False, so nothing publishes it
        return PlanResult(status=status, message=message, mode=mode, speed=speed, wind_source=wind.describe(),
                          summary=summary, trajectory=traj,
                          request_id=mission.request_id,
                          ground_track_distance_m=track_length_m(traj.lat_rad, traj.lon_rad, h), details=details)

    # -- keep-out zones (evtol_wind_planner.airspace) -------------------------------------------------------
    def _plan_in_airspace(self, mission: Mission, wind: WindField, mode: str, speed: str,
                          warm_start: PlanResult | None, max_wall_time_s: float | None, airspace: Airspace,
                          t_start: float) -> PlanResult:
        """A plan that enters no active zone, or a failure naming the zone.

        ``baseline`` and ``great_circle`` fly the great circle: if it crosses a zone active when it is
        flown, AIRSPACE_CONFLICT. ``wind_optimal``: with no zone considered (band, window, corridor) the
        plan is the zone-free one (same NLP, same numbers); otherwise one collocation solve per candidate
        way around (NLP with one row per zone slot at every collocation point), each checked densely, and
        the best OK plan is returned with every candidate's energy in ``details["airspace_candidates"]``.
        The local-optimum guard and warm starts are not used there (the candidates play the guard's role).
        """
        ac, acfg = self.config.aircraft, self.config.planner.airspace
        h = ac.cruise_altitude_m
        yardstick = fly_great_circle(mission, wind, self.config, "fixed")
        V = mission.airspeed_mps or ac.cruise_airspeed_mps
        duration = yardstick.summary.duration_s if yardstick.summary else mission.distance_m(h) / V
        t0 = mission.departure_time_s
        v_max = self.config.planner.limits.max_airspeed_mps if speed == "free" else V
        frame = MissionAirspace(airspace, mission, h, (t0, t0 + acfg.plausible_duration_factor * duration),
                                acfg.margin_m, acfg.smoothing_m, acfg.max_detour_factor,
                                max_ground_speed_mps=v_max + wind.max_speed_mps())
        fail = lambda status, msg, **d: PlanResult.failure(  # noqa: E731
            status, msg, mode, speed, wind.describe(), mission.request_id, zones_considered=len(frame.zones), **d)
        # each end point at the time it is flown: the departure, and the great circle's arrival (an estimate)
        for label, la, lo, t_end in (("origin", mission.origin_lat, mission.origin_lon, t0),
                                     ("destination", mission.destination_lat, mission.destination_lon, t0 + duration)):
            chk = frame.check_track([la, la], [lo, lo], [t_end, t_end])
            if not chk.ok:
                return fail("AIRSPACE_CONFLICT", f"the {label} lies inside active zone {chk.violations[0][0]!r} "
                                                 f"({chk.violations[0][1]:.1f} m from its edge)")
        if mode in ("baseline", "great_circle"):
            gc = yardstick if speed == "fixed" else fly_great_circle(mission, wind, self.config, speed)
            if gc.trajectory is not None:
                tr = gc.trajectory
                chk = frame.check_track(tr.lat_rad, tr.lon_rad, tr.t_s, acfg.check_step_m)
                if not chk.ok:
                    name, depth = chk.violations[0]
                    return fail("AIRSPACE_CONFLICT", f"{mode} flies the great circle, which enters active zone "
                                                     f"{name!r} by {depth:.1f} m; no plan",
                                min_zone_clearance_m=chk.min_clearance_m)
            result = gc if mode == "baseline" and speed == "fixed" else self.plan(mission, wind, mode, speed,
                                                                                  warm_start, max_wall_time_s)
            return self._airspace_verdict(result, frame, wind, max_wall_time_s=max_wall_time_s)
        if not frame.zones:
            return self._airspace_verdict(self.plan(mission, wind, mode, speed, warm_start, max_wall_time_s),
                                          frame, wind, max_wall_time_s=max_wall_time_s)
        slots = frame.slots()
        if max(slots) > acfg.max_slots:
            return fail("INVALID_MISSION", f"airspace: {slots[0]} circle / {slots[1]} polygon-piece slots near the route "
                                           f"exceed airspace.max_slots {acfg.max_slots}")
        # a gridded field: the NLP sees the zone-free plan's route window (its structure, hence one NLP per
        # slot count whatever the grid), each candidate's window widened to hold its detour
        template = self._nlp_wind(wind, mission, yardstick)
        spec = OcpSpec(mode, speed, template.structure_key(), self.config.planner.model.include_wind_rate_terms,
                       zone_slots=slots)
        solver = self.solvers.get(spec, template, max_wall_time_s)
        zone_p = frame.nlp_parameters(slots)
        ranked = self._ranked_candidates(frame, wind, mission, V)
        if ranked is None:
            return fail("AIRSPACE_CONFLICT", f"no way around the zones {[z.name for z in frame.zones]} "
                                             f"(origin or destination enclosed)")
        results, table = [], []
        for cand, fl, row, skip in ranked:
            if skip:
                table.append({**row, "status": "SKIPPED", "energy_MJ": float("nan")})
                continue
            guess0 = w0 = self._guess_along(solver, mission, frame, fl)
            extra, lam, window_report = {}, (), None
            nlp_wind = wind if template is wind else self._window_for_path(wind, mission, yardstick,
                                                                           fl["lat"], fl["lon"])
            T = fl["duration_s"]
            for attempt in range(acfg.max_tightenings + 1):
                # the path between samples cut into a zone: grow that zone's margin by twice the depth
                # and the margin, re-solve warm from the solution (the dense check stays the judge)
                zp = zone_p if not extra else frame.nlp_parameters(slots, extra)
                p = np.concatenate([solver.ocp.parameters(mission, nlp_wind, T, V), zp])
                raw = solver.solve(p, w0, *self._bounds(solver, mission, nlp_wind, p), *lam)
                if nlp_wind is not wind:   # the solved path presses on the window's edge: wider, same NLP
                    def cold(w, zp=zp):
                        pc = np.concatenate([solver.ocp.parameters(mission, w, T, V), zp])
                        return solver.solve(pc, guess0, *self._bounds(solver, mission, w, pc))
                    raw, nlp_wind, window_report = self._fit_window(solver, raw, mission, wind, nlp_wind,
                                                                    yardstick, cold, zp)
                r = self._assemble(solver, raw, mission, wind, mode, speed, yardstick, False, t_start,
                                   acfg.resim_points_per_interval)
                r = self._airspace_verdict(r, frame, wind, solver)
                if r.status != "AIRSPACE_VIOLATION" or attempt == acfg.max_tightenings:
                    break
                for name, depth in r.details["airspace_violations"]:
                    extra[name] = extra.get(name, 0.0) + 2.0 * depth + acfg.margin_m
                w0, lam = raw.w, (raw.lam_x, raw.lam_g)      # warm: the same NLP, a few numbers moved
            if extra:
                r = dataclasses.replace(r, details={**r.details, "airspace_tightened_m": extra})
            if window_report is not None:
                r = dataclasses.replace(r, details={**r.details, "wind_window": window_report})
                if window_report.get("warning"):
                    r = r.with_warning(window_report["warning"])
            results.append(r)
            table.append({**row, "status": r.status,
                          "energy_MJ": float(r.summary.energy_MJ) if r.summary else float("nan")})
        if not results:   # every candidate's wind-triangle flight failed: none was worth a solve
            why = "; ".join(f"{c['label']}: {c.get('reason') or 'no wind-triangle flight'}" for c in table)
            return fail("WIND_INFEASIBLE", f"no way around the zones can be flown in this wind ({why})",
                        airspace_candidates=table)
        ok = [r for r in results if r.ok]
        best = min(ok, key=lambda r: r.summary.energy_MJ) if ok else next(
            (r for r in results if r.status == "AIRSPACE_VIOLATION"), results[0])
        details = {**best.details, "airspace_candidates": table,
                   "plan_time_ms": (time.perf_counter() - t_start) * 1e3}
        return dataclasses.replace(best, details=details)

    def _ranked_candidates(self, frame: MissionAirspace, wind: WindField, mission: Mission, V_mps: float):
        """The ways around the zones (MissionAirspace.candidates), fastest first by their wind-triangle flight
        (:meth:`_fly_candidate`): (candidate, flight, its row of ``airspace_candidates``, skip) - skip when it
        cannot be flown or is slower than ``airspace.candidate_window`` beyond the fastest. None: there is no
        way around (an end point enclosed). Used by the cruise and the full profile."""
        acfg = self.config.planner.airspace
        cands = frame.candidates(acfg.guess_clearance_m, acfg.max_candidates, acfg.max_sided_zones)
        if not cands:
            return None
        flights = [self._fly_candidate(frame, c, wind, mission, V_mps) for c in cands]
        fastest = min(f["duration_s"] for f in flights)
        out = []
        for cand, fl in sorted(zip(cands, flights), key=lambda cf: cf[1]["duration_s"]):
            row = {"label": cand.label, "path_length_m": cand.length_m, "estimated_duration_s": fl["duration_s"]}
            skip = not math.isfinite(fl["duration_s"]) or fl["duration_s"] > fastest * (1 + acfg.candidate_window)
            out.append((cand, fl, row, skip))
        return out

    def _fly_candidate(self, frame: MissionAirspace, cand: Candidate, wind: WindField, mission: Mission,
                       V_mps: float, n: int = 129) -> dict:
        """A candidate path flown at ``V_mps`` in the wind at departure (wind triangle, no optimisation):
        the estimated duration that ranks the candidates, and the positions and headings of the guess."""
        frac = np.linspace(0.0, 1.0, n)
        lat, lon = frame.sample_path(cand, frac)
        leg = geodesy.initial_course_rad(lat[:-1], lon[:-1], lat[1:], lon[1:])
        # the course at a point: the mean of the legs before and after it (the ends: their one leg)
        course = np.concatenate([leg[:1], leg[:-1] + 0.5 * geodesy.wrap_pi(leg[1:] - leg[:-1]), leg[-1:]])
        wn, we = wind.wind_mps(lat, lon, mission.departure_time_s)
        try:
            heading, vgs = _wind_triangle(np.full(n, V_mps), wn, we, course)
        except BaselineInfeasible:
            return {"duration_s": float("inf")}
        ds = frac * cand.length_m
        t = np.concatenate([[0.0], np.cumsum(np.diff(ds) / (0.5 * (vgs[:-1] + vgs[1:])))])
        return {"duration_s": float(t[-1]), "t": t, "frac": frac, "heading": np.unwrap(heading), "cand": cand,
                "lat": lat, "lon": lon}

    def _guess_along(self, solver, mission: Mission, frame: MissionAirspace, flight: dict) -> np.ndarray:
        """Initial guess on a flown candidate (:meth:`_fly_candidate`): its positions and headings at the
        samples' times, constant airspeed."""
        T = flight["duration_s"]
        tq = solver.sample_s * T
        lat, lon = frame.sample_path(flight["cand"], np.interp(tq, flight["t"], flight["frac"]))
        psi = np.interp(tq, flight["t"], flight["heading"])
        lim = self.config.planner.limits
        omega = np.clip(np.gradient(psi, tq), -lim.max_turn_rate_radps, lim.max_turn_rate_radps)
        xi_n, xi_e = mission.scale_position(lat, lon)
        X, U = [xi_n, xi_e, psi], [omega / OMEGA_REF_RADPS]
        if solver.ocp.nx == 4:
            X.append(np.ones_like(tq))
            U.append(np.zeros_like(tq))
        return solver.pack(np.column_stack(X), np.column_stack(U), 1.0)

    def _airspace_verdict(self, result: PlanResult, frame: MissionAirspace, wind: WindField,
                          solver=None, max_wall_time_s: float | None = None) -> PlanResult:
        """The dense check: an OK plan whose track enters a zone active when it is flown becomes
        AIRSPACE_VIOLATION (the zone and the depth named). The track is the plan's re-simulation at
        ``airspace.resim_points_per_interval`` outputs per interval (a collocation plan) or its own
        samples (the baseline); ``details`` gain ``zones_considered`` and ``min_zone_clearance_m``."""
        acfg = self.config.planner.airspace
        tr = result.trajectory
        extra = {"zones_considered": len(frame.zones)}
        if tr is None:
            return dataclasses.replace(result, details={**result.details, **extra})
        lat, lon, t = tr.lat_rad, tr.lon_rad, tr.t_s
        spec = result.details.get("spec")
        resim = result.details.get("resim")
        if result.ok and resim is not None and resim.track_t_s is not None and solver is not None \
                and resim.track_t_s.size == len(solver.scheme.sample_groups()) * acfg.resim_points_per_interval + 1:
            lat, lon, t = resim.track_lat_rad, resim.track_lon_rad, resim.track_t_s   # already dense
        elif result.ok and spec is not None:
            if solver is None:   # the plan's own (cached) solver: its samples and intervals
                solver = self.solvers.get(spec, wind, max_wall_time_s)
            key = (tuple(solver.sample_s), wind.structure_key(), "dense", acfg.resim_points_per_interval)
            r = self._resims.get(key)
            if r is None:
                r = self._resims[key] = Resimulator(solver.sample_s, solver.scheme.sample_groups(), wind, self.config,
                                                    acfg.resim_points_per_interval)
            dense = r.run(tr.thrust_N, tr.pitch_rad, tr.roll_rad, float(t[0]), float(t[-1] - t[0]),
                          float(lat[0]), float(lon[0]), float(tr.airspeed_mps[0]),
                          float(tr.heading_rad[0]), wind, float(lat[-1]), float(lon[-1]), 1.0)
            lat, lon, t = dense.track_lat_rad, dense.track_lon_rad, dense.track_t_s
        chk = frame.check_track(lat, lon, t, acfg.check_step_m)
        extra.update(min_zone_clearance_m=chk.min_clearance_m, closest_zone=chk.closest_zone,
                     airspace_violations=chk.violations)
        if result.ok and not chk.ok:
            return self._zone_violation(result, chk, extra, "the re-simulated path",
                                        f"plan rejected ({result.message})")
        return dataclasses.replace(result, details={**result.details, **extra})

    @staticmethod
    def _zone_violation(result: PlanResult, chk, extra: dict, path: str, tail: str) -> PlanResult:
        """``result`` as AIRSPACE_VIOLATION: the deepest violation of ``chk`` named, ``extra`` in details."""
        name, depth = chk.violations[0]
        summary = dataclasses.replace(result.summary, solver_status="AIRSPACE_VIOLATION") if result.summary else None
        return dataclasses.replace(result, status="AIRSPACE_VIOLATION", summary=summary,
                                   message=f"{path} enters active zone {name!r} by {depth:.1f} m; {tail}",
                                   details={**result.details, **extra})

    # -- profiles beyond the cruise (additive: the cruise path above is unchanged) ------------------------
    def _plan_profile(self, mission, wind, mode, speed, warm_start, max_wall_time_s, profile, altitude,
                      battery_cfg, airspace=None) -> PlanResult:
        from . import battery as battery_mod

        if profile == "cruise":
            r = self.plan(mission, wind, mode, speed, warm_start, max_wall_time_s, airspace)
            energy = r.summary.energy_MJ * 1e6 if r.summary else float("nan")
            return battery_mod.apply(r, energy, self.config, battery_cfg)
        if profile != "full":
            return PlanResult.failure("INVALID_MISSION", f"profile: {profile!r} unknown; choose one of "
                                      f"{list(PROFILES)}", mode, speed, wind.describe(), mission.request_id)
        from .phases import plan_full_mission

        return plan_full_mission(self, mission, wind, mode, speed, warm_start, max_wall_time_s, altitude,
                                 battery_cfg, airspace)

    def _full_mission_airspace_verdict(self, result: PlanResult, mission: Mission, wind: WindField,
                                       airspace: Airspace, routed=frozenset()) -> PlanResult:
        """A full mission's plan checked in 3-D - every zone at the samples inside its band and window, the
        climb and descent included - and one that enters a zone becomes AIRSPACE_VIOLATION naming it.
        ``routed``: names of the zones the plan was routed around (phases.plan_full_mission; the message
        says which kind of zone was entered)."""
        if result.trajectory is None:
            return result
        acfg = self.config.planner.airspace
        tr = result.trajectory
        t0, t1 = float(tr.t_s[0]), float(tr.t_s[-1])
        frame = MissionAirspace(airspace, mission, self.config.aircraft.cruise_altitude_m, (t0, t1), acfg.margin_m,
                                acfg.smoothing_m, acfg.max_detour_factor)
        # the plan's samples (not a dense re-simulation, as the cruise profile checks): a straight polyline
        # between samples ~1.5 km apart in the cruise, up to ~350 m (5 s) in the transitions; a segment that
        # climbs or descends through a zone's floor or ceiling is cut there (airspace._band_pieces)
        chk = frame.check_track(tr.lat_rad, tr.lon_rad, tr.t_s, acfg.check_step_m, altitude_m=tr.altitude_m)
        h_lo, h_hi = float(np.min(tr.altitude_m)), float(np.max(tr.altitude_m))
        tested = [z for z in airspace.zones if z.active_during(t0, t1) and z.floor_m <= h_hi and z.ceiling_m >= h_lo]
        extra = {"zones_considered": len(tested), "min_zone_clearance_m": chk.min_clearance_m,
                 "closest_zone": chk.closest_zone, "airspace_violations": chk.violations}
        if chk.ok or not result.ok:
            return dataclasses.replace(result, details={**result.details, **extra})
        name = chk.violations[0][0]
        if name in routed:
            tail = ("plan rejected (routed around it, the track still cuts it between samples after the margin "
                    "tightening)")
        elif zone_outside_cruise_band(airspace, name, self.config.aircraft.cruise_altitude_m):
            tail = ("plan rejected (a zone below the cruise altitude, met in the climb or the descent: profile: full "
                    "checks such zones, it does not route around them)")
        else:
            tail = ("plan rejected (profile: full routes around zones at the cruise altitude with mode wind_optimal "
                    "and altitude fixed; profile: cruise with every mode)")
        return self._zone_violation(result, chk, extra, "the full mission's path", tail)


def zone_outside_cruise_band(airspace: Airspace, name: str, cruise_altitude_m: float) -> bool:
    """Whether the zone ``name`` lies outside the band the cruise altitude is in (the full profile checks such
    a zone in the climb and the descent; it does not route around it)."""
    z = next((z for z in airspace.zones if z.name == name), None)
    return z is not None and not z.in_band(cruise_altitude_m)
