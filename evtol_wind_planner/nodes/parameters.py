"""The planner node's parameters in one place: name, default, description, allowed values, and the reason a
value is refused. The node declares them (:func:`declare`), checks every change (:func:`check`) and hands
the values to the core's :class:`~evtol_wind_planner.service.PlanService`.

The name lists come from the core: ``mode`` from :data:`evtol_wind_planner.mission.OPTIMISATION_MODES`
(no node serves ``baseline``, the collocation's reference), ``speed`` from
:data:`~evtol_wind_planner.mission.SPEEDS`, ``profile`` from :data:`~evtol_wind_planner.mission.PROFILES`,
``default_wind`` from :data:`~evtol_wind_planner.wind.WIND_NAMES`.
To add a parameter, add one :class:`Param` to :data:`PARAMS`; ranges given as ``lo``/``hi`` appear both in
the ROS descriptor (``ros2 param describe``) and in the check.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

from evtol_wind_planner.airspace import Airspace, AirspaceError
from evtol_wind_planner.mission import MissionError
from evtol_wind_planner.vertiports import load_pads
from evtol_wind_planner.config import ConfigError, EnsembleConfig, load_aircraft, load_planner
from evtol_wind_planner.mission import OPTIMISATION_MODES, PROFILES, SPEEDS
from evtol_wind_planner.odds import ENSEMBLE_PLANS, RISKS
from evtol_wind_planner.replan import POLICIES as REPLAN_POLICIES
from evtol_wind_planner.wind import WIND_NAMES

__all__ = ["PLANNER_MODES", "SPEEDS", "DEFAULT_WINDS", "Param", "PARAMS", "spec", "check", "declare",
           "ParameterError"]

PLANNER_MODES = OPTIMISATION_MODES    # the collocation's modes; baseline is the planner's internal reference
DEFAULT_WINDS = WIND_NAMES


class ParameterError(ValueError):
    """A parameter value is refused; the message names the parameter, the value and what is allowed."""


@dataclass(frozen=True)
class Param:
    """One node parameter. ``lo``/``hi``: the inclusive descriptor range (int or float parameters);
    ``reason(value)``: why a value is refused (None: accepted)."""

    name: str
    default: object
    description: str
    reason: Callable[[object], str | None] = lambda v: None
    lo: float | None = None
    hi: float | None = None
    read_only: bool = False

    def descriptor(self) -> ParameterDescriptor:
        d = ParameterDescriptor(description=self.description, read_only=self.read_only)
        if self.lo is not None:
            if isinstance(self.default, int) and not isinstance(self.default, bool):
                d.integer_range = [IntegerRange(from_value=int(self.lo), to_value=int(self.hi), step=1)]
            else:
                d.floating_point_range = [FloatingPointRange(from_value=float(self.lo), to_value=float(self.hi))]
        return d


def _one_of(name: str, allowed: tuple) -> Callable:
    return lambda v: None if v in allowed else f"{name}: {v!r} unknown; one of {list(allowed)}"


def _int_in(name: str, lo: int, hi: int) -> Callable:
    return lambda v: None if lo <= v <= hi else f"{name}: {v!r} outside [{lo}, {hi}]"


def _limit_s(name: str, hi: float) -> Callable:
    """A time limit in [0, hi] s, 0 = no limit."""
    return lambda v: None if math.isfinite(v) and 0 <= v <= hi else \
        f"{name}: {v!r} must be in [0, {hi:.0f}] (0 = no limit)"


def _request_age(v):
    if not (math.isfinite(v) and v >= 0):
        return f"max_request_age_s: {v!r} must be >= 0 (0 = no limit)"
    return _limit_s("max_request_age_s", 86400.0)(v)


def _solve_limit(v):
    return None if math.isfinite(v) and 0 < v <= 3600 else f"solve_time_limit_s: {v!r} must be in (0, 3600]"


def _config_file(name: str, loader: Callable, error: type = ConfigError) -> Callable:
    """Empty, or a file that ``loader`` reads without raising ``error`` (whose message is the reason)."""
    def reason(v):
        if not v:
            return None
        try:
            loader(v)
        except error as e:
            return f"{name}: {e}"
        return None
    return reason


def _nominal(v):
    try:
        EnsembleConfig().with_choices(nominal=v)
    except ConfigError as e:
        return f"ensemble_nominal: {e}".replace("ensemble.nominal: value ", "")
    return None


YEAR_S = 31_536_000.0

PARAMS: tuple[Param, ...] = (
    Param("mode", "wind_optimal", f"planning mode: {' | '.join(PLANNER_MODES)}", _one_of("mode", PLANNER_MODES)),
    Param("speed", "fixed", "speed policy: fixed (V_cruise held) | free (airspeed optimised)",
          _one_of("speed", SPEEDS)),
    Param("profile", "cruise", "flight profile: cruise (the paper's top of climb to top of descent; pose z = cruise "
                               "altitude, unused) | full (vertiport to vertiport; z of the first and last poses = "
                               "the vertiports' elevations, m MSL)", _one_of("profile", PROFILES)),
    Param("default_wind", "calm", "embedded wind used until a wind_field message arrives: " + " | ".join(DEFAULT_WINDS),
          _one_of("default_wind", DEFAULT_WINDS)),
    Param("queue_size", 10, "bounded request queue; a request beyond it gets a QUEUE_OVERFLOW report",
          _int_in("queue_size", 1, 1000), 1, 1000),
    Param("max_request_age_s", 60.0, "a request that waited in the queue longer than this (s) gets a "
                                     "STALE_REQUEST report; 0 = no limit",
          _request_age, 0.0, 86400.0),
    Param("solve_time_limit_s", 30.0, "IPOPT wall-time limit per solve (s); hitting it is a TIMEOUT report",
          _solve_limit, 0.001, 3600.0),
    Param("max_departure_lag_s", 300.0, "a request whose departure time lies further in the past than this (s) "
                                        "gets a DEPARTURE_IN_PAST report; 0 = no limit",
          _limit_s("max_departure_lag_s", YEAR_S), 0.0, YEAR_S),
    Param("max_wind_age_s", 3600.0, "a plan made with a wind_field older than this (s; departure time minus its "
                                    "valid time, or time since it arrived when it has no stamp) is reported at "
                                    "level WARN 'stale wind'; 0 = no limit",
          _limit_s("max_wind_age_s", YEAR_S), 0.0, YEAR_S),
    Param("max_wind_grid_points", 40401, "a wind_field cloud whose horizontal grid has more than this many "
                                         "points (latitudes x longitudes, every epoch and level alike) is "
                                         "rejected; 40401 = 201 x 201 (HRRR's 3 km over 600 km)",
          _int_in("max_wind_grid_points", 4, 1_000_000), 4, 1_000_000),
    Param("max_wind_cloud_points", 969624, "a wind_field cloud with more points in all (height x width: every "
                                           "epoch and level) is rejected before it is unpacked; "
                                           "969624 = 201 x 201 x 24 epochs/levels",
          _int_in("max_wind_cloud_points", 4, 10_000_000), 4, 10_000_000),
    Param("planner_config", "", "path of the core's planner.yaml; empty = the installed config/ "
                                "(or $EVTOL_WIND_PLANNER_CONFIG_DIR); read at configure",
          _config_file("planner_config", load_planner)),
    Param("aircraft_config", "", "path of the core's aircraft.yaml; empty = the installed config/ "
                                 "(or $EVTOL_WIND_PLANNER_CONFIG_DIR); read at configure",
          _config_file("aircraft_config", load_aircraft)),
    Param("airspace_file", "", "keep-out zones: a GeoJSON FeatureCollection (README 'Airspace'); \"\" = none. "
                               "Read at configure and on every set (a file that does not load is refused with "
                               "the reason, the zones in force stay); planned with the airspace topic's zones "
                               "(the union)", _config_file("airspace_file", Airspace.load, AirspaceError)),
    Param("pads_file", "", "profile full: known vertiports' pads (FATO radius, surface, published bearing) as YAML "
                           "(evtol_wind_planner/vertiports.py, README 'Full mission'); \"\" = none. Read at "
                           "configure; a request's pose orientation (its bearing) wins over the file",
          _config_file("pads_file", load_pads, MissionError)),
    Param("ensemble_nominal", "mean", "an ensemble wind_field (a cloud with a member field): the field planned in - "
                                      "mean (the member mean) | control | a member index, e.g. \"3\" (issue 21)",
          _nominal),
    Param("ensemble_risk", "p95", "an ensemble wind_field: the battery's verdict on the members' mean | p95 (95 % "
                                  "value at risk) | worst energy", _one_of("ensemble_risk", RISKS)),
    Param("ensemble_plan", "nominal", "an ensemble wind_field: nominal (plan in ensemble_nominal) | robust (plan in "
                                      "the mean and in every member, keep the plan of lowest risk: N + 1 solves)",
          _one_of("ensemble_plan", ENSEMBLE_PLANS)),
    Param("autostart", True, "walk the lifecycle to active at start-up (configure + activate)", read_only=True),
)

# in flight (issue 19): the aircraft's state and the re-plan policy (evtol_wind_planner/inputs.py, replan.py)
IN_FLIGHT_PARAMS: tuple[Param, ...] = (
    Param("max_state_age_s", 2.0, "an aircraft_state or battery_state older than this (s; now minus its stamp) on "
                                  "arrival is rejected, and a plan from the aircraft's state whose latest state is "
                                  "older when the worker takes it is STATE_UNAVAILABLE; 0 = no limit",
          _limit_s("max_state_age_s", 3600.0), 0.0, 3600.0),
    Param("arrival_window_s", 0.0, "a mission_request's required time of arrival (its last pose's stamp) is met "
                                   "within +- this (s); 0 = exactly (the core's arrival.exact_within_s)",
          _limit_s("arrival_window_s", 86400.0), 0.0, 86400.0),
    Param("replan", "off", "re-plan policy: off | on_change (the active mission again from the aircraft's state "
                           "after a new wind_field or airspace, or when the aircraft leaves the plan)",
          _one_of("replan", REPLAN_POLICIES)),
    Param("replan_cross_track_m", 150.0, "replan on_change: the aircraft farther than this (m) off the published "
                                         "plan's track re-plans",
          lambda v: None if math.isfinite(v) and 0 < v <= 100_000 else
          f"replan_cross_track_m: {v!r} must be in (0, 100000]", 0.001, 100_000.0),
    Param("replan_along_track_s", 15.0, "replan on_change: the aircraft more than this (s) behind or ahead of the "
                                        "published plan re-plans",
          lambda v: None if math.isfinite(v) and 0 < v <= 3600 else
          f"replan_along_track_s: {v!r} must be in (0, 3600]", 0.001, 3600.0),
    Param("replan_min_interval_s", 5.0, "replan on_change: at most one re-plan per this many seconds",
          lambda v: None if math.isfinite(v) and 0 <= v <= 3600 else
          f"replan_min_interval_s: {v!r} must be in [0, 3600]", 0.0, 3600.0),
)
PARAMS = PARAMS + IN_FLIGHT_PARAMS
_BY_NAME = {p.name: p for p in PARAMS}


def spec(mode: str = "wind_optimal") -> dict[str, tuple[object, ParameterDescriptor]]:
    """name -> (default, descriptor); ``mode`` is the default of the ``mode`` parameter."""
    return {p.name: (mode if p.name == "mode" else p.default, p.descriptor()) for p in PARAMS}


def check(name: str, value) -> str | None:
    """The reason ``value`` is refused for parameter ``name`` (None: accepted, or not one of ours)."""
    p = _BY_NAME.get(name)
    return p.reason(value) if p is not None else None


def declare(node, mode: str = "wind_optimal") -> dict:
    """Declare every parameter on ``node`` (overrides from the command line / params file apply) and return
    name -> value; raises :class:`ParameterError` naming the first refused one."""
    values = {name: node.declare_parameter(name, default, desc).value for name, (default, desc) in spec(mode).items()}
    for name, v in values.items():
        reason = check(name, v)
        if reason:
            raise ParameterError(f"parameter {reason}")
    return values
