"""``evtol-wind-planner reproduce``: the paper's four case studies (``config/studies/``) through the study
machinery, and a per-route comparison with the published numbers (Tables 6 and 7; the paper prints the
DFW and New York 30 nm results only as bar charts, Figs. 4 and 7).
"""

from __future__ import annotations

import math
from pathlib import Path

from ..config import config_dir
from ..paper import CASES
from .runner import run_study
from .spec import load_spec

__all__ = ["CASES", "spec_paths"]   # CASES (the paper's case names) re-exported from paper.py


def spec_paths() -> list[Path]:
    d = config_dir() / "studies"
    return [d / f"{c}.yaml" for c in CASES]


def _pct(ours, paper):
    return 100.0 * (ours - paper) / paper if math.isfinite(paper) and paper else math.nan


def reproduce(out, config, jobs: int = 1, scheduler: str | None = None, figures: bool = True,
              progress: bool | None = None) -> list[dict]:
    """Run the four studies into ``out/<case>/`` and return one comparison row per route x speed x mode."""
    out = Path(out)
    rows = []
    for path in spec_paths():
        spec = load_spec(path)
        table = run_study(spec, out / spec.name, config, jobs=jobs, scheduler=scheduler, figures=figures,
                          progress=progress)
        for r in table:
            rows.append({"case": spec.name, "route": r["route"], "scenario": r["scenario"], "speed": r["speed"],
                         "mode": r["mode"], "status": r["status"], "distance_nm": r["distance_nm"],
                         "energy_MJ": r["energy_MJ"], "duration_s": r["duration_s"],
                         "paper_energy_MJ": r["paper_energy_MJ"], "paper_duration_s": r["paper_duration_s"],
                         "energy_diff_pct": _pct(r["energy_MJ"], r["paper_energy_MJ"]),
                         "duration_diff_pct": _pct(r["duration_s"], r["paper_duration_s"])})
    if figures:
        from . import figures as fig
        fig.bars([{**r, "route": f"{r['route']}", "key": ""} for r in rows], out / "all_cases_bars.png",
                 "The paper's case studies: energy and duration per route")
    with open(out / "comparison.md", "w") as fh:
        fh.write(format_comparison(rows, markdown=True) + "\n")
    return rows


def reproduce_full_mission(out, config, speed: str = "fixed", routes=None) -> list[dict]:
    """``reproduce --full-mission``: every paper route (:data:`evtol_wind_planner.paper.ROUTES`) planned
    cruise-only and vertiport to vertiport (``profile: full``, wind-optimal), one row per route with both
    energies and the battery margin (:func:`evtol_wind_planner.studies.full_mission.compare`), written to
    ``out/full_mission.md``. Not resumable: the rows are planned every time (~20 s for the eight routes)."""
    from ..planner import Planner
    from .full_mission import compare, markdown

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows, _ = compare(Planner(config), speed=speed, **({"routes": routes} if routes is not None else {}))
    (out / "full_mission.md").write_text(markdown(rows))
    return rows


def savings(rows) -> list[dict]:
    """Wind-optimal vs great-circle per route and speed policy: energy and duration savings (%)."""
    by = {(r["case"], r["route"], r["speed"], r["mode"]): r for r in rows}
    out = []
    for (c, rt, sp, m), r in by.items():
        g = by.get((c, rt, sp, "great_circle"))
        if m == "wind_optimal" and g is not None:
            out.append({"case": c, "route": rt, "speed": sp,
                        "energy_saving_pct": 100 * (g["energy_MJ"] - r["energy_MJ"]) / g["energy_MJ"],
                        "duration_saving_pct": 100 * (g["duration_s"] - r["duration_s"]) / g["duration_s"]})
    return out


def _fmt(v, nd=2, width=8):
    return f"{v:{width}.{nd}f}" if isinstance(v, float) and math.isfinite(v) else f"{'-':>{width}}"


def format_comparison(rows, markdown: bool = False) -> str:
    head = ("case", "route", "nm", "speed", "trajectory", "E ours MJ", "E paper", "dE %", "T ours s", "T paper",
            "dT %")
    lines = []
    body = []
    for r in rows:
        body.append((r["case"], r["route"], _fmt(r["distance_nm"], 1, 5), r["speed"],
                     "wind-optimal" if r["mode"] == "wind_optimal" else "great-circle",
                     _fmt(r["energy_MJ"]), _fmt(r["paper_energy_MJ"]), _fmt(r["energy_diff_pct"], 2, 6),
                     _fmt(r["duration_s"], 1), _fmt(r["paper_duration_s"], 1), _fmt(r["duration_diff_pct"], 2, 6)))
    sv = savings(rows)
    if markdown:
        lines.append("| " + " | ".join(head) + " |")
        lines.append("|" + "|".join("---" for _ in head) + "|")
        lines += ["| " + " | ".join(str(c).strip() for c in b) + " |" for b in body]
        lines.append("")
        lines.append("| case | route | speed | energy saving % | duration saving % |")
        lines.append("|---|---|---|---|---|")
        lines += [f"| {s['case']} | {s['route']} | {s['speed']} | {s['energy_saving_pct']:.2f} | "
                  f"{s['duration_saving_pct']:.2f} |" for s in sv]
        return "\n".join(lines)
    widths = [max(len(str(h)), *(len(str(b[i])) for b in body)) for i, h in enumerate(head)]
    fmt = "  ".join(f"{{:<{w}}}" if i < 5 else f"{{:>{w}}}" for i, w in enumerate(widths))
    lines.append(fmt.format(*head))
    lines += [fmt.format(*b) for b in body]
    lines.append("")
    lines.append("wind-optimal saving over great-circle (energy %, duration %):")
    lines += [f"  {s['case']:<18} {s['route']:<16} {s['speed']:<5} {s['energy_saving_pct']:6.2f} "
              f"{s['duration_saving_pct']:6.2f}" for s in sv]
    return "\n".join(lines)
