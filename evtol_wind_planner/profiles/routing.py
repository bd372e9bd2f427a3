"""Keep-out zones for every profile: the ways around them, the one candidate loop, the one airspace verdict.

:meth:`Router.plan` - a mission's view of the zones (:class:`~evtol_wind_planner.airspace.MissionAirspace`:
the zones in the cruise band, active in the plausible window, inside the reachable corridor); an end point
inside an active zone, or a great circle through one for the modes that fly it, is AIRSPACE_CONFLICT before
any solve. A request the profile routes (``wind_optimal``; ``profile: full`` at a fixed altitude) is solved
once per candidate way around the zones (:mod:`evtol_wind_planner.detours`: the fastest ones by a
wind-triangle flight) with one row per zone slot at every collocation point; a plan whose verdict finds a zone
entered between the samples is re-solved warm with that zone's margin grown by twice the depth and
``airspace.margin_m``, up to ``airspace.max_tightenings`` times; the cheapest plan that enters no zone wins,
with every candidate in ``details["airspace_candidates"]``. Anything else is planned without zones and
checked.

:meth:`Router.verdict` - an OK plan whose track (the profile's: the cruise's dense re-simulation in 2-D, the
full mission's samples in 3-D, each zone at the samples inside its band and window) enters an active zone
becomes AIRSPACE_VIOLATION naming the zone and the depth; ``details`` gain ``zones_considered``,
``min_zone_clearance_m``, ``closest_zone`` and ``airspace_violations``.
"""

from __future__ import annotations

import dataclasses
import time

from ..airspace import Airspace, MissionAirspace
from ..baseline import fly_great_circle
from ..config import Config
from ..detours import ranked_candidates
from ..result import PlanResult
from . import Profile, Request, Route
from .windowing import WindowPolicy

__all__ = ["Router", "zone_violation"]


class Router:
    """``config.planner.airspace`` applied to a profile's plans."""

    def __init__(self, config: Config, windows: WindowPolicy):
        self.config = config
        self.acfg = config.planner.airspace
        self.windows = windows

    def frame(self, profile: Profile, request: Request, airspace: Airspace, yardstick: PlanResult) -> MissionAirspace:
        """The zones as the request's mission sees them at the cruise altitude (module docstring)."""
        acfg, m = self.acfg, request.mission
        t0 = m.departure_time_s
        duration = profile.plausible_duration_s(request, yardstick)
        field = request.field.at_altitude(self.config.aircraft.cruise_altitude_m)
        return MissionAirspace(airspace, m, self.config.aircraft.cruise_altitude_m,
                               (t0, t0 + acfg.plausible_duration_factor * duration), acfg.margin_m, acfg.smoothing_m,
                               acfg.max_detour_factor,
                               max_ground_speed_mps=profile.max_ground_speed_mps(request) + field.max_speed_mps())

    # -- the plan ----------------------------------------------------------------------------------------
    def plan(self, profile: Profile, request: Request, airspace: Airspace) -> PlanResult:
        """A plan that enters no active zone, or a failure naming the zone (module docstring)."""
        acfg, m = self.acfg, request.mission
        field = request.field.at_altitude(self.config.aircraft.cruise_altitude_m)
        yardstick = fly_great_circle(m, field, self.config, "fixed")
        frame = self.frame(profile, request, airspace, yardstick)
        fail = lambda status, msg, **d: PlanResult.failure(  # noqa: E731
            status, msg, request.mode, request.speed, field.describe(), m.request_id,
            zones_considered=len(frame.zones), **d)
        conflict = self._conflict(profile, request, frame, yardstick)
        if conflict is not None:
            return fail("AIRSPACE_CONFLICT", *conflict[:1], **conflict[1])
        if not profile.routes_around_zones(request) or not frame.zones:
            return self.verdict(profile, request, profile.plan(request), frame, airspace)
        slots = frame.slots()
        if max(slots) > acfg.max_slots:
            return fail("INVALID_MISSION", f"airspace: {slots[0]} circle / {slots[1]} polygon-piece slots near the "
                                           f"route exceed airspace.max_slots {acfg.max_slots}")
        V = m.airspeed_mps or self.config.aircraft.cruise_airspeed_mps
        ranked = ranked_candidates(frame, field, m.departure_time_s, V, acfg.guess_clearance_m, acfg.max_candidates,
                                   acfg.max_sided_zones, acfg.candidate_window)
        if ranked is None:
            return fail("AIRSPACE_CONFLICT", f"no way around the zones {[z.name for z in frame.zones]} "
                                             f"(origin or destination enclosed)")
        routed = frozenset({name for name, *_ in frame.parts()[0]} | {name for name, _ in frame.parts()[1]})
        results, table = [], []
        for cand, flight, row, skip in ranked:
            if skip:
                table.append({**row, "status": "SKIPPED", "energy_MJ": float("nan")})
                continue
            r = self._around(profile, request, Route(cand, flight, frame, slots), field, yardstick, airspace, routed)
            results.append(r)
            table.append({**row, "status": r.status,
                          "energy_MJ": float(r.summary.energy_MJ) if r.summary else float("nan")})
        if not results:   # every candidate's wind-triangle flight failed: none was worth a solve
            why = "; ".join(f"{c['label']}: {c.get('reason') or 'no wind-triangle flight'}" for c in table)
            return fail("WIND_INFEASIBLE", f"no way around the zones can be flown in this wind ({why})",
                        airspace_candidates=table)
        best = profile.best_candidate(results)
        details = {**best.details, "airspace_candidates": table,
                   "plan_time_ms": (time.perf_counter() - request.started_s) * 1e3}
        return dataclasses.replace(best, details=details)

    def _conflict(self, profile: Profile, request: Request, frame: MissionAirspace, yardstick: PlanResult):
        """(message, details) of an AIRSPACE_CONFLICT known before any solve, else None: an end point inside a
        zone active when it is flown, or the great circle through one for a mode that flies it."""
        m = request.mission
        duration = (yardstick.summary.duration_s if yardstick.summary else
                    m.distance_m(self.config.aircraft.cruise_altitude_m)
                    / (m.airspeed_mps or self.config.aircraft.cruise_airspeed_mps))
        t0 = m.departure_time_s
        # each end point at the time it is flown: the departure, and the great circle's arrival (an estimate)
        for label, la, lo, t_end in (("origin", m.origin_lat, m.origin_lon, t0),
                                     ("destination", m.destination_lat, m.destination_lon, t0 + duration)):
            chk = frame.check_track([la, la], [lo, lo], [t_end, t_end])
            if not chk.ok:
                return (f"the {label} lies inside active zone {chk.violations[0][0]!r} "
                        f"({chk.violations[0][1]:.1f} m from its edge)", {})
        if request.mode not in ("baseline", "great_circle"):
            return None
        field = request.field.at_altitude(self.config.aircraft.cruise_altitude_m)
        gc = yardstick if request.speed == "fixed" else fly_great_circle(m, field, self.config, request.speed)
        if gc.trajectory is None:
            return None
        tr = gc.trajectory
        chk = frame.check_track(tr.lat_rad, tr.lon_rad, tr.t_s, self.acfg.check_step_m)
        if chk.ok:
            return None
        name, depth = chk.violations[0]
        return (f"{request.mode} flies the great circle, which enters active zone {name!r} by {depth:.1f} m; no plan",
                {"min_zone_clearance_m": chk.min_clearance_m})

    def _around(self, profile: Profile, request: Request, route: Route, field, yardstick, airspace,
                routed: frozenset) -> PlanResult:
        """One way around the zones: solved, its window fitted, assembled and checked; re-solved with the
        margins of the zones it entered grown (module docstring)."""
        acfg = self.acfg
        plan = profile.prepare(request, route)
        # a gridded field: the window starts wide enough for the candidate's detour (same NLP, its size fixed)
        window = self.windows.for_path(field, request.mission, yardstick, route.flight["lat"], route.flight["lon"])
        extra, warm = {}, None
        for attempt in range(acfg.max_tightenings + 1):
            zone_p = route.frame.nlp_parameters(route.slots, extra or None)
            att = plan.solve(window, warm, zone_p)
            att, report = self.windows.fit(att, lambda w, a, zp=zone_p: plan.solve(w, a, zp))
            if att.window is not None and hasattr(att.window, "geometry"):
                window = (att.window.geometry.half_width, att.window.geometry.along_margin)
            r = self.windows.apply_report(plan.assemble(att), report)
            r = self.verdict(profile, request, r, route.frame, airspace, routed)
            # the zones the rows hold that the verdict found entered (a zone below the cruise, met in a climb,
            # is not in the rows: growing its margin would change nothing)
            held = [(n, d) for n, d in r.details.get("airspace_violations") or [] if n in routed]
            if not held or r.summary is None or attempt == acfg.max_tightenings:
                break
            for name, depth in held:
                # the path between samples cut into a zone: grow that zone's margin by twice the depth and
                # the margin, re-solve warm from the solution (the verdict stays the judge)
                extra[name] = extra.get(name, 0.0) + 2.0 * depth + acfg.margin_m
            warm = att
        if extra:
            r = dataclasses.replace(r, details={**r.details, "airspace_tightened_m": extra})
        return r

    # -- the verdict ---------------------------------------------------------------------------------------
    def verdict(self, profile: Profile, request: Request, result: PlanResult, frame: MissionAirspace,
                airspace: Airspace, routed: frozenset = frozenset()) -> PlanResult:
        """The airspace verdict (module docstring) on the profile's track of ``result``."""
        if result.trajectory is None:
            return dataclasses.replace(result, details={**result.details, "zones_considered": len(frame.zones)})
        lat, lon, t, altitude_m, considered = profile.airspace_track(request, result, frame)
        chk = frame.check_track(lat, lon, t, self.acfg.check_step_m, altitude_m=altitude_m)
        extra = {"zones_considered": considered, "min_zone_clearance_m": chk.min_clearance_m,
                 "closest_zone": chk.closest_zone, "airspace_violations": chk.violations}
        if result.ok and not chk.ok:
            name = chk.violations[0][0]
            return zone_violation(result, chk, extra, profile.violation_path,
                                  profile.violation_tail(result, name, routed, airspace))
        return dataclasses.replace(result, details={**result.details, **extra})


def zone_violation(result: PlanResult, chk, extra: dict, path: str, tail: str) -> PlanResult:
    """``result`` as AIRSPACE_VIOLATION: the deepest violation of ``chk`` named, ``extra`` in details."""
    name, depth = chk.violations[0]
    summary = dataclasses.replace(result.summary, solver_status="AIRSPACE_VIOLATION") if result.summary else None
    return dataclasses.replace(result, status="AIRSPACE_VIOLATION", summary=summary,
                               message=f"{path} enters active zone {name!r} by {depth:.1f} m; {tail}",
                               details={**result.details, **extra})
