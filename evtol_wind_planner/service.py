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
* **inputs**: every job is planned with the wind field and the zones in force when the worker TAKES it,
  read together from :attr:`PlanService.inputs` (:class:`~evtol_wind_planner.inputs.PlanInputs`: the kept
  and rejected state, the airspace union and the notes every result carries - their rules are in
  :mod:`~evtol_wind_planner.inputs`), passed to the planner as ``plan(mission, wind, ..., airspace=zones)``;
  the warm-up plans in the embedded default wind with no zones and no notes. A topic plan carries its
  field's age (``details["wind_age_s"]``, 'stale wind' beyond ``params["max_wind_age_s"]``). Requests
  refused before the worker took them (INACTIVE, QUEUE_OVERFLOW, SUPERSEDED, DEPARTURE_IN_PAST,
  INVALID_MISSION at intake) were not planned in any field and carry no note about it (they are WARN or
  ERROR anyway);
* **one worker**: :meth:`PlanService.configure` refuses to start a worker while the previous one is still
  inside a solve; a stopped worker is never revived;
* **from the aircraft's state** (in flight, issue 19): a job with ``from_state`` (a ``mission_request`` from
  frame ``aircraft``, or a re-plan) is its mission flown from the latest aircraft state, read from the same
  snapshot when the worker takes it (:meth:`~evtol_wind_planner.inputs.InputSnapshot.start_state`; the worker
  never waits for a state): none, or one older than ``params["max_state_age_s"]``, is ``STATE_UNAVAILABLE``
  naming why; its departure is the state's time (no DEPARTURE_IN_PAST at intake). Its result carries the
  state's notes (:meth:`~evtol_wind_planner.inputs.InputSnapshot.state_noted`);
* **re-plans**: :attr:`PlanService.replans` (:mod:`~evtol_wind_planner.replan`) learns every published topic
  plan, and :meth:`PlanService.state_arrived` - called at each accepted aircraft state - submits the re-plan
  it asks for: a ``topic`` job with the mission's request id, ``replan_reason`` in its result's details
  (whatever its status) and the active plan as its warm start.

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

from .airspace import Airspace
from .ensemble import EnsembleWind
from .inputs import AircraftStatus, AirspaceStatus, InputSnapshot, PlanInputs, wind_age
from .mission import Mission, MissionError
from .replan import ReplanPolicy, ReplanStatus
from .result import TIMING_KEYS, PlanResult

# AirspaceStatus, AircraftStatus and wind_age live in .inputs, ReplanStatus in .replan; re-exported for the
# status's readers (msg_adapters.report)
__all__ = ["KINDS", "NOT_AN_ID", "Job", "PlanService", "ServiceStatus", "AirspaceStatus", "AircraftStatus",
           "ReplanStatus", "wind_age"]

KINDS = ("topic", "service", "warmup")
NOT_AN_ID = ("", "0.000000000")            # request ids that identify nothing (an unset stamp)

# details a failure to publish a plan keeps from the plan, besides TIMING_KEYS and its warnings
_KEPT_KEYS = ("wind_age_s", "wind_rejected", "airspace_rejected", "replan_reason", "state_age_s", "state_rejected",
              "battery_rejected")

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
    from_state: bool = False           # planned from the aircraft's latest state (module docstring)
    replan_reason: str = ""            # a re-plan's reason (replan.py); "" for a request
    warm_start: PlanResult | None = None   # the plan to warm-start from (a re-plan: the active plan)
    taken: InputSnapshot | None = None     # what the worker gave it (set when it takes the job)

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
    wind: object                       # the WindField new jobs will use (inputs.WindStatus.field)
    wind_from_topic: bool
    wind_received_s: float             # now_s() when the current topic field arrived (nan: embedded default)
    wind_error: str                    # "last wind_field rejected: <reason>" ("" after a good one)
    winds_rejected: int
    now_s: float
    airspace: AirspaceStatus | None = None
    aircraft: AircraftStatus | None = None
    replan: ReplanStatus | None = None

    @property
    def wind_age_s(self) -> float | None:
        """The current field's age now (:func:`wind_age`); None for an embedded default."""
        return wind_age(self.wind, self.wind_from_topic, self.wind_received_s, self.now_s)[0]

    @property
    def wind_stale(self) -> bool:
        limit, age = self.params["max_wind_age_s"], self.wind_age_s
        return limit > 0 and age is not None and age > limit


def _ensemble_choices(wind, params: Mapping) -> dict:
    """An ensemble wind's keyword for the planner (issue 21): the ensemble_* parameters; {} for one field."""
    if not isinstance(wind, EnsembleWind):
        return {}
    return {"ensemble": {k: params.get(f"ensemble_{k}") for k in ("nominal", "risk", "plan")}}


class PlanService:
    """The bounded queue and its worker; thread-safe (submit from any thread, one worker solves). The wind
    and the zones jobs take are :attr:`inputs` (a :class:`~evtol_wind_planner.inputs.PlanInputs`: pass one to
    share it, else one is made for ``params["default_wind"]``); the caller updates them there."""

    def __init__(self, params: Mapping, *, publish: Callable[[PlanResult, object, Airspace], float],
                 report: Callable[[PlanResult], None], now_s: Callable[[], float] = time.time,
                 log_error: Callable[[str], None] = lambda text: None,
                 running: Callable[[], bool] = lambda: True, name: str = "planner",
                 inputs: PlanInputs | None = None):
        self._cv = threading.Condition()   # lock order: self._cv, then the inputs' lock (never the reverse)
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
        self.inputs = inputs if inputs is not None else PlanInputs(self._params["default_wind"])
        self.replans = ReplanPolicy()

    # -- parameters -----------------------------------------------------------------------------------
    @property
    def params(self) -> dict:
        """A copy of the current parameters."""
        with self._cv:
            return dict(self._params)

    def update_params(self, changes: Mapping) -> None:
        """Apply (already validated) parameter values; the embedded default wind follows ``default_wind``
        (:meth:`PlanInputs.set_default_wind`). Queued jobs see the new values when the worker takes them. An
        ``airspace_file`` is (re)loaded first (:meth:`PlanInputs.load_airspace_file`): if it raises
        AirspaceError, nothing changes."""
        if "airspace_file" in changes:
            self.inputs.load_airspace_file(changes["airspace_file"])
        with self._cv:
            self._params.update(changes)
            self.inputs.set_default_wind(self._params["default_wind"])

    def status(self) -> ServiceStatus:
        now = self._now_s()
        with self._cv:
            taken = self.inputs.snapshot()
            w = taken.wind
            return ServiceStatus(self._state, len(self._queue), self._counts["received"], self._counts["ok"],
                                 self._counts["failed"], self._last, dict(self._params), w.field, w.from_topic,
                                 w.received_s, f"last wind_field rejected: {w.rejected}" if w.rejected else "",
                                 w.rejections, now, airspace=taken.airspace, aircraft=taken.aircraft,
                                 replan=self.replans.status())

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

    def state_arrived(self) -> Job | None:
        """An aircraft state was accepted (the caller stored it in :attr:`inputs`): the re-plan policy's
        verdict on it; the re-plan it asks for is submitted and returned (None: none)."""
        taken = self.inputs.snapshot()
        if taken.aircraft.state is None:
            return None
        hit = self.replans.check(taken.aircraft.state, taken.wind.version, taken.airspace.version, self.params,
                                 time.monotonic())
        if hit is None:
            return None
        active, reason = hit
        job = Job(active.mission, "topic", from_state=True, replan_reason=reason, warm_start=active.result)
        self.submit(job)
        return job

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
        p, wind = params or self._params, wind or self.inputs.wind.field
        return PlanResult.failure(status, message, p["mode"], p["speed"], wind.describe(),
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
                params, active, state = dict(self._params), self._active, self._state
                taken = self.inputs.snapshot()   # with the job: the field and the zones it is planned with
            if job.kind == "warmup":
                taken = InputSnapshot.embedded(params["default_wind"])
            job.taken = taken
            wind, zones, noted = taken.field, taken.zones, taken.noted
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
            mission, took_s = job.mission, self._now_s()     # the clock when the worker took it
            if job.from_state and job.kind != "warmup":
                mission, refused = self._from_state(job, taken, params, took_s)
                if refused is not None:
                    self._finish(job, noted(refused))
                    continue
            try:
                if plan is None:
                    raise RuntimeError(broken)
                result = plan(mission, wind, params["mode"], params["speed"],
                              max_wall_time_s=params["solve_time_limit_s"], airspace=zones,
                              **({"profile": "full"} if params.get("profile") == "full" else {}),
                              **_ensemble_choices(wind, params),
                              **({"warm_start": job.warm_start} if job.warm_start is not None else {}))
                if job.kind != "warmup":
                    result = taken.with_wind_age(result, mission, self._now_s(), params["max_wind_age_s"])
            except Exception as e:  # noqa: BLE001 - a bug in a solve must not kill the server
                result = self.failure(job.mission, "SOLVER_ERROR", f"{type(e).__name__}: {e}", wind=wind,
                                      params=params)
            if job.from_state and job.kind != "warmup":
                result = taken.state_noted(result, took_s, params.get("max_state_age_s", 0.0))
            try:
                self._finish(job, noted(result), wind, zones)
            except Exception as e:  # noqa: BLE001 - e.g. the node is being destroyed at shutdown
                job.complete()
                if stop.is_set() or not self._running():
                    return
                self._log_error(f"request {job.mission.request_id}: could not publish: {e}")

    def _from_state(self, job: Job, taken: InputSnapshot, params: Mapping,
                    now: float) -> tuple[Mission, PlanResult | None]:
        """(the job's mission from the latest aircraft state at ``now``, None), or (its mission, the refusal
        naming why)."""
        what = f"re-plan ({job.replan_reason})" if job.replan_reason else "mission_request from frame 'aircraft'"
        state, why = taken.start_state(now, params.get("max_state_age_s", 0.0))
        refused = None
        if state is None:
            refused = self.failure(job.mission, "STATE_UNAVAILABLE", f"{what}: {why}", wind=taken.field, params=params)
        else:
            try:
                return job.mission.from_state(state), None
            except MissionError as e:
                refused = self.failure(job.mission, "INVALID_MISSION", f"{what}: aircraft_state: {e}",
                                       wind=taken.field, params=params)
        return job.mission, taken.state_noted(refused, now, params.get("max_state_age_s", 0.0))

    def _finish(self, job: Job, result: PlanResult, wind=None, zones: Airspace | None = None):
        """Publish (topic jobs that planned OK), report, and wake whoever waits for the job."""
        if math.isfinite(job.started_s):  # the latency breakdown of the report (TIMING_KEYS)
            result = dataclasses.replace(result, details={
                **result.details, "queue_wait_ms": (job.started_s - job.received_s) * 1e3})
        if job.replan_reason:
            result = dataclasses.replace(result, details={**result.details, "replan_reason": job.replan_reason})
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
                    if job.taken is not None:   # the aircraft flies it now: the re-plan policy's active mission
                        self.replans.published(job.mission, result, job.taken.wind.version,
                                               job.taken.airspace.version)
                except Exception as e:  # noqa: BLE001 - ValueError (a stamp a Time cannot hold), or any bug
                    reason = str(e) if isinstance(e, ValueError) else f"{type(e).__name__}: {e}"
                    failed = self.failure(job.mission, "SOLVER_ERROR", f"plan not publishable: {reason}", wind=wind)
                    kept = {k: result.details[k] for k in (*TIMING_KEYS, *_KEPT_KEYS) if k in result.details}
                    failed = dataclasses.replace(failed, details={**failed.details, **kept})
                    for warning in result.warnings:   # the caveats of the plan hold for its failure too
                        failed = failed.with_warning(warning)
                    result = job.result = failed
        finally:  # every request gets its report, whatever publishing did
            if job.replan_reason:
                self.replans.finished()
            self.report(result)
            job.complete()
