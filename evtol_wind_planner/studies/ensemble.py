"""Ensemble studies (issue 21): every route x departure x mode x speed of a spec with an ``ensemble:`` section,
planned in the nominal field and flown in every member of an ensemble forecast (:mod:`evtol_wind_planner.odds`).

What a task gives besides its row (:data:`ROW_KEYS`: the plan and its odds) is its *fan* (:func:`fan`): the
cumulative energy of every member against the along-track distance on a common grid of ``FAN_POINTS`` points,
the nominal plan's own, and every member's flight time, state of charge at landing and failure - the data of
``members.csv`` and of the two figures a reader would rather look at than read:

* ``ensemble_fan_<route>.png`` - the energy fan chart along the route: cumulative energy (MJ) against the
  along-track distance (km), the members' 5-95 % and 25-75 % bands shaded, their median and the nominal plan
  as lines, the usable energy minus the reserve as the line not to cross;
* ``ensemble_soc_<route>.png`` - the histogram of the state of charge at landing over the members (one colour
  per departure), the reserve's state of charge as a vertical line, the members that cannot fly the track
  counted in the legend.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from ..odds import ENSEMBLE_KEYS

__all__ = ["ROW_KEYS", "MEMBER_KEYS", "FAN_POINTS", "read_ensemble", "fan", "write_members", "ensemble_figures"]

ROW_KEYS = ("departure_time_s", *ENSEMBLE_KEYS)     # after the study's ROW_KEYS (worker.py)
MEMBER_KEYS = ("key", "route", "departure_time_s", "mode", "speed", "member", "number", "energy_MJ",
               "duration_s", "soc_at_landing", "reserve_held", "failure")
FAN_POINTS = 101
FAN_BANDS = ((5, 95), (25, 75))                 # percent of the members, shaded light to dark


def read_ensemble(spec, config):
    """The spec's ensemble forecast (its ``wind.file``: one file, a directory or a glob) at the cruise
    altitude, every epoch, over the routes' box plus half the longest route (at least 20 km) on every side,
    resampled every ``wind.resolution_km`` (10 km). Raises SpecError when the file holds one field only."""
    from .. import geodesy
    from ..ensemble import EnsembleWind
    from ..weather.forecast import read_forecast
    from .spec import SpecError

    o = spec.wind.options
    path = o["file"] if os.path.isabs(o["file"]) else os.path.join(spec.wind.base_dir, o["file"])
    if o.get("region") is not None:
        region = tuple(o["region"])
    else:
        la = [p[0] for r in spec.routes for p in (r.origin_deg, r.destination_deg)]
        lo = [p[1] for r in spec.routes for p in (r.origin_deg, r.destination_deg)]
        pad = max(20_000.0, 0.5 * max(r.length_nm() for r in spec.routes) * geodesy.METERS_PER_NM)
        dlat = math.degrees(pad / geodesy.EARTH_RADIUS_M)
        dlon = dlat / math.cos(math.radians(0.5 * (min(la) + max(la))))
        region = (min(la) - dlat, max(la) + dlat, min(lo) - dlon, max(lo) + dlon)
    wind = read_forecast(path, region, (config.aircraft.cruise_altitude_m,), float(o.get("resolution_km", 10.0)))
    if not isinstance(wind, EnsembleWind):
        raise SpecError(f"{spec.source}: ensemble: {path} holds one field, not an ensemble (no member numbers)")
    return wind


def fan(result, n: int = FAN_POINTS) -> dict | None:
    """The fan of an ensemble plan (module docstring) as plain lists (JSON), or None without odds."""
    o = result.details.get("ensemble_odds")
    if o is None:
        return None
    f = o.flights
    s = f.s_m
    grid = np.linspace(0.0, float(s[-1]), n)
    # the cumulative energy at the distances of the grid; where the path holds still (a hover) the energy
    # grows at one distance: np.interp on a non-decreasing abscissa takes one of the values there
    def at(e):
        return np.interp(grid, s, e) if np.all(np.isfinite(e)) else np.full(n, np.nan)
    ref = o.reference.energy_cum_J[0] if o.reference is not None else np.full(s.shape, np.nan)
    return {"s_km": (grid / 1e3).tolist(), "numbers": list(o.numbers),
            "energy_MJ": [(at(e) / 1e6).tolist() for e in f.energy_cum_J],
            "planned_MJ": (at(ref) / 1e6).tolist(),
            "duration_s": [_num(x) for x in o.duration_s], "soc_at_landing": [_num(x) for x in o.soc_at_landing],
            "reserve_held": [bool(x) for x in o.held], "failure": list(f.failure),
            "usable_MJ": o.available_J / 1e6, "reserve_MJ": o.reserve_J / 1e6, "capacity_MJ": o.capacity_J / 1e6}


def _num(x):
    return float(x) if math.isfinite(x) else None


def write_members(rows, out) -> Path:
    """``members.csv``: one row per task and member (:data:`MEMBER_KEYS`) from the tasks' fans."""
    import csv

    out = Path(out)
    path = out / "members.csv"
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=MEMBER_KEYS)
        w.writeheader()
        for r in rows:
            fd = load_fan(out, r["key"])
            if fd is None:
                continue
            for i, num in enumerate(fd["numbers"]):
                e = fd["energy_MJ"][i][-1]
                w.writerow({"key": r["key"], "route": r["route"], "departure_time_s": r["departure_time_s"],
                            "mode": r["mode"], "speed": r["speed"], "member": i, "number": num,
                            "energy_MJ": "" if e is None or not math.isfinite(e) else e,
                            "duration_s": fd["duration_s"][i] if fd["duration_s"][i] is not None else "",
                            "soc_at_landing": fd["soc_at_landing"][i] if fd["soc_at_landing"][i] is not None else "",
                            "reserve_held": fd["reserve_held"][i], "failure": fd["failure"][i]})
    return path


def fan_path(out, key: str) -> Path:
    return Path(out) / "ensemble" / f"{key.replace('|', '__').replace(':', '')}.json"


def load_fan(out, key: str) -> dict | None:
    p = fan_path(out, key)
    if not p.is_file():
        return None
    with open(p) as fh:
        return json.load(fh)


def ensemble_figures(spec, rows, out) -> list[Path]:
    """The fan chart and the state-of-charge histogram of every route (module docstring): the fan of its
    first departure, mode and speed; the histogram of every departure of that mode and speed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..times import iso_utc

    out = Path(out)
    made = []
    for route in dict.fromkeys(r["route"] for r in rows):
        mine = [r for r in rows if r["route"] == route and load_fan(out, r["key"]) is not None]
        if not mine:
            continue
        first = mine[0]
        same = [r for r in mine if r["mode"] == first["mode"] and r["speed"] == first["speed"]]
        title = f"{spec.title}: {route}, {first['mode'].replace('_', '-')} / {first['speed']} speed"
        fd = load_fan(out, first["key"])
        made.append(fan_chart(fd, out / f"ensemble_fan_{route}.png",
                              f"{title}\ndeparture {iso_utc(first['departure_time_s'])}, "
                              f"{len(fd['numbers'])} members (nominal: {first['ensemble_nominal']})"))
        made.append(soc_histogram([(iso_utc(r["departure_time_s"]), load_fan(out, r["key"])) for r in same],
                                  out / f"ensemble_soc_{route}.png", title, first.get("ensemble_risk", "")))
        plt.close("all")
    return made


def fan_chart(fd: dict, path, title: str) -> Path:
    import matplotlib.pyplot as plt

    s = np.asarray(fd["s_km"])
    E = np.array([e for e in fd["energy_MJ"] if e is not None], float)
    flown = E[np.all(np.isfinite(E), axis=1)]
    fig, ax = plt.subplots(figsize=(8.0, 4.8), dpi=110)
    shades = ("#c6dbef", "#6baed6")
    for (lo, hi), c in zip(FAN_BANDS, shades):
        ax.fill_between(s, np.percentile(flown, lo, axis=0), np.percentile(flown, hi, axis=0), color=c, lw=0,
                        label=f"members {lo}-{hi} %")
    ax.plot(s, np.median(flown, axis=0), color="#08306b", lw=1.8, label="member median")
    ax.plot(s, fd["planned_MJ"], color="#d62728", lw=1.4, ls="--", label="the plan in its nominal field")
    limit = fd["usable_MJ"] - fd["reserve_MJ"]
    ax.axhline(limit, color="k", lw=1.0, ls=":")
    ax.annotate(f"usable - reserve {limit:.0f} MJ", (s[-1], limit), xytext=(-4, -12), textcoords="offset points",
                ha="right", fontsize=8)
    top = np.percentile(flown, FAN_BANDS[0][1], axis=0)
    over = np.flatnonzero(top > limit)
    if over.size:     # where the 95 % member eats into the reserve
        k = int(over[0])
        x = s[k] if k == 0 else float(np.interp(limit, [top[k - 1], top[k]], [s[k - 1], s[k]]))
        ax.axvline(x, color="#d62728", lw=0.8, ls="--")
        ax.annotate(f"the {FAN_BANDS[0][1]} % member reaches the reserve at {x:.1f} km", (x, limit),
                    xytext=(-6, 10), textcoords="offset points", ha="right", fontsize=8, color="#d62728")
    failed = sum(1 for f in fd["failure"] if f)
    if failed:
        ax.plot([], [], " ", label=f"{failed} member(s) cannot fly the track")
    ax.set_xlabel("along-track distance (km)")
    ax.set_ylabel("energy used (MJ)")
    ax.set_xlim(s[0], s[-1])
    ax.set_ylim(0, max(limit, float(np.max(flown))) * 1.08)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8, framealpha=0.9)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)


def soc_histogram(fans, path, title: str, risk: str = "") -> Path:
    """``fans``: [(label, fan)] of one route, e.g. one per departure."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8.0, 4.4), dpi=110)
    socs = [np.array([x for x in fd["soc_at_landing"] if x is not None], float) for _, fd in fans]
    allv = np.concatenate(socs) if socs else np.array([0.0])
    reserve = fans[0][1]["reserve_MJ"] / fans[0][1]["capacity_MJ"]
    lo, hi = min(float(allv.min()), reserve), max(float(allv.max()), reserve)
    width = 1.05 * max(hi - lo, 1e-3) / 25
    # the reserve is a bin edge: no bar straddles it
    bins = reserve + width * np.arange(math.floor((lo - reserve) / width) - 1, math.ceil((hi - reserve) / width) + 2)
    labels = []
    for label, fd in fans:
        failed = sum(1 for f in fd["failure"] if f)
        labels.append(f"{label}: {sum(fd['reserve_held'])}/{len(fd['numbers'])} hold the reserve"
                      + (f", {failed} cannot fly" if failed else ""))
    ax.hist([100 * v for v in socs], bins=100 * bins, label=labels)   # one bar per departure in every bin
    from matplotlib.ticker import MaxNLocator

    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.axvspan(100 * bins[0], 100 * reserve, color="#d62728", alpha=0.07, lw=0, label="lands below the reserve")
    ax.axvline(100 * reserve, color="#d62728", lw=2.0)

    if bins[0] < 0:
        ax.axvline(0.0, color="k", lw=0.8, ls=":")
        ax.annotate("battery empty", (0.0, 0), xytext=(-4, 6), textcoords="offset points", ha="right", fontsize=8)
    ax.set_xlabel("state of charge at landing (% of the usable capacity)")
    ax.set_ylabel("members")
    ax.grid(alpha=0.3)
    ax.set_ylim(0, ax.get_ylim()[1] * 1.25)          # room for the legend
    ax.annotate(f"reserve {100 * reserve:.1f} %", (100 * reserve, 0.72 * ax.get_ylim()[1]), xytext=(4, 0),
                textcoords="offset points", color="#d62728", fontsize=8, zorder=5,
                bbox=dict(fc="white", ec="none", alpha=0.85, pad=1.0))
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(f"{title}" + (f" (verdict on ensemble.risk {risk})" if risk else ""), fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)
