"""``make demo``: the three nodes end to end over DDS.

Starts ``wind_field_node`` (the paper's NY field on its 10 km grid), ``planner_node`` and
``great_circle_node`` as processes on a private domain (LOCALHOST discovery), sends the paper's NY missions
on ``mission_request``, collects both planners' ``~/plan_report``, prints a side-by-side table, and shuts
the nodes down with SIGINT. Returns 0 when every plan is OK and every node exits cleanly.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path as FsPath

from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Path
from rclpy.qos import QoSProfile, ReliabilityPolicy

from evtol_wind_planner.config import load_aircraft
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.paper import routes
from msg_adapters.mission import mission_to_path
from msg_adapters.report import status_values

from .client import Probe, start_nodes, stop_nodes

PLANNERS = {"wind-optimal": "wind_optimal_planner", "great-circle": "great_circle_planner"}


def run(out=sys.stdout, field: str = "ny", timeout_s: float = 300.0) -> int:
    domain = 1 + os.getpid() % 100
    log_dir = FsPath(tempfile.mkdtemp(prefix="evtol_demo_"))
    print(f"starting wind_field_node ({field}), planner_node, great_circle_node on ROS_DOMAIN_ID={domain} "
          f"(logs in {log_dir})", file=out)
    procs = start_nodes(domain, log_dir, {"wind_field_node": {"field": field}})
    probe = None
    failures = 0
    try:
        probe = Probe(domain, name="evtol_demo")
        reports = {}

        def on_report(msg):
            with probe.cv:
                for s in msg.status:
                    reports[(s.hardware_id, status_values(s)["request_id"])] = s
                probe.cv.notify_all()
        for node in PLANNERS.values():
            probe.node.create_subscription(DiagnosticArray, f"/{node}/plan_report", on_report, QoSProfile(depth=50))
        pub = probe.node.create_publisher(Path, "mission_request", QoSProfile(depth=10,
                                                                              reliability=ReliabilityPolicy.RELIABLE))
        probe.wait_matched(pub, 2, 60, "both planners on mission_request")
        for node in PLANNERS.values():  # every report publisher matched, so no report is missed
            probe.wait(lambda n=node: probe.node.count_publishers(f"/{n}/plan_report") >= 1, 60, f"{node} reports")
        # the planners use the wind_field once it arrives: wait until both say so on /diagnostics
        seen = set()

        def on_diag(msg):
            with probe.cv:
                for s in msg.status:
                    if s.name.endswith(": wind field") and s.message == "from wind_field":
                        seen.add(s.hardware_id)
                probe.cv.notify_all()
        probe.node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, QoSProfile(depth=50))
        probe.wait(lambda: set(PLANNERS.values()) <= seen, 60, "both planners to receive the wind field")

        ny = routes("ny")
        t0 = time.monotonic()
        for k, r in enumerate(ny):
            m = Mission.from_degrees(r.origin_deg, r.destination_deg, request_id=f"{k + 1}.000000000")
            pub.publish(mission_to_path(m, load_aircraft().cruise_altitude_m))
        wanted = [(node, f"{k + 1}.000000000") for k in range(len(ny)) for node in PLANNERS.values()]
        probe.wait(lambda: all(w in reports for w in wanted), timeout_s, "all plan reports")
        elapsed = time.monotonic() - t0

        hdr = (f"{'NY mission':<11}{'nm':>6} | {'wind-optimal MJ':>15} {'s':>8} | {'great-circle MJ':>15} {'s':>8} | "
               f"{'saving %':>8}")
        print("\n" + hdr, file=out)
        print("-" * len(hdr), file=out)
        wind_source = ""
        for k, r in enumerate(ny):
            v = {label: status_values(reports[(node, f"{k + 1}.000000000")]) for label, node in PLANNERS.items()}
            wo, gc = v["wind-optimal"], v["great-circle"]
            wind_source = wo["wind_source"]
            if wo["status"] not in ("OK", "OK_RETRIED") or gc["status"] not in ("OK", "OK_RETRIED"):
                failures += 1
                print(f"{r.scenario:<11} FAILED: {wo['status']} / {gc['status']}", file=out)
                continue
            saving = 100 * (gc["energy_MJ"] - wo["energy_MJ"]) / gc["energy_MJ"]
            print(f"{r.scenario:<11}{wo['distance_nm']:6.1f} | {wo['energy_MJ']:15.2f} {wo['duration_s']:8.1f} | "
                  f"{gc['energy_MJ']:15.2f} {gc['duration_s']:8.1f} | {saving:8.2f}", file=out)
        print(f"\n{len(ny)} missions x 2 planners over DDS in {elapsed:.1f} s; wind: {wind_source}", file=out)
    except TimeoutError as e:
        failures += 1
        print(f"demo: {e}; see the logs in {log_dir}", file=out)
    finally:
        if probe is not None:
            probe.close()
        codes = stop_nodes(procs)
    bad = {k: c for k, c in codes.items() if c != 0}
    print("nodes stopped with SIGINT: " + ", ".join(f"{k} exit {c}" for k, c in codes.items()), file=out)
    return 1 if failures or bad else 0


def main() -> int:
    return run()


if __name__ == "__main__":
    sys.exit(main())
