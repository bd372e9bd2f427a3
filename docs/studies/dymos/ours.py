"""Our planner (evtol_wind_planner, profile full) on the calm NY mission, under config / constraint variants.

Run with the package's venv:  .venv/bin/python docs/studies/dymos/ours.py [variant ...] [--dump DIR]
Each variant prints one JSON line: energy (MJ), per-phase energies/durations, iterations, solve time, re-sim.
Variants change our planner only through its config (Config.with_planner) or, where the brief asks for a
constraint the config does not expose (the transitions' V_ref cap, DURATION_PULL), by a documented monkeypatch
of the installed module *in this process only* - product code is not edited.
"""
from __future__ import annotations

import dataclasses
import json
import os
import sys
import time

import numpy as np

from evtol_wind_planner import mission_ocp
from evtol_wind_planner.config import load_config
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.planner import Planner
from evtol_wind_planner.wind import calm

ORIGIN, DEST = (40.703869, -74.176071), (40.203523, -74.176071)


def variant_config(name: str):
    cfg = load_config()
    fm, tr, lim = cfg.planner.full_mission, cfg.planner.transcription, cfg.planner.limits
    patches = {}
    for part in name.split("+"):
        key, _, val = part.partition("=")
        if key == "base":
            continue
        elif key == "nomono":
            fm = dataclasses.replace(fm, monotone_altitude=False)
        elif key == "tseg":             # transition (climb + descent) segments
            fm = dataclasses.replace(fm, transition_segments=int(val))
        elif key == "cseg":             # cruise segments
            tr = dataclasses.replace(tr, segments=int(val))
        elif key == "vseg":
            fm = dataclasses.replace(fm, vertical_segments=int(val))
        elif key == "hseg":
            fm = dataclasses.replace(fm, hover_segments=int(val))
        elif key == "noaz":             # vertical acceleration limit off (1 m/s^2 -> 10)
            fm = dataclasses.replace(fm, max_vertical_acceleration_mps2=float(val or 10.0))
        elif key == "notilt":           # thrust-tilt (and cruise bank) limit 30 deg -> 60 deg
            lim = dataclasses.replace(lim, max_bank_rad=float(val or 1.0472))
        elif key == "nocap":            # transitions' |v_h| <= V_ref cap off (max_airspeed instead)
            patches["nocap"] = True
        elif key == "nopull":
            patches["pull"] = 0.0
        elif key == "tmax":             # transition_max_s
            fm = dataclasses.replace(fm, transition_max_s=float(val))
        elif key == "dmax":
            fm = dataclasses.replace(fm, descent_max_s=float(val))
        elif key == "acc":              # horizontal acceleration limit
            lim = dataclasses.replace(lim, max_acceleration_mps2=float(val))
        else:
            raise SystemExit(f"unknown variant part {part!r}")
    return cfg.with_planner(full_mission=fm, transcription=tr, limits=lim), patches


def run(name: str, dump: str | None = None) -> dict:
    cfg, patches = variant_config(name)
    saved_pull, saved_gb = mission_ocp.DURATION_PULL, mission_ocp.MissionNlp.g_bounds
    try:
        if "pull" in patches:
            mission_ocp.DURATION_PULL = patches["pull"]
        if patches.get("nocap"):
            mission_ocp.MissionNlp.g_bounds = lambda self, V_ref: (self.lbg, self.ubg)
        m = Mission.from_degrees(ORIGIN, DEST)
        t = time.perf_counter()
        r = Planner(cfg).plan(m, calm(), "wind_optimal", "fixed", profile="full")
        wall = time.perf_counter() - t
    finally:
        mission_ocp.DURATION_PULL, mission_ocp.MissionNlp.g_bounds = saved_pull, saved_gb
    s = r.summary
    ms = r.details.get("mission_summary", {})
    out = {"variant": name, "status": r.status, "energy_MJ": s.energy_MJ if s else None,
           "iterations": s.iterations if s else None, "solve_time_s": s.solve_time_ms / 1e3 if s else None,
           "plan_wall_s": wall, "resim_miss_m": s.resim_miss_m if s else None,
           "resim_energy_rel": s.resim_energy_rel if s else None,
           "phases": {p["name"]: [round(p["energy_MJ"], 6), round(p["duration_s"], 4)] for p in ms.get("phases", [])}}
    if dump and r.trajectory is not None:
        os.makedirs(dump, exist_ok=True)
        outs = r.details["phase_outputs"]
        arrays = {}
        for k, o in enumerate(outs):
            for key in ("t", "lat", "lon", "van", "vae", "h", "vz", "an", "ae", "az", "p_induced", "p_parasite",
                        "p_profile", "Fn", "Fe", "Fu"):
                arrays[f"{k}_{key}"] = np.asarray(o[key], float)
            arrays[f"{k}_energy_J"] = np.array(o["energy_J"])
            arrays[f"{k}_duration_s"] = np.array(o["duration_s"])
        np.savez(os.path.join(dump, f"ours_{name.replace('=', '').replace('+', '_')}.npz"), **arrays)
    return out


if __name__ == "__main__":
    args = sys.argv[1:]
    dump = None
    if "--dump" in args:
        i = args.index("--dump")
        dump = args[i + 1]
        del args[i:i + 2]
    for v in args or ["base"]:
        print(json.dumps(run(v, dump)), flush=True)
