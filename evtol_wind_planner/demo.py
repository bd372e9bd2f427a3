"""``make demo``: plan the paper's missions with the embedded defaults and print a comparison table."""

from __future__ import annotations

import sys
import time

from .config import load_config
from .mission import Mission
from .paper import ROUTES
from .planner import Planner
from .wind import paper_wind


def run_core_table(out=sys.stdout) -> int:
    planner = Planner(load_config())
    hdr = (f"{'case':<17}{'scenario':<10}{'nm':>6} | {'wind-optimal MJ':>15} {'s':>8} | {'great-circle MJ':>15} "
           f"{'s':>8} | {'saving %':>8} | {'paper WO/GC MJ':>15}")
    print(hdr, file=out)
    print("-" * len(hdr), file=out)
    failures = 0
    t0 = time.perf_counter()
    for r in ROUTES:
        m = Mission.from_degrees(r.origin_deg, r.destination_deg)
        w = paper_wind(r.wind)
        wo = planner.plan(m, w, "wind_optimal", "fixed")
        gc = planner.plan(m, w, "great_circle", "fixed")
        if not (wo.ok and gc.ok):
            failures += 1
            print(f"{r.case:<17}{r.scenario:<10} FAILED: {wo.status} {wo.message} / {gc.status} {gc.message}", file=out)
            continue
        e_wo, e_gc = wo.summary.energy_MJ, gc.summary.energy_MJ
        paper = f"{r.wind_optimal[0]:.2f}/{r.great_circle[0]:.2f}" if r.wind_optimal else "(bars only)"
        print(f"{r.case:<17}{r.scenario:<10}{wo.summary.distance_nm:6.1f} | {e_wo:15.2f} {wo.summary.duration_s:8.1f} | "
              f"{e_gc:15.2f} {gc.summary.duration_s:8.1f} | {100 * (e_gc - e_wo) / e_gc:8.2f} | {paper:>15}", file=out)
    print(f"\n{len(ROUTES)} routes, 2 plans each, in {time.perf_counter() - t0:.1f} s "
          f"(speed policy: fixed at V_cruise; see README 'Reproducing the paper')", file=out)
    return 1 if failures else 0


def main() -> int:
    try:
        from .nodes.demo import main as node_demo  # the ROS demo, when the nodes are installed
    except ImportError:
        return run_core_table()
    return node_demo()


if __name__ == "__main__":
    sys.exit(main())
