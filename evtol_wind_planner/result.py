"""The result of a plan: a status, a time series and a summary. Plain data, no solver objects.

A failed or rejected plan is a result too (``ok`` False, ``status`` one of :data:`STATUS_CODES`), so
callers report failures instead of catching exceptions from the solver.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace

import numpy as np

from . import geodesy

#: Every status a plan can end with, and what it means. The ROS report and the README list the same.
STATUS_CODES = {
    "OK": "converged; re-simulation within tolerance",
    "OK_RETRIED": "converged after the local-optimum guard re-solved from the great-circle solution",
    "INFEASIBLE": "IPOPT reports the problem locally infeasible (e.g. wind too strong for the airspeed bounds)",
    "MAX_ITERATIONS": "IPOPT stopped at its iteration limit; the last iterate is not a plan",
    "TIMEOUT": "the solve hit its wall-time limit; nothing is published",
    "SOLVER_ERROR": "IPOPT failed for another reason (restoration failure, evaluation error, ...)",
    "RESIM_MISS": "the independent re-simulation misses the destination, or its energy, by more than the tolerance",
    "INVALID_MISSION": "the mission is malformed or outside the configured limits",
    "WIND_INFEASIBLE": "the wind is at or above the airspeed bound somewhere on the route (an ensemble: more members "
                       "cannot fly the plan's track than ensemble.risk tolerates)",
    "INSUFFICIENT_ENERGY": "the plan's energy plus the configured reserve exceeds the battery's usable energy (an "
                           "ensemble: the energy of ensemble.risk over the members)",
    "WIND_COVERAGE": "an end point lies outside the wind grid, or (checks.outside_forecast: error) the flight "
                     "departs or arrives outside a multi-epoch forecast's time span",
    "AIRSPACE_VIOLATION": "the plan's path (cruise: its dense re-simulation; full: its samples in 3-D) enters an "
                          "active keep-out zone (zone and depth named); plan rejected",
    "OBSTACLE_SURFACE": "no whole-mission plan was found that keeps above a vertiport's approach or departure surface "
                        "(the message names the pad and how far below it the plan without the surfaces flies)",
    "RTA_INFEASIBLE": "no plan arrives within the required time of arrival: the report names the feasible window "
                      "(earliest_arrival_s, latest_arrival_s)",
    "AIRSPACE_CONFLICT": "the great circle (baseline, great_circle modes) crosses an active keep-out zone, or an end "
                         "point lies in one, or no way around exists; no plan",
    # set by the ROS shell (evtol_wind_planner.nodes), never by the core
    "QUEUE_OVERFLOW": "the planner node's request queue was full; the request was not planned",
    "STALE_REQUEST": "the request waited in the queue longer than max_request_age_s; not planned",
    "SUPERSEDED": "a newer request with the same request id replaced this one before it started",
    "INACTIVE": "the planner node is not active (lifecycle state unconfigured or inactive); not planned",
    "DEPARTURE_IN_PAST": "the request's departure time lies further in the past than max_departure_lag_s; not planned",
    "STATE_UNAVAILABLE": "a plan from the aircraft's state (frame aircraft, or a re-plan) found no aircraft_state, or "
                         "only one older than max_state_age_s; not planned",
}

#: The phases of a full mission (``profile: full``), in flight order; ``Trajectory.phase_index`` indexes them
PHASES = ("takeoff_hover", "vertical_climb", "transition_climb", "cruise", "descent", "vertical_descent",
          "landing_hover")

# where a request's latency went (ms, ``details`` keys), as far as the server can see it: waiting in the
# queue, the core's plan (checks, baseline, solve, re-simulation, assembly), converting and publishing the paths
TIMING_KEYS = ("plan_time_ms", "queue_wait_ms", "publish_ms")
SUMMARY_KEYS = ("energy_MJ", "duration_s", "distance_nm", "max_power_kW", "solver_status", "iterations",
                "solve_time_ms", "resim_miss_m")


@dataclass(frozen=True)
class Trajectory:
    """Time series of a plan, each an array over the same samples (SI, radians)."""

    t_s: np.ndarray                 # absolute time (departure epoch + elapsed)
    lat_rad: np.ndarray
    lon_rad: np.ndarray
    airspeed_mps: np.ndarray
    heading_rad: np.ndarray         # psi, clockwise from north (continuous, may exceed +-pi)
    course_rad: np.ndarray          # chi of the ground track, wrapped to (-pi, pi]
    ground_speed_mps: np.ndarray
    wind_north_mps: np.ndarray
    wind_east_mps: np.ndarray
    thrust_N: np.ndarray
    pitch_rad: np.ndarray           # tip-path-plane pitch theta (= rotor angle of attack alpha)
    roll_rad: np.ndarray            # tip-path-plane roll phi
    power_induced_W: np.ndarray
    power_parasite_W: np.ndarray
    power_profile_W: np.ndarray
    # profile: full only (None for the cruise, flown at the aircraft's cruise altitude)
    altitude_m: np.ndarray | None = None        # m MSL
    climb_rate_mps: np.ndarray | None = None    # vertical airspeed V_z, positive up
    phase_index: np.ndarray | None = None       # index into PHASES

    @property
    def power_W(self) -> np.ndarray:
        return self.power_induced_W + self.power_parasite_W + self.power_profile_W

    def energy_J(self) -> float:
        """Trapezoidal energy of the samples (the solver's own quadrature is in the summary)."""
        return float(np.trapezoid(self.power_W, self.t_s))

    def as_dict(self) -> dict:
        d = {k: np.asarray(v).tolist() for k, v in asdict(self).items() if v is not None}
        d["power_W"] = self.power_W.tolist()
        return d


@dataclass(frozen=True)
class Summary:
    energy_MJ: float
    duration_s: float
    distance_nm: float
    max_power_kW: float
    solver_status: str
    iterations: int
    solve_time_ms: float
    resim_miss_m: float
    resim_energy_rel: float = float("nan")

    def as_dict(self) -> dict:
        return {k: getattr(self, k) for k in SUMMARY_KEYS}


@dataclass(frozen=True)
class PlanResult:
    status: str
    message: str
    mode: str
    speed: str
    wind_source: str
    summary: Summary | None = None
    trajectory: Trajectory | None = None
    request_id: str = ""
    ground_track_distance_m: float = float("nan")
    details: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.status not in STATUS_CODES:
            raise ValueError(f"status {self.status!r} unknown; one of {sorted(STATUS_CODES)}")

    @property
    def ok(self) -> bool:
        return self.status in ("OK", "OK_RETRIED")

    def summary_dict(self) -> dict:
        base = self.summary.as_dict() if self.summary else {k: None for k in SUMMARY_KEYS}
        base["solver_status"] = base["solver_status"] or self.status
        # profile: full adds mission_energy_MJ, cruise_altitude_m, phases, battery_used_kWh, reserve_kWh,
        # soc_at_landing (profiles/full.py, planner.py)
        return {**base, "mode": self.mode, "speed": self.speed, **self.details.get("mission_summary", {})}

    @property
    def warnings(self) -> list[str]:
        """The warnings attached with :meth:`with_warning` (``details["warnings"]``), oldest first."""
        return list(self.details.get("warnings", ()))

    def with_warning(self, text: str, **details) -> "PlanResult":
        """This result with one more warning, the one mechanism for every caveat on a plan (a stale wind
        field, a rejected ``wind_field``, ...): ``text`` is appended to ``details["warnings"]`` and named in
        the message (``"<message>; WARN <text>"``), ``details`` (e.g. ``wind_rejected=<reason>``) are merged
        in. The status is unchanged; the ROS report makes an OK-class result with warnings level WARN (a
        failure stays ERROR)."""
        return replace(self, message=f"{self.message}; WARN {text}",
                       details={**self.details, **details, "warnings": [*self.warnings, text]})

    @classmethod
    def failure(cls, status: str, message: str, mode: str, speed: str, wind_source: str,
                request_id: str = "", **details) -> "PlanResult":
        return cls(status=status, message=message, mode=mode, speed=speed, wind_source=wind_source,
                   request_id=request_id, details=details)


def track_length_m(lat, lon, altitude_m: float) -> float:
    """Length (m) of the polyline through the samples on the sphere R_Earth + h."""
    return float(np.sum(geodesy.distance_m(lat[:-1], lon[:-1], lat[1:], lon[1:], altitude_m)))
