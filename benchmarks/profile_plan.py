#!/usr/bin/env python3
"""Where one plan's time goes: ``python benchmarks/profile_plan.py [--speed fixed|free]`` (cProfile).

Plans the NY headwind route 50 times with the solver built and prints the cumulative time per stage.
"""

import argparse
import cProfile
import pstats

from evtol_wind_planner.config import load_config
from evtol_wind_planner.mission import SPEEDS, Mission
from evtol_wind_planner.planner import Planner
from evtol_wind_planner.wind import paper_wind

STAGES = {
    "plan (total)": "planner.py:.*\\(plan\\)",
    "IPOPT solve (incl. NLP function evaluations)": "solver.py:.*\\(solve\\)",
    "re-simulation (CVODES)": "simulate.py:.*\\(run\\)",
    "great-circle baseline (guess + guard yardstick)": "baseline.py:.*\\(fly_great_circle\\)",
    "result assembly (outputs, re-simulation call)": "planner.py:.*\\(_assemble\\)",
    "initial guess": "planner.py:.*\\(_guess\\)",
}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--speed", default="fixed", choices=SPEEDS)
    ap.add_argument("-n", type=int, default=50)
    a = ap.parse_args()
    p = Planner(load_config())
    m = Mission.from_degrees((40.703869, -74.176071), (40.203523, -74.176071))
    w = paper_wind("ny")
    p.plan(m, w, speed=a.speed)
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(a.n):
        r = p.plan(m, w, speed=a.speed)
    prof.disable()
    st = pstats.Stats(prof)
    import re

    rows = {}
    for (file, line, func), (cc, nc, tt, ct, callers) in st.stats.items():
        key = f"{file.rsplit('/', 1)[-1]}:{line}({func})"
        for name, pat in STAGES.items():
            if re.search(pat, key):
                rows[name] = rows.get(name, 0.0) + ct
    total = rows["plan (total)"]
    print(f"speed={a.speed}, {a.n} plans, IPOPT iterations {r.summary.iterations}, "
          f"IPOPT internal {r.summary.solve_time_ms:.2f} ms")
    for name in STAGES:
        ms = rows.get(name, 0.0) / a.n * 1e3
        print(f"  {name:<50} {ms:7.2f} ms  {100 * ms / (total / a.n * 1e3):5.1f} %")
    s = p.profiles["cruise"].solvers.get(r.details["spec"], w).nlp.nlpsol.stats()
    evals = {k[7:]: v * 1e3 for k, v in s.items() if k.startswith("t_wall_nlp")}
    print("  of the last solve, NLP function evaluations (ms): "
          + ", ".join(f"{k} {v:.2f}" for k, v in evals.items() if v > 0)
          + f"; IPOPT's own linear algebra and logic: {r.summary.solve_time_ms - sum(evals.values()):.2f} ms")


if __name__ == "__main__":
    main()
