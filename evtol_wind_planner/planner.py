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
import time

from . import battery as battery_mod
from .airspace import Airspace
from .checks import forecast_span, request_failure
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
        request = Request(mission, wind, mode, speed, warm_start, max_wall_time_s, altitude, started)
        failure = request_failure(mission, field, mode, speed, self.config) or prof.check(request)
        if failure is not None:
            return failure
        if airspace is not None and len(airspace) > 0:
            result = self.router.plan(prof, request, airspace)
        else:
            result = prof.plan(request)
            if airspace is not None:   # an empty set (the node's default): nothing was considered
                result = dataclasses.replace(result, details={**result.details, "zones_considered": 0})
        result = forecast_span(result, field, self.config)
        return self._battery(_levels_note(result, wind, h), prof, battery)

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
