"""``profile: cruise`` - the paper's problem: top of climb to top of descent at the cruise altitude.

The plan: the optimizer-free great circle (:func:`~evtol_wind_planner.baseline.fly_great_circle`: the yardstick,
and at the plan's speed policy the cold guess), one collocation solve of the
:class:`~evtol_wind_planner.ocp.CruiseOcp` (NLP built once per structure, :class:`~evtol_wind_planner.solver.SolverCache`),
the independent re-simulation (:class:`~evtol_wind_planner.simulate.Resimulator`) and the assembly. In
``wind_optimal`` mode a *local-optimum guard* compares the optimum with the great circle: a naive
transcription can converge to a path worse than the great circle, which is feasible for the same problem;
if that happens the solve is repeated from the converged ``great_circle`` collocation solution, and the
better of the two is returned (status ``OK_RETRIED``). ``baseline`` mode is the great circle itself.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from .. import geodesy
from ..atmosphere import density_kgpm3
from ..baseline import fastest_airspeed_mps, fly_great_circle
from ..battery import best_endurance
from ..config import Config
from ..ocp import ACCEL_REF_MPS2, OMEGA_REF_RADPS, P, P_REF_W, OcpSpec
from ..result import PlanResult, Summary, Trajectory, track_length_m
from ..simulate import Resimulator, resim_verdict
from ..solver import RawSolution, SolverCache
from ..wind import GridWind, WindField
from ..wind_window import RouteWindow, grid_crop
from . import Attempt, Plan, Profile, Request, Route, inside, remaining_flight, solve_started, usable_warm_start
from .windowing import WindowPolicy

__all__ = ["CruiseProfile"]


class CruiseProfile(Profile):
    """The cruise-only problem (module docstring); caches its solvers and re-simulators."""

    name = "cruise"
    battery_by_default = False
    violation_path = "the re-simulated path"

    def __init__(self, config: Config, windows: WindowPolicy):
        self.config = config
        self.windows = windows
        self.solvers = SolverCache(config)
        self._resims: dict = {}

    def nlp_count(self) -> int:
        return len(self.solvers)

    def field(self, request: Request) -> WindField:
        """The field the cruise flies: the request's at the cruise altitude."""
        return request.field.at_altitude(self.config.aircraft.cruise_altitude_m)

    # -- the zone-free plan ------------------------------------------------------------------------------
    def plan(self, request: Request) -> PlanResult:
        if request.mode == "baseline":
            return fly_great_circle(request.mission, self.field(request), self.config, request.speed)
        plan = self.prepare(request)
        if plan.warm is None and plan.guess().trajectory is None:    # the great circle cannot be flown
            return dataclasses.replace(plan.guess(), mode=request.mode)
        attempt = plan.guarded(plan.solve())
        attempt, report = self.windows.fit(attempt, plan.solve)
        return self.windows.apply_report(plan.assemble(attempt), report)

    def prepare(self, request: Request, route: Route | None = None) -> "_CruisePlan":
        return _CruisePlan(self, request, route)

    # -- airspace ----------------------------------------------------------------------------------------
    def plausible_duration_s(self, request: Request, yardstick: PlanResult) -> float:
        m = request.mission
        return yardstick.summary.duration_s if yardstick.summary else m.distance_m(
            self.config.aircraft.cruise_altitude_m) / (m.airspeed_mps or self.config.aircraft.cruise_airspeed_mps)

    def max_ground_speed_mps(self, request: Request) -> float:
        V = request.mission.airspeed_mps or self.config.aircraft.cruise_airspeed_mps
        return self.config.planner.limits.max_airspeed_mps if request.speed == "free" else V

    def airspace_track(self, request: Request, result: PlanResult, frame) -> tuple:
        """The plan's re-simulation at ``airspace.resim_points_per_interval`` outputs per interval (a
        collocation plan; reused when the plan was re-simulated that densely) or its own samples (the
        baseline, a failed plan): 2-D, every zone of the cruise band."""
        acfg = self.config.planner.airspace
        tr = result.trajectory
        lat, lon, t = tr.lat_rad, tr.lon_rad, tr.t_s
        spec, resim = result.details.get("spec"), result.details.get("resim")
        if result.ok and spec is not None:
            solver = self.solvers.get(spec, self.field(request), request.max_wall_time_s)
            if resim is not None and resim.track_t_s is not None \
                    and resim.track_t_s.size == len(solver.scheme.sample_groups()) * acfg.resim_points_per_interval + 1:
                lat, lon, t = resim.track_lat_rad, resim.track_lon_rad, resim.track_t_s   # already dense
            else:
                wind = self.field(request)
                dense = self._resimulator(solver, wind, acfg.resim_points_per_interval).run(
                    tr.thrust_N, tr.pitch_rad, tr.roll_rad, float(t[0]), float(t[-1] - t[0]), float(lat[0]),
                    float(lon[0]), float(tr.airspeed_mps[0]), float(tr.heading_rad[0]), wind, float(lat[-1]),
                    float(lon[-1]), 1.0)
                lat, lon, t = dense.track_lat_rad, dense.track_lon_rad, dense.track_t_s
        return lat, lon, t, None, len(frame.zones)

    def violation_tail(self, result: PlanResult, zone_name: str, routed: frozenset, airspace) -> str:
        return f"plan rejected ({result.message})"

    def _resimulator(self, solver, wind: WindField, points_per_interval: int = 1) -> Resimulator:
        key = (tuple(solver.sample_s), wind.structure_key()) + ((points_per_interval,) if points_per_interval > 1 else ())
        r = self._resims.get(key)
        if r is None:
            r = self._resims[key] = Resimulator(solver.sample_s, solver.scheme.sample_groups(), wind, self.config,
                                                points_per_interval)
        return r


class _CruisePlan(Plan):
    """One request's cruise problem, or one way around the zones (``route``)."""

    def __init__(self, profile: CruiseProfile, request: Request, route: Route | None):
        self.profile, self.request, self.route = profile, request, route
        config = profile.config
        self.config = config
        m = request.mission
        self.field = profile.field(request)
        self.V_ref = m.airspeed_mps or config.aircraft.cruise_airspeed_mps
        # in flight (mission.start): the first sample is the state - its heading, and its airspeed (speed=free:
        # pinned; speed=fixed: the airspeed held); the departure is the state's time (Mission.from_state)
        self.start_heading = self.start_airspeed = None
        if m.start is not None:
            vn, ve = m.start.air_velocity_mps(self.field)
            self.start_heading, self.start_airspeed = math.atan2(ve, vn), math.hypot(vn, ve)
            if request.speed == "fixed":
                self.V_ref = self.start_airspeed
        # the guard's yardstick: the great circle at the held airspeed is feasible for every mode and policy
        self.yardstick = fly_great_circle(m, self.field, config, "fixed")
        self.template = profile.windows.nlp_wind(self.field, m, self.yardstick)   # what the NLP sees
        slots = route.slots if route is not None else (0, 0)
        self.spec = OcpSpec(request.mode, request.speed, self.template.structure_key(),
                            config.planner.model.include_wind_rate_terms, zone_slots=slots, in_flight=m.start is not None)
        self.solver = profile.solvers.get(self.spec, self.template, request.max_wall_time_s)
        self.warm = None if route is not None else usable_warm_start(request.warm_start,
                                                                     profile.solvers.structure(self.spec))
        self._guess_base = None
        self.retried = False
        if self.warm is not None and m.arrival_window_s is not None and request.mode == "wind_optimal" \
                and self._bowed(request.warm_start.summary.duration_s) != self._bowed(
                    0.5 * sum(m.arrival_window_s) - m.departure_time_s):
            # a warm start on the other side of the bow (below it straight, above it bowed out, turning at the
            # best-endurance airspeed) is no start: 61-73 iterations where the cold start takes ~7
            self.warm = None

    def guess(self) -> PlanResult:
        """The cold start's flight (computed once, when needed): the request's previous plan from the state's
        time on, when it is in flight and the previous plan covers that time (the receding-horizon shift);
        else the great circle at the plan's own speed policy."""
        if self._guess_base is None:
            m = self.request.mission
            shifted = remaining_flight(self.request.warm_start, m.start) if m.start is not None else None
            if shifted is None and self.request.time_weight > 0:    # the fastest flight: flat out along the route
                fast = fastest_airspeed_mps(self.config, density_kgpm3(self.config.aircraft.cruise_altitude_m))
                shifted = fly_great_circle(dataclasses.replace(m, airspeed_mps=fast), self.field, self.config, "fixed",
                                           samples=self.solver.sample_s.size // 2 + 1)
                shifted = shifted if shifted.trajectory is not None else None
            self._guess_base = shifted or (self.yardstick if self.request.speed == "fixed" else fly_great_circle(
                m, self.field, self.config, self.request.speed,
                samples=self.solver.sample_s.size // 2 + 1, speed_tolerance_mps=0.05))
            self._guess_base = self._in_time(self._guess_base)
        return self._guess_base

    def _in_time(self, base: PlanResult) -> PlanResult:
        """With an arrival window the guess flies the great circle at the held airspeed that arrives in it
        (two wind-triangle flights: the ground speed's mean scales the airspeed), else ``base`` itself. An
        arrival later than the best-endurance airspeed makes along the route is flown, by the energy optimum
        (``wind_optimal``), at about that airspeed on a longer path: the guess is then a circular arc of the
        length that takes (IPOPT found the bow from a straight guess in 70-90 iterations, from the arc in ~10)."""
        m, lim = self.request.mission, self.config.planner.limits
        if m.arrival_window_s is None or base.trajectory is None:
            return base
        V_be = best_endurance(self.config, self.config.aircraft.cruise_altitude_m)[0]
        for _ in range(2):
            T = base.summary.duration_s
            target = self.time_scale_s(T)
            if abs(target - T) <= 0.01 * T:
                return base
            V = float(np.mean(base.trajectory.airspeed_mps))
            vg = float(np.mean(base.trajectory.ground_speed_mps))
            if self.request.mode == "wind_optimal" and V + (T / target - 1.0) * vg < V_be:
                return self._arc(target, V_be + (vg - V))
            V_new = float(np.clip(V + (T / target - 1.0) * vg, lim.min_airspeed_mps, lim.max_airspeed_mps))
            flown = fly_great_circle(dataclasses.replace(m, airspeed_mps=V_new), self.field, self.config, "fixed",
                                     samples=self.solver.sample_s.size // 2 + 1)
            if flown.trajectory is None:
                return base
            base = flown
        return base

    def _bowed(self, duration_s: float) -> bool:
        """Whether a flight of ``duration_s`` is flown on a longer path than the route, at about the
        best-endurance airspeed (:meth:`_in_time`): the route's mean ground speed at that duration is below
        what that airspeed makes in the great circle's wind."""
        ys = self.yardstick
        if ys.trajectory is None:
            return False
        tr = ys.trajectory
        w_along = float(np.mean(tr.ground_speed_mps - tr.airspeed_mps))
        V_be = best_endurance(self.config, self.config.aircraft.cruise_altitude_m)[0]
        return ys.summary.duration_s * float(np.mean(tr.ground_speed_mps)) / duration_s < V_be + w_along

    def _arc(self, T: float, ground_speed_mps: float) -> PlanResult:
        """A guess flown along a circular arc from the origin to the destination, bowed to the left, of the
        length ``ground_speed_mps`` T, at constant ground speed (a PlanResult with what :func:`_guess` reads)."""
        m = self.request.mission
        h = self.config.aircraft.cruise_altitude_m
        e_d, n_d, _ = geodesy.enu_from_geodetic(m.destination_lat, m.destination_lon, h, m.origin_lat, m.origin_lon, h)
        c = math.hypot(e_d, n_d)
        ratio = max(ground_speed_mps * T / c, 1.0 + 1e-9)
        lo, hi = 1e-9, math.pi - 1e-9            # the half angle theta of the arc: ratio = theta / sin(theta)
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if mid / math.sin(mid) < ratio else (lo, mid)
        theta = 0.5 * (lo + hi)
        R = c / (2 * math.sin(theta))
        phi = np.linspace(-theta, theta, 129)
        x, y = 0.5 * c + R * np.sin(phi), R * (np.cos(phi) - math.cos(theta))    # along the chord, to its left
        ue, un = e_d / c, n_d / c
        east, north = x * ue - y * un, x * un + y * ue
        lat, lon, _ = geodesy.geodetic_from_enu(east, north, 0 * east, m.origin_lat, m.origin_lon, h)
        de, dn = R * np.cos(phi) * ue + R * np.sin(phi) * un, R * np.cos(phi) * un - R * np.sin(phi) * ue
        heading = np.unwrap(np.arctan2(de, dn))
        t = m.departure_time_s + T * (phi + theta) / (2 * theta)
        V = np.full(t.shape, ground_speed_mps)
        zero = np.zeros_like(t)
        traj = Trajectory(t_s=t, lat_rad=lat, lon_rad=lon, airspeed_mps=V, heading_rad=heading, course_rad=heading,
                          ground_speed_mps=V, wind_north_mps=zero, wind_east_mps=zero, thrust_N=zero, pitch_rad=zero,
                          roll_rad=zero, power_induced_W=zero, power_parasite_W=zero, power_profile_W=zero)
        summary = Summary(energy_MJ=float("nan"), duration_s=T, distance_nm=float("nan"), max_power_kW=float("nan"),
                          solver_status="OK", iterations=0, solve_time_ms=0.0, resim_miss_m=float("nan"))
        return PlanResult("OK", "arc guess", self.request.mode, self.request.speed, self.field.describe(), summary, traj)

    def time_scale_s(self, base_duration_s: float) -> float:
        """t_ref of a cold start: the guess's duration, moved into the arrival window if there is one."""
        window = self.request.mission.arrival_window_s
        if window is None:
            return base_duration_s
        t0 = self.request.mission.departure_time_s
        return float(np.clip(base_duration_s, window[0] - t0, window[1] - t0))

    def nlp_wind(self, window: tuple[float, float] | None) -> WindField:
        if window is None:
            return self.template
        return self.profile.windows.nlp_wind(self.field, self.request.mission, self.yardstick, window)

    # -- solves ------------------------------------------------------------------------------------------
    def initial_guess(self) -> np.ndarray:
        return self._guess_along() if self.route is not None else self._guess(self.guess())

    def solve(self, window=None, warm: Attempt | None = None, zone_p=None, guess=None) -> Attempt:
        solver, m = self.solver, self.request.mission
        wind = self.nlp_wind(window)
        tail = np.zeros(0) if zone_p is None else np.asarray(zone_p, float)

        def run(w0, t_ref, V_ref, lam=()):
            p = np.concatenate([solver.ocp.parameters(m, wind, t_ref, V_ref, self.request.time_weight), tail])
            return solver.solve(p, w0, *self._bounds(wind, p), *lam, *self._row_bounds())

        def cold():      # the cold start: along the way around its wind-triangle flight, else the great circle
            if self.route is not None:
                return run(self._guess_along(), self.time_scale_s(self.route.flight["duration_s"]), self.V_ref)
            base = self.guess()
            return run(self._guess(base), self.time_scale_s(base.summary.duration_s), self.V_ref)

        if guess is not None:          # cold from the caller's decision vector, on the cold start's time scale
            T = self.route.flight["duration_s"] if self.route is not None else self.guess().summary.duration_s
            raw, start = run(np.asarray(guess, float), self.time_scale_s(T), self.V_ref), "cold (given guess)"
        elif warm is not None:         # a solution of this NLP: t_ref and the airspeed scale stay its own
            w = warm.raw
            raw, start = solve_started(lambda: run(w.w, float(w.p[P["t_ref"]]), float(w.p[P["V_ref"]]),
                                                   (w.lam_x, w.lam_g)), cold, "warm")
        elif self.warm is not None and m.start is None:    # the request's warm start (same NLP, same frame)
            w = self.warm
            raw, start = solve_started(lambda: run(w.w, float(w.p[P["t_ref"]]), self.V_ref, (w.lam_x, w.lam_g)),
                                       cold, "warm_start")
        else:
            raw, start = cold(), "cold"
        return self._attempt(raw, wind, start)

    def _attempt(self, raw: RawSolution, wind: WindField, start: str) -> Attempt:
        solver = self.solver

        def path():
            X, U, z = solver.unpack(raw.w)
            out = np.asarray(solver.outputs(X.T, U.T, z, raw.p, solver.sample_s[None, :]))
            return out[0], out[1]
        return Attempt(raw, wind if isinstance(wind, RouteWindow) else None, path, start)

    def guarded(self, attempt: Attempt) -> Attempt:
        """The local-optimum guard (module docstring) on the first solve of a wind_optimal plan."""
        raw, ys = attempt.raw, self.yardstick
        m = self.request.mission
        # the great circle is the yardstick of a free start and a free arrival: from a state's heading or to an
        # arrival window it is no feasible plan of the same problem
        if not (self.request.mode == "wind_optimal" and raw.status == "OK" and ys.ok and m.start is None
                and m.arrival_window_s is None and self.request.time_weight == 0.0
                and _energy_J(raw) > ys.summary.energy_MJ * 1e6 * (1 + self.config.planner.checks.local_optimum_tolerance)
                and self.guess().trajectory is not None):
            return attempt
        profile, spec, m = self.profile, self.spec, self.request.mission
        gc_solver = profile.solvers.get(OcpSpec("great_circle", spec.speed, spec.wind_key, spec.wind_rate_terms),
                                        self.template, self.request.max_wall_time_s)
        base = self.guess()
        p = gc_solver.ocp.parameters(m, self.template, base.summary.duration_s, self.V_ref)
        gc = gc_solver.solve(p, _guess(gc_solver, m, base, self.V_ref, self.config), *_bounds(gc_solver, m, self.template, p))
        if gc.status != "OK":
            return attempt
        again = self.solver.solve(gc.p, gc.w, *self._bounds(self.template, gc.p))
        self.retried = True
        if again.status == "OK" and _energy_J(again) < _energy_J(raw):
            again.iterations += raw.iterations + gc.iterations
            again.solve_time_s += raw.solve_time_s + gc.solve_time_s
            return self._attempt(again, self.template, attempt.start + ", re-solved from the great circle")
        return attempt

    def _bounds(self, wind: WindField, p):
        """lbx, ubx: the solver's end conditions, the grid's extent, the start state, the arrival window."""
        solver, m = self.solver, self.request.mission
        lbx, ubx = _bounds(solver, m, wind, p)
        first = solver.tr.first_x
        if self.start_heading is not None:
            lbx[first[2]] = ubx[first[2]] = self.start_heading
            if solver.ocp.nx == 4:
                lbx[first[3]] = ubx[first[3]] = self.start_airspeed / float(p[P["V_ref"]])
        if m.arrival_window_s is not None:     # t0 + t_ref z within [earliest, latest]
            t_ref, t0 = float(p[P["t_ref"]]), m.departure_time_s
            lo, hi = inside(m.arrival_window_s)
            zi = solver.tr.z_index
            lbx[zi] = max(lbx[zi], (lo - t0) / t_ref)
            ubx[zi] = min(ubx[zi], (hi - t0) / t_ref)
        return lbx, ubx

    def _row_bounds(self) -> tuple:
        """(lbg, ubg) to replace the transcription's, or () for its own: from a start state's heading the great
        circle's rows (eq. 23) are released at the first sample, where the aircraft may still be turning onto
        it."""
        if self.start_heading is None or self.request.mode != "great_circle":
            return ()
        solver = self.solver
        lbg, ubg = solver.tr.lbg.copy(), solver.tr.ubg.copy()
        for r in (2, 3):                         # the path rows of eq. 23 (ocp.CruiseOcp: after P/P_max, bank)
            rows, samples = solver.scheme.path_rows(solver.ocp.nx, solver.ocp.ng, r)
            first = rows[samples == samples.min()]
            lbg[first], ubg[first] = -np.inf, np.inf
        return lbg, ubg

    def _guess(self, base: PlanResult) -> np.ndarray:
        w0 = _guess(self.solver, self.request.mission, base, self.V_ref, self.config)
        return w0 if self.start_heading is None else self._from_state(w0)

    def _from_state(self, w0: np.ndarray) -> np.ndarray:
        """A guess that leaves the start state: its heading (the guess's branch of it, within pi) and airspeed
        turned and accelerated into the guess's at the limits' rates."""
        solver, lim = self.solver, self.config.planner.limits
        X, U, z = solver.unpack(w0)
        X, U = X.copy(), U.copy()
        T = self.time_scale_s(self.guess().summary.duration_s)
        t = solver.sample_s * T
        dpsi = float(geodesy.wrap_pi(self.start_heading - X[0, 2]))
        tau = max(abs(dpsi) / lim.max_turn_rate_radps, 1.0)
        X[:, 2] = X[:, 2] + dpsi * np.exp(-t / tau)
        X[:, 2] += self.start_heading - X[0, 2]     # exactly the state's heading (the pinned value)
        U[:, 0] = np.gradient(X[:, 2], t) / OMEGA_REF_RADPS
        if solver.ocp.nx == 4:
            V = X[:, 3] * self.V_ref
            dV = self.start_airspeed - V[0]
            V = V + dV * np.exp(-t / max(abs(dV) / lim.max_acceleration_mps2, 1.0))
            X[:, 3] = V / self.V_ref
            U[:, 1] = np.gradient(V, t) / ACCEL_REF_MPS2
        return solver.pack(X, U, z)

    def _guess_along(self) -> np.ndarray:
        """Initial guess on the route's flown candidate: its positions and headings at the samples' times,
        constant airspeed."""
        solver, fl, frame = self.solver, self.route.flight, self.route.frame
        T = fl["duration_s"]
        tq = solver.sample_s * T
        lat, lon = frame.sample_path(fl["cand"], np.interp(tq, fl["t"], fl["frac"]))
        psi = np.interp(tq, fl["t"], fl["heading"])
        lim = self.config.planner.limits
        omega = np.clip(np.gradient(psi, tq), -lim.max_turn_rate_radps, lim.max_turn_rate_radps)
        xi_n, xi_e = self.request.mission.scale_position(lat, lon)
        X, U = [xi_n, xi_e, psi], [omega / OMEGA_REF_RADPS]
        if solver.ocp.nx == 4:
            X.append(np.ones_like(tq))
            U.append(np.zeros_like(tq))
        return solver.pack(np.column_stack(X), np.column_stack(U), 1.0)

    # -- the result --------------------------------------------------------------------------------------
    def assemble(self, attempt: Attempt) -> PlanResult:
        """The plan's time series at the samples, re-simulated (densely along a way around the zones, for
        the airspace verdict), its summary and details."""
        solver, raw, m, mode, speed = self.solver, attempt.raw, self.request.mission, self.request.mode, self.request.speed
        X, U, z = solver.unpack(raw.w)
        out = np.asarray(solver.outputs(X.T, U.T, z, raw.p, solver.sample_s[None, :]))
        o = {k: out[i] for i, k in enumerate(solver.ocp.OUTPUT_NAMES)}
        vn = o["V"] * np.cos(o["psi"]) + o["wn"]
        ve = o["V"] * np.sin(o["psi"]) + o["we"]
        traj = Trajectory(t_s=o["t"], lat_rad=o["lat"], lon_rad=o["lon"], airspeed_mps=o["V"],
                          heading_rad=o["psi"], course_rad=np.arctan2(ve, vn), ground_speed_mps=np.hypot(vn, ve),
                          wind_north_mps=o["wn"], wind_east_mps=o["we"], thrust_N=o["thrust"], pitch_rad=o["pitch"],
                          roll_rad=o["roll"], power_induced_W=o["p_induced"], power_parasite_W=o["p_parasite"],
                          power_profile_W=o["p_profile"])
        energy = _energy_J(raw, z)
        duration = float(o["t"][-1] - o["t"][0])
        h = self.config.aircraft.cruise_altitude_m
        route = m.distance_m(h)
        status, message = raw.status, f"IPOPT: {raw.ipopt_status}"
        retried = self.retried and self.route is None
        resim = None
        if raw.status == "OK":
            wind = self.field
            flown = wind
            if isinstance(wind, GridWind):  # the original field where the plan goes, in pure SX
                flown = grid_crop(wind, o["lat"], o["lon"], float(o["t"][0]), float(o["t"][-1])) or wind
            points = self.config.planner.airspace.resim_points_per_interval if self.route is not None else 1
            resim = self.profile._resimulator(solver, flown, points).run(
                o["thrust"], o["pitch"], o["roll"], m.departure_time_s, duration, m.origin_lat,
                m.origin_lon, float(o["V"][0]), float(o["psi"][0]), flown,
                m.destination_lat, m.destination_lon, energy)
            rejected = resim_verdict(resim.miss_m, resim.energy_rel, route, self.config.planner.checks)
            if rejected:
                status, message = "RESIM_MISS", rejected
            else:
                status = "OK_RETRIED" if retried else "OK"
                message = (f"{mode}/{speed}: {energy / 1e6:.2f} MJ in {duration:.1f} s; re-simulation miss "
                           f"{resim.miss_m:.2f} m" + (" (re-solved from the great-circle solution)" if retried else ""))
        summary = Summary(energy_MJ=energy / 1e6, duration_s=duration, distance_nm=route / geodesy.METERS_PER_NM,
                          max_power_kW=float(np.max(traj.power_W)) / 1e3, solver_status=status,
                          iterations=raw.iterations, solve_time_ms=raw.solve_time_s * 1e3,
                          resim_miss_m=resim.miss_m if resim else float("nan"),
                          resim_energy_rel=resim.energy_rel if resim else float("nan"))
        ys = self.yardstick.summary
        details = {"raw": raw, "spec": solver.spec, "structure": self.profile.solvers.structure(solver.spec),
                   "baseline_energy_MJ": ys.energy_MJ if ys else float("nan"),
                   "baseline_duration_s": ys.duration_s if ys else float("nan"),
                   "plan_time_ms": (time.perf_counter() - self.request.started_s) * 1e3,
                   "ipopt_status": raw.ipopt_status, "resim": resim, "start": attempt.start}
        # a failed solve keeps its last iterate for diagnosis; ``ok`` is False, so nothing publishes it
        return PlanResult(status=status, message=message, mode=mode, speed=speed, wind_source=self.field.describe(),
                          summary=summary, trajectory=traj, request_id=m.request_id,
                          ground_track_distance_m=track_length_m(traj.lat_rad, traj.lon_rad, h), details=details)


def _energy_J(raw: RawSolution, z: float = 0.0) -> float:
    """The plan's energy (J) from its objective: the quadrature of the power, the time weight's term
    (``w_time`` z, z the solution's t_f / t_ref) taken out."""
    return (raw.objective - raw.p[P["w_time"]] * z) * P_REF_W * raw.p[P["t_ref"]]


def _bounds(solver, mission, wind: WindField, p):
    """lbx, ubx of a solve: the solver's end conditions, and a gridded field's extent for the inner samples."""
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


def _guess(solver, mission, base: PlanResult, V_ref: float, config: Config) -> np.ndarray:
    """Time-consistent guess: the baseline's state at the same fraction of its flight time. A baseline that could
    not be flown (a wind at or above the airspeed somewhere; the planner's checks refuse such a request first)
    gives none: a ValueError with its status."""
    tr = base.trajectory
    if tr is None:
        raise ValueError(f"no initial guess: the great circle cannot be flown ({base.status}: {base.message})")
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
        a = config.planner.limits.max_acceleration_mps2
        ramp = np.minimum(tq, tq[-1] - tq) * a
        V = np.clip(np.interp(tq, el, tr.airspeed_mps), V_ref - ramp, V_ref + ramp)
        X.append(V / V_ref)
        U.append(np.gradient(V, tq) / ACCEL_REF_MPS2)
    return solver.pack(np.column_stack(X), np.column_stack(U), 1.0)
