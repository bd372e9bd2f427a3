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
from .baseline import fly_great_circle, geodesic_samples
from .config import Config, load_config
from .mission import MODES, SPEEDS, Mission
from .ocp import ACCEL_REF_MPS2, OMEGA_REF_RADPS, P, P_REF_W, OcpSpec
from .result import PlanResult, Summary, Trajectory, track_length_m
from .simulate import Resimulator
from .solver import RawSolution, SolverCache
from .wind import WindField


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
             profile: str = "cruise", altitude: str | None = None, battery=None) -> PlanResult:
        """``profile`` cruise (the paper's problem) or full (vertiport to vertiport, :mod:`phases`);
        ``altitude`` fixed | optimal (full only; None: the config's); ``battery`` a BatteryConfig to check
        the plan against (full: the config's when None; cruise: no check when None)."""
        if profile != "cruise" or battery is not None:
            return self._plan_profile(mission, wind, mode, speed, warm_start, max_wall_time_s, profile,
                                      altitude, battery)
        t_start = time.perf_counter()
        failure = self.check(mission, wind, mode, speed)
        if failure is not None:
            return failure
        if mode == "baseline":
            return fly_great_circle(mission, wind, self.config, speed)
        # the guard's yardstick: the great circle at the held airspeed is feasible for every mode and policy
        yardstick = fly_great_circle(mission, wind, self.config, "fixed")
        spec = OcpSpec(mode, speed, wind.structure_key(), self.config.planner.model.include_wind_rate_terms)
        solver = self.solvers.get(spec, wind, max_wall_time_s)
        warm = self._usable_warm_start(warm_start, self.solvers.structure(spec))
        guess_base = None

        def guess():  # the baseline at the plan's own speed policy; only needed for a cold start
            nonlocal guess_base
            if guess_base is None:
                guess_base = yardstick if speed == "fixed" else fly_great_circle(
                    mission, wind, self.config, speed, samples=solver.sample_s.size // 2 + 1, speed_tolerance_mps=0.05)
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
        return self._assemble(solver, raw, mission, wind, mode, speed, yardstick, retried, t_start)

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
        xi = solver.ocp.scale_position(mission, mission.destination_lat, mission.destination_lon)
        lbx, ubx = solver.bounds((float(xi[0]), float(xi[1])), float(p[P["V_ref"]]))
        b = wind.bounds_rad()
        if b is not None:  # keep the path inside the wind grid
            lo = solver.ocp.scale_position(mission, np.array([b[0]]), np.array([b[2]]))
            hi = solver.ocp.scale_position(mission, np.array([b[1]]), np.array([b[3]]))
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
        xi_n, xi_e = solver.ocp.scale_position(mission, lat, lon)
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

    def _resimulator(self, solver, wind: WindField) -> Resimulator:
        key = (tuple(solver.sample_s), wind.structure_key())
        r = self._resims.get(key)
        if r is None:
            r = self._resims[key] = Resimulator(solver.sample_s, solver.scheme.sample_groups(), wind, self.config)
        return r

    def _assemble(self, solver, raw: RawSolution, mission: Mission, wind: WindField, mode: str, speed: str,
                  yardstick: PlanResult, retried: bool, t_start: float) -> PlanResult:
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
            resim = self._resimulator(solver, wind).run(
                o["thrust"], o["pitch"], o["roll"], mission.departure_time_s, duration, mission.origin_lat,
                mission.origin_lon, float(o["V"][0]), float(o["psi"][0]), wind,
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
                   "plan_time_ms": (time.perf_counter() - t_start) * 1e3, "ipopt_status": raw.ipopt_status}
        # a failed solve keeps its last iterate for diagnosis; ``ok`` is False, so nothing publishes it
        return PlanResult(status=status, message=message, mode=mode, speed=speed, wind_source=wind.describe(),
                          summary=summary, trajectory=traj,
                          request_id=mission.request_id,
                          ground_track_distance_m=track_length_m(traj.lat_rad, traj.lon_rad, h), details=details)

    # -- profiles beyond the cruise (additive: the cruise path above is unchanged) ------------------------
    def _plan_profile(self, mission, wind, mode, speed, warm_start, max_wall_time_s, profile, altitude,
                      battery_cfg) -> PlanResult:
        from . import battery as battery_mod

        if profile == "cruise":
            r = self.plan(mission, wind, mode, speed, warm_start, max_wall_time_s)
            energy = r.summary.energy_MJ * 1e6 if r.summary else float("nan")
            return battery_mod.apply(r, energy, self.config, battery_cfg)
        if profile != "full":
            return PlanResult.failure("INVALID_MISSION", f"profile: {profile!r} unknown; choose one of "
                                      f"{list(PROFILES)}", mode, speed, wind.describe(), mission.request_id)
        from .phases import plan_full_mission

        return plan_full_mission(self, mission, wind, mode, speed, warm_start, max_wall_time_s, altitude,
                                 battery_cfg)


PROFILES = ("cruise", "full")
