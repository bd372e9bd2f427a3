#!/usr/bin/env python3
"""Draw ``docs/figures/ensemble_fan_ny_headwind.png`` and ``ensemble_soc_ny_headwind.png`` (issue 21): the paper's
NY headwind route (Table 5: KEWR to 30 nm south) planned in the member mean of a 31-member ensemble and flown in
every member - the energy fan along the route and the state of charge at landing against the reserve.

No real ensemble forecast with winds could be shipped (test/weather/data/README.md), so the members are the
paper's NY field (eqs. 26-27) on a 57 x 57 grid over 140 km, three epochs 3 h apart, perturbed by
``weather.synthetic.perturbed_ensemble`` (offsets of sigma 2 m/s, planes of sigma 1 m/s per 50 km, drifts of
sigma 1 m/s per 3 h; member 0 the control). Battery: 180 kWh usable (planner.yaml's reserve: 20 min at the
best-endurance power). Run with the installed package: ``.venv/bin/python docs/figures/ensemble_figure.py``."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from evtol_wind_planner.config import load_config
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.odds import report_values
from evtol_wind_planner.planner import Planner
from evtol_wind_planner.studies.ensemble import fan, fan_chart, soc_histogram
from evtol_wind_planner.times import iso_utc
from evtol_wind_planner.weather.synthetic import perturbed_ensemble
from evtol_wind_planner.wind import GridWind, paper_wind

HERE = Path(__file__).parent
T0_S = 1_737_000_000.0
BATTERY_KWH = 180.0


def main() -> None:
    cfg = load_config()
    c, d = (40.45, -74.176071), 70.0 / 111.2
    base = GridWind.sample(paper_wind("ny"), np.linspace(c[0] - d, c[0] + d, 57),
                           np.linspace(c[1] - d / math.cos(math.radians(c[0])), c[1] + d / math.cos(math.radians(c[0])),
                                       57), name="ny")
    ens = perturbed_ensemble(base, 31, T0_S + 3 * 3600.0 * np.arange(3), name="NY eqs. 26-27, perturbed")
    m = Mission.from_degrees((40.703869, -74.176071), (40.203523, -74.176071), departure_time_s=T0_S)
    battery = dataclasses.replace(cfg.planner.battery, usable_capacity_kWh=BATTERY_KWH)
    r = Planner(cfg).plan(m, ens, "wind_optimal", "fixed", battery=battery)
    v = report_values(r)
    print(r.status, r.message)
    print({k: v[k] for k in ("energy_mean_MJ", "energy_p95_MJ", "energy_max_MJ", "energy_cvar95_MJ",
                             "soc_at_landing_p05", "reserve_held_members", "reflight_energy_rel")})
    fd = fan(r)
    title = f"Table 5 headwind route KEWR - 30 nm S, wind-optimal / fixed speed, {BATTERY_KWH:.0f} kWh battery"
    fan_chart(fd, HERE / "ensemble_fan_ny_headwind.png",
              f"{title}\ndeparture {iso_utc(T0_S)}, 31 members (perturbed NY field), planned in the member mean")
    soc_histogram([(f"departure {iso_utc(T0_S)}, {r.status}", fd)], HERE / "ensemble_soc_ny_headwind.png", title,
                  v["ensemble_risk"])


if __name__ == "__main__":
    main()
