"""Robustness helpers (a uniquely named module: several test folders have a conftest.py).

An in-process PlannerNode with its real worker thread, built through its public seams: every output
recorded (``outputs=``), the core planner behind a switch a test can put a stand-in on (``planner=``);
message builders, and private domain ids 101..149 (test/nodes uses 1..100, the node benchmark 150..199)."""

from __future__ import annotations

import contextlib
import os
import threading
import time
import zlib

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.parameter import Parameter

from evtol_wind_planner.config import load_aircraft
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.paper import routes
from msg_adapters.mission import mission_to_path

ALT = load_aircraft().cruise_altitude_m   # the nodes' cruise altitude: config/aircraft.yaml is its source


def domain_for(name: str) -> int:
    return 101 + (zlib.crc32(name.encode()) + os.getpid()) % 49


class Recorder:
    """Stands in for a publisher (what a PlannerNode's ``outputs`` returns): keeps every message, then
    publishes it for real."""

    def __init__(self, pub, cv):
        self.pub, self.cv, self.msgs = pub, cv, []
        self.by_id: dict[str, list] = {}     # request_id -> statuses (reports only)

    def publish(self, msg):
        with self.cv:
            self.msgs.append(msg)
            for s in msg.status if isinstance(msg, DiagnosticArray) else ():
                rid = next((kv.value for kv in s.values if kv.key == "request_id"), None)
                if rid is not None:
                    self.by_id.setdefault(rid, []).append(s)
            self.cv.notify_all()
        self.pub.publish(msg)

    def __getattr__(self, name):
        return getattr(self.pub, name)


class Since:
    """The messages a Recorder got from the moment this was made (``msgs``, growing as it records)."""

    def __init__(self, recorder: Recorder):
        self.recorder, self.start = recorder, len(recorder.msgs)

    @property
    def msgs(self) -> list:
        with self.recorder.cv:
            return self.recorder.msgs[self.start:]


class LiveNode:
    """A configured, active PlannerNode in this process (no executor: tests call its public callbacks,
    ``on_mission_request``, ``on_wind_field``, ``on_get_plan``, directly). ``outputs[topic]`` records what
    it publishes on each of its topics (planner_node.OUTPUTS); :meth:`planning_with` puts a stand-in in
    front of the core planner."""

    def __init__(self, name: str, mode: str = "wind_optimal", **params):
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain_for(name))
        from evtol_wind_planner.nodes.planner_node import PlannerNode, core_planner
        self.cv = threading.Condition()
        self.outputs: dict[str, Recorder] = {}
        self._stand_in = None

        def record(topic, pub):
            self.outputs[topic] = Recorder(pub, self.cv)
            return self.outputs[topic]

        def planner(config):   # the core planner, unless a test put a stand-in in front of it
            real = core_planner(config)

            def plan(*a, **kw):
                stand_in = self._stand_in
                return real(*a, **kw) if stand_in is None else stand_in(real, *a, **kw)
            return plan

        overrides = [Parameter("autostart", value=False), *(Parameter(k, value=v) for k, v in params.items())]
        self.node = PlannerNode(name, mode, context=self.ctx, parameter_overrides=overrides, outputs=record,
                                planner=planner)
        self.reports, self.diag = self.outputs["~/plan_report"], self.outputs["/diagnostics"]
        from rclpy.lifecycle import TransitionCallbackReturn
        assert self.node.trigger_configure() == TransitionCallbackReturn.SUCCESS, self.node.config_error
        assert self.node.trigger_activate() == TransitionCallbackReturn.SUCCESS

    def statuses(self, rid=None):
        with self.cv:
            if rid is not None:
                return list(self.reports.by_id.get(rid, []))
            return [s for m in self.reports.msgs for s in m.status]

    def wait_report(self, rid: str, timeout_s: float = 120.0):
        deadline = time.monotonic() + timeout_s
        with self.cv:
            while True:
                got = self.reports.by_id.get(rid)
                if got:
                    return got[-1]
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"no report for request {rid} within {timeout_s} s")
                self.cv.wait(timeout=min(left, 0.5))

    def wait_idle(self, timeout_s: float = 120.0):
        """The queue is empty and the worker is not solving (the last job's report is out)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if not self.node.service.status().queue_length:
                break
            time.sleep(0.01)  # polling a condition with a bound, not a synchronisation sleep
        else:
            raise TimeoutError("queue did not drain")

    def diagnostics(self):
        """A fresh /diagnostics array from the node (name -> DiagnosticStatus)."""
        n = len(self.diag.msgs)
        self.node.publish_diagnostics()
        return {s.name.split(": ", 1)[1]: s for s in self.diag.msgs[n].status}

    def published(self, topics) -> dict[str, Since]:
        """What the node publishes on ``topics`` from now on (topic -> Since)."""
        return {t: Since(self.outputs[t]) for t in topics}

    @contextlib.contextmanager
    def planning_with(self, stand_in):
        """Within the block the worker calls ``stand_in(real_plan, mission, wind, mode, speed, **kw)`` instead
        of the core planner's ``plan`` (looked up at each call: wait for the job's report inside the block)."""
        self._stand_in = stand_in
        try:
            yield
        finally:
            self._stand_in = None

    def close(self):
        self.node.service.stop(join=False)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def now_s() -> float:
    return time.time()


def ny_mission(rid: str, k: int = 0, departure_s: float = 0.0) -> Mission:
    r = routes("ny")[k]
    return Mission.from_degrees(r.origin_deg, r.destination_deg, departure_time_s=departure_s, request_id=rid)


def ny_path(rid: str, k: int = 0, departure_s: float = 0.0):
    return mission_to_path(ny_mission(rid, k, departure_s), ALT)
