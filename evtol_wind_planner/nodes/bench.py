"""Node latency for ``benchmarks/bench_plan.py``: request published -> path received, solver built.

Starts one ``planner_node`` process (default wind ``ny``, no wind_field publisher: the analytic field, as
the other benchmark figures) on a private domain, waits until it is active and matched, then publishes
the NY headwind mission with jittered end points one at a time and times the arrival of ``~/path`` (and of
``~/path_geodetic``). Each request's own latency breakdown from the planner's report (queue wait, plan,
path conversion and publishing) is returned beside it, so the figure reads as "transport and adapters on
top of the plan".
"""

from __future__ import annotations

import math
import os
import struct
import tempfile
import time
from pathlib import Path as FsPath

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Path
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from evtol_wind_planner.config import load_aircraft
from evtol_wind_planner.mission import Mission
from msg_adapters.mission import mission_to_path
from msg_adapters.report import status_values

from .client import Probe, start_nodes, stop_nodes

ORIGIN, DEST = (40.703869, -74.176071), (40.203523, -74.176071)


def node_latency(repeat: int = 30, timeout_s: float = 120.0, wind_cloud=None) -> tuple[list[float], dict[str, list[float]]]:
    """(latencies_ms to ``~/path``, per-request figures in ms: the planner's own report keys
    ``solve_time_ms``, ``plan_time_ms``, ``queue_wait_ms``, ``publish_ms``, and ``geodetic_ms``, the
    latency to ``~/path_geodetic``) over ``repeat`` requests. ``wind_cloud``: a ``wind_field`` PointCloud2
    published (latched) first; the requests are timed once the planner's reports say it plans in it."""
    domain = 150 + os.getpid() % 50
    procs = start_nodes(domain, FsPath(tempfile.mkdtemp(prefix="evtol_bench_")),
                        {"planner_node": {"default_wind": "ny"}}, names=("planner_node",))
    probe = Probe(domain, name="evtol_bench")
    keys = ("solve_time_ms", "plan_time_ms", "queue_wait_ms", "publish_ms")
    try:
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        arrivals: dict[str, dict[str, float]] = {"path": {}, "path_geodetic": {}}
        reported: dict[str, dict] = {}

        def on_path(topic):
            def cb(msg):
                t = time.perf_counter()
                if isinstance(msg, bytes):  # serialised: header.stamp right after the encapsulation header
                    sec, nsec = struct.unpack_from("<iI", msg, 4)
                else:
                    sec, nsec = msg.header.stamp.sec, msg.header.stamp.nanosec
                with probe.cv:
                    arrivals[topic][f"{sec}.{nsec:09d}"] = t
                    probe.cv.notify_all()
            return cb

        def on_report(msg):
            with probe.cv:
                for s in msg.status:
                    v = status_values(s)
                    if v.get("solve_time_ms") != "":
                        reported[v["request_id"]] = v
                probe.cv.notify_all()

        # ~/path is taken serialised (raw): the figure is the planner's and the transport's, not this Python
        # probe's deserialisation of 33 poses (~0.7 ms; a C++ consumer pays microseconds). ~/path_geodetic
        # is deserialised, as a Python consumer would see it.
        for topic in arrivals:
            probe.node.create_subscription(Path, f"/wind_optimal_planner/{topic}", on_path(topic), latched,
                                           raw=topic == "path")
        probe.node.create_subscription(DiagnosticArray, "/wind_optimal_planner/plan_report", on_report,
                                       QoSProfile(depth=50))
        pub = probe.node.create_publisher(Path, "mission_request", QoSProfile(depth=10,
                                                                              reliability=ReliabilityPolicy.RELIABLE))
        probe.wait_matched(pub, 1, timeout_s, "the planner on mission_request")
        for topic in arrivals:
            probe.wait(lambda t=topic: probe.node.count_publishers(f"/wind_optimal_planner/{t}") >= 1, timeout_s,
                       f"the planner's {topic} publisher")
        warmup = 2
        if wind_cloud is not None:
            from sensor_msgs.msg import PointCloud2

            wind_pub = probe.node.create_publisher(PointCloud2, "wind_field", latched)
            probe.wait_matched(wind_pub, 1, timeout_s, "the planner on wind_field")
            wind_pub.publish(wind_cloud)
            warmup = 4   # the first plans in the new field build its re-simulator and fit its spline
        rng = np.random.default_rng(1)
        altitude_m = load_aircraft().cruise_altitude_m   # the nodes run the installed config
        latencies, figures = [], {k: [] for k in (*keys, "geodetic_ms")}
        for k in range(repeat + warmup):  # the first ones warm up the DDS path (and the field)
            rid = f"{k + 1}.000000000"
            m = Mission.from_degrees((ORIGIN[0] + rng.uniform(-0.01, 0.01), ORIGIN[1]),
                                     (DEST[0] + rng.uniform(-0.01, 0.01), DEST[1]), request_id=rid)
            msg = mission_to_path(m, altitude_m)
            t = time.perf_counter()
            pub.publish(msg)
            probe.wait(lambda r=rid: all(r in a for a in arrivals.values()) and r in reported, timeout_s,
                       f"the paths and the report of request {rid}")
            if wind_cloud is not None and k == warmup - 1 and not str(reported[rid].get("wind_source", "")).startswith(
                    "wind_field"):
                raise RuntimeError(f"the planner did not take the wind_field cloud: {reported[rid].get('wind_source')}")
            if k >= warmup:
                latencies.append((arrivals["path"][rid] - t) * 1e3)
                figures["geodetic_ms"].append((arrivals["path_geodetic"][rid] - t) * 1e3)
                for key in keys:  # a value the planner did not set (e.g. baseline mode has no plan_time_ms)
                    v = reported[rid].get(key, "")
                    figures[key].append(float(v) if v != "" else math.nan)
        return latencies, figures
    finally:
        probe.close()
        stop_nodes(procs)


def grid_node_latency(repeat: int = 30, n: int = 201) -> tuple[list[float], dict[str, list[float]]]:
    """:func:`node_latency` with the NY field (eqs. 26-27) sampled on an n x n grid over a 140 km square,
    published as the ``wind_field`` cloud (issue 10's ``grid_node_latency_ms``)."""
    from evtol_wind_planner.wind import GridWind, paper_wind
    from msg_adapters.wind_cloud import grid_to_cloud

    d, c = 70.0 / 111.2, math.cos(math.radians(40.45))
    g = GridWind.sample(paper_wind("ny"), np.linspace(40.45 - d, 40.45 + d, n),
                        np.linspace(-74.176071 - d / c, -74.176071 + d / c, n), name=f"ny-{n}x{n}")
    return node_latency(repeat, wind_cloud=grid_to_cloud(g, "float32"))


def node_latency_ms(repeat: int = 30) -> list[float]:
    """The hook ``benchmarks/bench_plan.py`` calls: latencies in ms."""
    return node_latency(repeat)[0]
