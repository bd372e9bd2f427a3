"""Node latency for ``benchmarks/bench_plan.py``: request published -> path received, solver built.

Starts one ``planner_node`` process (default wind ``ny``, no wind_field publisher: the analytic field, as
the other benchmark figures) on a private domain, waits until it is active and matched, then publishes
the NY headwind mission with jittered end points one at a time and times the arrival of ``~/path`` (and of
``~/path_geodetic``). Each request's own latency breakdown from the planner's report (queue wait, plan,
path conversion and publishing) is returned beside it, so the figure reads as "transport and adapters on
top of the plan".

:func:`node_replan_latency` (``node_replan_latency_ms``): a planner with ``replan: on_change`` flying a
mission from the aircraft's state in a gridded wind; before each measurement a new ``wind_field`` (the same
grid, other values) is published and seen accepted, then ONE ``aircraft_state`` on the published plan: the
time from that state message to the re-plan's ``~/path``.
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


def node_replan_latency(repeat: int = 20, timeout_s: float = 180.0) -> tuple[list[float], dict[str, list[float]]]:
    """(latencies ms from an ``aircraft_state`` message to the re-plan's ``~/path``, per re-plan the planner's
    report keys ``plan_time_ms``, ``queue_wait_ms``, ``publish_ms``, ``solve_time_ms``) over ``repeat``
    re-plans, each after a wind update (module docstring). The mission: KEWR 13 km south-east in the NY field
    (eqs. 26-27) sampled on a 13 x 13 grid, alternately with 1 m/s more east wind."""
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import PointCloud2

    from evtol_wind_planner.mission import StartState
    from evtol_wind_planner.wind import GridWind, paper_wind
    from msg_adapters.aircraft_state import state_to_odometry
    from msg_adapters.path import geodetic_path_arrays
    from msg_adapters.stamps import request_id, s_to_time
    from msg_adapters.wind_cloud import grid_to_cloud

    from .client import state_on_path

    domain = 150 + (os.getpid() + 17) % 50
    procs = start_nodes(domain, FsPath(tempfile.mkdtemp(prefix="evtol_bench_replan_")),
                        {"planner_node": {"replan": "on_change", "replan_min_interval_s": 0.0}},
                        names=("planner_node",))
    probe = Probe(domain, name="evtol_bench_replan")
    keys = ("plan_time_ms", "queue_wait_ms", "publish_ms", "solve_time_ms")
    lat, lon = np.linspace(40.45, 40.95, 13), np.linspace(-74.5, -73.8, 13)
    base = GridWind.sample(paper_wind("ny"), lat, lon, name="ny-13x13")
    fields = [base, GridWind(lat, lon, base.wind_north_mps, base.wind_east_mps + 1.0, name="ny-13x13+1")]
    try:
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        rel = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        arrivals: list[float] = []
        paths: list[dict] = []
        reports: list[dict] = []
        winds: list[str] = []

        def on_path(msg):           # ~/path, serialised: the latency path (as node_latency)
            t = time.perf_counter()
            with probe.cv:
                arrivals.append(t)
                probe.cv.notify_all()

        def on_geodetic(msg):       # where the aircraft flies next
            arrays = geodetic_path_arrays(msg)
            with probe.cv:
                paths.append(arrays)
                probe.cv.notify_all()

        def on_report(msg):
            with probe.cv:
                reports.extend(status_values(s) for s in msg.status)
                probe.cv.notify_all()

        def on_diag(msg):
            with probe.cv:
                for s in msg.status:
                    if s.name.endswith(": wind field"):
                        winds.append({kv.key: kv.value for kv in s.values}["wind source"])
                probe.cv.notify_all()

        probe.node.create_subscription(Path, "/wind_optimal_planner/path", on_path, latched, raw=True)
        probe.node.create_subscription(Path, "/wind_optimal_planner/path_geodetic", on_geodetic, latched)
        probe.node.create_subscription(DiagnosticArray, "/wind_optimal_planner/plan_report", on_report,
                                       QoSProfile(depth=50))
        probe.node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, QoSProfile(depth=50))
        wind_pub = probe.node.create_publisher(PointCloud2, "wind_field", latched)
        state_pub = probe.node.create_publisher(Odometry, "aircraft_state", rel)
        req_pub = probe.node.create_publisher(Path, "mission_request", rel)
        for pub, what in ((wind_pub, "wind_field"), (state_pub, "aircraft_state"), (req_pub, "mission_request")):
            probe.wait_matched(pub, 1, timeout_s, f"the planner on {what}")
        for topic in ("path", "path_geodetic"):
            probe.wait(lambda t=topic: probe.node.count_publishers(f"/wind_optimal_planner/{t}") >= 1, timeout_s,
                       f"the planner's {topic} publisher")

        def new_wind(k):
            stamp = time.time()
            cloud = grid_to_cloud(fields[k % 2], "float32")
            cloud.header.stamp = s_to_time(stamp)
            wind_pub.publish(cloud)
            tag = f"wind_field@{request_id(cloud.header.stamp)}"
            probe.wait(lambda: any(w.startswith(tag) for w in winds), timeout_s, f"the planner taking {tag}")

        new_wind(0)
        # the mission: from a state at KEWR heading south-east at V_cruise, frame aircraft
        ac, h = load_aircraft(), math.radians(135.0)
        v = ac.cruise_airspeed_mps
        s0 = StartState(math.radians(40.703869), math.radians(-74.176071), ac.cruise_altitude_m, time.time(),
                        heading_rad=h, ground_velocity_mps=(v * math.cos(h), v * math.sin(h)))
        state_pub.publish(state_to_odometry(s0))
        m = Mission.from_degrees((40.703869, -74.176071), (40.62, -74.05), request_id="1.000000000")
        n_rep = len(reports)
        req_pub.publish(mission_to_path(m, ac.cruise_altitude_m, from_state=True))
        probe.wait(lambda: len(reports) > n_rep and paths, timeout_s, "the first plan from the state")
        if reports[-1]["status"] not in ("OK", "OK_RETRIED"):
            raise RuntimeError(f"the first plan from the state failed: {reports[-1]['status']}")
        warmup = 3        # the first re-plans build the in-flight NLP of the gridded window
        latencies, figures = [], {k: [] for k in keys}
        for k in range(repeat + warmup):
            new_wind(k + 1)
            n_path, n_geo, n_rep = len(arrivals), len(paths), len(reports)
            state = state_on_path(paths[-1], time.time())
            msg = state_to_odometry(state)
            t = time.perf_counter()
            state_pub.publish(msg)
            probe.wait(lambda: len(arrivals) > n_path and len(paths) > n_geo and len(reports) > n_rep, timeout_s,
                       f"re-plan {k + 1}")
            rep = reports[n_rep]
            if rep.get("replan_reason") != "wind_field" or rep["status"] not in ("OK", "OK_RETRIED"):
                raise RuntimeError(f"re-plan {k + 1}: {rep['status']} ({rep.get('replan_reason')!r})")
            if k >= warmup:
                latencies.append((arrivals[n_path] - t) * 1e3)
                for key in keys:
                    x = rep.get(key, "")
                    figures[key].append(float(x) if x != "" else math.nan)
        return latencies, figures
    finally:
        probe.close()
        stop_nodes(procs)


def node_latency_ms(repeat: int = 30) -> list[float]:
    """The hook ``benchmarks/bench_plan.py`` calls: latencies in ms."""
    return node_latency(repeat)[0]
