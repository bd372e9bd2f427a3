"""The one entry point of the core: ``Planner(config).plan(mission, wind, mode, speed, ...) -> PlanResult``.

A plan is, for every profile: the checks of the request (:mod:`.checks`; explicit failure results, never
exceptions) -> the wind at the cruise altitude -> the profile's plan (:mod:`.profiles`: ``cruise``, the
paper's problem, or ``full``, vertiport to vertiport), through the keep-out zones when there are any
(:class:`.profiles.routing.Router`) -> the forecast's span -> the battery's verdict (:mod:`.battery`).
An ensemble forecast (:mod:`.odds`) is planned in its nominal field (or in each robust candidate: each a
plan of one field, through ``plan``, its battery verdict deferred) -> the plan flown in every member -> the
battery's verdict on the risk measure. Every loop around a solve (window widening, zone candidates, margin
tightening) is written once in :mod:`.profiles` and serves both profiles.

Not thread-safe by design: one Planner (one CasADi solver thread) per process.
"""

from __future__ import annotations

import dataclasses
import math
import time

from . import battery as battery_mod
from .airspace import Airspace
from .checks import forecast_span, request_failure, route_wind_max, start_failure
from .config import BatteryConfig, Config, load_config
from .ensemble import EnsembleWind
from .mission import PROFILES, Mission
from .odds import plan_ensemble
from .profiles import Profile, Request
from .profiles.cruise import CruiseProfile
from .profiles.full import FullMissionProfile
from .profiles.routing import Router
from .profiles.windowing import WindowPolicy
from .result import PlanResult
from .times import iso_utc
from .wind import WindField

__all__ = ["Planner"]


class Planner:
    """Plans missions with a configuration; builds each NLP once, on first use, and keeps it."""

    def __init__(self, config: Config | None = None):
        self.config = config or load_config()
        windows = WindowPolicy(self.config)
        self.profiles: dict[str, Profile] = {"cruise": CruiseProfile(self.config, windows),
                                             "full": FullMissionProfile(self.config, windows)}
        self.router = Router(self.config, windows)

    def nlp_count(self) -> int:
        """NLPs built so far, over every profile (each built once per structure)."""
        return sum(p.nlp_count() for p in self.profiles.values())

    def plan(self, mission: Mission, wind: WindField, mode: str = "wind_optimal", speed: str = "fixed",
             warm_start: PlanResult | None = None, max_wall_time_s: float | None = None,
             airspace: Airspace | None = None, profile: str = "cruise", altitude: str | None = None,
             battery: BatteryConfig | None = None,
             ensemble=None) -> PlanResult:
        """Plan ``mission`` in ``wind``.

        ``mode`` wind_optimal | great_circle | baseline (cruise only); ``speed`` fixed | free; ``warm_start`` a
        previous plan of the same NLP structure to start from; ``max_wall_time_s`` IPOPT's wall-time limit (a
        TIMEOUT result); ``airspace`` keep-out zones (None: as if there were none; see
        :mod:`.profiles.routing`); ``profile`` cruise | full; ``altitude`` fixed | optimal (full only; None:
        ``full_mission.altitude``); ``battery`` the battery to check the plan against (full: the configured
        one when None; cruise: no check when None). A multi-level forecast is flown at each height's level
        (the cruise at the cruise altitude).

        An :class:`~.ensemble.EnsembleWind` ``wind`` (issue 21, :mod:`.odds`): the same request is planned in its
        nominal field (``ensemble.plan: robust``: in the mean and in every member), the plan flown in every member
        and the battery's verdict taken on the risk measure; ``ensemble`` overrides planner.yaml's choices (a
        mapping of ``nominal``, ``risk``, ``plan``, or an EnsembleConfig)."""
        if isinstance(wind, EnsembleWind):   # each candidate is planned here in one field, the verdict deferred
            return plan_ensemble(self, wind, {k: v for k, v in locals().items() if k not in ("self", "wind")})
        started = time.perf_counter()
        prof = self.profiles.get(profile)
        if prof is None:
            return PlanResult.failure("INVALID_MISSION", f"profile: {profile!r} unknown; choose one of "
                                      f"{list(PROFILES)}", mode, speed, wind.describe(), mission.request_id)
        h = self.config.aircraft.cruise_altitude_m
        field = wind.at_altitude(h)
        asked = speed
        if mission.arrival_window_s is not None and speed == "fixed" and mode != "baseline":
            speed = "free"            # a required time of arrival is met with the airspeed free within its limits
        request = Request(mission, wind, mode, speed, warm_start, max_wall_time_s, altitude, started)
        failure = (request_failure(mission, field, mode, speed, self.config)
                   or start_failure(mission, wind, prof.name, self.config) or prof.check(request))
        if failure is not None:
            return failure
        result = self._plan(prof, request, airspace)
        result = forecast_span(result, field, self.config)
        result = self._battery(_levels_note(result, wind, h), prof, _with_state(battery, mission, self.config))
        if asked != speed:
            result = result.with_warning("speed: fixed became free - a required time of arrival is met with the "
                                         "airspeed free within the limits")
        return self._arrival(result, prof, request, airspace, _with_state(battery, mission, self.config))

    def _plan(self, prof: Profile, request: Request, airspace: Airspace | None) -> PlanResult:
        """The profile's plan, around the zones when there are any."""
        if airspace is not None and len(airspace) > 0:
            return self.router.plan(prof, request, airspace)
        result = prof.plan(request)
        if airspace is not None:   # an empty set (the node's default): nothing was considered
            result = dataclasses.replace(result, details={**result.details, "zones_considered": 0})
        return result

    # -- in flight: the start state, the required time of arrival -------------------------------------------
    def _arrival(self, result: PlanResult, prof: Profile, request: Request, airspace, battery) -> PlanResult:
        """The arrival time and the start state in the details; a plan that found no way into its arrival
        window becomes RTA_INFEASIBLE naming the feasible window (computed only then: it costs solves)."""
        m = request.mission
        extra = {"arrival_time_s": float(result.trajectory.t_s[-1]) if result.trajectory is not None else None,
                 "start_state": m.start.as_dict() if m.start is not None else None}
        if m.arrival_window_s is None:
            return dataclasses.replace(result, details={**result.details, **extra})
        extra["arrival_window_s"] = list(m.arrival_window_s)
        if result.ok or result.status not in ("INFEASIBLE", "MAX_ITERATIONS", "SOLVER_ERROR", "RESIM_MISS"):
            return dataclasses.replace(result, details={**result.details, **extra})
        window = self._feasible_arrival(prof, request, airspace, battery)
        window.pop("optimal_plan")
        extra.update(window)
        earliest, latest = window["earliest_arrival_s"], window["latest_arrival_s"]
        lo, hi = m.arrival_window_s
        if math.isfinite(earliest) and (hi < earliest or not math.isfinite(latest) or lo > latest):
            bound = "none: the battery and its reserve fly no arrival" if not math.isfinite(latest) else \
                f"{iso_utc(earliest)} .. {iso_utc(latest)}"
            return PlanResult.failure(
                "RTA_INFEASIBLE", f"no plan arrives within [{iso_utc(lo)}, {iso_utc(hi)}]: the feasible window is "
                f"{bound} (the latest bound by {window['latest_bound']})", result.mode, result.speed,
                result.wind_source, result.request_id, **{**result.details, **extra})
        return dataclasses.replace(result, details={**result.details, **extra})

    def feasible_arrival(self, mission: Mission, wind: WindField, mode: str = "wind_optimal", profile: str = "cruise",
                         airspace: Airspace | None = None, altitude: str | None = None,
                         battery: BatteryConfig | None = None, max_wall_time_s: float | None = None) -> dict:
        """The arrival window a mission can be flown in: ``earliest_arrival_s`` - the fastest plan within
        ``limits.max_airspeed_mps`` and P_max (the mission's problem with its flight time weighted in the
        objective, ``arrival.time_weight``) -, ``latest_arrival_s`` - the slowest the limits allow: flown at
        ``limits.min_airspeed_mps`` (into a stronger wind the airspeed that still makes
        ``arrival.min_ground_speed_mps``), or earlier where the battery and its reserve run out (the battery
        given; the profile's default; a start state's charge) -, ``latest_bound`` (``min_airspeed`` |
        ``battery``), ``optimal_arrival_s`` (the energy-optimal free plan's) and ``optimal_plan`` (that plan).
        UNIX s; NaN where a bound cannot be planned."""
        prof = self.profiles[profile]
        request = Request(dataclasses.replace(mission, arrival_window_s=None), wind, mode, "free", None,
                          max_wall_time_s, altitude, time.perf_counter())
        return self._feasible_arrival(prof, request, airspace, _with_state(battery, mission, self.config))

    def _feasible_arrival(self, prof: Profile, request: Request, airspace, battery: BatteryConfig | None) -> dict:
        cfg = self.config.planner.arrival
        m = dataclasses.replace(request.mission, arrival_window_s=None)
        free = dataclasses.replace(request, mission=m, speed="free", warm_start=None)
        t0 = m.departure_time_s
        arrival = lambda r: t0 + r.summary.duration_s if r.ok else float("nan")  # noqa: E731
        earliest = arrival(self._plan(prof, dataclasses.replace(free, time_weight=cfg.time_weight), airspace))
        field = request.field.at_altitude(self.config.aircraft.cruise_altitude_m)
        slowest = max(self.config.planner.limits.min_airspeed_mps, route_wind_max(m, field)[0] + cfg.min_ground_speed_mps)
        slow = self._plan(prof, dataclasses.replace(free, mission=dataclasses.replace(m, airspeed_mps=slowest),
                                                    speed="fixed"), airspace)
        best = self._plan(prof, free, airspace)
        out = {"earliest_arrival_s": earliest, "latest_arrival_s": arrival(slow), "latest_bound": "min_airspeed",
               "optimal_arrival_s": arrival(best), "optimal_plan": best}
        if battery is None and not prof.battery_by_default:
            return out
        usable_J = _usable_energy_J(self.config, battery, self.config.aircraft.cruise_altitude_m)
        if not best.ok or best.summary.energy_MJ * 1e6 > usable_J:     # no arrival time is within the battery
            out.update(latest_arrival_s=float("nan"), latest_bound="battery")
            return out
        if slow.ok and slow.summary.energy_MJ * 1e6 <= usable_J:
            return out
        # the energy grows as the arrival moves later than the optimum: regula falsi between the optimum and
        # the slowest flight for where it meets the battery, each step warm from the nearest plan before it
        (t_ok, e_ok, near), t_bad = (out["optimal_arrival_s"], best.summary.energy_MJ * 1e6, best), \
            (out["latest_arrival_s"] if slow.ok else t0 + 3.0 * best.summary.duration_s)
        e_bad = slow.summary.energy_MJ * 1e6 if slow.ok else 2.0 * usable_J
        for _ in range(cfg.battery_bisections):
            t = t_ok + (usable_J - e_ok) / (e_bad - e_ok) * (t_bad - t_ok)
            t = min(max(t, t_ok + 0.02 * (t_bad - t_ok)), t_bad - 0.02 * (t_bad - t_ok))
            r = self._plan(prof, dataclasses.replace(free, mission=m.with_arrival(t), warm_start=near), airspace)
            if r.ok and r.summary.energy_MJ * 1e6 <= usable_J:
                t_ok, e_ok, near = t, r.summary.energy_MJ * 1e6, r
                if usable_J - e_ok < 1e-3 * usable_J:
                    break
            else:
                t_bad, e_bad = t, (r.summary.energy_MJ * 1e6 if r.summary else e_bad)
        out.update(latest_arrival_s=t_ok, latest_bound="battery")
        return out

    def _battery(self, result: PlanResult, prof: Profile, battery: BatteryConfig | None) -> PlanResult:
        """The battery's verdict (the profile's default battery when none is given); a full mission's
        assessment in its ``mission_summary`` whatever the status."""
        if battery is battery_mod.DEFERRED or (battery is None and not prof.battery_by_default):
            return result
        ms = result.details.get("mission_summary")
        h = ms["cruise_altitude_m"] if ms else None
        energy = result.summary.energy_MJ * 1e6 if result.summary else float("nan")
        result = battery_mod.apply(result, energy, self.config, battery, h)
        if ms is None or result.summary is None:
            return result
        a = result.details.get("battery") or battery_mod.assess(energy, self.config, battery, h)
        return dataclasses.replace(result, details={**result.details, "mission_summary": {**ms, **a.as_dict()}})


def _usable_energy_J(config: Config, battery: BatteryConfig | None, altitude_m: float) -> float:
    """The energy a plan may use (J): the usable energy at departure less the reserve."""
    a = battery_mod.assess(0.0, config, battery, altitude_m)
    return (a.available_kWh - a.reserve_kWh) * battery_mod.J_PER_KWH


def _with_state(battery: BatteryConfig | None, mission: Mission, config: Config) -> BatteryConfig | None:
    """The battery a plan in flight starts with: its state's charge (``soc``, or the configured initial
    charge less ``energy_used_J``); unchanged without a state or without a charge in it."""
    s = mission.start
    if s is None or (s.soc is None and s.energy_used_J is None):
        return battery
    b = battery or config.planner.battery
    soc = s.soc if s.soc is not None else b.initial_soc - s.energy_used_J / battery_mod.J_PER_KWH / b.usable_capacity_kWh
    return dataclasses.replace(b, initial_soc=float(soc))


def _levels_note(result: PlanResult, wind: WindField, h_default_m: float) -> PlanResult:
    """An OK plan whose cruise altitude (the plan's own, else ``h_default_m``) lies outside a multi-level
    forecast's levels carries a warning: the wind there is held at the nearest level."""
    levels = wind.levels_m
    if levels is None or not len(levels) or not result.ok:
        return result
    h = result.details.get("mission_summary", {}).get("cruise_altitude_m", h_default_m)
    if levels[0] - 1e-6 <= h <= levels[-1] + 1e-6:
        return result
    return result.with_warning(f"the cruise altitude {h:g} m lies outside the forecast's levels ({levels[0]:g} .. "
                               f"{levels[-1]:g} m MSL): the wind is held at the nearest level")
