"""A :class:`~evtol_wind_planner.result.PlanResult` (a plan or a failure) -> diagnostic_msgs (``~/plan_report``).

One DiagnosticStatus per request: ``level`` OK (status OK or OK_RETRIED), WARN (SUPERSEDED, or an OK plan
whose ``details["warnings"]`` is non-empty, e.g. made with a stale wind field) or ERROR (every other status, see :data:`evtol_wind_planner.result.STATUS_CODES`); ``name`` ``"<node>: plan"``;
``message`` ``"<STATUS>: <readable reason>"``; ``hardware_id`` the node name; key-values :data:`REPORT_KEYS`
(numbers with 17 significant digits; absent values as empty strings), among them the latency breakdown
:data:`TIMING_KEYS`.
"""

from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from std_msgs.msg import Header

from evtol_wind_planner.result import STATUS_CODES, PlanResult

from .errors import AdapterError
from .stamps import s_to_time

REPORT_KEYS = ("request_id", "status", "mode", "speed", "energy_MJ", "duration_s", "distance_nm", "max_power_kW",
               "solver_status", "iterations", "solve_time_ms", "resim_miss_m", "wind_source", "wind_age_s",
               "plan_time_ms", "queue_wait_ms", "publish_ms",
               # profile: full only (empty for the cruise): phases.py / battery.py
               "mission_energy_MJ", "cruise_altitude_m", "battery_used_kWh", "reserve_kWh", "soc_at_landing")
# where a request's latency went (ms), as far as the node can see it: waiting in the queue, the core's plan
# (checks, baseline, solve, re-simulation, assembly), converting and publishing the paths
TIMING_KEYS = ("plan_time_ms", "queue_wait_ms", "publish_ms")
_WARN = ("SUPERSEDED",)


def level_of(status: str) -> bytes:
    if status not in STATUS_CODES:
        raise AdapterError(f"status: {status!r} unknown; one of {sorted(STATUS_CODES)}")
    if status in ("OK", "OK_RETRIED"):
        return DiagnosticStatus.OK
    return DiagnosticStatus.WARN if status in _WARN else DiagnosticStatus.ERROR


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.17g}"
    return str(v)


def result_to_status(result: PlanResult, node_name: str) -> DiagnosticStatus:
    values = {"request_id": result.request_id, "status": result.status, **result.summary_dict(),
              "wind_source": result.wind_source,
              **{k: result.details.get(k) for k in ("wind_age_s", *TIMING_KEYS)}}
    level = level_of(result.status)
    if level == DiagnosticStatus.OK and result.details.get("warnings"):
        level = DiagnosticStatus.WARN      # e.g. a plan made with a stale wind field
    return DiagnosticStatus(level=level, name=f"{node_name}: plan",
                            message=f"{result.status}: {result.message}", hardware_id=node_name,
                            values=[KeyValue(key=k, value=_fmt(values.get(k))) for k in REPORT_KEYS])


def report_array(statuses, stamp_s: float) -> DiagnosticArray:
    return DiagnosticArray(header=Header(stamp=s_to_time(stamp_s)), status=list(statuses))


def status_values(status: DiagnosticStatus) -> dict:
    """The key-values of a report as a dict (numbers parsed as float where they are numbers)."""
    out = {}
    for kv in status.values:
        try:
            out[kv.key] = float(kv.value) if kv.key not in ("request_id", "status", "mode", "speed", "solver_status",
                                                            "wind_source") and kv.value != "" else kv.value
        except ValueError:
            out[kv.key] = kv.value
    return out
