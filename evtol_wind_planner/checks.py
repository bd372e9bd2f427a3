"""What every plan is checked for, whatever its profile: before the solve (the request) and after it (the
forecast's span). Failures are results (:class:`~evtol_wind_planner.result.PlanResult`), never exceptions.

Before: a known mode and speed policy; a route within ``limits.min_route_length_m`` ..
``max_route_length_m``; both end points inside the wind field; no wind on the route at or above the
airspeed bound (``WIND_INFEASIBLE``); a requested fixed airspeed within the limits.

After: which epochs and levels the plan used (``details["wind_epochs_used_s"]``, ``wind_levels_used_m``); a
flight outside a multi-epoch forecast's time span is a warning or, with ``checks.outside_forecast: error``,
``WIND_COVERAGE``.
"""

from __future__ import annotations

import math

import numpy as np

from . import geodesy
from .baseline import geodesic_samples
from .config import Config
from .mission import MODES, SPEEDS, Mission
from .result import PlanResult
from .times import iso_utc
from .wind import WindField

__all__ = ["request_failure", "forecast_span"]


def request_failure(mission: Mission, wind: WindField, mode: str, speed: str, config: Config) -> PlanResult | None:
    """A failure result if the request cannot be planned (module docstring), else None. ``wind``: the field
    at the cruise altitude."""
    fail = lambda status, msg, **d: PlanResult.failure(status, msg, mode, speed, wind.describe(),  # noqa: E731
                                                       mission.request_id, **d)
    if mode not in MODES:
        return fail("INVALID_MISSION", f"mode: {mode!r} unknown; choose one of {list(MODES)}")
    if speed not in SPEEDS:
        return fail("INVALID_MISSION", f"speed: {speed!r} unknown; choose one of {list(SPEEDS)}")
    lim = config.planner.limits
    d = mission.distance_m(config.aircraft.cruise_altitude_m)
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
    V = mission.airspeed_mps or config.aircraft.cruise_airspeed_mps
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


def forecast_span(result: PlanResult, field: WindField, config: Config) -> PlanResult:
    """Which epochs and levels the plan used; a flight outside a multi-epoch forecast's time span is a
    warning or a WIND_COVERAGE failure (``checks.outside_forecast``). ``field``: the field at the cruise
    altitude (its epochs; its levels unless the result names the levels it flew)."""
    result.details.setdefault("wind_levels_used_m", list(field.levels_used_m()))   # the profile's, if it has
    #   flown several heights (profile: full)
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
    if config.planner.checks.outside_forecast == "error" and result.ok:
        return PlanResult.failure("WIND_COVERAGE", f"{why} (checks.outside_forecast: error)", result.mode,
                                  result.speed, result.wind_source, result.request_id, **result.details)
    if result.ok:
        return result.with_warning(f"{why}: the wind is held at the first/last epoch")
    return result
