#!/usr/bin/env python3
"""Draw ``docs/figures/airspace_around_zone.png``: a wind-optimal route around a keep-out zone next to the
great circle that crosses it (Table 7 route, the simulated eqs. 28-29 wind). Run with the installed package:
``.venv/bin/python docs/figures/airspace_figure.py``."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from evtol_wind_planner import geodesy  # noqa: E402
from evtol_wind_planner.airspace import Airspace, MissionAirspace  # noqa: E402
from evtol_wind_planner.baseline import fly_great_circle  # noqa: E402
from evtol_wind_planner.config import load_config  # noqa: E402
from evtol_wind_planner.mission import Mission  # noqa: E402
from evtol_wind_planner.planner import Planner  # noqa: E402
from evtol_wind_planner.wind import paper_wind  # noqa: E402

OUT = Path(__file__).with_name("airspace_around_zone.png")


def main() -> None:
    cfg = load_config()
    h = cfg.aircraft.cruise_altitude_m
    m = Mission.from_degrees((32.901767, -97.193954), (32.897850, -96.204208))   # Table 7
    wind = paper_wind("dfw-simulated")
    la, lo = geodesy.intermediate_point(m.origin_lat, m.origin_lon, m.destination_lat, m.destination_lon, 0.4)
    la, lo = geodesy.destination_point(la, lo, 0.0, 3000.0, h)   # 3 km north: on the great circle and the no-zone plan
    zone = {"type": "Feature", "geometry": {"type": "Point", "coordinates": [math.degrees(lo), math.degrees(la)]},
            "properties": {"name": "TFR", "radius_m": 4000}}
    air = Airspace.from_geojson({"type": "FeatureCollection", "features": [zone]}, "figure")
    planner = Planner(cfg)
    free = planner.plan(m, wind)
    res = planner.plan(m, wind, airspace=air)
    gc = fly_great_circle(m, wind, cfg)
    assert free.ok and res.ok, (free.message, res.message)
    frame = MissionAirspace(air, m, h, (0.0, 1e9), cfg.planner.airspace.margin_m, cfg.planner.airspace.smoothing_m,
                            cfg.planner.airspace.max_detour_factor)

    def xy(tr):
        x, y = frame.project(tr.lat_rad, tr.lon_rad)
        return np.asarray(x) / 1e3, np.asarray(y) / 1e3

    fig, ax = plt.subplots(figsize=(9, 4.4), dpi=130)
    zx, zy = frame.shapes["TFR"].exterior.xy
    ax.fill(np.asarray(zx) / 1e3, np.asarray(zy) / 1e3, color="tab:red", alpha=0.25, label="keep-out zone TFR (r 4 km)")
    gx, gy = xy(gc.trajectory)
    ax.plot(gx, gy, "k--", lw=1.2, label=f"great circle: crosses the zone ({gc.summary.energy_MJ:.1f} MJ)")
    fx, fy = xy(free.trajectory)
    ax.plot(fx, fy, color="tab:gray", lw=1.2, label=f"wind-optimal, no zone ({free.summary.energy_MJ:.1f} MJ)")
    rx, ry = xy(res.trajectory)
    other = ", ".join(f"{c['label']} {c['energy_MJ']:.1f} MJ" for c in res.details["airspace_candidates"]
                      if not math.isclose(c["energy_MJ"], res.summary.energy_MJ))
    ax.plot(rx, ry, color="tab:blue", lw=2.2,
            label=f"wind-optimal around the zone ({res.summary.energy_MJ:.1f} MJ, clearance "
                  f"{res.details['min_zone_clearance_m']:.0f} m; other side: {other})")
    for c in res.details["airspace_candidates"]:
        print(f"candidate {c['label']}: {c['status']} {c['energy_MJ']:.2f} MJ")
    # the wind at cruise altitude on a grid over the plot
    X, Y = np.meshgrid(np.linspace(gx.min(), gx.max(), 13), np.linspace(-10, 14, 5))
    wl, wo = frame.unproject(X.ravel() * 1e3, Y.ravel() * 1e3)
    wn, we = wind.wind_mps(wl, wo, m.departure_time_s)
    ax.quiver(X.ravel(), Y.ravel(), we, wn, color="tab:orange", alpha=0.7, scale=250, width=0.003, label="wind")
    ax.set_aspect("equal")
    ax.set_xlabel("east (km, local azimuthal equidistant frame)")
    ax.set_ylabel("north (km)")
    ax.set_title("Table 7 route, simulated wind (eqs. 28-29): the best way around a zone on the great circle")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2, fontsize=7.5)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(OUT)
    print(f"wrote {OUT}; great circle {gc.summary.energy_MJ:.2f} MJ, no zone {free.summary.energy_MJ:.2f} MJ, "
          f"around the zone {res.summary.energy_MJ:.2f} MJ")


if __name__ == "__main__":
    main()
