"""Robustness helpers (a uniquely named module: several test folders have a conftest.py).

An in-process PlannerNode with its real worker thread (reports and /diagnostics captured from its
publishers), message builders, and private domain ids 101..149 (test/nodes uses 1..100, the node benchmark
150..199)."""

from __future__ import annotations

import os
import threading
import time
import zlib

import rclpy
from rclpy.parameter import Parameter

from evtol_wind_planner.config import load_aircraft
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.paper import routes
from msg_adapters.mission import mission_to_path

ALT = load_aircraft().cruise_altitude_m   # the nodes' cruise altitude: config/aircraft.yaml is its source


def domain_for(name: str) -> int:
    return 101 + (zlib.crc32(name.encode()) + os.getpid()) % 49


class Recorder:
    """Stands in for a publisher: keeps every message, then publishes it for real."""

    def __init__(self, pub, cv):
        self.pub, self.cv, self.msgs = pub, cv, []
        self.by_id: dict[str, list] = {}     # request_id -> statuses (reports only)

    def publish(self, msg):
        with self.cv:
            self.msgs.append(msg)
            for s in getattr(msg, "status", []):
                rid = next((kv.value for kv in s.values if kv.key == "request_id"), None)
                if rid is not None:
                    self.by_id.setdefault(rid, []).append(s)
            self.cv.notify_all()
        self.pub.publish(msg)

    def __getattr__(self, name):
        return getattr(self.pub, name)


class LiveNode:
    """A configured, active PlannerNode in this process (no executor: tests call its callbacks directly)."""

    def __init__(self, name: str, mode: str = "wind_optimal", **params):
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain_for(name))
        from evtol_wind_planner.nodes.planner_node import PlannerNode
        overrides = [Parameter("autostart", value=False), *(Parameter(k, value=v) for k, v in params.items())]
        self.node = PlannerNode(name, mode, context=self.ctx, parameter_overrides=overrides)
        self.cv = threading.Condition()
        self.reports = Recorder(self.node._report_pub, self.cv)
        self.diag = Recorder(self.node._diag_pub, self.cv)
        self.node._report_pub, self.node._diag_pub = self.reports, self.diag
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
        self.node._publish_diagnostics()
        return {s.name.split(": ", 1)[1]: s for s in self.diag.msgs[n].status}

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
