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

__all__ = ["request_failure", "start_failure", "route_wind_max", "forecast_span"]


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
    w_max, lat_k, lon_k = route_wind_max(mission, wind)
    if w_max >= v_bound:
        return fail("WIND_INFEASIBLE", f"wind speed {w_max:.1f} m/s at ({math.degrees(lat_k):.4f}, "
                                       f"{math.degrees(lon_k):.4f}) deg on the route is at or above the "
                                       f"airspeed bound {v_bound:.1f} m/s: the mission is infeasible")
    if speed == "fixed" and mission.airspeed_mps is not None and not (
            lim.min_airspeed_mps <= mission.airspeed_mps <= lim.max_airspeed_mps):
        return fail("INVALID_MISSION", f"airspeed_mps: {mission.airspeed_mps!r} outside "
                                       f"[{lim.min_airspeed_mps}, {lim.max_airspeed_mps}] m/s")
    return None


def route_wind_max(mission: Mission, wind: WindField) -> tuple[float, float, float]:
    """(the strongest wind m/s on the great circle at departure, its lat, lon rad): a field may be strong far
    away from the route, so the route's own samples."""
    _, lat, lon, _ = geodesic_samples(mission, 33)
    wn, we = wind.wind_mps(lat, lon, mission.departure_time_s)
    speed_w = np.hypot(wn, we)
    k = int(np.argmax(speed_w))
    return float(speed_w[k]), float(lat[k]), float(lon[k])


def start_failure(mission: Mission, wind: WindField, profile: str, config: Config) -> PlanResult | None:
    """A failure result if an in-flight request cannot be planned, else None: a start state
    (:class:`~evtol_wind_planner.mission.StartState`) with a value that is not a finite number, without a
    horizontal velocity (airspeed and heading, or the ground velocity), outside the envelope (its airspeed in
    the wind at its point outside the limits - ``profile: full`` may hover, from 0 m/s -, its climb rate beyond
    the full mission's, below the destination pad), a state of charge outside [0, 1]; an arrival window that
    closes before the departure. ``wind``: the field as given (the state's own height is taken)."""
    fail = lambda msg: PlanResult.failure("INVALID_MISSION", msg, "", "", wind.describe(),  # noqa: E731
                                          mission.request_id)
    window = mission.arrival_window_s
    if window is not None and window[1] <= mission.departure_time_s:
        return fail(f"arrival_window_s: the latest arrival {iso_utc(window[1])} is not after the departure "
                    f"{iso_utc(mission.departure_time_s)}")
    s = mission.start
    if s is None:
        return None
    for name in ("lat_rad", "lon_rad", "altitude_m", "time_s", "climb_rate_mps", "airspeed_mps", "heading_rad",
                 "soc", "energy_used_J"):
        v = getattr(s, name)
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)):
            return fail(f"start state {name}: {v!r} is not a finite number")
    gv = s.ground_velocity_mps
    if gv is not None and (len(gv) != 2 or not all(math.isfinite(float(c)) for c in gv)):
        return fail(f"start state ground_velocity_mps: {gv!r} is not two finite numbers (north, east) m/s")
    if (s.airspeed_mps is None or s.heading_rad is None) and gv is None:
        return fail("start state: needs airspeed_mps and heading_rad, or ground_velocity_mps")
    if s.soc is not None and not 0.0 <= s.soc <= 1.0:
        return fail(f"start state soc: {s.soc!r} outside [0, 1]")
    if s.energy_used_J is not None and s.energy_used_J < 0:
        return fail(f"start state energy_used_J: {s.energy_used_J!r} is negative")
    lim, fm = config.planner.limits, config.planner.full_mission
    V = math.hypot(*s.air_velocity_mps(wind.at_altitude(s.altitude_m)))
    lo = 0.0 if profile == "full" else lim.min_airspeed_mps
    if not lo <= V <= lim.max_airspeed_mps:
        return fail(f"start state airspeed {V:.2f} m/s (in the wind at its point) outside [{lo:g}, "
                    f"{lim.max_airspeed_mps:g}] m/s")
    if profile == "full" and not -fm.max_descent_rate_mps <= s.climb_rate_mps <= fm.max_climb_rate_mps:
        return fail(f"start state climb_rate_mps: {s.climb_rate_mps!r} outside [{-fm.max_descent_rate_mps:g}, "
                    f"{fm.max_climb_rate_mps:g}] m/s")
    pad = float(mission.destination_elevation_m or 0.0)
    if s.altitude_m < pad - 1e-6:
        return fail(f"start state altitude_m: {s.altitude_m!r} below the destination pad ({pad:g} m MSL)")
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
