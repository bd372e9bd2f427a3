"""Planning profiles: one shape for every problem the planner solves.

A profile states ONE problem - the paper's cruise (:mod:`.cruise`), vertiport to vertiport (:mod:`.full`) -
and owns what is particular to it: its NLP and caches, its guess, its bounds, its assembly into a
:class:`~evtol_wind_planner.result.PlanResult`, the track its airspace verdict looks at. Everything around a
solve is shared and written once:

* the gridded-wind window and its widening loop (:class:`.windowing.WindowPolicy`);
* the ways around keep-out zones, the candidate loop with margin tightening and the airspace verdict, 2-D
  or 3-D by the track the profile gives (:class:`.routing.Router`);
* the warm-start gate (:func:`usable_warm_start`, :func:`solve_started`) and the IPOPT wrapper
  (:class:`~evtol_wind_planner.solver.NlpSolver`);
* the checks, the forecast's span and the battery verdict (:class:`~evtol_wind_planner.planner.Planner`,
  :mod:`~evtol_wind_planner.checks`).

The interface (:class:`Profile`): ``prepare(request, route)`` gives a :class:`Plan` - the problem of one
request (at one cruise altitude; along one way around the zones) - whose ``solve(window, warm, zone_p)``
makes an :class:`Attempt` (one NLP solve) and ``assemble(attempt)`` the result; ``plan(request)`` is the
zone-free plan (solve, window fit, assembly); ``airspace_track(result, frame)`` the track the verdict checks.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..mission import Mission
from ..result import PlanResult, Trajectory
from ..solver import RawSolution
from ..wind import WindField

__all__ = ["Request", "Route", "Attempt", "Plan", "Profile", "usable_warm_start", "solve_started", "remaining_flight",
           "inside"]


@dataclass(frozen=True)
class Request:
    """What is asked of a profile: one mission in one field, mode, speed policy and options."""

    mission: Mission
    field: WindField                 # as given: a multi-level field keeps its levels (each phase takes its own)
    mode: str                        # wind_optimal | great_circle | baseline
    speed: str                       # fixed | free
    warm_start: PlanResult | None = None
    max_wall_time_s: float | None = None
    altitude: str = "fixed"          # fixed | optimal (profile: full)
    started_s: float = 0.0           # time.perf_counter() when the plan began (plan_time_ms)
    time_weight: float = 0.0         # of the flight time in the objective (0: energy only; large: the fastest)


@dataclass(frozen=True)
class Route:
    """A way around keep-out zones (:class:`.routing.Router`): the candidate, its wind-triangle flight (the
    guess) and the NLP's zone slots."""

    candidate: object                # airspace.Candidate
    flight: dict                     # detours.fly_candidate
    frame: object                    # airspace.MissionAirspace
    slots: tuple[int, int]


@dataclass
class Attempt:
    """One NLP solve of a :class:`Plan`: the raw solution (iterations and time cumulative over the solves
    the attempt took), the wind the NLP saw (a gridded field's route window: the window loop checks the path
    against it), the solved path at the samples (rad) and what the plan needs to assemble it."""

    raw: RawSolution
    window: WindField | None         # the route window at the cruise altitude (None: not a gridded field)
    path: Callable[[], tuple[np.ndarray, np.ndarray]]   # () -> (lat, lon) of the samples, rad
    start: str = "cold"              # how the solve was started (cold | warm_start | warm_from_last | ...)
    context: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.raw.status == "OK"


class Plan:
    """The problem of one request at one cruise altitude (and along one :class:`Route`): solved one or more
    times (window widening, margin tightening), assembled once."""

    def solve(self, window: tuple[float, float] | None = None, warm: Attempt | None = None,
              zone_p: np.ndarray | None = None, guess: np.ndarray | None = None) -> Attempt:
        """One solve: ``window`` a gridded field's (half width, along margin) in route lengths (None: the
        configured window), ``warm`` an attempt of this plan to start from (None: the request's own start -
        a usable warm start, else the cold guess), ``zone_p`` the zone parameters of the route's slots,
        ``guess`` a decision vector to start from cold instead (:meth:`initial_guess`'s layout)."""
        raise NotImplementedError

    def initial_guess(self) -> np.ndarray:
        """The decision vector a cold solve starts from."""
        raise NotImplementedError

    def assemble(self, attempt: Attempt) -> PlanResult:
        raise NotImplementedError


class Profile:
    """One planning problem (module docstring). Subclasses set ``name`` and ``battery_by_default``."""

    name = "abstract"
    battery_by_default = False       # the battery verdict without an explicit battery (profile: full)

    def check(self, request: Request) -> PlanResult | None:
        """A failure result for a request this profile cannot plan (beyond the common checks), else None."""
        return None

    def plan(self, request: Request) -> PlanResult:
        """The plan without keep-out zones."""
        raise NotImplementedError

    def prepare(self, request: Request, route: Route | None = None) -> Plan:
        raise NotImplementedError

    def routes_around_zones(self, request: Request) -> bool:
        """Whether this request is planned around keep-out zones (else planned without them and checked)."""
        return request.mode == "wind_optimal"

    def plausible_duration_s(self, request: Request, yardstick: PlanResult) -> float:
        """The flight time the airspace frame's window is sized from (s)."""
        raise NotImplementedError

    def max_ground_speed_mps(self, request: Request) -> float:
        """An upper bound of the airspeed (m/s; plus the wind: the fastest ground speed, for zone reachability)."""
        raise NotImplementedError

    def airspace_track(self, result: PlanResult, frame) -> tuple:
        """(lat, lon, t, altitude_m or None, zones considered) the airspace verdict checks."""
        raise NotImplementedError

    def violation_tail(self, result: PlanResult, zone_name: str, routed: frozenset, airspace) -> str:
        """The end of an AIRSPACE_VIOLATION message: what the plan did about the zone."""
        raise NotImplementedError

    def best_candidate(self, results: list[PlanResult]) -> PlanResult:
        """The cheapest OK way around the zones; else the first that entered a zone; else the first."""
        ok = [r for r in results if r.ok]
        return min(ok, key=lambda r: r.summary.energy_MJ) if ok else next(
            (r for r in results if r.status == "AIRSPACE_VIOLATION"), results[0])

    def nlp_count(self) -> int:
        """NLPs built so far (each built once per structure)."""
        return 0


def solve_started(warm_solve: Callable[[], RawSolution] | None, cold_solve: Callable[[], RawSolution],
                  start: str) -> tuple[RawSolution, str]:
    """The warm-start gate's second half: solve warm (``warm_solve``; None: cold at once) and, when that
    fails, cold (a start from another problem that failed: the cold start decides; the report counts both).
    Returns the solution and how it was started."""
    if warm_solve is None:
        return cold_solve(), start
    raw = warm_solve()
    if raw.status == "OK":
        return raw, start
    again = cold_solve()
    again.iterations += raw.iterations
    again.solve_time_s += raw.solve_time_s
    return again, start + ", failed; cold"


def usable_warm_start(warm_start: PlanResult | None, structure: tuple) -> RawSolution | None:
    """The warm-start gate: a previous plan's solution, if it was a valid plan of an NLP of the same
    structure (problem, mesh, scheme); a failed solve's last iterate and multipliers are no starting point."""
    if warm_start is None or not warm_start.ok or warm_start.details.get("structure") != structure:
        return None
    return warm_start.details.get("raw")


ARRIVAL_MARGIN_S = 1e-3   # an arrival window is met this far inside its edges (IPOPT meets a bound to ~1e-8)


def inside(window_s: tuple[float, float]) -> tuple[float, float]:
    """An arrival window (UNIX s) as the NLP bounds it: :data:`ARRIVAL_MARGIN_S` inside each edge (an empty
    window stays the point it is), so that the plan lands in it, not on it within the solver's tolerance."""
    lo, hi = window_s
    margin = min(ARRIVAL_MARGIN_S, 0.5 * (hi - lo))
    return lo + margin, hi - margin


def remaining_flight(plan: PlanResult | None, state) -> PlanResult | None:
    """The receding-horizon shift: an OK cruise plan's flight from ``state``'s time (a
    :class:`~evtol_wind_planner.mission.StartState`) to its end, its positions moved so that the first is the
    state's (the offset fading out linearly to the destination) - the guess of a re-plan in flight. None when
    there is no such plan, or the state's time lies outside it (within 1 s of its end included)."""
    if plan is None or not plan.ok or plan.trajectory is None or "mission_summary" in plan.details:
        return None
    tr = plan.trajectory
    t = tr.t_s
    if not (t[0] <= state.time_s < t[-1] - 1.0):
        return None
    keep = t > state.time_s
    tq = np.concatenate([[state.time_s], t[keep]])
    frac = (tq - tq[0]) / (tq[-1] - tq[0])

    def at(x):
        return np.interp(tq, t, x)
    lat, lon = at(tr.lat_rad), at(tr.lon_rad)
    lat = lat + (state.lat_rad - lat[0]) * (1.0 - frac)
    lon = lon + (state.lon_rad - lon[0]) * (1.0 - frac)
    fields = {f.name: getattr(tr, f.name) for f in dataclasses.fields(tr)}
    moved = {k: (at(v) if isinstance(v, np.ndarray) and v.shape == t.shape else v) for k, v in fields.items()}
    moved.update(t_s=tq, lat_rad=lat, lon_rad=lon, heading_rad=at(np.unwrap(tr.heading_rad)))
    summary = dataclasses.replace(plan.summary, duration_s=float(tq[-1] - tq[0]))
    return dataclasses.replace(plan, trajectory=Trajectory(**moved), summary=summary)
