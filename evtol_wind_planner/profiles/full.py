"""``profile: full`` - vertiport to vertiport: the seven phases of :mod:`evtol_wind_planner.mission_ocp` as one NLP.

The plan: a kinematic guess (:func:`~evtol_wind_planner.mission_guess.mission_guess`), one solve of the
multiphase NLP per cruise-altitude candidate, the independent 3-D re-simulation
(:class:`~evtol_wind_planner.simulate.MissionResimulator`) and the assembly; the battery's verdict follows in
the planner (every full plan is checked against ``battery``).

Cruise altitude: ``fixed`` (the aircraft's cruise_altitude_m) or ``optimal`` in the configured band: for a
field without levels the cruise altitude is a free variable of the same NLP (only the density depends on
it); for a field with levels (``WindField.levels_m``) each level inside the band (and the band's ends) is
solved with the wind of :meth:`WindField.at_altitude` and the cheapest mission wins. The climb and the
descent fly the field through every level between their pad and the cruise
(:class:`~evtol_wind_planner.height_blend.HeightBlend`).

Warm starts: a request's ``warm_start`` (a plan of the same NLP) or, with ``full_mission.warm_from_last``, the
last re-simulated solution of the same NLP if its mission's end points and route wind are near this one's;
in flight from a state in the climbing transition or the cruise, the request's ``warm_start`` (the active plan
of the whole mission) mapped onto the rest's NLP (:mod:`~evtol_wind_planner.resume`: 5-19 iterations where a
cold rest took 30-81);
a warm solve that fails is re-solved cold.

Gridded winds: the NLP sees the cruise's route window at each phase's height, the re-simulation flies the grid
itself (a pure-SX crop of its spline where the mission goes).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from .. import geodesy
from ..baseline import fly_great_circle
from ..config import Config
from ..height_blend import HeightBlend, blend_heights
from ..mission_guess import mission_guess
from ..mission_ocp import FULL_MISSION_SCHEMES, RADAU_NOTE, MissionNlp
from ..result import PHASES
from ..ocp import P, P_REF_W
from ..result import PlanResult, Summary, Trajectory, track_length_m
from ..resume import RESTS, rest_start
from ..simulate import MissionResimulator, resim_verdict
from ..solver import RawSolution
from ..surfaces import has_sectors, surface_parameters
from .pads import below_surface, pad_report, pad_verdict
from ..wind import GridWind, WindField
from ..wind_window import RouteWindow, grid_crop
from . import Attempt, Plan, Profile, Request, Route, inside, solve_started, usable_warm_start
from .windowing import WindowPolicy

__all__ = ["FullMissionProfile", "candidate_rank", "heights_flown_m"]

ALTITUDES = ("fixed", "optimal")
#: altitude: optimal in a field of one level (a forecast read at one height, an analytic field)
ONE_LEVEL_WARNING = ("altitude: optimal in a field of one level, {field}: the wind is the same at every height, so "
                     "the cruise altitude was chosen by air density alone (give a forecast with its levels)")


class FullMissionProfile(Profile):
    """Vertiport to vertiport (module docstring); caches its NLPs, re-simulators and last solutions."""

    name = "full"
    battery_by_default = True
    violation_path = "the full mission's path"

    def __init__(self, config: Config, windows: WindowPolicy):
        self.config = config
        self.windows = windows
        self._nlps: dict = {}
        self._resims: dict = {}
        self._last: dict = {}        # NLP key -> (raw, end points, route wind) of its last re-simulated solution
        self._bare = None            # the same profile without the surfaces (OBSTACLE_SURFACE's diagnosis)

    def nlp_count(self) -> int:
        return len(self._nlps)

    def cached_nlp(self, key: tuple) -> MissionNlp | None:
        return self._nlps.get(key)

    def nlp(self, key: tuple, build) -> MissionNlp:
        nlp = self._nlps.get(key)
        if nlp is None:
            nlp = self._nlps[key] = build()
        return nlp

    # -- checks ------------------------------------------------------------------------------------------
    def check(self, request: Request) -> PlanResult | None:
        fail = lambda status, msg: PlanResult.failure(status, msg, request.mode, request.speed,  # noqa: E731
                                                      self.field(request).describe(), request.mission.request_id)
        if request.mode == "baseline":
            return fail("INVALID_MISSION", "mode: 'baseline' has no full-mission profile; use wind_optimal or "
                                           "great_circle")
        scheme = self.config.planner.transcription.scheme
        if scheme not in FULL_MISSION_SCHEMES:
            return fail("INVALID_MISSION", f"transcription.scheme: {scheme!r} is not supported by profile: full (one "
                                           f"of {list(FULL_MISSION_SCHEMES)}); {RADAU_NOTE}")
        altitude = self.altitude(request)
        if altitude not in ALTITUDES:
            return fail("INVALID_MISSION", f"altitude: {altitude!r} unknown; choose one of {list(ALTITUDES)}")
        top = max(_elevations(request.mission)) + self.config.planner.full_mission.vertical_climb_height_m
        if self.config.aircraft.cruise_altitude_m <= top and altitude == "fixed":
            return fail("INVALID_MISSION", f"cruise altitude {self.config.aircraft.cruise_altitude_m:.1f} m is not "
                                           f"above the vertiports' vertical-climb height {top:.1f} m MSL")
        return None

    def altitude(self, request: Request) -> str:
        return request.altitude or self.config.planner.full_mission.altitude

    def field(self, request: Request) -> WindField:
        """The field at the configured cruise altitude: the checks, the NLP's structure and the report's."""
        return request.field.at_altitude(self.config.aircraft.cruise_altitude_m)

    def phases_from(self, request: Request, band: tuple[float, float]) -> tuple[tuple, tuple | None]:
        """(the phases flown, the start as (v_N, v_E air m/s, h m MSL, V_z m/s) or None): the whole mission
        from the ground - no state, or a state at rest (ground speed < 1 m/s) within 1 m of the origin pad -;
        in flight the rest of it from the cruise (a state within ``full_mission.altitude_tolerance_m`` of the
        cruise band) or from the transition to the cruise altitude."""
        s = request.mission.start
        if s is None:
            return PHASES, None
        van, vae = s.air_velocity_mps(request.field.at_altitude(s.altitude_m))
        wn, we = (float(v) for v in request.field.at_altitude(s.altitude_m).wind_mps(s.lat_rad, s.lon_rad, s.time_s))
        h_pad = _elevations(request.mission)[0]
        if abs(s.altitude_m - h_pad) <= 1.0 and float(np.hypot(van + wn, vae + we)) < 1.0:
            return PHASES, None
        tol = self.config.planner.full_mission.altitude_tolerance_m
        if band[0] - tol <= s.altitude_m <= band[1] + tol:
            return PHASES[3:], (van, vae, s.altitude_m, 0.0)
        return PHASES[2:], (van, vae, s.altitude_m, s.climb_rate_mps)

    def bands(self, request: Request) -> list[tuple[float, float]]:
        """The cruise-altitude candidates: (lo, hi) m MSL each - one fixed altitude, the band (a field
        without levels: the altitude a variable of the NLP), or every level inside it."""
        fm = self.config.planner.full_mission
        if self.altitude(request) == "fixed":
            bands = [(self.config.aircraft.cruise_altitude_m,) * 2]
        else:
            lo, hi = fm.min_cruise_altitude_m, fm.max_cruise_altitude_m
            levels = request.field.levels_m
            bands = [(lo, hi)] if levels is None else [
                (h, h) for h in sorted({lo, hi, *(float(x) for x in levels if lo <= x <= hi)})]
        top = max(_elevations(request.mission)) + fm.vertical_climb_height_m
        return [(max(a, top + 1.0), max(b, top + 1.0)) for a, b in bands]

    # -- the zone-free plan ------------------------------------------------------------------------------
    def plan(self, request: Request) -> PlanResult:
        """Every cruise-altitude candidate solved (window fitted) and assembled; the one whose solve converged
        cheapest wins - one that keeps above every pad's surface before one that does not
        (:func:`candidate_rank`) -, and seeds ``warm_from_last`` if it re-simulated. ``altitude: optimal`` reports every
        candidate (``details["altitude_candidates"]``) and warns when the field has fewer than two levels (the
        altitude then decided by density alone). Each candidate starts cold: warm from the neighbouring level's
        solution took 5 % fewer iterations in a gently sheared field and more in a turning one (measured)."""
        bands = self.bands(request)
        yardstick = self._yardstick(request)
        surfaces = self.config.planner.full_mission.surfaces
        best = result = None
        tried = []
        for band in bands:
            plan = _FullPlan(self, request, band, yardstick, single_band=len(bands) == 1)
            attempt, report = self.windows.fit(plan.solve(), plan.solve)
            r = self.windows.apply_report(plan.assemble(attempt), report)
            tried.append(_candidate(band, attempt, r, surfaces))
            if best is None or candidate_rank(attempt, r, surfaces) > candidate_rank(best, result, surfaces):
                best, result = attempt, r
        if best.ok and result.status != "RESIM_MISS":
            # a solution that re-simulated (the battery's verdict is separate) seeds full_mission.warm_from_last
            m = request.mission
            self._last[best.context["key"]] = (best.raw, _ends(m), _route_wind(m, best.context["cruise_field"]))
        if self.config.planner.full_mission.surfaces:
            result = self._surface_verdict(request, result)
        return self._altitude_report(request, result, tried)

    def _altitude_report(self, request: Request, result: PlanResult, tried: list) -> PlanResult:
        """``altitude: optimal``: the candidates in ``details``, and the one-level warning. Here, not in the
        planner: this profile is where a field without levels turns the choice into density alone (one NLP,
        the altitude a variable: :meth:`bands`); the cruise profile has no altitude to choose."""
        if self.altitude(request) != "optimal":
            return result
        result = dataclasses.replace(result, details={**result.details, "altitude_candidates": tried})
        levels = request.field.levels_m
        if levels is None or len(levels) < 2:
            result = result.with_warning(ONE_LEVEL_WARNING.format(field=request.field.describe()))
        return result

    def _surface_verdict(self, request: Request, result: PlanResult) -> PlanResult:
        """A mission that failed with the surfaces (and sectors) is planned without them: if that plan flies,
        they made the difference - OBSTACLE_SURFACE naming the pad whose surface it goes below, or whose
        sector it leaves, and by how much (:func:`.pads.pad_verdict`). A converged plan whose cruise flies
        below a surface (its top above the cruise altitude) is OBSTACLE_SURFACE too (:func:`.pads.below_surface`)."""
        if result.ok:
            verdict = below_surface(result.details)
        else:
            if self._bare is None:
                fm = dataclasses.replace(self.config.planner.full_mission, surfaces=False)
                self._bare = FullMissionProfile(self.config.with_planner(full_mission=fm), self.windows)
            bare = self._bare.plan(request)
            verdict = pad_verdict(bare.details, result.status) if bare.ok else None
        if verdict is None:
            return result
        return PlanResult.failure("OBSTACLE_SURFACE", verdict[1], request.mode, request.speed,
                                  self.field(request).describe(), request.mission.request_id, **verdict[2],
                                  with_surfaces=result.status)

    def prepare(self, request: Request, route: Route | None = None) -> "_FullPlan":
        return _FullPlan(self, request, self.bands(request)[0], self._yardstick(request), route=route,
                         single_band=len(self.bands(request)) == 1)

    def _yardstick(self, request: Request) -> PlanResult | None:
        """The great circle at the held airspeed (the route window's span), for gridded fields only."""
        field = self.field(request)
        return fly_great_circle(request.mission, field, self.config, "fixed") if isinstance(field, GridWind) else None

    def last_near(self, key: tuple, request: Request, cruise_field: WindField):
        """The last re-simulated solution of NLP ``key`` if its mission is near this one (``warm_from_last``:
        both end points within ``warm_from_last_max_shift_m``, the route wind within
        ``warm_from_last_max_wind_change_mps``), else None."""
        fm = self.config.planner.full_mission
        last = self._last.get(key)
        if last is None:
            return None
        raw, ends, route_wind = last
        m = request.mission
        if _shift_m(ends, m) <= fm.warm_from_last_max_shift_m and np.max(
                np.abs(route_wind - _route_wind(m, cruise_field))) <= fm.warm_from_last_max_wind_change_mps:
            return raw
        return None

    def resimulator(self, key: tuple, nlp: MissionNlp, template: WindField) -> MissionResimulator:
        rk = (key, template.structure_key())
        if rk not in self._resims:
            self._resims[rk] = MissionResimulator(nlp, template, self.config)
        return self._resims[rk]

    # -- airspace ----------------------------------------------------------------------------------------
    def routes_around_zones(self, request: Request) -> bool:
        return request.mode == "wind_optimal" and self.altitude(request) == "fixed"

    def plausible_duration_s(self, request: Request, yardstick: PlanResult) -> float:
        """The great circle's cruise and the longest hovers, transition and descent."""
        fm, m = self.config.planner.full_mission, request.mission
        V_ref = m.airspeed_mps or self.config.aircraft.cruise_airspeed_mps
        cruise = yardstick.summary.duration_s if yardstick.summary else m.distance_m(
            self.config.aircraft.cruise_altitude_m) / V_ref
        return cruise + 2 * fm.hover_max_s + fm.transition_max_s + fm.descent_max_s

    def max_ground_speed_mps(self, request: Request) -> float:
        return self.config.planner.limits.max_airspeed_mps

    def airspace_track(self, request: Request, result: PlanResult, frame) -> tuple:
        """The plan's samples in 3-D (a straight polyline between samples ~1.5 km apart in the cruise, up to
        ~350 m (5 s) in the transitions; a segment that climbs or descends through a zone's floor or ceiling is
        cut there): every zone active during the flight whose band the flight's heights meet."""
        tr = result.trajectory
        t0, t1 = float(tr.t_s[0]), float(tr.t_s[-1])
        h_lo, h_hi = float(np.min(tr.altitude_m)), float(np.max(tr.altitude_m))
        tested = [z for z in frame.airspace.zones
                  if z.active_during(t0, t1) and z.floor_m <= h_hi and z.ceiling_m >= h_lo]
        return tr.lat_rad, tr.lon_rad, tr.t_s, tr.altitude_m, len(tested)

    def violation_tail(self, result: PlanResult, zone_name: str, routed: frozenset, airspace) -> str:
        if zone_name in routed:
            return ("plan rejected (routed around it, the track still cuts it between samples after the margin "
                    "tightening)")
        z = next((z for z in airspace.zones if z.name == zone_name), None)
        if z is not None and not z.in_band(self.config.aircraft.cruise_altitude_m):
            return ("plan rejected (a zone below the cruise altitude, met in the climb or the descent: profile: full "
                    "checks such zones, it does not route around them)")
        return ("plan rejected (profile: full routes around zones at the cruise altitude with mode wind_optimal "
                "and altitude fixed; profile: cruise with every mode)")


class _FullPlan(Plan):
    """One request's mission at one cruise-altitude band (and along one way around the zones)."""

    def __init__(self, profile: FullMissionProfile, request: Request, band: tuple[float, float],
                 yardstick: PlanResult | None, route: Route | None = None, single_band: bool = True):
        self.profile, self.request, self.band, self.route = profile, request, band, route
        self.yardstick, self.single_band = yardstick, single_band
        config = profile.config
        self.config = config
        m = request.mission
        self.h_o, self.h_d = _elevations(m)
        self.V_ref = m.airspeed_mps or config.aircraft.cruise_airspeed_mps
        field = profile.field(request)
        self.field = field
        self.names, self.start = profile.phases_from(request, band)
        if self.names == PHASES[3:]:          # in flight at the cruise altitude: it stays there
            band = self.band = (self.start[2], self.start[2])
            if request.speed == "fixed":      # ... at the state's airspeed (|v_h| = V_ref holds in the cruise)
                self.V_ref = float(np.hypot(*self.start[:2]))
        h_c = band[0] if band[0] == band[1] else config.aircraft.cruise_altitude_m
        self.h_c = min(max(h_c, band[0]), band[1])
        # the height the mission's first phase starts from: the origin pad's, or in flight the state's
        self.h_first = self.h_o if self.start is None else self.start[2]
        # the climb and the descent fly the field through every level between their pad (or the state) and the
        # cruise
        levelled = request.field
        self.climb_z, self.desc_z = (blend_heights(levelled.levels_m, h, self.h_c) for h in (self.h_first, self.h_d))
        self.at = {z: levelled.at_altitude(z) for z in {*self.climb_z, *self.desc_z}}
        self.fields = self.per_phase(self.at)
        template = profile.windows.nlp_wind(field, m, yardstick) if yardstick is not None else field
        knots = (len(self.climb_z), len(self.desc_z))
        slots = route.slots if route is not None else (0, 0)
        mode, speed = request.mode, request.speed
        arrival = m.arrival_window_s is not None
        def key(knots_):
            return ("full", mode, speed, template.structure_key(), config.planner, request.max_wall_time_s, knots_,
                    slots)
        self.key = key(knots)
        # in flight: the key of this mission's whole NLP (the active plan's), its climb from the origin's pad
        self.whole_key = key((len(blend_heights(levelled.levels_m, self.h_o, self.h_c)), knots[1]))
        if self.names != PHASES or arrival:     # (the whole mission without an arrival window keeps its key)
            self.key += (self.names, arrival)
        self.surfaces = config.planner.full_mission.surfaces
        # the sector rows only when a pad the plan leaves or reaches publishes a bearing (the NLP without them
        # is the one a mission without bearings always had)
        sectors = self.surfaces and has_sectors(m, config, departure=self.start is None)
        if sectors:
            self.key += ("sectors",)
        if self.surfaces and has_sectors(m, config, departure=True):
            self.whole_key += ("sectors",)
        self.nlp = profile.nlp(self.key, lambda: MissionNlp(mode, speed, template, config, request.max_wall_time_s,
                                                            knots, slots, self.names, arrival, self.surfaces, sectors))
        self.surface_p = surface_parameters(m, config, self.start is None, sectors) if self.surfaces else None
        self.path = None if route is None else (lambda f, c=route.candidate, fr=route.frame:
                                                fr.sample_path(c, np.asarray(f, float)), route.candidate.length_m)

    def per_phase(self, F: dict) -> list:
        """Each flown phase's wind from the fields at the heights ``F``: the pads', the blends', the cruise's."""
        h_o, h_d, h_c = self.h_o, self.h_d, self.h_c
        every = {"takeoff_hover": lambda: F[h_o], "vertical_climb": lambda: F[h_o],
                 "transition_climb": lambda: HeightBlend(tuple(F[z] for z in self.climb_z), self.climb_z),
                 "cruise": lambda: F[h_c], "descent": lambda: HeightBlend(tuple(F[z] for z in self.desc_z), self.desc_z),
                 "vertical_descent": lambda: F[h_d], "landing_hover": lambda: F[h_d]}
        return [every[n]() for n in self.names]

    def nlp_winds(self, window) -> tuple[list, WindField]:
        """What the NLP sees per phase (a gridded field's route window at each height), and at the cruise."""
        if self.yardstick is None:
            return self.fields, self.fields[self.nlp.cruise]
        base = {z: self.profile.windows.nlp_wind(f, self.request.mission, self.yardstick, window)
                for z, f in self.at.items()}
        return self.per_phase(base), base[self.h_c]

    # -- solves ------------------------------------------------------------------------------------------
    def initial_guess(self) -> np.ndarray:
        return mission_guess(self.nlp, self.request.mission, self.h_first, self.h_d, self.h_c, self.V_ref,
                             self.fields, self.path, self.start)[0]

    def solve(self, window=None, warm: Attempt | None = None, zone_p=None, guess=None) -> Attempt:
        nlp, m, V_ref, band = self.nlp, self.request.mission, self.V_ref, self.band
        winds, cruise_window = self.nlp_winds(window)
        w0, t_refs0 = mission_guess(nlp, m, self.h_first, self.h_d, self.h_c, V_ref, self.fields, self.path, self.start)
        start_raw, start = self._start(warm)
        if guess is not None:          # cold from the caller's decision vector (the guess's time scales)
            w0, start_raw, start = np.asarray(guess, float), None, "cold (given guess)"
        K = len(self.names)
        t_refs = t_refs0 if start_raw is None else start_raw.p[len(P):len(P) + K]
        window_s = m.arrival_window_s

        def run(w0, t_refs, lam=()):
            p = nlp.parameters(m, winds, t_refs, V_ref, zone_p, self.request.time_weight, self.surface_p)
            arrival = None if window_s is None else tuple((t - m.departure_time_s) / float(np.sum(t_refs))
                                                          for t in inside(window_s))
            return nlp.solve(p, w0, *nlp.bounds(m, self.h_first, self.h_d, band, V_ref, t_refs, self.start), *lam,
                             V_ref=V_ref, arrival=arrival)

        warm_solve = None if start_raw is None else (
            lambda: run(start_raw.w, t_refs, (start_raw.lam_x, start_raw.lam_g)))
        raw, start = solve_started(warm_solve, lambda: run(w0, t_refs0), start)
        outs = {}

        def outputs():
            if "o" not in outs:
                outs["o"] = nlp.phase_outputs(raw.w, raw.p)
            return outs["o"]

        def path():
            o = outputs()
            return np.concatenate([d["lat"] for d in o]), np.concatenate([d["lon"] for d in o])
        context = {"key": self.key, "fields": self.fields, "outputs": outputs, "cruise_field": self.fields[nlp.cruise],
                   # incl. the DURATION_PULL term (a time weight's term taken out); the phases' t_ref of the
                   # solve that counts (raw.p)
                   "energy_J": (raw.objective * float(np.sum(raw.p[len(P):len(P) + K]))
                                - raw.p[P["w_time"]] * _duration_s(nlp, raw)) * P_REF_W}
        return Attempt(raw, cruise_window if isinstance(cruise_window, RouteWindow) else None, path, start, context)

    def _start(self, warm: Attempt | None):
        """(raw solution to start from or None, its name): the attempt given (tightened zone margins, a wider
        window), else the request's warm start or the last near solution (one cruise altitude, no zones)."""
        if warm is not None:
            return warm.raw, "warm (tightened zone margins or a wider wind window)"
        if self.start is not None and self.route is None and self.single_band:
            raw = self._rest_of_active()
            return (None, "cold") if raw is None else (raw, "warm_start (the active plan's rest)")
        if self.route is not None or not self.single_band or self.start is not None:
            return None, "cold"
        raw = usable_warm_start(self.request.warm_start, self.key)
        if raw is not None:
            return raw, "warm_start"
        if self.config.planner.full_mission.warm_from_last:
            raw = self.profile.last_near(self.key, self.request, self.fields[self.nlp.cruise])
            if raw is not None:
                return raw, "warm_from_last"
        return None, "cold"

    def _rest_of_active(self) -> RawSolution | None:
        """In flight in the climbing transition or the cruise, no arrival slot: the request's warm start (a
        valid plan of this mission's whole-mission NLP, the active plan) mapped onto the rest's NLP
        (resume.rest_start), else None."""
        if self.names not in RESTS or self.request.mission.arrival_window_s is not None:
            return None
        raw = usable_warm_start(self.request.warm_start, self.whole_key)
        active = self.profile.cached_nlp(self.whole_key)
        if raw is None or active is None:
            return None
        return rest_start(active, raw, self.nlp, self.request.mission, self.V_ref)

    # -- the result --------------------------------------------------------------------------------------
    def assemble(self, attempt: Attempt) -> PlanResult:
        """The mission's time series (all phases), re-simulated in 3-D, its summary, per-phase energies."""
        config, raw, m, mode, speed = self.config, attempt.raw, self.request.mission, self.request.mode, self.request.speed
        outs = attempt.context["outputs"]()
        cat = lambda k: np.concatenate([o[k] for o in outs])  # noqa: E731
        V, psi, wn, we = cat("V"), cat("psi"), cat("wn"), cat("we")
        vn, ve = cat("van") + wn, cat("vae") + we          # ground velocity from the air velocity itself
        traj = Trajectory(t_s=cat("t"), lat_rad=cat("lat"), lon_rad=cat("lon"), airspeed_mps=V, heading_rad=psi,
                          course_rad=np.arctan2(ve, vn), ground_speed_mps=np.hypot(vn, ve), wind_north_mps=wn,
                          wind_east_mps=we, thrust_N=cat("thrust"), pitch_rad=cat("pitch"), roll_rad=cat("roll"),
                          power_induced_W=cat("p_induced"), power_parasite_W=cat("p_parasite"),
                          power_profile_W=cat("p_profile"), altitude_m=cat("h"), climb_rate_mps=cat("vz"),
                          phase_index=np.concatenate([np.full(o["t"].size, PHASES.index(n))
                                                      for n, o in zip(self.names, outs)]))
        energy = float(sum(o["energy_J"] for o in outs))
        duration = float(sum(o["duration_s"] for o in outs))
        cruise = self.nlp.cruise
        h_cruise = float(outs[cruise]["h"][0])
        route = m.distance_m(h_cruise)
        status, message = raw.status, f"IPOPT: {raw.ipopt_status}"
        miss = e_rel = float("nan")
        if status == "OK":
            miss, e_rel = self._resimulate(outs, traj, energy)
            rejected = resim_verdict(miss, e_rel, route, config.planner.checks, "the destination pad in 3-D")
            if rejected:
                status, message = "RESIM_MISS", rejected
            else:
                message = (f"full mission {mode}/{speed}: {energy / 1e6:.2f} MJ in {duration:.1f} s, cruise at "
                           f"{h_cruise:.1f} m; re-simulation miss {miss:.2f} m")
        phases = [{"name": n, "energy_MJ": float(o["energy_J"]) / 1e6, "duration_s": float(o["duration_s"])}
                  for n, o in zip(self.names, outs)]
        summary = Summary(energy_MJ=energy / 1e6, duration_s=duration, distance_nm=route / geodesy.METERS_PER_NM,
                          max_power_kW=float(np.max(traj.power_W)) / 1e3, solver_status=status,
                          iterations=raw.iterations, solve_time_ms=raw.solve_time_s * 1e3, resim_miss_m=miss,
                          resim_energy_rel=e_rel)
        surface = pad_report(self.request.mission, self.config, traj, self.start is not None)
        mission_summary = {"profile": "full", "mission_energy_MJ": energy / 1e6, "cruise_altitude_m": h_cruise,
                           "cruise_energy_MJ": float(outs[cruise]["energy_J"]) / 1e6, "phases": phases, **surface}
        details = {"raw": raw, "structure": self.key, "mission_summary": mission_summary, "phase_outputs": outs,
                   "plan_time_ms": (time.perf_counter() - self.request.started_s) * 1e3,
                   "ipopt_status": raw.ipopt_status, "start": attempt.start, "build_time_s": self.nlp.build_time_s,
                   # every level the climb, the cruise and the descent were interpolated from
                   "wind_levels_used_m": sorted({z for f in self.at.values() for z in f.levels_used_m()}),
                   **surface}
        return PlanResult(status=status, message=message, mode=mode, speed=speed, wind_source=self.field.describe(),
                          summary=summary, trajectory=traj, request_id=m.request_id,
                          ground_track_distance_m=track_length_m(traj.lat_rad, traj.lon_rad, h_cruise), details=details)

    def _resimulate(self, outs, traj: Trajectory, energy_J: float) -> tuple[float, float]:
        """(3-D miss at the destination pad m, relative energy difference) of the independent re-simulation:
        a gridded field flown as the pure-SX crop of its own spline where the mission goes (a 201 x 201 grid
        through CasADi's MX bspline made the re-simulation 14.6 s), as the cruise profile does."""
        m = self.request.mission
        flown, template = self.fields, self.field
        if isinstance(self.field, GridWind):
            t_s = traj.t_s
            leaves = [g for f in flown for g in (f.fields if isinstance(f, HeightBlend) else (f,))]
            crops = {id(f): grid_crop(f, traj.lat_rad, traj.lon_rad, float(t_s[0]), float(t_s[-1])) for f in leaves}
            if all(c is not None for c in crops.values()):
                flown = [f.replace_fields(lambda g: crops[id(g)]) if isinstance(f, HeightBlend) else crops[id(f)]
                         for f in flown]
                template = flown[self.nlp.cruise]
        o0 = outs[0]
        v0 = [o0["van"][0], o0["vae"][0], o0["vz"][0]]
        yf = self.profile.resimulator(self.key, self.nlp, template).run(
            outs, flown, [m.origin_lat, m.origin_lon, self.h_first, *v0, 0.0])
        horiz = float(geodesy.distance_m(yf[0], yf[1], m.destination_lat, m.destination_lon, self.h_d))
        return math.hypot(horiz, yf[2] - self.h_d), (yf[6] * 1e6 - energy_J) / energy_J


def _duration_s(nlp: MissionNlp, raw) -> float:
    """The mission's duration (s) of a solution: the phases' t_ref z."""
    t_refs = raw.p[len(P):len(P) + len(nlp.names)]
    return float(sum(t_refs[k] * raw.w[ph.offset + ph.tr.z_index] for k, ph in enumerate(nlp.phases)))


def candidate_rank(attempt: Attempt, result: PlanResult, surfaces: bool = True) -> tuple:
    """The order of cruise-altitude candidates (the largest wins): a converged solve before one that did not,
    then - with the surfaces on (``full_mission.surfaces``) - one whose plan keeps above every pad's surface
    before one whose cruise flies under a surface's top (:func:`.pads.below_surface`: it is no plan), then the
    cheaper. Candidates that did not converge rank alike (the first stays)."""
    if not attempt.ok:
        return (False, False, 0.0)
    return (True, not (surfaces and _under_surface(attempt, result)), -float(attempt.context["energy_J"]))


def _under_surface(attempt: Attempt, result: PlanResult) -> bool:
    return attempt.ok and result.summary is not None and below_surface(result.details) is not None


def _candidate(band: tuple[float, float], attempt: Attempt, result: PlanResult, surfaces: bool) -> dict:
    """One cruise-altitude candidate of ``altitude: optimal``: the altitude flown (m MSL; a band's solved
    altitude), the band it was free in, its status before the battery's verdict, the mission energy (MJ; NaN
    when the solve did not converge), IPOPT's iterations and how the solve was started."""
    ms = result.details.get("mission_summary") or {}
    status = result.status
    if surfaces and _under_surface(attempt, result):
        status = "OBSTACLE_SURFACE"          # its cruise flies under a pad's surface (the plan's verdict)
    return {"altitude_m": float(ms.get("cruise_altitude_m", band[0] if band[0] == band[1] else math.nan)),
            "band_m": [float(band[0]), float(band[1])], "status": status,
            "energy_MJ": float(result.summary.energy_MJ) if attempt.ok and result.summary else math.nan,
            "iterations": int(attempt.raw.iterations), "start": attempt.start}


def heights_flown_m(config: Config, origin_elevation_m: float | None = None,
                    destination_elevation_m: float | None = None) -> tuple[float, float]:
    """(lowest, highest) height MSL (m) a full mission between pads at these elevations (None: 0 m) can fly,
    either altitude mode: the lower pad, and the top of ``altitude: optimal``'s band - or the fixed cruise
    altitude, or just above the vertical climb when the pads are high (:meth:`FullMissionProfile.bands`),
    whichever is higher. What ``plan --wind FILE --profile full`` reads a forecast's levels over."""
    fm = config.planner.full_mission
    pads = (float(origin_elevation_m or 0.0), float(destination_elevation_m or 0.0))
    return min(pads), max(fm.max_cruise_altitude_m, config.aircraft.cruise_altitude_m,
                          max(pads) + fm.vertical_climb_height_m + 1.0)


def _elevations(mission) -> tuple[float, float]:
    return (float(getattr(mission, "origin_elevation_m", None) or 0.0),
            float(getattr(mission, "destination_elevation_m", None) or 0.0))


def _ends(mission) -> tuple:
    return (mission.origin_lat, mission.origin_lon, mission.destination_lat, mission.destination_lon)


def _shift_m(ends, mission) -> float:
    """The larger distance (m) between the end points ``ends`` (rad: lat_o, lon_o, lat_d, lon_d) and a mission's."""
    return max(float(geodesy.distance_m(ends[0], ends[1], mission.origin_lat, mission.origin_lon)),
               float(geodesy.distance_m(ends[2], ends[3], mission.destination_lat, mission.destination_lon)))


def _route_wind(mission, field: WindField) -> np.ndarray:
    """(W_N, W_E) in m/s at the origin, the midpoint and the destination at departure: what
    full_mission.warm_from_last compares with the last solution's."""
    lat, lon = geodesy.intermediate_point(mission.origin_lat, mission.origin_lon, mission.destination_lat,
                                          mission.destination_lon, np.array([0.0, 0.5, 1.0]))
    return np.asarray(field.wind_mps(lat, lon, mission.departure_time_s), float)
