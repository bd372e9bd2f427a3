"""PNG figures (matplotlib, Agg) of studies and wind data.

* ``routes_map.png``   - Figs. 4, 7, 9: wind-optimal (solid) and great-circle (dashed) tracks over the wind
                         field (arrows toward where the air moves; colour = wind speed)
* ``bars.png``         - Figs. 4, 7 (bar panels): energy (MJ) and duration (min) per route, trajectory type and
                         speed policy; ``savings.png`` (histogram of the wind-optimal saving) for many routes
* ``timeseries_<route>.png`` - airspeed, heading, roll and electrical power along the plans of one route
* ``wind_map.png``, ``wind_fit.png``, ``mean_speed.png`` - Figs. 3, 5, 6 from data: the field at the strongest
                         epoch, the fitted planes over the samples, and the spatial mean speed per epoch
"""

from __future__ import annotations

import json
import math
import textwrap
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

DPI = 100
MODE_LABEL = {"wind_optimal": "wind-optimal", "great_circle": "great-circle", "baseline": "baseline"}
STYLE = {("wind_optimal", "fixed"): dict(ls="-", lw=2.0), ("great_circle", "fixed"): dict(ls="--", lw=1.6),
         ("wind_optimal", "free"): dict(ls=":", lw=2.0), ("great_circle", "free"): dict(ls="-.", lw=1.2)}
COLORS = plt.rcParams["axes.prop_cycle"].by_key()["color"]
MODE_COLOR = {"wind_optimal": "#d62728", "great_circle": "#ff7f0e", "baseline": "#7f7f7f"}  # same in every figure


def _ok(r) -> bool:
    return r["status"] in ("OK", "OK_RETRIED")


def _label(mode, speed) -> str:
    return f"{MODE_LABEL.get(mode, mode)}, {speed} speed"


def load_trajectory(out, key):
    p = Path(out) / "trajectories" / f"{key.replace('|', '__')}.json"
    if not p.is_file():
        return None
    with open(p) as fh:
        return {k: np.asarray(v) for k, v in json.load(fh).items()}


def _aspect(ax, lat_mid_deg):
    ax.set_aspect(1.0 / math.cos(math.radians(lat_mid_deg)))


def _quiver(ax, wind, bbox, n=16, t_s=0.0):
    lat0, lat1, lon0, lon1 = bbox
    la = np.linspace(lat0, lat1, n)
    lo = np.linspace(lon0, lon1, max(4, int(round(n * (lon1 - lon0) * math.cos(math.radians(0.5 * (lat0 + lat1)))
                                                   / max(lat1 - lat0, 1e-9)))))
    LA, LO = np.meshgrid(la, lo, indexing="ij")
    wn, we = wind.wind_mps(np.radians(LA), np.radians(LO), t_s)
    sp = np.hypot(wn, we)
    kw = dict(scale_units="inches", scale=max(float(np.nanmax(sp)), 1.0) * 3.0, width=0.0035, alpha=0.9)
    if np.ptp(sp) < 0.05:  # uniform: one colour, the speed in a key instead of a colour bar
        q = ax.quiver(LO, LA, we, wn, color="0.45", **kw)
        ax.quiverkey(q, 0.86, 1.015, float(sp.mean()), f"{float(sp.mean()):.2f} m/s", labelpos="E",
                     coordinates="axes", fontproperties={"size": 8})
        return None
    return ax.quiver(LO, LA, we, wn, sp, cmap="viridis", **kw)


def square_bbox(lat_deg, lon_deg, margin=1.15, min_km=20.0):
    """A roughly square (in km) lat/lon box (deg) around points, with a margin."""
    lat_deg, lon_deg = np.asarray(lat_deg, float), np.asarray(lon_deg, float)
    coslat = math.cos(math.radians(float(lat_deg.mean())))
    half_km = 0.5 * max(np.ptp(lat_deg) * 111.2, np.ptp(lon_deg) * 111.2 * coslat, min_km) * margin
    lat_c, lon_c = 0.5 * (lat_deg.min() + lat_deg.max()), 0.5 * (lon_deg.min() + lon_deg.max())
    return [lat_c - half_km / 111.2, lat_c + half_km / 111.2,
            lon_c - half_km / (111.2 * coslat), lon_c + half_km / (111.2 * coslat)]


def routes_map(rows, out, wind, path, title, max_routes=12, t_s=0.0):
    routes = list(dict.fromkeys(r["route"] for r in rows))[:max_routes]
    tracks = []
    for r in rows:
        if r["route"] in routes and _ok(r):
            tr = load_trajectory(out, r["key"])
            if tr is not None:
                tracks.append((r, tr))
    lats = [np.degrees(tr["lat_rad"]) for _, tr in tracks] or [np.array([rows[0]["origin_lat"], rows[0]["destination_lat"]])]
    lons = [np.degrees(tr["lon_rad"]) for _, tr in tracks] or [np.array([rows[0]["origin_lon"], rows[0]["destination_lon"]])]
    lat_all, lon_all = np.concatenate(lats), np.concatenate(lons)
    bbox = square_bbox(lat_all, lon_all)
    b = wind.bounds_rad()
    if b is not None:  # stay where the field is defined
        bd = np.degrees(b)
        bbox = [max(bbox[0], bd[0]), min(bbox[1], bd[1]), max(bbox[2], bd[2]), min(bbox[3], bd[3])]
    fig, ax = plt.subplots(figsize=(7.5, 6.5))
    q = _quiver(ax, wind, bbox, t_s=t_s)
    if q is not None:
        fig.colorbar(q, ax=ax, shrink=0.7, label="wind speed (m/s)")
    for name in routes:
        for r, tr in tracks:
            if r["route"] != name:
                continue
            st = STYLE.get((r["mode"], r["speed"]), dict(ls="-", lw=1))
            c = MODE_COLOR.get(r["mode"], "k")
            ax.plot(np.degrees(tr["lon_rad"]), np.degrees(tr["lat_rad"]), color=c, **st)
        r0 = next(r for r in rows if r["route"] == name)
        ax.plot(r0["origin_lon"], r0["origin_lat"], "o", color="k", ms=5)
        ax.plot(r0["destination_lon"], r0["destination_lat"], "s", color="w", ms=6, mec="k")
        right = r0["destination_lon"] > 0.5 * (bbox[2] + bbox[3])
        ax.annotate(name, (r0["destination_lon"], r0["destination_lat"]), textcoords="offset points",
                    xytext=(-6 if right else 6, 6), ha="right" if right else "left", fontsize=8,
                    bbox=dict(boxstyle="round,pad=0.2", fc="w", alpha=0.7, lw=0))
    handles = [plt.Line2D([], [], color=MODE_COLOR[k[0]], **STYLE[k],
                          label=_label(*k)) for k in STYLE if any((r["mode"], r["speed"]) == k for r, _ in tracks)]
    handles += [plt.Line2D([], [], color="k", marker="o", ls="", label="origin"),
                plt.Line2D([], [], color="w", marker="s", ls="", mec="k", label="destination")]
    ax.legend(handles=handles, fontsize=8, loc="best", framealpha=0.85)
    ax.set_xlim(bbox[2], bbox[3])
    ax.set_ylim(bbox[0], bbox[1])
    _aspect(ax, 0.5 * (bbox[0] + bbox[1]))
    ax.set_xlabel("longitude (deg)")
    ax.set_ylabel("latitude (deg)")
    ax.set_title(f"{title}\nwind: {wind.describe()}", fontsize=9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def bars(rows, path, title):
    routes = list(dict.fromkeys(r["route"] for r in rows))
    combos = [k for k in STYLE if any((r["mode"], r["speed"]) == k for r in rows)]
    by = {(r["route"], r["mode"], r["speed"]): r for r in rows}
    fig, axes = plt.subplots(1, 2, figsize=(max(8.5, 1.6 * len(routes) + 3), 4.6))
    width = 0.8 / max(len(combos), 1)
    x = np.arange(len(routes))
    hatches = {"fixed": "", "free": "//"}
    for ax, key, scale, ylabel in ((axes[0], "energy_MJ", 1.0, "energy (MJ)"),
                                   (axes[1], "duration_s", 1 / 60, "flight duration (min)")):
        for i, (m, s) in enumerate(combos):
            vals = [by.get((rt, m, s), {}).get(key, math.nan) * scale if _ok(by.get((rt, m, s), {"status": ""}))
                    else math.nan for rt in routes]
            ax.bar(x + (i - (len(combos) - 1) / 2) * width, vals, width, label=_label(m, s),
                   color=MODE_COLOR.get(m, "0.5"), hatch=hatches.get(s, ""),
                   edgecolor="k", lw=0.5)
            pk = "paper_energy_MJ" if key == "energy_MJ" else "paper_duration_s"
            pub = [by.get((rt, m, s), {}).get(pk, math.nan) * scale for rt in routes]
            if any(np.isfinite(pub)):
                ax.plot(x + (i - (len(combos) - 1) / 2) * width, pub, "k*", ms=9,
                        label="paper" if i == 0 else None)
        ax.set_xticks(x, routes, rotation=20 if len(routes) > 3 else 0, ha="right" if len(routes) > 3 else "center",
                      fontsize=8)
        ax.set_ylabel(ylabel)
        ax.grid(axis="y", alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    by_label = dict(zip(labels, handles))
    if any(np.isfinite(r.get("paper_energy_MJ", math.nan)) for r in rows) and "paper" not in by_label:
        by_label["paper (published)"] = plt.Line2D([], [], color="k", marker="*", ls="", ms=9)
    fig.legend(by_label.values(), by_label.keys(), fontsize=8, loc="lower center", ncol=min(len(by_label), 5),
               frameon=False)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def savings(rows, path, title):
    by = {(r["route"], r["mode"], r["speed"]): r for r in rows}
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for s, c in (("fixed", COLORS[0]), ("free", COLORS[2])):
        sv = []
        for (rt, m, sp), r in by.items():
            g = by.get((rt, "great_circle", sp))
            if m == "wind_optimal" and sp == s and g and _ok(r) and _ok(g):
                sv.append(100 * (g["energy_MJ"] - r["energy_MJ"]) / g["energy_MJ"])
        if sv:
            ax.hist(sv, bins=20, alpha=0.6, color=c, label=f"{s} speed (n={len(sv)}, median {np.median(sv):.2f} %)")
    ax.set_xlabel("energy saving of wind-optimal over great-circle (%)")
    ax.set_ylabel("routes")
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def timeseries(rows, out, route, path, title):
    fig, axes = plt.subplots(4, 1, figsize=(7.5, 8), sharex=True)
    for r in rows:
        if r["route"] != route or not _ok(r):
            continue
        tr = load_trajectory(out, r["key"])
        if tr is None:
            continue
        t = (tr["t_s"] - tr["t_s"][0]) / 60
        st = STYLE.get((r["mode"], r["speed"]), {})
        c = MODE_COLOR.get(r["mode"], "k")
        lab = f"{_label(r['mode'], r['speed'])}: {r['energy_MJ']:.1f} MJ"
        axes[0].plot(t, tr["airspeed_mps"], color=c, label=lab, **st)
        axes[1].plot(t, np.degrees(np.unwrap(tr["heading_rad"])) % 360, color=c, **st)
        axes[2].plot(t, np.degrees(tr["roll_rad"]), color=c, **st)
        axes[3].plot(t, tr["power_W"] / 1e3, color=c, **st)
    for ax, lab in zip(axes, ("airspeed (m/s)", "heading (deg from north)", "roll (deg)", "power (kW)")):
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="best")
    axes[-1].set_xlabel("elapsed time (min)")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def wind_data_figures(data, analysis, out) -> list[Path]:
    """Figs. 3/5 (field at the strongest epoch), 6 (fitted planes) and the mean speed per epoch."""
    from ..weather.data import iso_utc

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    k = analysis.index
    LA, LO = np.meshgrid(data.lat_deg, data.lon_deg, indexing="ij")
    wn, we = data.wind_north_mps[k], data.wind_east_mps[k]
    sp = np.hypot(wn, we)
    lat_mid = 0.5 * (data.lat_deg[0] + data.lat_deg[-1])
    paths = []
    fig, ax = plt.subplots(figsize=(7, 6))
    pc = ax.pcolormesh(LO, LA, sp, shading="nearest", cmap="viridis")
    ax.quiver(LO, LA, we, wn, color="w", scale_units="inches", scale=float(sp.max()) * 2.5, width=0.003)
    ax.plot(LO, LA, "k.", ms=2)
    fig.colorbar(pc, ax=ax, shrink=0.8, label="wind speed (m/s)")
    _aspect(ax, lat_mid)
    ax.set_xlabel("longitude (deg)")
    ax.set_ylabel("latitude (deg)")
    ax.set_title(f"{Path(data.source).name}: wind at {iso_utc(analysis.epoch_s)} (strongest mean "
                 f"{analysis.mean_speed_mps:.2f} m/s)\n" + textwrap.fill(data.level, 80), fontsize=8)
    ax.xaxis.set_major_locator(MaxNLocator(5))
    fig.tight_layout()
    paths.append(out / "wind_map.png")
    fig.savefig(paths[-1], dpi=DPI)
    plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.8))
    for ax, w, fit, lab in ((axes[0], wn, analysis.north, "W_N"), (axes[1], we, analysis.east, "W_E")):
        plane = fit.a + fit.b * np.radians(LA) + fit.c * np.radians(LO)
        cs = ax.contourf(LO, LA, plane, levels=14, cmap="coolwarm")
        sc = ax.scatter(LO, LA, c=w, cmap="coolwarm", norm=cs.norm, edgecolors="k", linewidths=0.3, s=22)
        fig.colorbar(cs, ax=ax, shrink=0.85, label=f"{lab} (m/s, toward {'north' if lab == 'W_N' else 'east'})")
        _aspect(ax, lat_mid)
        ax.set_xlabel("longitude (deg)")
        ax.set_ylabel("latitude (deg)")
        ax.set_title(f"{lab} = {fit.a:.1f} {fit.b:+.1f} lat {fit.c:+.1f} lon (rad), R² = {fit.r2:.4f}\n"
                     f"fill: fitted plane; dots: data, same colours (mean {fit.mean_mps:.2f}, std {fit.std_mps:.2f} m/s)",
                     fontsize=8)
        ax.xaxis.set_major_locator(MaxNLocator(5))
        del sc
    fig.suptitle(f"linear fits at {iso_utc(analysis.epoch_s)}; model: {analysis.model} "
                 f"(uniform if std <= {analysis.std_threshold_mps:g} m/s)", fontsize=9)
    fig.tight_layout()
    paths.append(out / "wind_fit.png")
    fig.savefig(paths[-1], dpi=DPI)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 3.5))
    t = data.times_s
    ms = data.mean_speed_mps()
    hours = (t - t[0]) / 3600
    ax.plot(hours, ms, "o-", ms=3)
    ax.plot(hours[k], ms[k], "r*", ms=12, label=f"strongest: {iso_utc(t[k])}")
    ax.set_xlabel(f"hours since {iso_utc(t[0])}")
    ax.set_ylabel("spatial mean wind speed (m/s)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    paths.append(out / "mean_speed.png")
    fig.savefig(paths[-1], dpi=DPI)
    plt.close(fig)
    return paths


def model_wind_map(wind, bbox, path, title, t_s=0.0, points=()):
    """Fig. 8 analogue: a model field (north component coloured, arrows) over ``bbox`` (deg)."""
    lat0, lat1, lon0, lon1 = bbox
    LA, LO = np.meshgrid(np.linspace(lat0, lat1, 60), np.linspace(lon0, lon1, 80), indexing="ij")
    wn, we = wind.wind_mps(np.radians(LA), np.radians(LO), t_s)
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    if np.ptp(wn) > 0.05:
        cs = ax.contourf(LO, LA, wn, levels=16, cmap="coolwarm")
        fig.colorbar(cs, ax=ax, shrink=0.8, label="W_N (m/s, toward north)")
    for la, lo in points:
        ax.plot(lo, la, "ko", ms=5)
    s = (slice(None, None, 6), slice(None, None, 6))
    sp = np.hypot(wn, we)
    ax.quiver(LO[s], LA[s], we[s], wn[s], scale_units="inches", scale=float(sp.max()) * 2.5, width=0.003)
    _aspect(ax, 0.5 * (lat0 + lat1))
    ax.set_xlabel("longitude (deg)")
    ax.set_ylabel("latitude (deg)")
    ax.set_title(f"{title}\n{wind.describe()}", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def study_figures(spec, rows, out, wind, data=None, analysis=None) -> None:
    out = Path(out)
    t_s = getattr(wind, "valid_time_s", None) or spec.departure_time_s
    routes_map(rows, out, wind, out / "routes_map.png", spec.title, t_s=t_s)
    routes = list(dict.fromkeys(r["route"] for r in rows))
    if len(routes) <= 16:
        bars(rows, out / "bars.png", spec.title)
    if len(routes) > 3 and any(r["mode"] == "great_circle" for r in rows):
        savings(rows, out / "savings.png", spec.title)
    for rt in routes[:8]:
        timeseries(rows, out, rt, out / f"timeseries_{rt}.png", f"{spec.title}: {rt}")
    if data is not None and analysis is not None:
        wind_data_figures(data, analysis, out)
    elif getattr(wind, "kind", "") == "linear":  # Fig. 8 analogue for a model field
        la = [r[k] for r in rows for k in ("origin_lat", "destination_lat")]
        lo = [r[k] for r in rows for k in ("origin_lon", "destination_lon")]
        model_wind_map(wind, square_bbox(la, lo, margin=1.3), out / "wind_field.png", spec.title, t_s,
                       points=set(zip(la, lo)))


def arrival_curve_figure(curve: dict, path, title: str = "Energy against arrival time") -> Path:
    """The arrival curve (:func:`evtol_wind_planner.arrival.arrival_curve`): energy (MJ) against the arrival
    time in minutes after the earliest, the state of charge at landing on the right axis, the feasible
    window's ends and the energy-optimal arrival marked."""
    rows = [c for c in curve["curve"] if c["energy_MJ"] is not None]
    t0 = curve["earliest_arrival_s"]
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    ok = [c for c in rows if c["status"] in ("OK", "OK_RETRIED")]
    bad = [c for c in rows if c not in ok]
    minutes = lambda cs: [(c["arrival_time_s"] - t0) / 60.0 for c in cs]  # noqa: E731
    ax.plot(minutes(rows), [c["energy_MJ"] for c in rows], "-", color="0.6", zorder=1)
    ax.plot(minutes(ok), [c["energy_MJ"] for c in ok], "o", color="C0", label="planned (OK)", zorder=2)
    if bad:
        ax.plot(minutes(bad), [c["energy_MJ"] for c in bad], "x", color="C3", label="not OK (status)", zorder=2)
    for key, label, style in (("earliest_arrival_s", "earliest", "--"), ("latest_arrival_s", "latest", "--"),
                              ("optimal_arrival_s", "energy-optimal", ":")):
        t = curve.get(key)
        if t is not None and math.isfinite(t):
            ax.axvline((t - t0) / 60.0, ls=style, color="0.3", lw=1)
            ax.text((t - t0) / 60.0, ax.get_ylim()[1], f" {label}", rotation=90, va="top", ha="right", fontsize=8)
    ax.set_xlabel("arrival time (min after the earliest)")
    ax.set_ylabel("energy (MJ)")
    socs = [c for c in rows if c["soc_at_landing"] is not None]
    if socs:
        ax2 = ax.twinx()
        ax2.plot(minutes(socs), [100 * c["soc_at_landing"] for c in socs], "s-", color="C2", ms=3, lw=1,
                 label="state of charge at landing")
        ax2.set_ylabel("state of charge at landing (%)", color="C2")
        ax2.tick_params(axis="y", colors="C2")
    ax.set_title(title)
    ax.legend(loc="upper center", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
