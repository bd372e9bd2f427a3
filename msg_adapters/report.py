"""A :class:`~evtol_wind_planner.result.PlanResult` (a plan or a failure) -> diagnostic_msgs (``~/plan_report``).

Also the planner's ``/diagnostics`` entries from a :class:`~evtol_wind_planner.service.ServiceStatus`
(:func:`service_diagnostics`).

One DiagnosticStatus per request: ``level`` from :func:`report_level`: OK (status OK or OK_RETRIED without
warnings), WARN (SUPERSEDED, or an OK-class result with warnings: ``PlanResult.warnings``, attached with
``PlanResult.with_warning``, e.g. a stale wind field or a rejected last ``wind_field``) or ERROR (every other
status, with or without warnings, see :data:`evtol_wind_planner.result.STATUS_CODES`; among
them AIRSPACE_VIOLATION and AIRSPACE_CONFLICT, whose message names the zone); ``name``
``"<node>: plan"``; ``message`` ``"<STATUS>: <readable reason>"`` (each warning is named there as
``"; WARN <text>"``); ``hardware_id`` the node name; key-values :data:`REPORT_KEYS` (numbers with 17
significant digits; absent values as empty strings), among them ``warnings`` (their number),
``wind_rejected`` (why the last ``wind_field`` was rejected, empty when it was not), ``airspace_rejected``
(the same for the last ``airspace`` message) and the latency breakdown :data:`TIMING_KEYS`.
``wind_epochs_used_s`` / ``wind_levels_used_m`` (:data:`FORECAST_KEYS`) say which forecast epochs and
altitude levels a plan used; a flight outside a multi-epoch forecast's span comes as a warning
(``checks.outside_forecast: warn``) or as WIND_COVERAGE (``error``) from the core.
"""

from __future__ import annotations

import json
import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from std_msgs.msg import Header

from evtol_wind_planner.odds import ENSEMBLE_KEYS, report_values
from evtol_wind_planner.result import STATUS_CODES, TIMING_KEYS, PlanResult
from evtol_wind_planner.service import AircraftStatus, AirspaceStatus, ReplanStatus, ServiceStatus

from .errors import AdapterError
from .stamps import s_to_time

# keep-out zones (evtol_wind_planner.airspace): how many the plan considered, the closest approach to an active
# zone along the re-simulated path (m, negative inside), which zone that was, and every candidate way around
# as JSON [{label, status, path_length_m, energy_MJ}]; empty when the request had no airspace
AIRSPACE_KEYS = ("zones_considered", "min_zone_clearance_m", "closest_zone", "airspace_candidates")
# why the last `airspace` message was rejected when the worker took the request (service.py; empty otherwise)
AIRSPACE_REJECTED_KEY = "airspace_rejected"
# profile: full only (empty for the cruise; profiles/full.py / battery.py): the whole mission's energy, the cruise
# altitude flown (m MSL), the battery energy used and the reserve (kWh), the state of charge at landing, the least
# height above a pad's approach/departure surface (m; negative: below) and which pad (origin | destination), the
# courses flown out of the origin's pad and into the destination's at the surface's extent (deg true), the least
# distance inside a published sector (m; negative: outside; empty when no pad publishes a bearing) and its pad
MISSION_KEYS = ("mission_energy_MJ", "cruise_altitude_m", "battery_used_kWh", "reserve_kWh", "soc_at_landing",
                "min_surface_margin_m", "min_surface_pad", "departure_bearing_deg", "arrival_bearing_deg",
                "min_sector_margin_m", "min_sector_pad")
# profile: full, altitude: optimal only (empty otherwise): every cruise altitude tried, as JSON [{altitude_m,
# band_m, status, energy_MJ (null: not converged), iterations, start}] (profiles/full.py)
ALTITUDE_KEY = "altitude_candidates"
REPORT_KEYS = ("request_id", "status", "mode", "speed", "energy_MJ", "duration_s", "distance_nm", "max_power_kW",
               "solver_status", "iterations", "solve_time_ms", "resim_miss_m", "wind_source", "wind_age_s",
               "plan_time_ms", "queue_wait_ms", "publish_ms", "warnings", "wind_rejected", *AIRSPACE_KEYS,
               AIRSPACE_REJECTED_KEY, "wind_epochs_used_s", "wind_levels_used_m", "wind_window_widenings",
               *MISSION_KEYS, ALTITUDE_KEY, *ENSEMBLE_KEYS, "ensemble_candidates")
# an ensemble wind_field (issue 21, evtol_wind_planner.odds): the members the plan was flown in, its energy
# distribution (MJ; inf where members that cannot fly the track decide), the verdict's risk measure, and for
# ensemble_plan robust the candidates as JSON [{candidate, status, energy_mean_MJ, energy_p95_MJ, energy_max_MJ,
# members_failed}]; empty for a single field
# the forecast a plan used: its epochs (UNIX s) and altitude levels (m MSL), comma-separated ("" = none: an
# analytic or single-epoch/single-level field); wind_window_widenings: how often the route window the NLP
# sees was widened (gridded winds)
FORECAST_KEYS = ("wind_epochs_used_s", "wind_levels_used_m")
_TEXT_KEYS = ("request_id", "status", "mode", "speed", "solver_status", "wind_source", "wind_rejected",
              "closest_zone", "airspace_candidates", AIRSPACE_REJECTED_KEY, *FORECAST_KEYS, ALTITUDE_KEY,
              "min_surface_pad", "min_sector_pad", "ensemble_nominal", "ensemble_risk", "ensemble_plan", "ensemble_candidates")
_WARN = ("SUPERSEDED",)
# in flight (issue 19; service.py, inputs.py, replan.py, planner.py): why a re-plan was made (empty for a request),
# the planned arrival and, for RTA_INFEASIBLE, the feasible window (UNIX s), the age of the aircraft_state the
# plan started from when the worker took it (s; empty unless from the state), and why the last aircraft_state /
# battery_state stood rejected then (empty otherwise)
IN_FLIGHT_KEYS = ("replan_reason", "arrival_time_s", "earliest_arrival_s", "latest_arrival_s", "state_age_s",
                  "state_rejected", "battery_rejected")
REPORT_KEYS = (*REPORT_KEYS, *IN_FLIGHT_KEYS)
_TEXT_KEYS = (*_TEXT_KEYS, "replan_reason", "state_rejected", "battery_rejected")


def level_of(status: str) -> bytes:
    if status not in STATUS_CODES:
        raise AdapterError(f"status: {status!r} unknown; one of {sorted(STATUS_CODES)}")
    if status in ("OK", "OK_RETRIED"):
        return DiagnosticStatus.OK
    return DiagnosticStatus.WARN if status in _WARN else DiagnosticStatus.ERROR


def report_level(result: PlanResult) -> bytes:
    """The report's level: :func:`level_of` the status, raised from OK to WARN when warnings are attached."""
    level = level_of(result.status)
    return DiagnosticStatus.WARN if level == DiagnosticStatus.OK and result.warnings else level


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.17g}"
    return str(v)


def result_to_status(result: PlanResult, node_name: str) -> DiagnosticStatus:
    d = result.details
    values = {"request_id": result.request_id, "status": result.status, **result.summary_dict(),
              "wind_source": result.wind_source,
              **{k: result.details.get(k) for k in ("wind_age_s", "wind_rejected", *TIMING_KEYS, *AIRSPACE_KEYS[:3],
                                                    AIRSPACE_REJECTED_KEY)},
              "warnings": len(result.warnings),
              **{k: ",".join(f"{float(v):.17g}" for v in d.get(k) or ()) for k in FORECAST_KEYS},
              "wind_window_widenings": (d.get("wind_window") or {}).get("widenings")}
    finite = lambda v: (float(v) if math.isfinite(v) else None) if isinstance(v, float) else v  # noqa: E731
    for key in ("airspace_candidates", ALTITUDE_KEY):
        if key in result.details:
            values[key] = json.dumps([{k: finite(v) for k, v in c.items()} for c in result.details[key]])
    values.update({k: d.get(k) for k in IN_FLIGHT_KEYS})
    values.update(report_values(result))
    if "ensemble_candidates" in values:
        values["ensemble_candidates"] = json.dumps(values["ensemble_candidates"])
    return DiagnosticStatus(level=report_level(result), name=f"{node_name}: plan",
                            message=f"{result.status}: {result.message}", hardware_id=node_name,
                            values=[KeyValue(key=k, value=_fmt(values.get(k))) for k in REPORT_KEYS])


def report_array(statuses, stamp_s: float) -> DiagnosticArray:
    return DiagnosticArray(header=Header(stamp=s_to_time(stamp_s)), status=list(statuses))


def service_diagnostics(s: ServiceStatus, node_name: str) -> list[DiagnosticStatus]:
    """The planner's /diagnostics entries: ``"<node>: planner"`` (lifecycle state, queue, counters, the
    last plan; level OK when active, else WARN), ``"<node>: wind field"`` (source, age, rejections; WARN
    when stale, ERROR after a rejected cloud) and, when the status has one, ``"<node>: airspace"``
    (:func:`airspace_diagnostic`)."""
    kv = lambda k, v: KeyValue(key=k, value=str(v))  # noqa: E731
    last, p = s.last, s.params
    planner = DiagnosticStatus(
        level=DiagnosticStatus.OK if s.state == "active" else DiagnosticStatus.WARN, name=f"{node_name}: planner",
        hardware_id=node_name, message=f"{s.state}; {s.queue_length} queued",
        values=[kv("lifecycle state", s.state), kv("mode", p["mode"]), kv("speed", p["speed"]),
                kv("queue length", s.queue_length), kv("queue size", p["queue_size"]),
                kv("requests received", s.received), kv("plans OK", s.ok), kv("requests failed", s.failed),
                kv("last status", last.status if last else ""),
                kv("last energy (MJ)", f"{last.summary.energy_MJ:.3f}" if last and last.summary else ""),
                kv("last solve time (ms)", f"{last.summary.solve_time_ms:.1f}" if last and last.summary else "")])
    age = s.wind_age_s
    since = s.now_s - s.wind_received_s if s.wind_from_topic else None
    text = "from wind_field" if s.wind_from_topic else "embedded default"
    if s.wind_stale:
        text += f"; stale wind: {age:.1f} s old (max_wind_age_s {p['max_wind_age_s']:g} s)"
    if s.wind_error:
        text = f"{s.wind_error}; keeping the previous field ({text})"
    wind = DiagnosticStatus(
        level=(DiagnosticStatus.ERROR if s.wind_error else
               DiagnosticStatus.WARN if s.wind_stale else DiagnosticStatus.OK),
        name=f"{node_name}: wind field", hardware_id=node_name, message=text,
        values=[kv("wind source", s.wind.describe()), kv("from topic", s.wind_from_topic),
                kv("wind age (s)", f"{age:.1f}" if age is not None else ""),
                kv("received (s ago)", f"{since:.1f}" if since is not None else ""),
                kv("clouds rejected", s.winds_rejected)])
    return [planner, wind] + ([airspace_diagnostic(s.airspace, node_name)] if s.airspace is not None else []) + \
        ([aircraft_diagnostic(s.aircraft, s.replan, p, s.now_s, node_name)] if s.aircraft is not None else [])


def airspace_diagnostic(a: AirspaceStatus, node_name: str) -> DiagnosticStatus:
    """``"<node>: airspace"``: the zones in force (count, their names, the file and the topic's share) and
    the last rejection; level ERROR while the last ``airspace`` message stands rejected, else OK."""
    kv = lambda k, v: KeyValue(key=k, value=str(v))  # noqa: E731
    text = a.describe()
    if a.error:
        text = f"last airspace message rejected: {a.error}; keeping {text}"
    return DiagnosticStatus(
        level=DiagnosticStatus.ERROR if a.error else DiagnosticStatus.OK, name=f"{node_name}: airspace",
        hardware_id=node_name, message=text,
        values=[kv("zones", len(a.zones)), kv("zone names", ", ".join(z.name for z in a.zones.zones)),
                kv("airspace_file", a.file), kv("file zones", a.file_zones), kv("topic zones", a.topic_zones),
                kv("from topic", a.from_topic), kv("rejected", a.rejected), kv("last rejection", a.last_rejection)])


def status_values(status: DiagnosticStatus) -> dict:
    """The key-values of a report as a dict (numbers parsed as float where they are numbers)."""
    out = {}
    for kv in status.values:
        try:
            out[kv.key] = float(kv.value) if kv.key not in _TEXT_KEYS and kv.value != "" else kv.value
        except ValueError:
            out[kv.key] = kv.value
    return out


def aircraft_diagnostic(a: AircraftStatus, r: ReplanStatus | None, params: dict, now_s: float,
                        node_name: str) -> DiagnosticStatus:
    """``"<node>: aircraft state"``: the latest aircraft_state (age, position), the battery's charge, the
    rejections, the re-plan policy (active mission, re-plans, the last reason); level ERROR while the last
    aircraft_state or battery_state stands rejected, WARN while the latest state is older than
    ``max_state_age_s`` or the charge is unknown (NaN), else OK."""
    kv = lambda k, v: KeyValue(key=k, value=str(v))  # noqa: E731
    limit, age, s = params.get("max_state_age_s", 0.0), a.age_s(now_s), a.state
    stale = s is not None and limit > 0 and age > limit
    text = "no aircraft_state received" if s is None else \
        (f"state {age:.2f} s old{' (stale)' if stale else ''} at ({math.degrees(s.lat_rad):.6f}, "
         f"{math.degrees(s.lon_rad):.6f}) deg, {s.altitude_m:.1f} m MSL; {a.describe_charge()}")
    if a.battery_error:
        text = f"last battery_state rejected: {a.battery_error}; {text}"
    if a.error:
        text = f"last aircraft_state rejected: {a.error}; {text}"
    level = (DiagnosticStatus.ERROR if a.error or a.battery_error else
             DiagnosticStatus.WARN if stale or a.soc_unknown else DiagnosticStatus.OK)
    pos = "" if s is None else f"{math.degrees(s.lat_rad):.7f}, {math.degrees(s.lon_rad):.7f}, {s.altitude_m:.2f}"
    return DiagnosticStatus(
        level=level, name=f"{node_name}: aircraft state", hardware_id=node_name, message=text,
        values=[kv("states received", a.received), kv("states rejected", a.rejected),
                kv("last state rejection", a.last_rejection), kv("state age (s)", f"{age:.3f}" if s else ""),
                kv("state time (s)", f"{s.time_s:.3f}" if s else ""), kv("position (lat, lon deg, alt m)", pos),
                kv("batteries received", a.batteries), kv("batteries rejected", a.batteries_rejected),
                kv("last battery rejection", a.battery_last_rejection),
                kv("state of charge", "" if a.charge() is None else f"{a.charge():g}"),
                kv("replan", params.get("replan", "off")), kv("active mission", r.active if r else ""),
                kv("replans", r.replans if r else 0), kv("last replan reason", r.last_reason if r else "")])
