"""10,000 randomly malformed messages of both input types (seeded generator, :mod:`robust_fuzz`): no crash, no hang,
every mission request answered exactly once (issue 6, "Load and faults").

The bulk (8,000) goes straight into the callbacks of an in-process PlannerNode with its real worker thread;
2,000 more go over DDS to a ``planner_node`` process."""

from __future__ import annotations

import collections
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Path
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2

from evtol_wind_planner.nodes.client import Probe, start_nodes, stop_nodes
from evtol_wind_planner.result import STATUS_CODES
from msg_adapters.report import status_values

import robust_fuzz as fuzz
from robust_helpers import LiveNode, domain_for, ny_path

pytestmark = [pytest.mark.slow]

ALL = QoSProfile(depth=1, history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
ALL_LATCHED = QoSProfile(depth=1, history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


@pytest.mark.timeout(900)
def test_8000_malformed_messages_in_process():
    live = LiveNode("fuzz_in_process")
    try:
        rng = np.random.default_rng(20261214)
        ids = []
        t0 = time.monotonic()
        n_clouds = 0
        for k in range(8000):
            if k % 2 == 0:
                sec = 1_000_000 + k
                ids.append(f"{sec}.000000000")
                live.node.on_mission_request(fuzz.mission(rng, sec))
            else:
                live.node.on_wind_field(fuzz.cloud(rng))
                n_clouds += 1
        sent_s = time.monotonic() - t0
        for rid in ids:
            live.wait_report(rid, timeout_s=300)
        by_id = live.reports.by_id
        assert all(len(by_id[r]) == 1 for r in ids), [r for r in ids if len(by_id[r]) != 1][:10]
        assert len(live.statuses()) == len(ids)                    # no report without a request either
        statuses = collections.Counter(status_values(by_id[r][0])["status"] for r in ids)
        assert set(statuses) <= set(STATUS_CODES)
        print(f"\nin-process fuzz: {len(ids)} missions + {n_clouds} clouds sent in {sent_s:.1f} s; "
              f"reports {dict(statuses)}; clouds rejected {live.node.service.status().winds_rejected}, "
              f"accepted {n_clouds - live.node.service.status().winds_rejected}")
        assert live.node.service.status().winds_rejected > n_clouds * 0.5
        # still serving: a good field and a good request
        live.node.on_wind_field(fuzz.good_cloud())
        live.node.on_mission_request(ny_path("9999999.000000000"))
        rep = live.wait_report("9999999.000000000")
        assert status_values(rep)["status"] == "OK", rep.message
    finally:
        live.close()


@pytest.mark.ros
@pytest.mark.timeout(900)
def test_2000_malformed_messages_over_dds(tmp_path):
    domain = domain_for("fuzz_dds")
    procs = start_nodes(domain, tmp_path, names=("planner_node",))
    probe = Probe(domain, name="fuzz_probe")
    try:
        reports = {}

        def on_report(msg):
            with probe.cv:
                for s in msg.status:
                    reports.setdefault(status_values(s)["request_id"], []).append(s)
                probe.cv.notify_all()
        sub = probe.node.create_subscription(DiagnosticArray, "/wind_optimal_planner/plan_report", on_report,
                                             QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE))
        mpub = probe.node.create_publisher(Path, "mission_request", ALL)
        wpub = probe.node.create_publisher(PointCloud2, "wind_field", ALL_LATCHED)
        probe.wait_matched(mpub, 1, 120, "the planner on mission_request")
        probe.wait_matched(wpub, 1, 120, "the planner on wind_field")
        probe.wait_matched(sub, 1, 120, "the planner's plan_report")
        mpub.publish(ny_path("1.000000000"))
        probe.wait(lambda: "1.000000000" in reports, 120, "a first report")
        rng = np.random.default_rng(7)
        ids = []
        t0 = time.monotonic()
        for k in range(2000):
            if k % 2 == 0:
                sec = 2_000_000 + k
                ids.append(f"{sec}.000000000")
                mpub.publish(fuzz.mission(rng, sec))
            else:
                wpub.publish(fuzz.cloud(rng))
        sent_s = time.monotonic() - t0
        probe.wait(lambda: all(r in reports for r in ids), 600, "a report for every fuzzed mission")
        assert all(len(reports[r]) == 1 for r in ids)
        statuses = collections.Counter(status_values(reports[r][0])["status"] for r in ids)
        print(f"\nDDS fuzz: {len(ids)} missions + {len(ids)} clouds published in {sent_s:.1f} s; reports {dict(statuses)}")
        assert procs["planner_node"].poll() is None                   # no crash
        wpub.publish(fuzz.good_cloud())
        mpub.publish(ny_path("3.000000000"))
        probe.wait(lambda: "3.000000000" in reports, 120, "the report of a fresh request")
        assert status_values(reports["3.000000000"][0])["status"] == "OK", reports["3.000000000"][0].message
    finally:
        probe.close()
        codes = stop_nodes(procs)
    assert codes["planner_node"] == 0
