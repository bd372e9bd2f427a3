"""The re-plan policy (parameter ``replan``: ``off`` | ``on_change``), without ROS: when the active mission is
planned again from the aircraft's latest state. The rules, all here and nowhere else:

* **active mission**: the last topic plan published - a ``mission_request``'s or a re-plan of it - with the
  mission as requested (destination, required time of arrival, request id), its trajectory and the input
  versions its job took (:meth:`ReplanPolicy.published`; :mod:`~evtol_wind_planner.inputs`, "versions"). A
  newer published plan replaces it, a failed one leaves it; it ends when a state's time passes the plan's end.
* **evaluated at each aircraft_state** (:meth:`ReplanPolicy.check`, on the caller's thread: the node's
  executor, which stored the state; nothing waits): with ``replan: on_change`` and the active mission being
  flown - the state's time within the plan, more than :data:`FINAL_S` before its end - the reasons are
  ``wind_field`` (a ``wind_field`` accepted since the plan's job was taken), ``airspace`` (the zones in force
  changed since), ``cross_track`` (the state more than ``replan_cross_track_m`` off the plan's track) and
  ``along_track`` (more than ``replan_along_track_s`` behind or ahead of it) - the drift of
  :func:`~evtol_wind_planner.track.deviation` -, joined by ``"; "``, the drift with its numbers.
* **at most one**: none while a re-plan is queued or planning (:meth:`ReplanPolicy.finished` ends it,
  whatever its status), and at most one per ``replan_min_interval_s`` (from the last one started). A reason
  that comes during the interval is not lost: the versions still differ, the drift persists, and the first
  state after the interval fires it.
* **the re-plan**: the active mission from the aircraft's state (the service fills the latest state in when
  its worker takes the job): the same destination, arrival window and request id, warm-started from the
  active plan (its rest from the state, :func:`~evtol_wind_planner.profiles.remaining_flight`); its report
  names the reason (``details["replan_reason"]``).
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from typing import Mapping

from .mission import Mission, StartState
from .result import PlanResult
from .track import deviation

__all__ = ["POLICIES", "FINAL_S", "ActivePlan", "ReplanStatus", "ReplanPolicy"]

POLICIES = ("off", "on_change")
FINAL_S = 10.0     # no re-plan in the plan's last seconds (a route shorter than the planner's minimum is near)


@dataclass(frozen=True)
class ActivePlan:
    """The mission being flown: as requested (no start state), the plan published for it, and the versions of
    the wind and the zones its job took."""

    mission: Mission
    result: PlanResult
    wind_version: int
    airspace_version: int


@dataclass(frozen=True)
class ReplanStatus:
    """The policy's state for diagnostics."""

    active: str            # the active mission's request id ("" = none)
    replans: int           # re-plans started since the start
    last_reason: str       # the last one's reason ("" = none yet)
    outstanding: bool      # one is queued or planning


class ReplanPolicy:
    """The active mission and when to plan it again (module docstring); thread-safe."""

    def __init__(self):
        self._lock = threading.Lock()
        self._active: ActivePlan | None = None
        self._outstanding = False
        self._last_started_s = -math.inf
        self._count = 0
        self._last_reason = ""

    @property
    def active(self) -> ActivePlan | None:
        with self._lock:
            return self._active

    def published(self, mission: Mission, result: PlanResult, wind_version: int, airspace_version: int) -> None:
        """A topic plan went out for ``mission`` (as requested): it is the active mission now."""
        if result.trajectory is None:
            return
        with self._lock:
            self._active = ActivePlan(mission, result, wind_version, airspace_version)

    def check(self, state: StartState, wind_version: int, airspace_version: int, params: Mapping,
              now_s: float) -> tuple[ActivePlan, str] | None:
        """The active plan and why to plan it again from ``state`` (the latest aircraft_state; ``now_s`` a
        monotonic clock), or None. A re-plan returned is started: no other until :meth:`finished`."""
        if params.get("replan", "off") != "on_change":
            return None
        with self._lock:
            a = self._active
            if a is None or self._outstanding or now_s - self._last_started_s < params["replan_min_interval_s"]:
                return None
            t = a.result.trajectory.t_s
            if state.time_s >= t[-1]:
                self._active = None            # flown: nothing left to re-plan
                return None
            if state.time_s < t[0]:
                return None                    # not yet departed on it
            reasons = [name for name, changed in (("wind_field", wind_version != a.wind_version),
                                                  ("airspace", airspace_version != a.airspace_version)) if changed]
            tr = a.result.trajectory
            d = deviation(t, tr.lat_rad, tr.lon_rad, state.lat_rad, state.lon_rad, state.time_s, state.altitude_m)
            if d.remaining_s < FINAL_S:
                return None
            if abs(d.cross_track_m) > params["replan_cross_track_m"]:
                reasons.append(f"cross_track {abs(d.cross_track_m):.1f} m > {params['replan_cross_track_m']:g} m")
            if abs(d.along_track_lag_s) > params["replan_along_track_s"]:
                side = "behind" if d.along_track_lag_s > 0 else "ahead of"
                reasons.append(f"along_track {abs(d.along_track_lag_s):.1f} s {side} the plan > "
                               f"{params['replan_along_track_s']:g} s")
            if not reasons:
                return None
            self._outstanding, self._last_started_s = True, now_s
            self._count += 1
            self._last_reason = "; ".join(reasons)
            return a, self._last_reason

    def finished(self) -> None:
        """The re-plan :meth:`check` started has its result (any status): the next may start."""
        with self._lock:
            self._outstanding = False

    def status(self) -> ReplanStatus:
        with self._lock:
            return ReplanStatus(self._active.mission.request_id if self._active else "", self._count,
                                self._last_reason, self._outstanding)
