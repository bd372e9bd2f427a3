"""The planner server: one lifecycle node class for both planners (``mode`` is a parameter).

``planner_node`` runs it as ``wind_optimal_planner`` (mode ``wind_optimal``), ``great_circle_node`` as
``great_circle_planner`` (mode ``great_circle``). The node only converts (``msg_adapters``), queues, calls
the core ``Planner`` and publishes; the interface is documented in README.md, "ROS 2 interface".

Threads: the executor (a SingleThreadedExecutor) runs subscriptions, the ``~/get_plan`` service, parameter
and lifecycle services and the diagnostics timer; ONE worker thread owns the ``Planner`` and runs every solve
(CasADi: one solver thread per process), taking requests in order from a bounded queue. A ``~/get_plan``
call is queued like a topic request; its callback is a coroutine that awaits the worker's answer, so it
blocks no other callback. (rclpy's MultiThreadedExecutor added 2-250 ms of latency per message on this
2-core machine - measured with an echo node - against 0.6 ms for the single-threaded one.) A wind update
replaces the field the worker reads when it *starts* a request.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import threading
import time
from collections import deque
from dataclasses import dataclass, field

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Path
from nav_msgs.srv import GetPlan
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.lifecycle import Node as LifecycleNode
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from sensor_msgs.msg import NavSatFix, PointCloud2
from std_msgs.msg import Header
from visualization_msgs.msg import MarkerArray

from evtol_wind_planner.config import ConfigError, load_aircraft, load_config, load_planner
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.paper import routes
from evtol_wind_planner.result import PlanResult
from evtol_wind_planner.wind import paper_wind
from msg_adapters import GEODETIC_FRAME, AdapterError
from msg_adapters.markers import plan_markers
from msg_adapters.mission import get_plan_to_mission, path_to_mission
from msg_adapters.path import (enu_origin, origin_to_navsatfix, result_to_enu_path_cdr, result_to_geodetic_path,
                               result_to_geodetic_path_cdr)
from msg_adapters.report import TIMING_KEYS, report_array, result_to_status
from msg_adapters.stamps import request_id, time_to_s
from msg_adapters.wind_cloud import cloud_to_grid

from .process import StartupError, run_node

PLANNER_MODES = ("wind_optimal", "great_circle")
SPEEDS = ("fixed", "free")
DEFAULT_WINDS = ("calm", "dfw", "ny", "dfw-simulated")

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     history=HistoryPolicy.KEEP_LAST)
REQUESTS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE,
                      history=HistoryPolicy.KEEP_LAST)
REPORTS = REQUESTS
# The node's own ends of mission_request and ~/plan_report keep more than the contract's depth 10 (QoS
# compatibility does not depend on depth): a burst of requests is neither dropped from the subscription's
# history before the executor takes it, nor are its reports overwritten in the writer's history before a
# reliable reader acknowledged them. Every request gets its report; none is lost inside DDS on this side.
REQUEST_BUFFER = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)


@dataclass
class Job:
    """One request on its way through the queue."""

    mission: Mission
    kind: str                          # "topic" | "service" | "warmup"
    received_s: float = field(default_factory=time.monotonic)
    done: threading.Event | None = None
    result: PlanResult | None = None
    started_s: float = math.nan        # when the worker took it (time.monotonic, as received_s)
    future: Future | None = None       # ~/get_plan: the coroutine awaits it
    executor: object = None            # ... and this executor must be woken when it completes

    def complete(self) -> None:
        """Wake whoever waits for this job (configure's warm-up, a ~/get_plan coroutine)."""
        if self.done is not None:
            self.done.set()
        if self.future is not None and not self.future.done():
            self.future.set_result(self.result)
            if self.executor is not None:
                self.executor.wake()


def _params_spec(mode: str) -> dict:
    """name -> (default, descriptor); validation ranges live in the descriptors and in _check."""
    d = ParameterDescriptor
    return {
        "mode": (mode, d(description=f"planning mode: {' | '.join(PLANNER_MODES)}")),
        "speed": ("fixed", d(description="speed policy: fixed (V_cruise held) | free (airspeed optimised)")),
        "default_wind": ("calm", d(description="embedded wind used until a wind_field message arrives: "
                                               + " | ".join(DEFAULT_WINDS))),
        "queue_size": (10, d(description="bounded request queue; a request beyond it gets a QUEUE_OVERFLOW report",
                             integer_range=[IntegerRange(from_value=1, to_value=1000, step=1)])),
        "max_request_age_s": (60.0, d(description="a request that waited in the queue longer than this (s) gets a "
                                                  "STALE_REQUEST report; 0 = no limit",
                                      floating_point_range=[FloatingPointRange(from_value=0.0, to_value=86400.0)])),
        "solve_time_limit_s": (30.0, d(description="IPOPT wall-time limit per solve (s); hitting it is a TIMEOUT report",
                                       floating_point_range=[FloatingPointRange(from_value=0.001, to_value=3600.0)])),
        "max_departure_lag_s": (300.0, d(description="a request whose departure time lies further in the past than "
                                                     "this (s) gets a DEPARTURE_IN_PAST report; 0 = no limit",
                                         floating_point_range=[FloatingPointRange(from_value=0.0,
                                                                                  to_value=31_536_000.0)])),
        "max_wind_age_s": (3600.0, d(description="a plan made with a wind_field older than this (s; departure time "
                                                 "minus its valid time, or time since it arrived when it has no "
                                                 "stamp) is reported at level WARN 'stale wind'; 0 = no limit",
                                     floating_point_range=[FloatingPointRange(from_value=0.0,
                                                                              to_value=31_536_000.0)])),
        "max_wind_grid_points": (40401, d(description="a wind_field cloud with more than height x width points is "
                                                       "rejected (the NLP carries one coefficient per point; "
                                                       "40401 = 201 x 201)",
                                           integer_range=[IntegerRange(from_value=4, to_value=1_000_000, step=1)])),
        "planner_config": ("", d(description="path of the core's planner.yaml; empty = the installed config/ "
                                             "(or $EVTOL_WIND_PLANNER_CONFIG_DIR); read at configure")),
        "aircraft_config": ("", d(description="path of the core's aircraft.yaml; empty = the installed config/ "
                                              "(or $EVTOL_WIND_PLANNER_CONFIG_DIR); read at configure")),
        "autostart": (True, d(description="walk the lifecycle to active at start-up (configure + activate)",
                              read_only=True)),
    }


def _check(name: str, value) -> str | None:
    """The reason a parameter value is rejected, or None."""
    if name == "mode" and value not in PLANNER_MODES:
        return f"mode: {value!r} unknown; one of {list(PLANNER_MODES)}"
    if name == "speed" and value not in SPEEDS:
        return f"speed: {value!r} unknown; one of {list(SPEEDS)}"
    if name == "default_wind" and value not in DEFAULT_WINDS:
        return f"default_wind: {value!r} unknown; one of {list(DEFAULT_WINDS)}"
    if name == "queue_size" and not 1 <= value <= 1000:
        return f"queue_size: {value!r} outside [1, 1000]"
    if name == "max_request_age_s" and not (math.isfinite(value) and value >= 0):
        return f"max_request_age_s: {value!r} must be >= 0 (0 = no limit)"
    if name == "solve_time_limit_s" and not (math.isfinite(value) and 0 < value <= 3600):
        return f"solve_time_limit_s: {value!r} must be in (0, 3600]"
    if name in ("max_departure_lag_s", "max_wind_age_s") and not (math.isfinite(value) and 0 <= value <= 31_536_000):
        return f"{name}: {value!r} must be in [0, 31536000] (0 = no limit)"
    if name == "max_wind_grid_points" and not 4 <= value <= 1_000_000:
        return f"max_wind_grid_points: {value!r} outside [4, 1000000]"
    if name == "max_request_age_s" and value > 86400:
        return f"max_request_age_s: {value!r} must be in [0, 86400] (0 = no limit)"
    if name in ("planner_config", "aircraft_config") and value:
        try:
            (load_planner if name == "planner_config" else load_aircraft)(value)
        except ConfigError as e:
            return f"{name}: {e}"
    return None


class PlannerNode(LifecycleNode):
    def __init__(self, node_name: str = "wind_optimal_planner", mode: str = "wind_optimal", **kwargs):
        super().__init__(node_name, **kwargs)
        self._cv = threading.Condition()
        self._queue: deque[Job] = deque()
        self._active = False
        self._state = "unconfigured"
        self._worker: threading.Thread | None = None
        self._worker_stop = threading.Event()   # each worker has its own: a late one can never be revived
        self._config = None
        self._counts = {"received": 0, "published": 0, "failed": 0}
        self._last: PlanResult | None = None
        self._wind_error = ""
        self._pub_lock = threading.Lock()

        self._params = {}
        for name, (default, desc) in _params_spec(mode).items():
            self._params[name] = self.declare_parameter(name, default, desc).value
        for name, v in self._params.items():
            reason = _check(name, v)
            if reason:
                raise ValueError(f"parameter {reason}")
        self._wind = paper_wind(self._params["default_wind"])
        self._wind_from_topic = False
        self._wind_received_s = math.nan     # node clock (epoch s) when the current wind_field arrived
        self._wind_rejected = 0
        self.config_error = ""               # why the last configure failed (main prints it at start-up)
        self.quiet_config_errors = False     # main's autostart prints the reason itself, in one line
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self._path_pub = self.create_publisher(Path, "~/path", LATCHED)
        self._geo_pub = self.create_publisher(Path, "~/path_geodetic", LATCHED)
        self._origin_pub = self.create_publisher(NavSatFix, "~/enu_origin", LATCHED)
        self._marker_pub = self.create_publisher(MarkerArray, "~/markers", LATCHED)
        self._report_pub = self.create_publisher(DiagnosticArray, "~/plan_report", REQUEST_BUFFER)
        self._diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_subscription(PointCloud2, "wind_field", self._on_wind, LATCHED)
        self.create_subscription(Path, "mission_request", self._on_mission, REQUEST_BUFFER)
        # its own group: a coroutine holds its callback group until it returns, and in the node's default
        # (mutually exclusive) group a pending ~/get_plan would hold back every other callback
        self.create_service(GetPlan, "~/get_plan", self._on_get_plan, callback_group=ReentrantCallbackGroup())
        self.create_timer(1.0, self._publish_diagnostics)

    # -- parameters ---------------------------------------------------------------------------------
    def _on_set_parameters(self, params) -> SetParametersResult:
        for p in params:
            if p.name in self._params:
                reason = _check(p.name, p.value)
                if reason:
                    return SetParametersResult(successful=False, reason=reason)
        with self._cv:
            old_default = self._params["default_wind"]
            for p in params:
                if p.name in self._params:
                    self._params[p.name] = p.value
            if not self._wind_from_topic and self._params["default_wind"] != old_default:
                self._wind = paper_wind(self._params["default_wind"])
        return SetParametersResult(successful=True)

    # -- lifecycle ----------------------------------------------------------------------------------
    def on_configure(self, state) -> TransitionCallbackReturn:
        try:
            self._config = load_config(self._params["aircraft_config"] or None, self._params["planner_config"] or None)
        except ConfigError as e:
            self.config_error = str(e)
            if not self.quiet_config_errors:
                self.get_logger().error(f"configure: {e}")
            return TransitionCallbackReturn.FAILURE
        self.config_error = ""
        if self._worker is not None and self._worker.is_alive():
            # a previous worker did not finish its last solve within the join: a second one would solve
            # in parallel with it (CasADi: one solver thread per process)
            self.config_error = "the previous worker is still finishing a solve; configure again later"
            self.get_logger().error(f"configure: {self.config_error}")
            return TransitionCallbackReturn.FAILURE
        self._worker_stop = threading.Event()
        self._worker = threading.Thread(target=self._work, args=(self._worker_stop,),
                                        name=f"{self.get_name()}-solver", daemon=True)
        self._worker.start()
        # warm-up: build the NLP for the embedded wind kind (one plan, on the worker thread)
        r = routes("ny")[0]
        job = Job(Mission.from_degrees(r.origin_deg, r.destination_deg, request_id="warmup"), "warmup",
                  done=threading.Event())
        with self._cv:
            self._queue.appendleft(job)
            self._cv.notify_all()
        if not job.done.wait(timeout=300.0) or job.result is None or not job.result.ok:
            msg = job.result.message if job.result is not None else "no answer within 300 s"
            self.config_error = f"warm-up plan failed: {msg}"
            self.get_logger().error(f"configure: warm-up plan failed: {msg}")
            self._stop_worker()
            return TransitionCallbackReturn.FAILURE
        self._state = "inactive"
        self.get_logger().info(f"configured: {self._params['mode']}/{self._params['speed']}, warm-up plan "
                               f"{job.result.summary.solve_time_ms:.0f} ms")
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state) -> TransitionCallbackReturn:
        with self._cv:
            self._active = True
            self._state = "active"
        self.get_logger().info("active: serving mission_request and ~/get_plan")
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state) -> TransitionCallbackReturn:
        with self._cv:
            self._active = False
            self._state = "inactive"
            pending = list(self._queue)
            self._queue.clear()
        for job in pending:
            self._finish(job, self._failure(job.mission, "INACTIVE", "the planner was deactivated before this "
                                                                     "request started"))
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state) -> TransitionCallbackReturn:
        self._stop_worker()
        self._config = None
        self._state = "unconfigured"
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state) -> TransitionCallbackReturn:
        self.on_deactivate(state)
        self._stop_worker(join=False)
        self._state = "finalized"
        return TransitionCallbackReturn.SUCCESS

    def _stop_worker(self, join: bool = True):
        """Stop the worker; the thread is kept (``self._worker``) until it has really ended, so that
        configure cannot start a second one beside a worker still inside a solve."""
        with self._cv:
            self._worker_stop.set()
            self._cv.notify_all()
        w = self._worker
        if join and w is not None and w is not threading.current_thread():
            w.join(timeout=float(self._params["solve_time_limit_s"]) + 10.0)
        if w is not None and not w.is_alive():
            self._worker = None

    # -- inputs (executor threads) ------------------------------------------------------------------
    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_wind(self, msg: PointCloud2):
        try:
            limit = self._params["max_wind_grid_points"]
            if msg.height * msg.width > limit:   # before unpacking: a huge grid would stall the worker's NLP build
                raise AdapterError(f"height x width: {msg.height} x {msg.width} = {msg.height * msg.width} points "
                                   f"exceeds max_wind_grid_points {limit}")
            stamp = msg.header.stamp
            grid = cloud_to_grid(msg, name="wind_field" + (f"@{request_id(stamp)}" if time_to_s(stamp) > 0 else ""))
        except Exception as e:  # noqa: BLE001 - AdapterError, or anything a malformed cloud provokes: never fatal
            reason = str(e) if isinstance(e, AdapterError) else f"{type(e).__name__}: {e}"
            with self._cv:
                self._wind_error = f"last wind_field rejected: {reason}"
                self._wind_rejected += 1
                keep = self._wind.describe()
            self.get_logger().error(f"wind_field rejected, keeping {keep}: {reason}")
            return
        now = self._now_s()
        with self._cv:
            self._wind, self._wind_from_topic, self._wind_error = grid, True, ""
            self._wind_received_s = now
        self.get_logger().info(f"wind_field: now {grid.describe()} (applies to requests not yet started)")
        age, _ = self._wind_age(grid, True, now, now)
        limit = self._params["max_wind_age_s"]
        if limit > 0 and age is not None and age > limit:
            self.get_logger().warning(f"stale wind: {grid.describe()} is {age:.1f} s old (valid time vs now; "
                                      f"max_wind_age_s {limit:g} s)")

    @staticmethod
    def _wind_age(wind, from_topic: bool, received_s: float, at_s: float) -> tuple[float | None, str]:
        """How old a wind field is at time ``at_s`` (a departure, or now): ``at_s`` minus its valid time, or
        the time since it arrived when it has no stamp; None for an embedded default."""
        if not from_topic:
            return None, ""
        valid = getattr(wind, "valid_time_s", None)
        if valid:
            return at_s - valid, "departure time minus the field's valid time"
        return at_s - received_s, "time since it arrived (the field has no valid time)"

    def _departure_check(self, mission: Mission, label: str) -> PlanResult | None:
        lag = self._params["max_departure_lag_s"]
        behind = self._now_s() - mission.departure_time_s
        if lag > 0 and behind > lag:
            return self._failure(mission, "DEPARTURE_IN_PAST",
                                 f"{label}.header.stamp (departure time): {mission.departure_time_s:.3f} s is "
                                 f"{behind:.1f} s in the past; at most max_departure_lag_s {lag:g} s (0 = now)")
        return None

    def _on_mission(self, msg: Path):
        rid = request_id(msg.header.stamp)
        try:
            mission = path_to_mission(msg, self._now_s())
        except Exception as e:  # noqa: BLE001 - AdapterError, or anything else a malformed Path provokes
            reason = str(e) if isinstance(e, AdapterError) else f"{type(e).__name__}: {e}"
            self._report(self._failure(None, "INVALID_MISSION", f"mission_request: {reason}", rid))
            return
        late = self._departure_check(mission, "poses[0]")
        if late is not None:
            self._report(late)
            return
        self._submit(Job(mission, "topic"))

    async def _on_get_plan(self, request, response):
        response.plan = Path(header=Header(frame_id=GEODETIC_FRAME))
        try:
            mission = get_plan_to_mission(request.start, request.goal, self._now_s())
        except Exception as e:  # noqa: BLE001 - AdapterError, or anything else a malformed request provokes
            reason = str(e) if isinstance(e, AdapterError) else f"{type(e).__name__}: {e}"
            self._report(self._failure(None, "INVALID_MISSION", f"get_plan: {reason}",
                                       request_id(request.goal.header.stamp)))
            return response
        late = self._departure_check(mission, "start")
        if late is not None:
            self._report(late)
            return response
        job = Job(mission, "service", future=Future(), executor=self.executor)
        self._submit(job)
        await job.future  # the worker completes it and wakes the executor; other callbacks run meanwhile
        if job.result is not None and job.result.ok:
            response.plan = result_to_geodetic_path(job.result, self._config.aircraft.cruise_altitude_m)
        return response

    def _submit(self, job: Job):
        rejected = superseded = None
        with self._cv:
            self._counts["received"] += 1
            rid = job.mission.request_id
            if not self._active:
                rejected = self._failure(job.mission, "INACTIVE", f"the planner is {self._state}; activate it "
                                                                  f"through ~/change_state")
            else:
                same = [i for i, q in enumerate(self._queue) if q.kind == job.kind and rid not in ("", "0.000000000")
                        and q.mission.request_id == rid]
                if same:
                    superseded = self._queue[same[0]]
                    self._queue[same[0]] = job
                elif len(self._queue) >= self._params["queue_size"]:
                    rejected = self._failure(job.mission, "QUEUE_OVERFLOW", f"queue full ({len(self._queue)} of "
                                                                            f"queue_size {self._params['queue_size']})")
                else:
                    self._queue.append(job)
                self._cv.notify_all()
        if superseded is not None:
            self._finish(superseded, self._failure(superseded.mission, "SUPERSEDED", f"replaced by a newer request "
                                                                                     f"with the same id {rid}"))
        if rejected is not None:
            self._finish(job, rejected)

    # -- the worker ---------------------------------------------------------------------------------
    def _work(self, stop: threading.Event):
        from evtol_wind_planner.planner import Planner  # built here: the worker owns the solver
        try:
            planner, broken = Planner(self._config), ""
        except Exception as e:  # noqa: BLE001 - answer every job (the warm-up first) instead of dying silently
            planner, broken = None, f"the planner could not be built: {type(e).__name__}: {e}"
        while True:
            with self._cv:
                while not self._queue and not stop.is_set():
                    self._cv.wait()
                if stop.is_set():
                    return
                job = self._queue.popleft()
                job.started_s = time.monotonic()
                wind, params, active = self._wind, dict(self._params), self._active
                from_topic, received_s = self._wind_from_topic, self._wind_received_s
            if job.kind == "warmup":
                wind = paper_wind(params["default_wind"])
            elif not active:
                self._finish(job, self._failure(job.mission, "INACTIVE", f"the planner is {self._state}",
                                                params=params))
                continue
            age = time.monotonic() - job.received_s
            if job.kind != "warmup" and params["max_request_age_s"] > 0 and age > params["max_request_age_s"]:
                self._finish(job, self._failure(job.mission, "STALE_REQUEST", f"waited {age:.3f} s in the queue, "
                                                f"more than max_request_age_s {params['max_request_age_s']:g} s",
                                                wind=wind, params=params))
                continue
            try:
                if planner is None:
                    raise RuntimeError(broken)
                result = planner.plan(job.mission, wind, params["mode"], params["speed"],
                                      max_wall_time_s=params["solve_time_limit_s"])
                if job.kind != "warmup":
                    result = self._with_wind_age(result, wind, from_topic, received_s, params, job.mission)
            except Exception as e:  # noqa: BLE001 - a bug in a solve must not kill the server
                result = self._failure(job.mission, "SOLVER_ERROR", f"{type(e).__name__}: {e}", wind=wind,
                                       params=params)
            try:
                self._finish(job, result, wind)
            except Exception as e:  # noqa: BLE001 - e.g. the node is being destroyed at shutdown
                job.complete()
                if stop.is_set() or not self.context.ok():
                    return
                self.get_logger().error(f"request {job.mission.request_id}: could not publish: {e}")

    def _with_wind_age(self, result: PlanResult, wind, from_topic: bool, received_s: float, params: dict,
                       mission: Mission) -> PlanResult:
        """The result with ``wind_age_s`` (and a 'stale wind' warning: level WARN) when the wind came from the topic.

        Age: departure time minus the field's valid time; for a field without a stamp, the time since it
        arrived (at the later of now and the departure)."""
        stamped = bool(getattr(wind, "valid_time_s", None))
        at = mission.departure_time_s if stamped else max(mission.departure_time_s, self._now_s())
        age, basis = self._wind_age(wind, from_topic, received_s, at)
        if age is None:
            return result
        details = {**result.details, "wind_age_s": age}
        message = result.message
        limit = params["max_wind_age_s"]
        if limit > 0 and age > limit:
            warning = f"stale wind: {wind.describe()} is {age:.1f} s old ({basis}); max_wind_age_s {limit:g} s"
            details["warnings"] = [*details.get("warnings", []), warning]
            message = f"{message}; WARN {warning}"
        return dataclasses.replace(result, message=message, details=details)

    def _finish(self, job: Job, result: PlanResult, wind=None):
        """Publish (topic requests that planned OK), report, and wake a waiting service call."""
        if math.isfinite(job.started_s):  # the latency breakdown of the report (msg_adapters.report.TIMING_KEYS)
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
                    paths_out = self._publish_plan(result, wind)
                    result = dataclasses.replace(result, details={**result.details,
                                                                  "publish_ms": (paths_out - t) * 1e3})
                    job.result = result
                except Exception as e:  # noqa: BLE001 - AdapterError (a stamp a Time cannot hold), or any bug
                    reason = str(e) if isinstance(e, AdapterError) else f"{type(e).__name__}: {e}"
                    failed = self._failure(job.mission, "SOLVER_ERROR", f"plan not publishable: {reason}", wind=wind)
                    timing = {k: result.details[k] for k in TIMING_KEYS if k in result.details}
                    result = dataclasses.replace(failed, details={**failed.details, **timing})
                    job.result = result
        finally:  # every request gets its report, whatever publishing did
            self._report(result)
            job.complete()

    def _publish_plan(self, result: PlanResult, wind) -> float:
        """Publish the paths, then the markers; returns when the paths were out (time.monotonic)."""
        h = self._config.aircraft.cruise_altitude_m
        origin = enu_origin(result, h)
        # serialised straight from the arrays (msg_adapters.cdr): no Python message object per pose. All
        # three are built before any goes out, so a conversion error publishes nothing; then the origin
        # (small, so a consumer usually has it when ~/path lands; DDS orders nothing across topics) and
        # ~/path, the latency path, before the geodetic copy
        fix = origin_to_navsatfix(origin, self._now_s())
        enu = result_to_enu_path_cdr(result, origin, h)
        geo = result_to_geodetic_path_cdr(result, h)
        with self._pub_lock:
            self._origin_pub.publish(fix)
            self._path_pub.publish(enu)
            self._geo_pub.publish(geo)
        paths_out = time.monotonic()
        # the markers (121 wind arrows, ~6 ms to build) are for people: after the paths, off the latency
        # path; the paths are out, so a failure here is logged and does not change the plan's status
        try:
            markers = plan_markers(result, wind, origin, h, stamp_s=self._now_s())
            with self._pub_lock:
                self._marker_pub.publish(markers)
        except Exception as e:  # noqa: BLE001
            self.get_logger().error(f"request {result.request_id}: markers not published: {type(e).__name__}: {e}")
        return paths_out

    def _failure(self, mission: Mission | None, status: str, message: str, rid: str = "", wind=None,
                 params: dict | None = None) -> PlanResult:
        """A failure result; ``params`` is the worker's snapshot for a request it took (mode and speed as
        planned, not as the parameters may have changed since)."""
        p = params or self._params
        return PlanResult.failure(status, message, p["mode"], p["speed"], (wind or self._wind).describe(),
                                  request_id=mission.request_id if mission is not None else rid)

    def _report(self, result: PlanResult):
        with self._cv:
            self._last = result
            self._counts["published" if result.ok else "failed"] += 1
        text = f"request {result.request_id or '-'}: {result.status}: {result.message}"
        if result.ok:  # rclpy loggers insist on one severity per call site
            self.get_logger().info(text)
        else:
            self.get_logger().warning(text)
        with self._pub_lock:
            self._report_pub.publish(report_array([result_to_status(result, self.get_name())], self._now_s()))

    # -- /diagnostics ---------------------------------------------------------------------------------
    def _publish_diagnostics(self):
        with self._cv:
            last, counts, n_queue = self._last, dict(self._counts), len(self._queue)
            wind, from_topic, state = self._wind, self._wind_from_topic, self._state
            wind_error, received_s, n_rejected = self._wind_error, self._wind_received_s, self._wind_rejected
        level = DiagnosticStatus.OK if state == "active" else DiagnosticStatus.WARN
        kv = lambda k, v: KeyValue(key=k, value=str(v))  # noqa: E731
        planner = DiagnosticStatus(
            level=level, name=f"{self.get_name()}: planner", hardware_id=self.get_name(),
            message=f"{state}; {n_queue} queued",
            values=[kv("lifecycle state", state), kv("mode", self._params["mode"]), kv("speed", self._params["speed"]),
                    kv("queue length", n_queue), kv("queue size", self._params["queue_size"]),
                    kv("requests received", counts["received"]), kv("plans OK", counts["published"]),
                    kv("requests failed", counts["failed"]),
                    kv("last status", last.status if last else ""),
                    kv("last energy (MJ)", f"{last.summary.energy_MJ:.3f}" if last and last.summary else ""),
                    kv("last solve time (ms)", f"{last.summary.solve_time_ms:.1f}" if last and last.summary else "")])
        now = self._now_s()
        age, _ = self._wind_age(wind, from_topic, received_s, now)
        since = now - received_s if from_topic else None
        limit = self._params["max_wind_age_s"]
        stale = limit > 0 and age is not None and age > limit
        text = "from wind_field" if from_topic else "embedded default"
        if stale:
            text += f"; stale wind: {age:.1f} s old (max_wind_age_s {limit:g} s)"
        if wind_error:
            text = f"{wind_error}; keeping the previous field ({text})"
        wind_status = DiagnosticStatus(
            level=DiagnosticStatus.ERROR if wind_error else DiagnosticStatus.WARN if stale else DiagnosticStatus.OK,
            name=f"{self.get_name()}: wind field", hardware_id=self.get_name(), message=text,
            values=[kv("wind source", wind.describe()), kv("from topic", from_topic),
                    kv("wind age (s)", f"{age:.1f}" if age is not None else ""),
                    kv("received (s ago)", f"{since:.1f}" if since is not None else ""),
                    kv("clouds rejected", n_rejected)])
        self._diag_pub.publish(report_array([planner, wind_status], self._now_s()))


def main(args=None, node_name: str = "wind_optimal_planner", mode: str = "wind_optimal") -> int:
    def build():
        node = PlannerNode(node_name, mode)
        if node.get_parameter("autostart").value:
            node.quiet_config_errors = True
            configured = node.trigger_configure() == TransitionCallbackReturn.SUCCESS
            node.quiet_config_errors = False
            if not configured:
                # a malformed config file (ConfigError names file, key and reason) or a failed warm-up
                node.destroy_node()
                raise StartupError(f"configure failed: {node.config_error}", 1)
            node.trigger_activate()
        return node

    return run_node(node_name, build, lambda node: node._stop_worker(join=False), args)


if __name__ == "__main__":
    sys.exit(main())
