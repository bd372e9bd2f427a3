"""The planner server's request queue and its one worker, without ROS: plain Python, testable as such.

A :class:`PlanService` takes :class:`Job` s (a mission and its kind: ``topic`` | ``service`` | ``warmup``)
into a bounded queue and plans them in order on ONE worker thread (CasADi: one solver thread per process),
which builds the planner itself (``make_planner``, called on that thread) and calls it per job. The rules,
all here and nowhere else:

* **inactive**: a job submitted while the service is not active gets an ``INACTIVE`` report, and so does a
  queued job when the service is deactivated (nothing is dropped silently);
* **supersede**: a job with the same request id and kind as a queued one replaces it in its place; the old
  one gets ``SUPERSEDED``. Empty ids and the zero stamp ``0.000000000`` are not ids and never supersede;
* **overflow**: beyond ``params["queue_size"]`` queued jobs a new one gets ``QUEUE_OVERFLOW``;
* **stale request**: a job that waited longer than ``params["max_request_age_s"]`` (0 = no limit) before the
  worker took it gets ``STALE_REQUEST``; a departure further than ``params["max_departure_lag_s"]`` in the
  past is ``DEPARTURE_IN_PAST`` (:meth:`PlanService.departure_failure`, checked by the caller at intake);
* **wind age**: a plan made with a field from the topic carries ``details["wind_age_s"]``, and a 'stale
  wind' warning (level WARN) beyond ``params["max_wind_age_s"]`` (0 = no limit);
* **rejected wind**: while the LAST ``wind_field`` received was rejected (:meth:`PlanService.reject_wind`;
  cleared by the next good one, :meth:`PlanService.set_wind`), jobs are still planned - and topic plans
  published - in the kept field (the last good one, else the embedded default): a field that is known and
  was good beats no plan at all, and the consumer decides. Every result of such a job, whatever its status,
  carries ``details["wind_rejected"]`` (the reason) and the warning ``"last wind_field rejected (<reason>);
  planned in <kept field>"`` (level at least WARN). The state is read when the worker TAKES a job, together
  with the field: a rejection (or a good cloud) arriving during a solve changes the next job, not the one in
  flight, whose report describes the field it was really planned in. Requests refused before the worker
  took them (INACTIVE, QUEUE_OVERFLOW, SUPERSEDED, DEPARTURE_IN_PAST, INVALID_MISSION at intake) were not
  planned in any field and do not name it (they are WARN or ERROR anyway);
* **airspace**: every job is planned with the zones in force when the worker TAKES it (like the wind: a
  zone set arriving during a solve changes the next job, not the one in flight), passed to the planner as
  ``airspace=`` - an empty :class:`~evtol_wind_planner.airspace.Airspace` when there are none, so every plan
  report carries ``zones_considered``; the warm-up plans with an empty one (a zone on the warm-up route must
  not fail ``configure``). The zones in force are the UNION of two sets: the ``airspace_file`` parameter's
  (:meth:`PlanService.load_airspace_file`: the standing zones configured with the node, e.g. airports) and
  the ``airspace`` topic's (:meth:`PlanService.set_topic_airspace`: the ones that change at run time, e.g.
  TFRs; an empty collection clears them, never the file's). A union because the two sources are owned by
  different people: a run-time publisher that restarts or clears its set must not lift the standing zones,
  and an extra zone errs on the safe side. Names must be unique across both (an update repeating a name of
  the other set is rejected with the reason). A rejected update (:meth:`PlanService.reject_airspace`, or a
  file that does not load) keeps the zones in force; while the LAST ``airspace`` message stands rejected,
  every job the worker takes carries ``details["airspace_rejected"]`` and the warning ``"last airspace
  message rejected (<reason>); planned with <zones in force>"`` (level at least WARN), as for the wind;
* **one worker**: :meth:`PlanService.configure` refuses to start a worker while the previous one is still
  inside a solve; a stopped worker is never revived.

The caller supplies the edges as callables: ``publish(result, wind, zones) -> float`` (puts a planned topic
request out, ``zones`` the Airspace it was planned with; returns ``time.monotonic()`` when the
latency-relevant part was out), ``report(result)`` (every job's one report), ``now_s()`` (the clock
departure times and wind stamps are on, epoch s), ``log_error(text)`` and ``running()`` (False once the
host is shutting down: the worker then ends instead of logging).
The ROS node (``nodes/planner_node.py``) passes publishers; the tests pass lists.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Callable, Mapping

from .airspace import Airspace, AirspaceError
from .mission import Mission
from .result import TIMING_KEYS, PlanResult
from .wind import paper_wind

__all__ = ["KINDS", "NOT_AN_ID", "Job", "PlanService", "ServiceStatus", "AirspaceStatus", "wind_age",
           "wind_rejected_warning", "airspace_rejected_warning"]

KINDS = ("topic", "service", "warmup")
NOT_AN_ID = ("", "0.000000000")            # request ids that identify nothing (an unset stamp)

# details a failure to publish a plan keeps from the plan, besides TIMING_KEYS and its warnings
_KEPT_KEYS = ("wind_age_s", "wind_rejected", "airspace_rejected")

PlanFn = Callable[..., PlanResult]   # plan(mission, wind, mode, speed, max_wall_time_s=..., airspace=...) -> PlanResult


@dataclass
class Job:
    """One request on its way through the queue; ``on_done(job)`` is called once when it has its result."""

    mission: Mission
    kind: str                          # one of KINDS
    received_s: float = field(default_factory=time.monotonic)
    on_done: Callable[["Job"], None] | None = None
    result: PlanResult | None = None
    started_s: float = math.nan        # when the worker took it (time.monotonic, as received_s)
    done: threading.Event = field(default_factory=threading.Event)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"Job.kind: {self.kind!r} unknown; one of {list(KINDS)}")

    def complete(self) -> None:
        """Wake whoever waits for this job (``done``, ``on_done``)."""
        self.done.set()
        if self.on_done is not None:
            self.on_done(self)


@dataclass(frozen=True)
class ServiceStatus:
    """A consistent snapshot of the service (for diagnostics), taken at ``now_s``."""

    state: str                         # unconfigured | inactive | active | finalized
    queue_length: int
    received: int                      # jobs submitted (accepted or not)
    ok: int                            # reports with an OK-class status (PlanResult.ok)
    failed: int
    last: PlanResult | None
    params: dict
    wind: object                       # the WindField new jobs will use
    wind_from_topic: bool
    wind_received_s: float             # now_s() when the current topic field arrived (nan: embedded default)
    wind_error: str                    # why the last topic field was rejected ("" after a good one)
    winds_rejected: int
    now_s: float
    airspace: "AirspaceStatus | None" = None

    @property
    def wind_age_s(self) -> float | None:
        """The current field's age now (:func:`wind_age`); None for an embedded default."""
        return wind_age(self.wind, self.wind_from_topic, self.wind_received_s, self.now_s)[0]

    @property
    def wind_stale(self) -> bool:
        limit, age = self.params["max_wind_age_s"], self.wind_age_s
        return limit > 0 and age is not None and age > limit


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

    def describe(self) -> str:
        where = [f"{self.file_zones} from airspace_file {self.file}" if self.file else "",
                 f"{self.topic_zones} from the airspace topic" if self.from_topic else ""]
        where = ", ".join(w for w in where if w)
        return f"{len(self.zones)} zone(s)" + (f" ({where})" if where else " (no airspace_file, no airspace message)")


def airspace_rejected_warning(reason: str, kept: str) -> str:
    """The warning on a plan made while the last ``airspace`` message was rejected for ``reason``; ``kept``
    describes the zones it was planned with."""
    return f"last airspace message rejected ({reason}); planned with {kept}"


def wind_rejected_warning(reason: str, kept) -> str:
    """The warning on a plan made while the last ``wind_field`` was rejected for ``reason``; ``kept`` is the
    field it was planned in."""
    return f"last wind_field rejected ({reason}); planned in {kept.describe()}"


def wind_age(wind, from_topic: bool, received_s: float, at_s: float) -> tuple[float | None, str]:
    """How old a wind field is at time ``at_s`` (a departure, or now; s): ``at_s`` minus its valid time, or
    the time since it arrived when it has no stamp; (None, "") for an embedded default."""
    if not from_topic:
        return None, ""
    valid = getattr(wind, "valid_time_s", None)
    if valid:
        return at_s - valid, "departure time minus the field's valid time"
    return at_s - received_s, "time since it arrived (the field has no valid time)"


class PlanService:
    """The bounded queue and its worker; thread-safe (submit from any thread, one worker solves)."""

    def __init__(self, params: Mapping, *, publish: Callable[[PlanResult, object], float],
                 report: Callable[[PlanResult], None], now_s: Callable[[], float] = time.time,
                 log_error: Callable[[str], None] = lambda text: None,
                 running: Callable[[], bool] = lambda: True, name: str = "planner"):
        self._cv = threading.Condition()
        self._queue: deque[Job] = deque()
        self._params = dict(params)
        self._publish, self._report_fn, self._now_s, self._log_error = publish, report, now_s, log_error
        self._running = running
        self._name = name
        self._active = False
        self._state = "unconfigured"
        self._worker: threading.Thread | None = None
        self._worker_stop = threading.Event()   # each worker has its own: a late one can never be revived
        self._counts = {"received": 0, "ok": 0, "failed": 0}
        self._last: PlanResult | None = None
        self._wind = paper_wind(self._params["default_wind"])
        self._wind_from_topic = False
        self._wind_received_s = math.nan
        self._wind_rejected = ""           # why the last wind_field was rejected ("" after a good one)
        self._winds_rejected = 0
        # zones (module docstring, "airspace"): the file's and the topic's set, and their union in force
        self._zones = {"file": Airspace(source="airspace_file"), "topic": Airspace(source="airspace topic")}
        self._airspace_file, self._airspace_from_topic = "", False
        self._airspace_rejected, self._airspaces_rejected, self._airspace_last_rejection = "", 0, ""
        self._airspace = Airspace()

    # -- parameters and wind ------------------------------------------------------------------------
    @property
    def params(self) -> dict:
        """A copy of the current parameters."""
        with self._cv:
            return dict(self._params)

    def update_params(self, changes: Mapping) -> None:
        """Apply (already validated) parameter values; the embedded default wind follows ``default_wind``
        until a field came from the topic. Queued jobs see the new values when the worker takes them. An
        ``airspace_file`` is (re)loaded first (:meth:`load_airspace_file`): if it raises AirspaceError,
        nothing changes."""
        if "airspace_file" in changes:
            self.load_airspace_file(changes["airspace_file"])
        with self._cv:
            old_default = self._params["default_wind"]
            self._params.update(changes)
            if not self._wind_from_topic and self._params["default_wind"] != old_default:
                self._wind = paper_wind(self._params["default_wind"])

    def set_wind(self, wind, received_s: float) -> str | None:
        """A field from the topic, arrived at ``received_s`` (now_s clock): jobs the worker has not started
        yet plan with it. Returns a 'stale wind' warning when it is already older than ``max_wind_age_s``."""
        with self._cv:
            self._wind, self._wind_from_topic, self._wind_rejected = wind, True, ""
            self._wind_received_s = received_s
            limit = self._params["max_wind_age_s"]
        age, _ = wind_age(wind, True, received_s, received_s)
        if limit > 0 and age > limit:
            return f"stale wind: {wind.describe()} is {age:.1f} s old (valid time vs now; max_wind_age_s {limit:g} s)"
        return None

    def reject_wind(self, reason: str) -> str:
        """Count a rejected field and keep the current one; returns the kept field's description. Until the
        next good field (:meth:`set_wind`), jobs the worker takes carry the 'last wind_field rejected'
        warning (module docstring, "rejected wind")."""
        with self._cv:
            self._wind_rejected = reason
            self._winds_rejected += 1
            return self._wind.describe()

    # -- airspace (module docstring, "airspace") -------------------------------------------------------
    def load_airspace_file(self, path: str) -> Airspace:
        """Read ``path`` ("" = no file) as the file's zones (jobs not yet started plan with them); returns the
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
        self._note_rejection(f"airspace message: {reason}")
        with self._cv:
            self._airspace_rejected = reason
        return self.airspace_status().describe()

    def airspace_status(self) -> AirspaceStatus:
        with self._cv:
            return AirspaceStatus(self._airspace, self._airspace_file, len(self._zones["file"]),
                                  len(self._zones["topic"]), self._airspace_from_topic, self._airspace_rejected,
                                  self._airspaces_rejected, self._airspace_last_rejection)

    def _set_zones(self, which: str, zones: Airspace, path: str = "") -> Airspace:
        with self._cv:
            sets = {**self._zones, which: zones}
            file = path if which == "file" else self._airspace_file
            # the union in force; Airspace raises AirspaceError naming a zone name both sets use
            union = Airspace(sets["file"].zones + sets["topic"].zones,
                             source=f"airspace_file {file!r} + airspace topic" if file else "airspace topic")
            self._zones, self._airspace = sets, union
            if which == "file":
                self._airspace_file = path
            else:
                self._airspace_from_topic, self._airspace_rejected = True, ""
            return union

    def _note_rejection(self, text: str) -> None:
        with self._cv:
            self._airspaces_rejected += 1
            self._airspace_last_rejection = text

    def status(self) -> ServiceStatus:
        now = self._now_s()
        with self._cv:
            return ServiceStatus(self._state, len(self._queue), self._counts["received"], self._counts["ok"],
                                 self._counts["failed"], self._last, dict(self._params), self._wind,
                                 self._wind_from_topic, self._wind_received_s,
                                 f"last wind_field rejected: {self._wind_rejected}" if self._wind_rejected else "",
                                 self._winds_rejected, now, airspace=self.airspace_status())

    # -- lifecycle ------------------------------------------------------------------------------------
    def configure(self, make_planner: Callable[[], PlanFn], warmup: Mission,
                  timeout_s: float = 300.0) -> tuple[bool, str, PlanResult | None]:
        """Start the worker (it calls ``make_planner()`` on its thread) and plan ``warmup`` first, with the
        embedded default wind. (ok, reason, warm-up result); on failure the worker is stopped again. A
        :meth:`stop` from another thread (the process's signal handling) ends the wait at once: (False,
        "stopped during the warm-up plan", None), the worker left to end its solve on its own."""
        if self._worker is not None and self._worker.is_alive():
            # a previous worker did not finish its last solve within the join: a second one would solve
            # in parallel with it (CasADi: one solver thread per process)
            return False, "the previous worker is still finishing a solve; configure again later", None
        stop = self._worker_stop = threading.Event()
        self._worker = threading.Thread(target=self._work, args=(stop, make_planner),
                                        name=f"{self._name}-solver", daemon=True)
        self._worker.start()
        job = Job(warmup, "warmup", on_done=lambda j: self._wake())
        with self._cv:
            self._queue.appendleft(job)
            self._cv.notify_all()
            self._cv.wait_for(lambda: job.done.is_set() or stop.is_set(), timeout=timeout_s)
        if stop.is_set() and not job.done.is_set():
            return False, "stopped during the warm-up plan", None
        if not job.done.is_set() or job.result is None or not job.result.ok:
            msg = job.result.message if job.result is not None else f"no answer within {timeout_s:g} s"
            self.stop()
            return False, f"warm-up plan failed: {msg}", job.result
        with self._cv:
            self._state = "inactive"
        return True, "", job.result

    def _wake(self) -> None:
        with self._cv:
            self._cv.notify_all()

    def activate(self) -> None:
        with self._cv:
            self._active = True
            self._state = "active"

    def deactivate(self) -> None:
        """Stop serving: every queued job is reported INACTIVE."""
        with self._cv:
            self._active = False
            if self._state == "active":
                self._state = "inactive"
            pending = list(self._queue)
            self._queue.clear()
        for job in pending:
            self._finish(job, self.failure(job.mission, "INACTIVE", "the planner was deactivated before this "
                                                                    "request started"))

    def cleanup(self) -> None:
        """Back to unconfigured: the worker is stopped (joined)."""
        self.stop()
        with self._cv:
            self._state = "unconfigured"

    def shutdown(self) -> None:
        """Finalized: queued jobs are reported INACTIVE; the worker is told to stop (not joined)."""
        self.deactivate()
        self.stop(join=False)
        with self._cv:
            self._state = "finalized"

    def stop(self, join: bool = True) -> None:
        """Stop the worker; the thread is kept until it has really ended, so that configure cannot start a
        second one beside a worker still inside a solve."""
        with self._cv:
            self._worker_stop.set()
            self._cv.notify_all()
        w = self._worker
        if join and w is not None and w is not threading.current_thread():
            w.join(timeout=float(self._params["solve_time_limit_s"]) + 10.0)
        if w is not None and not w.is_alive():
            self._worker = None

    @property
    def worker_alive(self) -> bool:
        return self._worker is not None and self._worker.is_alive()

    # -- intake ---------------------------------------------------------------------------------------
    def submit(self, job: Job) -> None:
        """Queue a job, or answer it at once (INACTIVE, QUEUE_OVERFLOW); a queued job with the same id and
        kind is replaced and reported SUPERSEDED."""
        rejected = superseded = None
        with self._cv:
            self._counts["received"] += 1
            rid = job.mission.request_id
            if not self._active:
                rejected = self.failure(job.mission, "INACTIVE", f"the planner is {self._state}; activate it "
                                                                 f"through ~/change_state")
            else:
                same = [i for i, q in enumerate(self._queue)
                        if q.kind == job.kind and rid not in NOT_AN_ID and q.mission.request_id == rid]
                if same:
                    superseded = self._queue[same[0]]
                    self._queue[same[0]] = job
                elif len(self._queue) >= self._params["queue_size"]:
                    rejected = self.failure(job.mission, "QUEUE_OVERFLOW", f"queue full ({len(self._queue)} of "
                                                                           f"queue_size {self._params['queue_size']})")
                else:
                    self._queue.append(job)
                self._cv.notify_all()
        if superseded is not None:
            self._finish(superseded, self.failure(superseded.mission, "SUPERSEDED", f"replaced by a newer request "
                                                                                    f"with the same id {rid}"))
        if rejected is not None:
            self._finish(job, rejected)

    def queued(self) -> list[Mission]:
        """The missions waiting, in the order the worker will take them."""
        with self._cv:
            return [j.mission for j in self._queue]

    def departure_failure(self, mission: Mission, label: str) -> PlanResult | None:
        """DEPARTURE_IN_PAST when the departure lies more than ``max_departure_lag_s`` behind ``now_s()``."""
        lag = self._params["max_departure_lag_s"]
        behind = self._now_s() - mission.departure_time_s
        if lag > 0 and behind > lag:
            return self.failure(mission, "DEPARTURE_IN_PAST",
                                f"{label}.header.stamp (departure time): {mission.departure_time_s:.3f} s is "
                                f"{behind:.1f} s in the past; at most max_departure_lag_s {lag:g} s (0 = now)")
        return None

    def failure(self, mission: Mission | None, status: str, message: str, rid: str = "", wind=None,
                params: Mapping | None = None) -> PlanResult:
        """A failure result; ``params`` is the worker's snapshot for a job it took (mode and speed as
        planned, not as the parameters may have changed since)."""
        p = params or self._params
        return PlanResult.failure(status, message, p["mode"], p["speed"], (wind or self._wind).describe(),
                                  request_id=mission.request_id if mission is not None else rid)

    def report(self, result: PlanResult) -> None:
        """Count a result and hand it to ``report`` (also for requests refused before they became jobs)."""
        with self._cv:
            self._last = result
            self._counts["ok" if result.ok else "failed"] += 1
        self._report_fn(result)

    # -- the worker -----------------------------------------------------------------------------------
    def _work(self, stop: threading.Event, make_planner: Callable[[], PlanFn]):
        try:
            plan, broken = make_planner(), ""
        except Exception as e:  # noqa: BLE001 - answer every job (the warm-up first) instead of dying silently
            plan, broken = None, f"the planner could not be built: {type(e).__name__}: {e}"
        while True:
            with self._cv:
                while not self._queue and not stop.is_set():
                    self._cv.wait()
                if stop.is_set():
                    return
                job = self._queue.popleft()
                job.started_s = time.monotonic()
                wind, params, active, state = self._wind, dict(self._params), self._active, self._state
                from_topic, received_s = self._wind_from_topic, self._wind_received_s
                rejected = self._wind_rejected      # with the field: what this job is planned in
                zones, zones_rejected = self._airspace, self._airspace_rejected   # and the zones in force
            if job.kind == "warmup":
                wind, rejected = paper_wind(params["default_wind"]), ""
                zones, zones_rejected = Airspace(), ""

            def noted(r: PlanResult) -> PlanResult:   # the caveats of what this job was taken with
                return self._zones_noted(self._noted(r, rejected, wind), zones_rejected, zones)
            if job.kind != "warmup" and not active:
                self._finish(job, noted(self.failure(job.mission, "INACTIVE", f"the planner is {state}",
                                                     wind=wind, params=params)))
                continue
            age = time.monotonic() - job.received_s
            if job.kind != "warmup" and params["max_request_age_s"] > 0 and age > params["max_request_age_s"]:
                self._finish(job, noted(self.failure(
                    job.mission, "STALE_REQUEST", f"waited {age:.3f} s in the queue, more than max_request_age_s "
                    f"{params['max_request_age_s']:g} s", wind=wind, params=params)))
                continue
            try:
                if plan is None:
                    raise RuntimeError(broken)
                result = plan(job.mission, wind, params["mode"], params["speed"],
                              max_wall_time_s=params["solve_time_limit_s"], airspace=zones,
                              **({"profile": "full"} if params.get("profile") == "full" else {}))
                if job.kind != "warmup":
                    result = self._with_wind_age(result, wind, from_topic, received_s, params, job.mission)
            except Exception as e:  # noqa: BLE001 - a bug in a solve must not kill the server
                result = self.failure(job.mission, "SOLVER_ERROR", f"{type(e).__name__}: {e}", wind=wind,
                                      params=params)
            try:
                self._finish(job, noted(result), wind, zones)
            except Exception as e:  # noqa: BLE001 - e.g. the node is being destroyed at shutdown
                job.complete()
                if stop.is_set() or not self._running():
                    return
                self._log_error(f"request {job.mission.request_id}: could not publish: {e}")

    @staticmethod
    def _noted(result: PlanResult, rejected: str, wind) -> PlanResult:
        """``result`` with the 'last wind_field rejected' warning when the job was taken while the last
        ``wind_field`` stood rejected for ``rejected`` (its reason; "" = not rejected)."""
        if not rejected:
            return result
        return result.with_warning(wind_rejected_warning(rejected, wind), wind_rejected=rejected)

    @staticmethod
    def _zones_noted(result: PlanResult, rejected: str, zones: Airspace) -> PlanResult:
        """``result`` with the 'last airspace message rejected' warning when the job was taken while the
        last ``airspace`` message stood rejected for ``rejected`` ("" = not rejected)."""
        if not rejected:
            return result
        return result.with_warning(airspace_rejected_warning(rejected, f"{len(zones)} zone(s) in force"),
                                   airspace_rejected=rejected)

    def _with_wind_age(self, result: PlanResult, wind, from_topic: bool, received_s: float, params: Mapping,
                       mission: Mission) -> PlanResult:
        """The result with ``wind_age_s`` (and a 'stale wind' warning: level WARN) when the wind came from the
        topic. Age: departure time minus the field's valid time; for a field without a stamp, the time since
        it arrived (at the later of now and the departure)."""
        stamped = bool(getattr(wind, "valid_time_s", None))
        at = mission.departure_time_s if stamped else max(mission.departure_time_s, self._now_s())
        age, basis = wind_age(wind, from_topic, received_s, at)
        if age is None:
            return result
        result = dataclasses.replace(result, details={**result.details, "wind_age_s": age})
        limit = params["max_wind_age_s"]
        if limit > 0 and age > limit:
            return result.with_warning(f"stale wind: {wind.describe()} is {age:.1f} s old ({basis}); "
                                       f"max_wind_age_s {limit:g} s")
        return result

    def _finish(self, job: Job, result: PlanResult, wind=None, zones: Airspace | None = None):
        """Publish (topic jobs that planned OK), report, and wake whoever waits for the job."""
        if math.isfinite(job.started_s):  # the latency breakdown of the report (TIMING_KEYS)
            result = dataclasses.replace(result, details={
                **result.details, "queue_wait_ms": (job.started_s - job.received_s) * 1e3})
        job.result = result
        if job.kind == "warmup":
            job.complete()
            return
        try:
            if job.kind == "topic" and result.ok:
                try:
                    t = time.monotonic()
                    paths_out = self._publish(result, wind, zones if zones is not None else Airspace())
                    result = dataclasses.replace(result, details={**result.details,
                                                                  "publish_ms": (paths_out - t) * 1e3})
                    job.result = result
                except Exception as e:  # noqa: BLE001 - ValueError (a stamp a Time cannot hold), or any bug
                    reason = str(e) if isinstance(e, ValueError) else f"{type(e).__name__}: {e}"
                    failed = self.failure(job.mission, "SOLVER_ERROR", f"plan not publishable: {reason}", wind=wind)
                    kept = {k: result.details[k] for k in (*TIMING_KEYS, *_KEPT_KEYS) if k in result.details}
                    failed = dataclasses.replace(failed, details={**failed.details, **kept})
                    for warning in result.warnings:   # the caveats of the plan hold for its failure too
                        failed = failed.with_warning(warning)
                    result = job.result = failed
        finally:  # every request gets its report, whatever publishing did
            self.report(result)
            job.complete()
