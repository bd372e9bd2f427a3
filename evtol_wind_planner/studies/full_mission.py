"""The paper's routes flown vertiport to vertiport: cruise-only vs full-mission energy and battery margin.

``python -m evtol_wind_planner.studies.full_mission OUT`` plans every route of
:data:`evtol_wind_planner.paper.ROUTES` twice (``profile: cruise``, the paper's problem, and ``profile: full``),
writes ``full_mission.md`` (the table) and ``full_mission_timeseries.png`` (altitude, airspeed, power and
state of charge of one full mission over time) into OUT.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from ..config import load_config
from ..mission import Mission
from ..paper import ROUTES
from ..result import PHASES
from ..planner import Planner
from ..wind import paper_wind

COLUMNS = ("case", "scenario", "cruise_MJ", "mission_MJ", "extra_MJ", "battery_used_kWh", "reserve_kWh",
           "margin_kWh", "soc_at_landing", "status")


def compare(planner: Planner, mode: str = "wind_optimal", speed: str = "fixed", routes=ROUTES):
    """One row per route (dict with :data:`COLUMNS`) and the full-mission results by route."""
    rows, results = [], {}
    for rt in routes:
        m = Mission.from_degrees(rt.origin_deg, rt.destination_deg)
        wind = paper_wind(rt.wind)
        cruise = planner.plan(m, wind, mode, speed)
        full = planner.plan(m, wind, mode, speed, profile="full")
        s = full.summary_dict()
        a = full.details.get("battery")
        rows.append({"case": rt.case, "scenario": rt.scenario,
                     "cruise_MJ": cruise.summary.energy_MJ if cruise.summary else float("nan"),
                     "mission_MJ": s.get("mission_energy_MJ", float("nan")),
                     "extra_MJ": s.get("mission_energy_MJ", float("nan")) - (cruise.summary.energy_MJ
                                                                            if cruise.summary else float("nan")),
                     "battery_used_kWh": s.get("battery_used_kWh", float("nan")),
                     "reserve_kWh": s.get("reserve_kWh", float("nan")),
                     "margin_kWh": -a.shortfall_kWh if a is not None else float("nan"),
                     "soc_at_landing": s.get("soc_at_landing", float("nan")), "status": full.status})
        results[(rt.case, rt.scenario)] = full
    return rows, results


def markdown(rows) -> str:
    head = "| " + " | ".join(COLUMNS) + " |\n|" + "---|" * len(COLUMNS) + "\n"
    fmt = lambda v: f"{v:.2f}" if isinstance(v, float) else str(v)  # noqa: E731
    return head + "".join("| " + " | ".join(fmt(r[c]) for c in COLUMNS) + " |\n" for r in rows)


def timeseries(result, path, title: str, config=None) -> None:
    """Altitude, airspeed, electrical power and state of charge of a full mission over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    b = (config or load_config()).planner.battery
    tr = result.trajectory
    t = tr.t_s - tr.t_s[0]
    P = tr.power_W
    # state of charge: the usable energy at departure minus the energy drawn so far (trapezoid of P)
    drawn_kWh = np.concatenate([[0.0], np.cumsum(0.5 * (P[1:] + P[:-1]) * np.diff(t))]) / 3.6e6
    soc = b.initial_soc - drawn_kWh / b.usable_capacity_kWh
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    series = ((tr.altitude_m, "altitude (m MSL)"), (tr.airspeed_mps, "horizontal airspeed (m/s)"),
              (P / 1e3, "power (kW)"), (soc, "state of charge"))
    for ax, (y, label) in zip(axes, series):
        for k, name in enumerate(PHASES):
            sel = tr.phase_index == k
            ax.plot(t[sel], y[sel], ".-", ms=2, lw=1, label=name if ax is axes[0] else None)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=2)
    axes[-1].set_xlabel("time since departure (s)")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--speed", default="fixed", choices=("fixed", "free"))
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    config = load_config()
    rows, results = compare(Planner(config), speed=args.speed)
    text = markdown(rows)
    (args.out / "full_mission.md").write_text(text)
    print(text)
    r = results.get(("dfw-simulated", "varying"))
    if r is not None and r.trajectory is not None:
        timeseries(r, args.out / "full_mission_timeseries.png",
                   f"Table 7 route, full mission ({r.status}, {r.summary.energy_MJ:.1f} MJ)", config)
    return 0


if __name__ == "__main__":
    sys.exit(main())
