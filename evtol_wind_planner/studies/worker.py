"""What runs in a worker process: one :class:`~evtol_wind_planner.planner.Planner` per process, built on
first use and reused for every task (CasADi solvers are not thread-safe: a lock keeps a process with several
worker threads, e.g. a Dask worker, to one solve at a time).

Winds travel as plain *payloads* (numbers and arrays) and are rebuilt and cached here by their key, so no
CasADi object is ever pickled.
"""

from __future__ import annotations

import hashlib
import math
import threading
import traceback

import numpy as np

from ..ensemble import EnsembleWind
from ..mission import Mission, MissionError
from ..wind import GridWind, LinearWind, WindField

_LOCK = threading.Lock()
_STATE: dict = {"config": None, "planner": None, "winds": {}}

ROW_KEYS = ("key", "route", "scenario", "mode", "speed", "origin_lat", "origin_lon", "destination_lat",
            "destination_lon", "status", "energy_MJ", "duration_s", "distance_nm", "max_power_kW", "iterations",
            "resim_miss_m", "solve_time_ms", "message")
TRAJ_KEYS = ("t_s", "lat_rad", "lon_rad", "airspeed_mps", "heading_rad", "roll_rad", "ground_speed_mps",
             "wind_north_mps", "wind_east_mps")


def wind_payload(w: WindField) -> dict:
    if isinstance(w, EnsembleWind):     # its members' payloads, rebuilt into one EnsembleWind in the worker
        p = {"kind": "ensemble", "members": [wind_payload(m) for m in w.members], "numbers": list(w.numbers),
             "name": w.name}
        p["key"] = hashlib.sha1("".join(m["key"] for m in p["members"]).encode() + repr(p["numbers"]).encode()).hexdigest()
        return p
    if isinstance(w, LinearWind):
        p = {"kind": "linear", "coef": [float(x) for x in w.parameter_vector()], "name": w.name,
             "region_rad": None if w.region_rad is None else [float(x) for x in w.region_rad]}
    elif isinstance(w, GridWind):
        p = {"kind": "grid", "lat_deg": w.lat_deg, "lon_deg": w.lon_deg, "wn": w.wind_north_mps,
             "we": w.wind_east_mps, "times_s": w.times_s, "valid_time_s": w.valid_time_s, "name": w.name,
             "levels_m": w.levels_m}
    else:
        raise TypeError(f"cannot ship a {type(w).__name__} to workers")
    h = hashlib.sha1(repr(p["kind"]).encode())
    for v in p.values():
        h.update(np.asarray(v).tobytes() if isinstance(v, np.ndarray) else repr(v).encode())
    p["key"] = h.hexdigest()
    return p


def wind_from_payload(p: dict) -> WindField:
    w = _STATE["winds"].get(p["key"])
    if w is None:
        if p["kind"] == "ensemble":
            w = EnsembleWind(tuple(_grid(m) for m in p["members"]), tuple(p["numbers"]), name=p["name"])
        elif p["kind"] == "linear":
            c = p["coef"]
            w = LinearWind(*c, name=p["name"], region_rad=None if p["region_rad"] is None else tuple(p["region_rad"]))
        else:
            w = _grid(p)
        _STATE["winds"] = {p["key"]: w}  # keep one: a study uses one wind
    return w


def _grid(p: dict) -> GridWind:
    wn, we = p["wn"], p["we"]
    if wn.shape[0] == 1:
        wn, we = wn[0], we[0]
    return GridWind(p["lat_deg"], p["lon_deg"], wn, we, times_s=p["times_s"], valid_time_s=p["valid_time_s"],
                    name=p["name"], levels_m=p.get("levels_m"))


def init_worker(config, payload: dict | None = None) -> None:
    """ProcessPoolExecutor initializer: build the Planner (and the wind) once for this process."""
    _planner(config)
    _STATE["payload"] = payload
    if payload is not None:
        wind_from_payload(payload)


def _planner(config):
    from ..planner import Planner

    if _STATE["planner"] is None or _STATE["config"] != config:
        _STATE["planner"] = Planner(config)
        _STATE["config"] = config
    return _STATE["planner"]


def _airspace(path: str | None):
    """The task's keep-out zones (cached by file: a study uses one), or None."""
    if not path:
        return None
    if _STATE.get("airspace_file") != path:
        from ..airspace import Airspace

        _STATE["airspace"], _STATE["airspace_file"] = Airspace.load(path), path
    return _STATE["airspace"]


def _f(v) -> float:
    return float("nan") if v is None else float(v)


def solve_task(task: dict, payload: dict, config) -> dict:
    """Plan one task; returns {'row': {...ROW_KEYS}, 'trajectory': {...} or None}. Never raises."""
    row = {k: "" for k in ROW_KEYS}
    row.update({k: task[k] for k in ("key", "route", "scenario", "mode", "speed")})
    (row["origin_lat"], row["origin_lon"]), (row["destination_lat"], row["destination_lon"]) = (
        task["origin_deg"], task["destination_deg"])
    traj, extra = None, None
    with _LOCK:
        try:
            planner = _planner(config)
            wind = wind_from_payload(payload)
            mission = Mission.from_degrees(task["origin_deg"], task["destination_deg"],
                                           departure_time_s=task["departure_time_s"], request_id=task["key"])
            res = planner.plan(mission, wind, task["mode"], task["speed"], airspace=_airspace(task.get("airspace_file")),
                               **_ensemble_options(task, config))
            row["status"], row["message"] = res.status, res.message
            if "ensemble" in task:      # an ensemble study: the odds in the row, the fan beside it
                from ..odds import report_values
                from .ensemble import fan

                row.update({k: v for k, v in report_values(res).items() if k != "ensemble_candidates"},
                           departure_time_s=task["departure_time_s"])
                extra = {"fan": fan(res), "candidates": res.details.get("ensemble_candidates")}
            s = res.summary
            for k in ("energy_MJ", "duration_s", "distance_nm", "max_power_kW", "resim_miss_m", "solve_time_ms"):
                row[k] = _f(getattr(s, k)) if s is not None else math.nan
            row["iterations"] = int(s.iterations) if s is not None else -1
            if res.ok:  # a failed solve's last iterate is not a trajectory to plot or compare
                tr = res.trajectory
                traj = {k: np.asarray(getattr(tr, k)).tolist() for k in TRAJ_KEYS}
                traj["power_W"] = tr.power_W.tolist()
        except MissionError as exc:
            row.update(status="INVALID_MISSION", message=str(exc))
        except Exception as exc:  # noqa: BLE001 - a study reports every failure as a row, never dies
            row.update(status="ERROR", message=f"{type(exc).__name__}: {exc} "
                                               f"({traceback.format_exc(limit=1).splitlines()[-1]})")
    for k in ("energy_MJ", "duration_s", "distance_nm", "max_power_kW", "resim_miss_m", "solve_time_ms"):
        if row[k] == "":
            row[k] = math.nan
    if row["iterations"] == "":
        row["iterations"] = -1
    return {"row": row, "trajectory": traj, **({"ensemble": extra} if extra is not None else {})}


def _ensemble_options(task: dict, config) -> dict:
    """The planner's keywords of an ensemble study's task: the choices, the profile, the battery."""
    e = task.get("ensemble")
    if e is None:
        return {}
    import dataclasses

    battery = None if e.get("battery_kWh") is None else dataclasses.replace(
        config.planner.battery, usable_capacity_kWh=float(e["battery_kWh"]))
    return {"ensemble": {k: e[k] for k in ("nominal", "risk", "plan")}, "profile": e.get("profile", "cruise"),
            "battery": battery}


def solve_task_pool(task: dict) -> dict:
    """For ProcessPoolExecutor: the config and wind were installed by :func:`init_worker`."""
    return solve_task(task, _STATE["payload"], _STATE["config"])
