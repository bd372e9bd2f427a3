"""The refactoring pin: every kind of plan the benchmark and the tests make, recorded once.

THIS IS A REFACTORING GUARD, NOT A CORRECTNESS TEST. It records what the planner returns today - status,
energy, duration, IPOPT iterations - for a fixed list of cases, so that a change that only moves code can
show it moved no number. Its values are the program's own output; they prove nothing about physics (the
tests in test/core, test/profiles, ... do that against independent answers).

Regenerate ``pin.json`` (``python test/pin/record_pin.py``) only in a commit whose message says which change
moved which number, and why.

The cases run in the order listed, in ONE planner (its caches are part of what a user sees), each case
self-contained (a warm-start case plans what it starts from itself). Every case is a dict of plain values;
:func:`run_case` plans it. They run with one BLAS thread (record_pin.py, test_pin.py say why).

Two cases are marked ``ulp_sensitive``: the full mission across the NY crosswind route in the 201 x 201 grid
took 89 or 132 IPOPT iterations (and the narrow-window twin 90 or 85) when one wind value of the guess changed
in its last bit (the B-spline weights of a single point computed as x * (1/6) instead of x / 6), its energy
equal to 1e-16. Their iteration count is compared within a band; everything else exactly.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

PIN_FILE = Path(__file__).with_name("pin.json")
KEWR = (40.703869, -74.176071)
NY_HEADWIND = (KEWR, (40.203523, -74.176071))
NY_CROSSWIND = (KEWR, (40.701997, -73.518651))
LOW, HIGH = 304.8, 914.4


def _routes():
    from evtol_wind_planner.paper import ROUTES

    return {r.name: r for r in ROUTES}


def cases() -> list[dict]:
    """The pinned cases, in the order they run."""
    out = []
    names = list(_routes())
    # the paper's eight routes, cruise profile: every mode and speed policy (the study and the reproduction)
    for name in names:
        for mode in ("wind_optimal", "great_circle", "baseline"):
            for speed in ("fixed", "free"):
                out.append(dict(route=name, profile="cruise", mode=mode, speed=speed))
    # the paper's eight routes vertiport to vertiport (reproduce --full-mission, the full-mission tests)
    for name in names:
        for speed in ("fixed", "free"):
            out.append(dict(route=name, profile="full", mode="wind_optimal", speed=speed))
    for name in ("ny-headwind", "dfw-simulated"):
        out.append(dict(route=name, profile="full", mode="great_circle", speed="fixed"))
    # the cruise with a battery verdict
    out.append(dict(route="ny-headwind", profile="cruise", mode="wind_optimal", speed="fixed", battery=True))
    # keep-out zones on the NY headwind route (the benchmark's 1 and 5 zones)
    for zones in (1, 5):
        for speed in ("fixed", "free"):
            out.append(dict(route="ny-headwind", profile="cruise", mode="wind_optimal", speed=speed, zones=zones))
        out.append(dict(route="ny-headwind", profile="cruise", mode="great_circle", speed="fixed", zones=zones))
        out.append(dict(route="ny-headwind", profile="full", mode="wind_optimal", speed="fixed", zones=zones))
    out.append(dict(route="ny-headwind", profile="cruise", mode="wind_optimal", speed="fixed", zones=0))
    out.append(dict(route="ny-headwind", profile="full", mode="wind_optimal", speed="fixed", zones=0))
    # the NY field sampled on a 201 x 201 grid (the route window in the NLP, the grid in the re-simulation)
    for route in ("ny-headwind", "ny-crosswind"):
        for speed in ("fixed", "free"):
            out.append(dict(route=route, profile="cruise", mode="wind_optimal", speed=speed, wind="grid201"))
        out.append(dict(route=route, profile="full", mode="wind_optimal", speed="fixed", wind="grid201"))
    out.append(dict(route="ny-headwind", profile="cruise", mode="wind_optimal", speed="fixed", wind="grid201",
                    zones=1))
    # a narrow wind window that the path outgrows: the widening loop (cruise and full)
    for profile in ("cruise", "full"):
        out.append(dict(route="ny-crosswind", profile=profile, mode="wind_optimal", speed="fixed", wind="grid201",
                        half_width=0.14))
    # altitude optimal: without levels (the altitude a variable of the NLP) and a two-level grid (one solve
    # per level); altitude fixed in the same two-level grid
    out.append(dict(route="ny-headwind", profile="full", mode="wind_optimal", speed="fixed", altitude="optimal"))
    for altitude in ("fixed", "optimal"):
        out.append(dict(route="ny-headwind", profile="full", mode="wind_optimal", speed="fixed", wind="two_level",
                        altitude=altitude))
    # the wind-rate terms of eqs. 1-2 (model.include_wind_rate_terms) in both profiles
    for profile in ("cruise", "full"):
        out.append(dict(route="ny-headwind", profile=profile, mode="wind_optimal", speed="fixed", rate_terms=True))
    # the Radau transcription (cruise)
    for speed in ("fixed", "free"):
        out.append(dict(route="ny-headwind", profile="cruise", mode="wind_optimal", speed=speed, scheme="radau"))
    # warm starts: a re-plan after a wind update from the previous plan (cruise), and full_mission.warm_from_last
    out.append(dict(route="ny-headwind", profile="cruise", mode="wind_optimal", speed="fixed", warm="wind_update"))
    out.append(dict(route="ny-headwind", profile="cruise", mode="wind_optimal", speed="free", warm="wind_update"))
    out.append(dict(route="ny-headwind", profile="full", mode="wind_optimal", speed="fixed", warm="from_last"))
    # a time-varying gridded field (two epochs)
    out.append(dict(route="ny-headwind", profile="cruise", mode="wind_optimal", speed="fixed", wind="two_epochs"))
    out.append(dict(route="ny-headwind", profile="full", mode="wind_optimal", speed="fixed", wind="two_epochs"))
    for i, c in enumerate(out):
        c["id"] = f"{i:03d}-" + "-".join(str(v) for k, v in c.items() if k != "route") + f"-{c['route']}"
        if c["profile"] == "full" and c.get("wind") == "grid201" and c["route"] == "ny-crosswind":
            c["ulp_sensitive"] = True
    return out


# -- the inputs the cases name --------------------------------------------------------------------------
def ny_square_grid(n: int, half_km: float = 70.0, centre=(40.45, -74.176071)):
    """The NY field of eqs. 26-27 sampled on an n x n grid over a 140 km square (as the benchmark)."""
    from evtol_wind_planner.wind import GridWind, paper_wind

    d = half_km / 111.2
    c = math.cos(math.radians(centre[0]))
    return GridWind.sample(paper_wind("ny"), np.linspace(centre[0] - d, centre[0] + d, n),
                           np.linspace(centre[1] - d / c, centre[1] + d / c, n), name=f"ny-{n}x{n}")


def airspace_zones(n: int):
    """The benchmark's zones about the NY headwind route: 1 (a 3 km circle on the midpoint) or 5."""
    from evtol_wind_planner import geodesy
    from evtol_wind_planner.airspace import Airspace

    la0, lo0, la1, lo1 = (math.radians(v) for v in (*NY_HEADWIND[0], *NY_HEADWIND[1]))

    def at(f, off_m):
        la, lo = geodesy.intermediate_point(la0, lo0, la1, lo1, f)
        la, lo = geodesy.destination_point(la, lo, math.pi / 2, off_m, 487.68)
        return [math.degrees(float(lo)), math.degrees(float(la))]

    def circle(name, f, off, r):
        return {"type": "Feature", "geometry": {"type": "Point", "coordinates": at(f, off)},
                "properties": {"name": name, "radius_m": r}}

    def polygon(name, pts):
        ring = [at(f, off) for f, off in pts]
        return {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [ring + ring[:1]]},
                "properties": {"name": name}}

    feats = [circle("mid", 0.5, 0.0, 3000.0)] if n else []
    if n == 5:
        feats += [circle("west", 0.3, -8000.0, 2000.0), circle("east", 0.7, 8000.0, 2000.0),
                  polygon("square", [(0.2, 2000), (0.2, 5000), (0.25, 5000), (0.25, 2000)]),
                  polygon("ell", [(0.75, -2000), (0.75, -6000), (0.85, -6000), (0.85, -5000), (0.8, -5000),
                                  (0.8, -2000)])]
    return Airspace.from_geojson({"type": "FeatureCollection", "features": feats}, f"pin zones_{n}")


def _two_level_grid():
    from evtol_wind_planner.wind import GridWind

    lat, lon = np.linspace(39.9, 41.0, 12), np.linspace(-74.6, -73.7, 10)
    wn = np.stack([np.zeros((12, 10)), np.full((12, 10), -15.0)])
    return GridWind(lat, lon, wn, np.zeros_like(wn), levels_m=[LOW, HIGH], name="two-level grid")


def _two_epoch_grid():
    from evtol_wind_planner.wind import GridWind, paper_wind

    g = ny_square_grid(25)
    t0 = 1.7e9
    ny = paper_wind("ny")
    lat2, lon2 = np.meshgrid(np.radians(g.lat_deg), np.radians(g.lon_deg), indexing="ij")
    wn, we = ny.wind_mps(lat2, lon2)
    return GridWind(g.lat_deg, g.lon_deg, np.stack([wn, wn + 4.0]), np.stack([we, we - 3.0]),
                    times_s=np.array([t0, t0 + 3600.0]), name="ny two epochs")


class Inputs:
    """Winds, zones and planners the cases share, built once."""

    def __init__(self):
        from evtol_wind_planner.config import load_config
        from evtol_wind_planner.planner import Planner

        self.config = load_config()
        self._planners = {}
        self._winds = {}
        self.Planner = Planner
        self.last = {}

    def planner(self, case: dict):
        key = (case.get("rate_terms", False), case.get("scheme"), case.get("half_width"),
               case.get("warm") == "from_last")
        p = self._planners.get(key)
        if p is None:
            c = self.config
            if key[0]:
                c = c.with_planner(model=dataclasses.replace(c.planner.model, include_wind_rate_terms=True))
            if key[1]:
                c = c.with_planner(transcription=dataclasses.replace(c.planner.transcription, scheme=key[1]))
            if key[2]:
                c = c.with_planner(wind_window=dataclasses.replace(c.planner.wind_window, half_width=key[2]))
            if key[3]:
                c = c.with_planner(full_mission=dataclasses.replace(c.planner.full_mission, warm_from_last=True))
            p = self._planners[key] = self.Planner(c)
        return p

    def wind(self, case: dict, route):
        from evtol_wind_planner.wind import paper_wind

        kind = case.get("wind", "analytic")
        if kind == "analytic":
            return paper_wind(route.wind)
        if kind not in self._winds:
            self._winds[kind] = {"grid201": lambda: ny_square_grid(201), "two_level": _two_level_grid,
                                 "two_epochs": _two_epoch_grid}[kind]()
        return self._winds[kind]


def run_case(inputs: Inputs, case: dict) -> dict:
    """Plan one case; its status, energy (MJ), duration (s) and IPOPT iterations."""
    from evtol_wind_planner.mission import Mission

    route = _routes()[case["route"]]
    planner = inputs.planner(case)
    wind = inputs.wind(case, route)
    dep = 1.7e9 + 600.0 if case.get("wind") == "two_epochs" else 0.0
    mission = Mission.from_degrees(route.origin_deg, route.destination_deg, departure_time_s=dep)
    kw = dict(profile=case["profile"])
    if "zones" in case:
        kw["airspace"] = airspace_zones(case["zones"])
    if case.get("altitude"):
        kw["altitude"] = case["altitude"]
    if case.get("battery"):
        kw["battery"] = inputs.config.planner.battery
    warm = case.get("warm")
    if warm == "wind_update":
        prev = planner.plan(mission, wind, case["mode"], case["speed"], **kw)
        wind = dataclasses.replace(wind, a_N=wind.a_N + 0.7, a_E=wind.a_E - 0.4)
        kw["warm_start"] = prev
    elif warm == "from_last":   # the last solution of a route 2 km away
        near = Mission.from_degrees((route.origin_deg[0] + 0.01, route.origin_deg[1] + 0.01),
                                    route.destination_deg)
        planner.plan(near, wind, case["mode"], case["speed"], **kw)
    r = planner.plan(mission, wind, case["mode"], case["speed"], **kw)
    s = r.summary
    return {"status": r.status,
            "energy_MJ": None if s is None else float(s.energy_MJ),
            "duration_s": None if s is None else float(s.duration_s),
            "iterations": None if s is None else int(s.iterations)}


def load_pin() -> dict:
    return json.loads(PIN_FILE.read_text())
