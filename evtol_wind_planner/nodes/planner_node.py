"""The planner server: one lifecycle node class for both planners (``mode`` is a parameter) - wiring only.

``planner_node`` runs it as ``wind_optimal_planner`` (mode ``wind_optimal``), ``great_circle_node`` as
``great_circle_planner`` (mode ``great_circle``). The node converts (``msg_adapters``), hands requests to the
ROS-free :class:`~evtol_wind_planner.service.PlanService` (queue, supersede/stale/overflow rules, the one
solver thread) and publishes what it returns; its parameters are declared and checked in
:mod:`.parameters`. The interface is documented in README.md, "ROS 2 interface".

Threads: the executor (a SingleThreadedExecutor: rclpy's multi-threaded one added 2-250 ms per message here,
README "Architecture of the shell") runs subscriptions, services and timers; the service's ONE worker thread
runs every solve and calls back ``_publish_plan`` and ``_report``. A ``~/get_plan`` callback is a coroutine
that awaits the worker's answer, so it blocks no other callback.

Seams (public, for tests and embedders): the constructor's ``outputs(topic, publisher)`` stands between the
node and each of its publishers (:data:`OUTPUTS`; default: the publisher itself) and ``planner(config)``
builds the planning function on the worker thread (default: :class:`~evtol_wind_planner.planner.Planner`);
the subscription and service callbacks are the public methods :meth:`PlannerNode.on_mission_request`,
:meth:`~PlannerNode.on_wind_field`, :meth:`~PlannerNode.on_airspace`, :meth:`~PlannerNode.on_aircraft_state`,
:meth:`~PlannerNode.on_battery_state` and :meth:`~PlannerNode.on_get_plan`,
which a test may call in-process exactly as the executor does, and :meth:`~PlannerNode.publish_diagnostics`
is the 1 s timer's.
"""

from __future__ import annotations

import sys
import threading
import time
from typing import Any, Callable

from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry, Path
from nav_msgs.srv import GetPlan
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.lifecycle import Node as LifecycleNode
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.task import Future
from sensor_msgs.msg import BatteryState, NavSatFix, PointCloud2
from std_msgs.msg import Header, String
from visualization_msgs.msg import MarkerArray

from evtol_wind_planner.airspace import AirspaceError
from evtol_wind_planner.config import Config, ConfigError, load_config
from evtol_wind_planner.mission import Mission, MissionError
from evtol_wind_planner.paper import routes
from evtol_wind_planner.result import PlanResult
from evtol_wind_planner.service import Job, PlanFn, PlanService
from evtol_wind_planner.vertiports import PadTable, load_pads
from msg_adapters import GEODETIC_FRAME, AdapterError
from msg_adapters.aircraft_state import battery_to_soc, odometry_to_state
from msg_adapters.airspace import string_to_airspace
from msg_adapters.markers import plan_markers
from msg_adapters.mission import get_plan_to_mission, path_to_request
from msg_adapters.path import plan_messages, result_to_geodetic_path
from msg_adapters.report import report_array, result_to_status, service_diagnostics
from msg_adapters.stamps import request_id, time_to_s
from msg_adapters.wind_cloud import cloud_to_grid

from . import parameters
from .process import StartupError, on_stop, run_node
from .qos import LATCHED, REQUEST_BUFFER, STATE_STREAM


# the topics the node publishes on (the keys ``outputs`` is called with)
OUTPUTS = ("~/path", "~/path_geodetic", "~/enu_origin", "~/markers", "~/plan_report", "/diagnostics")


def _reason(e: Exception) -> str:
    return str(e) if isinstance(e, (AdapterError, AirspaceError)) else f"{type(e).__name__}: {e}"


def core_planner(config: Config) -> PlanFn:
    """The default ``planner`` of :class:`PlannerNode`: the core Planner's ``plan``, built on the calling
    (worker) thread, which then owns its solvers."""
    from evtol_wind_planner.planner import Planner
    return Planner(config).plan


class PlannerNode(LifecycleNode):
    def __init__(self, node_name: str = "wind_optimal_planner", mode: str = "wind_optimal", *,
                 outputs: Callable[[str, Any], Any] | None = None,
                 planner: Callable[[Config], PlanFn] = core_planner, **kwargs):
        """``outputs(topic, publisher)`` returns what the node publishes ``topic``'s messages through (an
        object with ``publish(msg)``; called once per topic of :data:`OUTPUTS` at construction; default: the
        rclpy publisher itself). ``planner(config)`` returns the ``plan(mission, wind, mode, speed,
        **options)`` function the worker calls (built on the worker thread at configure). ``kwargs`` go to
        rclpy's Node (``context``, ``parameter_overrides``, ...)."""
        super().__init__(node_name, **kwargs)
        self._config = None
        self._pads = PadTable()      # pads_file's, read at configure
        self._planner = planner
        self._pub_lock = threading.Lock()
        self.paths_published = 0             # plans put out on ~/path (diagnostics and tests)
        self.config_error = ""               # why the last configure failed (main prints it at start-up)
        self.quiet_config_errors = False     # main's autostart prints the reason itself, in one line
        self.service = PlanService(parameters.declare(self, mode), publish=self._publish_plan, report=self._report,
                                   now_s=self._now_s, log_error=self.get_logger().error,
                                   running=lambda: self.context.ok(), name=self.get_name())
        self.add_on_set_parameters_callback(self._on_set_parameters)

        def output(msg_type, topic, qos):
            pub = self.create_publisher(msg_type, topic, qos)
            return outputs(topic, pub) if outputs is not None else pub
        self._path_pub = output(Path, "~/path", LATCHED)
        self._geo_pub = output(Path, "~/path_geodetic", LATCHED)
        self._origin_pub = output(NavSatFix, "~/enu_origin", LATCHED)
        self._marker_pub = output(MarkerArray, "~/markers", LATCHED)
        self._report_pub = output(DiagnosticArray, "~/plan_report", REQUEST_BUFFER)
        self._diag_pub = output(DiagnosticArray, "/diagnostics", 10)
        self.create_subscription(PointCloud2, "wind_field", self.on_wind_field, LATCHED)
        self.create_subscription(String, "airspace", self.on_airspace, LATCHED)
        self.create_subscription(Path, "mission_request", self.on_mission_request, REQUEST_BUFFER)
        self.create_subscription(Odometry, "aircraft_state", self.on_aircraft_state, STATE_STREAM)
        self.create_subscription(BatteryState, "battery_state", self.on_battery_state, STATE_STREAM)
        # its own group: a coroutine holds its callback group until it returns, and in the node's default
        # (mutually exclusive) group a pending ~/get_plan would hold back every other callback
        self.create_service(GetPlan, "~/get_plan", self.on_get_plan, callback_group=ReentrantCallbackGroup())
        self.create_timer(1.0, self.publish_diagnostics)

    def _on_set_parameters(self, params) -> SetParametersResult:
        reason = next(filter(None, (parameters.check(p.name, p.value) for p in params)), "")
        try:  # an airspace_file is (re)loaded here: refused with the reason, the zones in force stay
            if not reason:
                self.service.update_params({p.name: p.value for p in params if p.name in self.service.params})
        except AirspaceError as e:
            reason = f"airspace_file: {e}"
        return SetParametersResult(successful=not reason, reason=reason)

    # -- lifecycle ----------------------------------------------------------------------------------
    def on_configure(self, state) -> TransitionCallbackReturn:
        params = self.service.params
        try:
            config = self._config = load_config(params["aircraft_config"] or None, params["planner_config"] or None)
            self.service.inputs.load_airspace_file(params["airspace_file"])
            self.service.inputs.set_configured_soc(config.planner.battery.initial_soc)   # a NaN battery_state's
            self._pads = load_pads(params["pads_file"])
        except (ConfigError, AirspaceError, MissionError) as e:
            self.config_error = str(e)
            if not self.quiet_config_errors:
                self.get_logger().error(f"configure: {e}")
            return TransitionCallbackReturn.FAILURE

        r = routes("ny")[0]  # warm-up: build the NLP for the embedded wind kind
        warmup = Mission.from_degrees(r.origin_deg, r.destination_deg, request_id="warmup")
        # the planner is built on the worker thread: it owns the solvers
        ok, self.config_error, result = self.service.configure(lambda: self._planner(config), warmup,
                                                               timeout_s=300.0)
        if not ok:
            if self.context.ok():   # else a signal stopped the process during the warm-up: nothing went wrong
                self.get_logger().error(f"configure: {self.config_error}")
            return TransitionCallbackReturn.FAILURE
        self.get_logger().info(f"configured: {params['mode']}/{params['speed']}, warm-up plan "
                               f"{result.summary.solve_time_ms:.0f} ms")
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state) -> TransitionCallbackReturn:
        self.service.activate()
        self.get_logger().info("active: serving mission_request and ~/get_plan")
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state) -> TransitionCallbackReturn:
        self.service.deactivate()
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state) -> TransitionCallbackReturn:
        self.service.cleanup()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state) -> TransitionCallbackReturn:
        self.service.shutdown()
        return TransitionCallbackReturn.SUCCESS

    # -- inputs (executor threads; public: a test may call them in-process as the executor does) ------
    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def on_wind_field(self, msg: PointCloud2) -> None:
        """The ``wind_field`` subscription: a good cloud becomes the field jobs not yet taken plan in; a bad
        one is rejected with the reason, the kept field stays (:mod:`evtol_wind_planner.inputs`, "rejected
        wind")."""
        try:
            stamp = msg.header.stamp
            prm = self.service.params   # size bounds: the whole cloud before unpacking, then the horizontal grid
            grid = cloud_to_grid(msg, name="wind_field" + (f"@{request_id(stamp)}" if time_to_s(stamp) > 0 else ""),
                                 max_wind_grid_points=prm["max_wind_grid_points"],
                                 max_wind_cloud_points=prm["max_wind_cloud_points"])
        except Exception as e:  # noqa: BLE001 - AdapterError, or anything a malformed cloud provokes: never fatal
            keep = self.service.inputs.reject_wind(_reason(e))
            self.get_logger().error(f"wind_field rejected, keeping {keep} (plans WARN until a good one): {_reason(e)}")
            return
        stale = self.service.inputs.set_wind(grid, self._now_s(), prm["max_wind_age_s"])
        self.get_logger().info(f"wind_field: now {grid.describe()} (applies to requests not yet started)")
        if stale:
            self.get_logger().warning(stale)

    def on_airspace(self, msg: String) -> None:
        """The ``airspace`` subscription: the topic's zone set, or a rejection with the reason (the zones in
        force stay; :mod:`evtol_wind_planner.inputs`, "airspace")."""
        inputs = self.service.inputs
        try:
            inputs.set_topic_airspace(string_to_airspace(msg))
        except Exception as e:  # noqa: BLE001 - AdapterError, a name repeated from the file, anything: never fatal
            keep = inputs.reject_airspace(_reason(e))
            self.get_logger().error(f"airspace rejected, keeping {keep} (plans WARN until a good one): {_reason(e)}")
            return
        self.get_logger().info(f"airspace: now {inputs.airspace.describe()} (requests not yet started)")

    def on_aircraft_state(self, msg: Odometry) -> None:
        """The ``aircraft_state`` subscription: the latest state (what a plan from the state takes when the
        worker takes it), or a rejection with the reason (:mod:`evtol_wind_planner.inputs`, "aircraft state");
        then the re-plan policy's verdict on it (:mod:`evtol_wind_planner.replan`)."""
        now, inputs = self._now_s(), self.service.inputs
        try:
            state = odometry_to_state(msg, now)
        except Exception as e:  # noqa: BLE001 - AdapterError, or anything a malformed message provokes
            inputs.reject_state(_reason(e))
            self.get_logger().error(f"aircraft_state rejected: {_reason(e)}", throttle_duration_sec=1.0)
            return
        stale = inputs.set_state(state, now, self.service.params["max_state_age_s"])
        if stale:
            self.get_logger().error(f"aircraft_state rejected: {stale}", throttle_duration_sec=1.0)
            return
        job = self.service.state_arrived()
        if job is not None:
            self.get_logger().info(f"re-plan of request {job.mission.request_id}: {job.replan_reason}")

    def on_battery_state(self, msg: BatteryState) -> None:
        """The ``battery_state`` subscription: the charge plans from the aircraft's state take (NaN: unknown, the
        configured initial charge with a warning), or a rejection with the reason."""
        now, inputs = self._now_s(), self.service.inputs
        try:
            soc, t = battery_to_soc(msg, now)
        except Exception as e:  # noqa: BLE001
            inputs.reject_battery(_reason(e))
            self.get_logger().error(f"battery_state rejected: {_reason(e)}", throttle_duration_sec=1.0)
            return
        stale = inputs.set_battery(soc, t, now, self.service.params["max_state_age_s"])
        if stale:
            self.get_logger().error(f"battery_state rejected: {stale}", throttle_duration_sec=1.0)

    def _intake(self, mission: Mission, label: str, job: Job) -> bool:
        """Submit ``job`` unless its departure lies too far in the past (then: its report); a job from the
        aircraft's state departs at the state's time, known when the worker takes it."""
        late = None if job.from_state else self.service.departure_failure(mission, label)
        if late is not None:
            self.service.report(late)
            return False
        self.service.submit(job)
        return True

    def on_mission_request(self, msg: Path) -> None:
        """The ``mission_request`` subscription: queue the mission, or report why not (INVALID_MISSION,
        DEPARTURE_IN_PAST, and the service's intake rules); exactly one report per request."""
        prm = self.service.params
        try:
            req = path_to_request(msg, self._now_s(), prm.get("profile", "cruise"), prm["arrival_window_s"])
            req = req._replace(mission=self._pads.apply(req.mission))
        except Exception as e:  # noqa: BLE001 - AdapterError, or anything else a malformed Path provokes
            self.service.report(self.service.failure(None, "INVALID_MISSION", f"mission_request: {_reason(e)}",
                                                     request_id(msg.header.stamp)))
            return
        self._intake(req.mission, "poses[0]", Job(req.mission, "topic", from_state=req.from_state))

    async def on_get_plan(self, request: GetPlan.Request, response: GetPlan.Response) -> GetPlan.Response:
        """The ``~/get_plan`` service (a coroutine: it awaits the worker's answer, the executor wakes it;
        drive it with ``send(None)`` in-process): the plan's geodetic path, empty on any failure, which is
        reported on ``~/plan_report``; never published on the plan topics."""
        response.plan = Path(header=Header(frame_id=GEODETIC_FRAME))
        try:
            mission = self._pads.apply(get_plan_to_mission(request.start, request.goal, self._now_s(),
                                                           self.service.params.get("profile", "cruise")))
        except Exception as e:  # noqa: BLE001 - AdapterError, or anything else a malformed request provokes
            self.service.report(self.service.failure(None, "INVALID_MISSION", f"get_plan: {_reason(e)}",
                                                     request_id(request.goal.header.stamp)))
            return response
        future, executor = Future(), self.executor

        def answered(job: Job):  # on the worker thread (or here): complete the future, wake the executor
            if not future.done():
                future.set_result(job.result)
                if executor is not None:
                    executor.wake()

        if not self._intake(mission, "start", Job(mission, "service", on_done=answered)):
            return response
        result = await future  # the worker completes it; other callbacks run meanwhile
        if result is not None and result.ok:
            response.plan = result_to_geodetic_path(result, self._config.aircraft.cruise_altitude_m)
        return response

    # -- outputs ------------------------------------------------------------------------------------
    def _publish_plan(self, result: PlanResult, wind, zones) -> float:
        """Publish the paths, then the markers (with ``zones``, the plan's); returns when the paths were out."""
        h = self._config.aircraft.cruise_altitude_m
        origin, fix, enu, geo = plan_messages(result, h, self._now_s())
        # the origin first (small: a consumer usually has it when ~/path lands; DDS orders nothing across
        # topics), then ~/path, the latency path, before the geodetic copy
        with self._pub_lock:
            self._origin_pub.publish(fix)
            self._path_pub.publish(enu)
            self._geo_pub.publish(geo)
            self.paths_published += 1
        paths_out = time.monotonic()
        # the markers (121 wind arrows, ~6 ms to build) are for people: after the paths, off the latency
        # path; the paths are out, so a failure here is logged and does not change the plan's status
        try:
            markers = plan_markers(result, wind, origin, h, stamp_s=self._now_s(), zones=zones)
            with self._pub_lock:
                self._marker_pub.publish(markers)
        except Exception as e:  # noqa: BLE001
            self.get_logger().error(f"request {result.request_id}: markers not published: {type(e).__name__}: {e}")
        return paths_out

    def _report(self, result: PlanResult):
        text = f"request {result.request_id or '-'}: {result.status}: {result.message}"
        if result.ok and not result.warnings:  # rclpy loggers insist on one severity per call site
            self.get_logger().info(text)
        else:
            self.get_logger().warning(text)
        with self._pub_lock:
            self._report_pub.publish(report_array([result_to_status(result, self.get_name())], self._now_s()))

    def publish_diagnostics(self) -> None:
        """Publish the ``/diagnostics`` entries now (the 1 s timer's callback)."""
        self._diag_pub.publish(report_array(service_diagnostics(self.service.status(), self.get_name()),
                                            self._now_s()))


def main(args=None, node_name: str = "wind_optimal_planner", mode: str = "wind_optimal") -> int:
    def build():
        node = PlannerNode(node_name, mode)
        on_stop(lambda: node.service.stop(join=False))   # a signal during the warm-up ends configure's wait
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

    return run_node(node_name, build, lambda node: node.service.stop(join=False), args)


if __name__ == "__main__":
    sys.exit(main())
