"""Node latency for ``benchmarks/bench_plan.py``: request published -> path received, solver built.

Starts one ``planner_node`` process (default wind ``ny``, no wind_field publisher: the analytic field, as
the other benchmark figures) on a private domain, waits until it is active and matched, then publishes
the NY headwind mission with jittered end points one at a time and times the arrival of ``~/path_geodetic``.
Each request's ``plan_time_ms`` (from the planner's own report) is returned beside it, so the figure reads
as "transport and adapters on top of the plan".
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path as FsPath

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Path
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from evtol_wind_planner.mission import Mission
from msg_adapters.mission import mission_to_path
from msg_adapters.report import status_values

from .harness import Probe, start_nodes, stop_nodes

ORIGIN, DEST = (40.703869, -74.176071), (40.203523, -74.176071)


def node_latency(repeat: int = 30, timeout_s: float = 120.0) -> tuple[list[float], list[float]]:
    """(latencies_ms, planner-reported solve_time_ms) over ``repeat`` requests."""
    domain = 150 + os.getpid() % 50
    procs = start_nodes(domain, FsPath(tempfile.mkdtemp(prefix="evtol_bench_")),
                        {"planner_node": {"default_wind": "ny"}}, names=("planner_node",))
    probe = Probe(domain, name="evtol_bench")
    try:
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        arrivals: dict[str, float] = {}
        solve_ms: dict[str, float] = {}

        def on_path(msg):
            with probe.cv:
                arrivals[f"{msg.header.stamp.sec}.{msg.header.stamp.nanosec:09d}"] = time.perf_counter()
                probe.cv.notify_all()

        def on_report(msg):
            with probe.cv:
                for s in msg.status:
                    v = status_values(s)
                    if v.get("solve_time_ms"):
                        solve_ms[v["request_id"]] = float(v["solve_time_ms"])
                probe.cv.notify_all()

        probe.node.create_subscription(Path, "/wind_optimal_planner/path_geodetic", on_path, latched)
        probe.node.create_subscription(DiagnosticArray, "/wind_optimal_planner/plan_report", on_report,
                                       QoSProfile(depth=50))
        pub = probe.node.create_publisher(Path, "mission_request", QoSProfile(depth=10,
                                                                              reliability=ReliabilityPolicy.RELIABLE))
        probe.wait_matched(pub, 1, timeout_s, "the planner on mission_request")
        probe.wait(lambda: probe.node.count_publishers("/wind_optimal_planner/path_geodetic") >= 1, timeout_s,
                   "the planner's path publisher")
        rng = np.random.default_rng(1)
        latencies = []
        for k in range(repeat + 2):  # the first two warm up the DDS path
            rid = f"{k + 1}.000000000"
            m = Mission.from_degrees((ORIGIN[0] + rng.uniform(-0.01, 0.01), ORIGIN[1]),
                                     (DEST[0] + rng.uniform(-0.01, 0.01), DEST[1]), request_id=rid)
            msg = mission_to_path(m, 487.68)
            t = time.perf_counter()
            pub.publish(msg)
            probe.wait(lambda r=rid: r in arrivals and r in solve_ms, timeout_s, f"the path of request {rid}")
            if k >= 2:
                latencies.append((arrivals[rid] - t) * 1e3)
        ids = [f"{k + 1}.000000000" for k in range(2, repeat + 2)]
        return latencies, [solve_ms[i] for i in ids]
    finally:
        probe.close()
        stop_nodes(procs)


def node_latency_ms(repeat: int = 30) -> list[float]:
    """The hook ``benchmarks/bench_plan.py`` calls: latencies in ms."""
    return node_latency(repeat)[0]
