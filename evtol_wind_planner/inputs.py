"""The wind field and the keep-out zones a plan is made with, without ROS: plain Python, testable as such.

:class:`PlanInputs` keeps what the next job takes: thread-safe, updated by the node's callbacks and read by
the :class:`~evtol_wind_planner.service.PlanService` worker. :class:`InputSnapshot` is what one job took, read
in one piece (:meth:`PlanInputs.snapshot`) when the worker TAKES the job: an update (a field, a rejection, a
zone set) that arrives during a solve changes the next job, not the one in flight, whose report describes the
field and the zones it was really planned with. The rules, all here and nowhere else (the queue's are in
:mod:`~evtol_wind_planner.service`):

* **wind**: the last field accepted from the ``wind_field`` topic (:meth:`PlanInputs.set_wind`), else the
  embedded default - the paper's field named by the ``default_wind`` parameter, which it follows until a
  field came from the topic (:meth:`PlanInputs.set_default_wind`);
* **wind age**: a plan made with a field from the topic carries ``details["wind_age_s"]`` (:func:`wind_age`),
  and a 'stale wind' warning (level WARN) beyond ``max_wind_age_s`` (0 = no limit)
  (:meth:`InputSnapshot.with_wind_age`);
* **rejected wind**: while the LAST ``wind_field`` received was rejected (:meth:`PlanInputs.reject_wind`;
  cleared by the next good one), jobs are still planned - and topic plans published - in the kept field
  (the last good one, else the embedded default): a field that is known and was good beats no plan at all,
  and the consumer decides. Every result of such a job, whatever its status, carries
  ``details["wind_rejected"]`` (the reason) and the warning ``"last wind_field rejected (<reason>); planned
  in <kept field>"`` (level at least WARN) (:meth:`InputSnapshot.noted`). Requests refused before the worker
  took them were not planned in any field and carry no such note;
* **airspace**: the zones in force are the UNION of two sets: the ``airspace_file`` parameter's
  (:meth:`PlanInputs.load_airspace_file`: the standing zones configured with the node, e.g. airports) and
  the ``airspace`` topic's (:meth:`PlanInputs.set_topic_airspace`: the ones that change at run time, e.g.
  TFRs; an empty collection clears them, never the file's). A union because the two sources are owned by
  different people: a run-time publisher that restarts or clears its set must not lift the standing zones,
  and an extra zone errs on the safe side. Names must be unique across both (an update repeating a name of
  the other set is rejected with the reason). A job is always given an
  :class:`~evtol_wind_planner.airspace.Airspace` - an empty one when there are none - so that every plan
  report carries ``zones_considered``;
* **rejected airspace**: a rejected update (:meth:`PlanInputs.reject_airspace`, or a file that does not
  load) keeps the zones in force; while the LAST ``airspace`` message stands rejected, every job the worker
  takes carries ``details["airspace_rejected"]`` and the warning ``"last airspace message rejected
  (<reason>); planned with <zones in force>"`` (level at least WARN), as for the wind;
* **warm-up**: :meth:`InputSnapshot.embedded` - the embedded default, no zones, no notes (a zone on the
  warm-up route must not fail ``configure``);
* **versions**: every accepted ``wind_field`` and every change of the zones in force counts up
  (``WindStatus.version``, ``AirspaceStatus.version``): a plan knows which inputs it was made with, and the
  re-plan policy (:mod:`~evtol_wind_planner.replan`) sees what changed since. The same field again (a
  re-delivered or re-published latched message: :func:`same_wind`) and the same zones again are no change;
* **aircraft state** (in flight, issue 19): the LATEST accepted ``aircraft_state`` only (no history), with
  the caller's clock when it arrived, and the latest ``battery_state`` charge (:meth:`PlanInputs.set_state`,
  :meth:`PlanInputs.set_battery`; the node's executor stores them, the worker never waits for one). A state
  or battery message older than ``max_state_age_s`` on arrival, or malformed (the adapter's reason), is
  rejected (:meth:`PlanInputs.reject_state`, :meth:`PlanInputs.reject_battery`): counted and named, the last
  good one kept. A job from the aircraft's state takes the latest good state when the worker takes it
  (:meth:`InputSnapshot.start_state`): none, or one older than ``max_state_age_s`` by then, refuses the job
  by name; its heading is the state's, its airspeed the wind triangle's ``|ground velocity - wind|`` in the
  job's field at the state's point and height, its charge the battery's (a NaN percentage: the configured
  initial charge, with a warning). Its result carries ``state_age_s`` and, while the last state or battery
  message stands rejected, ``state_rejected`` / ``battery_rejected`` and a warning, as for the wind
  (:meth:`InputSnapshot.state_noted`).

Locks: :class:`PlanInputs` has its own; a caller holding another lock (the service's) may take it, never
the reverse (no callback runs under it).
"""

from __future__ import annotations

import dataclasses
import math
import threading
from dataclasses import dataclass

import numpy as np

from .airspace import Airspace, AirspaceError
from .mission import Mission, StartState
from .result import PlanResult
from .wind import paper_wind

__all__ = ["PlanInputs", "InputSnapshot", "WindStatus", "AirspaceStatus", "AircraftStatus", "wind_age",
           "wind_rejected_warning", "airspace_rejected_warning", "same_wind"]

# what a gridded field is made of: two fields alike in these (and in their description) are one field
_SAMPLES = ("lat_deg", "lon_deg", "times_s", "levels_m", "wind_north_mps", "wind_east_mps")


def same_wind(a, b) -> bool:
    """Whether field ``b`` is field ``a`` again: the same description (name, valid time, grid) and the same
    samples - an ensemble member by member. A field of a kind this cannot compare counts as new."""
    if a is b:
        return True
    if type(a) is not type(b) or a.describe() != b.describe():
        return False
    if hasattr(a, "members"):
        return tuple(a.numbers) == tuple(b.numbers) and len(a.members) == len(b.members) and all(
            same_wind(x, y) for x, y in zip(a.members, b.members))
    if not all(hasattr(a, n) for n in _SAMPLES):
        return False
    return all(np.array_equal(getattr(a, n), getattr(b, n)) for n in _SAMPLES)


def wind_age(wind, from_topic: bool, received_s: float, at_s: float) -> tuple[float | None, str]:
    """How old a wind field is at time ``at_s`` (a departure, or now; s): ``at_s`` minus its valid time, or
    the time since it arrived when it has no stamp; (None, "") for an embedded default."""
    if not from_topic:
        return None, ""
    valid = getattr(wind, "valid_time_s", None)
    if valid:
        return at_s - valid, "departure time minus the field's valid time"
    return at_s - received_s, "time since it arrived (the field has no valid time)"


def wind_rejected_warning(reason: str, kept) -> str:
    """The warning on a plan made while the last ``wind_field`` was rejected for ``reason``; ``kept`` is the
    field it was planned in."""
    return f"last wind_field rejected ({reason}); planned in {kept.describe()}"


def airspace_rejected_warning(reason: str, kept: str) -> str:
    """The warning on a plan made while the last ``airspace`` message was rejected for ``reason``; ``kept``
    describes the zones it was planned with."""
    return f"last airspace message rejected ({reason}); planned with {kept}"


@dataclass(frozen=True)
class WindStatus:
    """The wind field new jobs take and where it came from (module docstring, "wind")."""

    field: object                      # the WindField
    from_topic: bool                   # False: the embedded default
    received_s: float                  # the caller's clock when it arrived (nan: embedded default)
    rejected: str                      # why the LAST wind_field was rejected ("" after a good one)
    rejections: int                    # wind_field messages rejected since the start
    version: int = 0                   # wind_field messages accepted since the start


@dataclass(frozen=True)
class AirspaceStatus:
    """The zones in force (module docstring, "airspace") and where they came from."""

    zones: Airspace                    # what the next job plans with: the file's zones, then the topic's
    file: str                          # the airspace_file they were read from ("" = none)
    file_zones: int
    topic_zones: int
    from_topic: bool                   # an airspace message was accepted since the start
    error: str                         # why the LAST airspace message was rejected ("" after a good one)
    rejected: int                      # airspace messages and airspace_file values rejected
    last_rejection: str                # the latest of them, with its source ("" = none yet)
    version: int = 0                   # changes of the zones in force since the start

    def describe(self) -> str:
        where = [f"{self.file_zones} from airspace_file {self.file}" if self.file else "",
                 f"{self.topic_zones} from the airspace topic" if self.from_topic else ""]
        where = ", ".join(w for w in where if w)
        return f"{len(self.zones)} zone(s)" + (f" ({where})" if where else " (no airspace_file, no airspace message)")


@dataclass(frozen=True)
class AircraftStatus:
    """The latest aircraft state and battery charge (module docstring, "aircraft state") and their rejections."""

    state: StartState | None = None    # the latest accepted aircraft_state as measured: position, time (its stamp),
    #                                    heading, ground velocity, climb rate (no airspeed: the job's wind gives it)
    received_s: float = math.nan       # the caller's clock when it arrived
    error: str = ""                    # why the LAST aircraft_state was rejected ("" after a good one)
    received: int = 0                  # aircraft_state messages, accepted or not
    rejected: int = 0
    last_rejection: str = ""           # the latest rejection, kept after a good message ("" = none yet)
    soc: float | None = None           # the latest battery_state's charge (0-1); None: none yet, or unknown (NaN)
    soc_unknown: bool = False          # the latest accepted battery_state's percentage was NaN
    battery_time_s: float = math.nan   # its time (the stamp)
    battery_error: str = ""            # why the LAST battery_state was rejected ("" after a good one)
    batteries: int = 0                 # battery_state messages, accepted or not
    batteries_rejected: int = 0
    battery_last_rejection: str = ""
    configured_soc: float | None = None   # the battery's configured initial charge: the fallback of a NaN

    def age_s(self, now_s: float) -> float | None:
        """How old the latest state is at ``now_s`` (its stamp; negative: stamped ahead of the clock)."""
        return None if self.state is None else now_s - self.state.time_s

    def charge(self) -> float | None:
        """The charge a job from the state takes: the battery's, the configured one for an unknown (NaN)
        percentage, None without a battery_state (the core's default)."""
        return self.configured_soc if self.soc_unknown else self.soc

    def describe_charge(self) -> str:
        c = self.charge()
        if self.soc_unknown:
            return f"the configured initial state of charge {c:g}" if c is not None else "no state of charge"
        return f"state of charge {c:g}" if c is not None else "no state of charge (no battery_state accepted)"


@dataclass(frozen=True)
class InputSnapshot:
    """What one job is planned with: the wind and the zones in force when the worker took it, with their
    rejection states (read together, :meth:`PlanInputs.snapshot`)."""

    wind: WindStatus
    airspace: AirspaceStatus
    aircraft: AircraftStatus = dataclasses.field(default_factory=AircraftStatus)

    @classmethod
    def embedded(cls, default_wind: str) -> "InputSnapshot":
        """The warm-up's: the embedded default field ``default_wind``, no zones, nothing rejected."""
        return cls(WindStatus(paper_wind(default_wind), False, math.nan, "", 0),
                   AirspaceStatus(Airspace(), "", 0, 0, False, "", 0, ""))

    @property
    def field(self):
        """The WindField to plan in."""
        return self.wind.field

    @property
    def zones(self) -> Airspace:
        """The zones in force, to plan around (empty when there are none)."""
        return self.airspace.zones

    def noted(self, result: PlanResult) -> PlanResult:
        """``result`` with the caveats of what the job took: the 'last wind_field rejected' and the 'last
        airspace message rejected' warnings and details, when those stood rejected (module docstring)."""
        if self.wind.rejected:
            result = result.with_warning(wind_rejected_warning(self.wind.rejected, self.wind.field),
                                         wind_rejected=self.wind.rejected)
        if self.airspace.error:
            result = result.with_warning(
                airspace_rejected_warning(self.airspace.error, f"{len(self.zones)} zone(s) in force"),
                airspace_rejected=self.airspace.error)
        return result

    def with_wind_age(self, result: PlanResult, mission: Mission, now_s: float, max_wind_age_s: float) -> PlanResult:
        """``result`` with ``wind_age_s`` (and a 'stale wind' warning: level WARN, beyond ``max_wind_age_s``
        > 0) when the wind came from the topic. Age: the departure time minus the field's valid time; for a
        field without a stamp, the time since it arrived, at the later of ``now_s`` and the departure."""
        w = self.wind
        stamped = bool(getattr(w.field, "valid_time_s", None))
        at = mission.departure_time_s if stamped else max(mission.departure_time_s, now_s)
        age, basis = wind_age(w.field, w.from_topic, w.received_s, at)
        if age is None:
            return result
        result = dataclasses.replace(result, details={**result.details, "wind_age_s": age})
        if max_wind_age_s > 0 and age > max_wind_age_s:
            return result.with_warning(f"stale wind: {w.field.describe()} is {age:.1f} s old ({basis}); "
                                       f"max_wind_age_s {max_wind_age_s:g} s")
        return result


    def start_state(self, now_s: float, max_age_s: float) -> tuple[StartState | None, str]:
        """(the state a job from the aircraft's state plans from, "") or (None, why not): the latest good state
        (module docstring, "aircraft state"), no older than ``max_age_s`` (> 0; 0 = no limit) at ``now_s``;
        its airspeed from the wind triangle in this snapshot's field (left unset where the field does not
        reach: the planner then names the coverage), its charge :meth:`AircraftStatus.charge`."""
        a = self.aircraft
        if a.state is None:
            return None, "no aircraft_state received" + (f" (the last one was rejected: {a.error})" if a.error else "")
        age = a.age_s(now_s)
        if max_age_s > 0 and age > max_age_s:
            return None, (f"the latest aircraft_state (stamp {a.state.time_s:.3f} s) is {age:.2f} s old; at most "
                          f"max_state_age_s {max_age_s:g} s")
        s = a.state
        field = self.wind.field.at_altitude(s.altitude_m)
        airspeed = None
        if s.ground_velocity_mps is not None and field.contains(s.lat_rad, s.lon_rad):
            wn, we = (float(v) for v in field.wind_mps(s.lat_rad, s.lon_rad, s.time_s))
            airspeed = math.hypot(s.ground_velocity_mps[0] - wn, s.ground_velocity_mps[1] - we)
        return dataclasses.replace(s, airspeed_mps=airspeed, soc=a.charge()), ""

    def state_noted(self, result: PlanResult, now_s: float, max_age_s: float) -> PlanResult:
        """``result`` of a job from the aircraft's state with ``state_age_s`` (at ``now_s``, when the worker took
        it) and the caveats of what it took: a standing rejection of the last aircraft_state or battery_state
        (``state_rejected``, ``battery_rejected``), an unknown (NaN) charge, a charge older than ``max_age_s``."""
        a = self.aircraft
        result = dataclasses.replace(result, details={**result.details, "state_age_s": a.age_s(now_s)})
        if a.error:
            result = result.with_warning(f"last aircraft_state rejected ({a.error}); planned from the state stamped "
                                         f"{a.state.time_s:.3f} s" if a.state is not None else
                                         f"last aircraft_state rejected ({a.error})", state_rejected=a.error)
        if a.battery_error:
            result = result.with_warning(f"last battery_state rejected ({a.battery_error}); planned with "
                                         f"{a.describe_charge()}", battery_rejected=a.battery_error)
        if a.soc_unknown:
            result = result.with_warning(f"battery_state percentage unknown (NaN): planned with {a.describe_charge()}")
        elif a.soc is not None and max_age_s > 0 and now_s - a.battery_time_s > max_age_s:
            result = result.with_warning(f"battery_state is {now_s - a.battery_time_s:.1f} s old (max_state_age_s "
                                         f"{max_age_s:g} s): planned with its {a.describe_charge()}")
        return result


class PlanInputs:
    """The wind and the zones the next job takes, with their rejection states (module docstring);
    thread-safe."""

    def __init__(self, default_wind: str):
        self._lock = threading.Lock()
        self._default = default_wind
        self._wind = WindStatus(paper_wind(default_wind), False, math.nan, "", 0)
        # zones: the file's and the topic's set, and their union in force
        self._sets = {"file": Airspace(source="airspace_file"), "topic": Airspace(source="airspace topic")}
        self._airspace = AirspaceStatus(Airspace(), "", 0, 0, False, "", 0, "")
        self._aircraft = AircraftStatus()

    # -- wind ---------------------------------------------------------------------------------------
    @property
    def wind(self) -> WindStatus:
        with self._lock:
            return self._wind

    def set_default_wind(self, name: str) -> None:
        """The ``default_wind`` parameter changed: the embedded default follows it until a field came from
        the topic."""
        with self._lock:
            if name != self._default and not self._wind.from_topic:
                self._wind = dataclasses.replace(self._wind, field=paper_wind(name))
            self._default = name

    def set_wind(self, wind, received_s: float, max_wind_age_s: float = 0.0) -> str | None:
        """A field from the topic, arrived at ``received_s`` (epoch s): jobs the worker has not taken yet plan
        with it; a standing rejection is cleared. Returns a 'stale wind' warning when it is already older
        than ``max_wind_age_s`` (> 0) on arrival."""
        with self._lock:
            w = self._wind
            if w.from_topic and same_wind(w.field, wind):   # the same field again: as old as it was, no change
                self._wind = dataclasses.replace(w, rejected="")
            else:
                self._wind = WindStatus(wind, True, received_s, "", w.rejections, w.version + 1)
        age, _ = wind_age(wind, True, received_s, received_s)
        if max_wind_age_s > 0 and age > max_wind_age_s:
            return (f"stale wind: {wind.describe()} is {age:.1f} s old (valid time vs now; max_wind_age_s "
                    f"{max_wind_age_s:g} s)")
        return None

    def reject_wind(self, reason: str) -> str:
        """A rejected field: counted, the current one kept; returns the kept field's description. Until the
        next good field, jobs the worker takes carry the 'last wind_field rejected' warning."""
        with self._lock:
            self._wind = dataclasses.replace(self._wind, rejected=reason, rejections=self._wind.rejections + 1)
            return self._wind.field.describe()

    # -- airspace -----------------------------------------------------------------------------------
    @property
    def airspace(self) -> AirspaceStatus:
        with self._lock:
            return self._airspace

    def load_airspace_file(self, path: str) -> Airspace:
        """Read ``path`` ("" = no file) as the file's zones (jobs not yet taken plan with them); returns the
        zones in force. Raises :class:`AirspaceError` (the file does not load, or repeats a topic zone's
        name), counted as a rejection; the zones in force are then unchanged."""
        try:
            zones = Airspace.load(path) if path else Airspace(source="airspace_file")
            return self._set_zones("file", zones, path)
        except AirspaceError as e:
            self._note_rejection(f"airspace_file {path!r}: {e}")
            raise

    def set_topic_airspace(self, zones: Airspace) -> Airspace:
        """An accepted ``airspace`` message: its zones replace the topic's set (an empty one clears it) and
        clear a standing rejection; returns the zones in force. Raises :class:`AirspaceError` when a name
        repeats one of the file's zones (then nothing changes: call :meth:`reject_airspace`)."""
        return self._set_zones("topic", zones)

    def reject_airspace(self, reason: str) -> str:
        """A rejected ``airspace`` message: the zones in force stay, jobs the worker takes carry the 'last
        airspace message rejected' warning until the next good one; returns the kept zones' description."""
        self._note_rejection(f"airspace message: {reason}", error=reason)
        return self.airspace.describe()

    def _set_zones(self, which: str, zones: Airspace, path: str = "") -> Airspace:
        with self._lock:
            sets = {**self._sets, which: zones}
            a = self._airspace
            file = path if which == "file" else a.file
            # the union in force; Airspace raises AirspaceError naming a zone name both sets use
            union = Airspace(sets["file"].zones + sets["topic"].zones,
                             source=f"airspace_file {file!r} + airspace topic" if file else "airspace topic")
            changed = zones.zones != self._sets[which].zones
            self._sets = sets
            self._airspace = dataclasses.replace(
                a, zones=union, file=file, file_zones=len(sets["file"]), topic_zones=len(sets["topic"]),
                version=a.version + changed, **({} if which == "file" else {"from_topic": True, "error": ""}))
            return union

    def _note_rejection(self, text: str, error: str | None = None) -> None:
        with self._lock:
            a = self._airspace
            self._airspace = dataclasses.replace(a, rejected=a.rejected + 1, last_rejection=text,
                                                 **({} if error is None else {"error": error}))

    # -- the aircraft's state and battery -------------------------------------------------------------
    @property
    def aircraft(self) -> AircraftStatus:
        with self._lock:
            return self._aircraft

    def set_configured_soc(self, soc: float) -> None:
        """The battery's configured initial charge (0-1): what an unknown (NaN) percentage plans with."""
        with self._lock:
            self._aircraft = dataclasses.replace(self._aircraft, configured_soc=float(soc))

    def set_state(self, state: StartState, received_s: float, max_age_s: float = 0.0) -> str | None:
        """An ``aircraft_state`` (a measured :class:`~evtol_wind_planner.mission.StartState`, time = its stamp)
        arrived at ``received_s``: the latest state, a standing rejection cleared - unless it is older than
        ``max_age_s`` (> 0) already, then it is rejected (:meth:`reject_state`) and the reason returned."""
        reason = _stale(state.time_s, received_s, max_age_s)
        if reason:
            self.reject_state(reason)
            return reason
        with self._lock:
            a = self._aircraft
            self._aircraft = dataclasses.replace(a, state=state, received_s=received_s, error="",
                                                 received=a.received + 1)
        return None

    def reject_state(self, reason: str) -> None:
        """A rejected ``aircraft_state``: counted, the latest good state kept; jobs from the state the worker
        takes carry the 'last aircraft_state rejected' warning until the next good one."""
        with self._lock:
            a = self._aircraft
            self._aircraft = dataclasses.replace(a, error=reason, received=a.received + 1, rejected=a.rejected + 1,
                                                 last_rejection=reason)

    def set_battery(self, soc: float | None, time_s: float, received_s: float, max_age_s: float = 0.0) -> str | None:
        """A ``battery_state`` (``soc`` 0-1, None: unknown - its NaN; ``time_s`` its stamp) arrived at
        ``received_s``; older than ``max_age_s`` (> 0) it is rejected (:meth:`reject_battery`), the reason
        returned."""
        reason = _stale(time_s, received_s, max_age_s)
        if reason:
            self.reject_battery(reason)
            return reason
        with self._lock:
            a = self._aircraft
            self._aircraft = dataclasses.replace(a, soc=soc, soc_unknown=soc is None, battery_time_s=time_s,
                                                 battery_error="", batteries=a.batteries + 1)
        return None

    def reject_battery(self, reason: str) -> None:
        """A rejected ``battery_state``: counted, the last good charge kept (warning on jobs until a good one)."""
        with self._lock:
            a = self._aircraft
            self._aircraft = dataclasses.replace(a, battery_error=reason, batteries=a.batteries + 1,
                                                 batteries_rejected=a.batteries_rejected + 1,
                                                 battery_last_rejection=reason)

    # -- what a job takes ---------------------------------------------------------------------------
    def snapshot(self) -> InputSnapshot:
        """The wind, the zones in force and the aircraft's state with their rejection states, read together
        (what the worker gives the job it takes)."""
        with self._lock:
            return InputSnapshot(self._wind, self._airspace, self._aircraft)


def _stale(stamp_s: float, received_s: float, max_age_s: float) -> str | None:
    """Why an aircraft_state / battery_state stamped ``stamp_s`` is too old on arrival at ``received_s`` (older
    than ``max_age_s`` > 0), or None."""
    age = received_s - stamp_s
    if max_age_s > 0 and age > max_age_s:
        return (f"stale: header.stamp {stamp_s:.3f} s is {age:.2f} s old on arrival; at most max_state_age_s "
                f"{max_age_s:g} s")
    return None
