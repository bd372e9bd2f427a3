"""The arrival curve for a scheduler: when the mission can arrive, and what each arrival costs.

UAM arrival schedulers (a MILP over arrival times; energy-efficient arrival with a required time of arrival)
take the earliest and the latest feasible arrival and the energy of each arrival time as their input.
:func:`arrival_curve` gives them: the feasible window (:meth:`~evtol_wind_planner.planner.Planner.feasible_arrival`)
and the energy-optimal plan for ``arrival.curve_points`` arrival times across it, each met within
``arrival.exact_within_s``, each warm-started from its neighbour's solution (the same NLP: the arrival is a
bound, not a structure), with its energy, the state of charge at landing (the battery given, else the
configured one) and its status. ``evtol-wind-planner arrival-window`` prints it and draws it.
"""

from __future__ import annotations

import math

import numpy as np

from .airspace import Airspace
from .config import BatteryConfig
from .mission import Mission
from .planner import Planner
from .wind import WindField

__all__ = ["arrival_curve"]


def arrival_curve(planner: Planner, mission: Mission, wind: WindField, mode: str = "wind_optimal",
                  profile: str = "cruise", points: int | None = None, airspace: Airspace | None = None,
                  altitude: str | None = None, battery: BatteryConfig | None = None,
                  max_wall_time_s: float | None = None) -> dict:
    """``earliest_arrival_s``, ``latest_arrival_s`` (UNIX s), ``latest_bound``, ``optimal_arrival_s`` and
    ``curve``: one row per arrival time (``arrival_time_s``, ``status``, ``energy_MJ``, ``soc_at_landing``,
    ``duration_s``, ``iterations``), earliest to latest (module docstring). An empty curve when the window
    cannot be planned."""
    cfg = planner.config.planner.arrival
    battery = battery or planner.config.planner.battery
    window = planner.feasible_arrival(mission, wind, mode, profile, airspace, altitude, battery, max_wall_time_s)
    lo, hi = window["earliest_arrival_s"], window["latest_arrival_s"]
    out = {**{k: v for k, v in window.items() if k != "optimal_plan"}, "curve": []}
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
        return out
    w = cfg.exact_within_s
    optimum = window.pop("optimal_plan")
    t_opt = window["optimal_arrival_s"]
    times = np.linspace(lo + w, hi - w, points or cfg.curve_points)
    rows = {}
    # from the energy-optimal arrival outward, each plan warm from its neighbour on the same side: there the
    # same edge of the arrival window binds (before the optimum its latest, after it its earliest)
    later = [t for t in times if not t < t_opt]
    earlier = [t for t in times if t < t_opt][::-1]
    for side in (later, earlier):
        prev = optimum if optimum.ok else None
        for T in side:
            r = planner.plan(mission.with_arrival(float(T) - w, float(T) + w), wind, mode, "free", warm_start=prev,
                             max_wall_time_s=max_wall_time_s, airspace=airspace, profile=profile, altitude=altitude,
                             battery=battery)
            rows[float(T)] = _row(float(T), r)
            prev = r if r.ok else prev
    out["curve"] = [rows[float(T)] for T in times]
    out.update(window)
    return out


def _row(T: float, r) -> dict:
    b = r.details.get("battery")
    soc = b.soc_at_landing if b is not None else r.details.get("mission_summary", {}).get("soc_at_landing")
    return {"arrival_time_s": T, "status": r.status, "energy_MJ": r.summary.energy_MJ if r.summary else None,
            "soc_at_landing": None if soc is None else float(soc),
            "duration_s": r.summary.duration_s if r.summary else None,
            "iterations": r.summary.iterations if r.summary else None}
