"""Run a :class:`~.spec.StudySpec`: every route x speed x mode, serially, on local processes (``jobs``) or on
a Dask distributed cluster (``scheduler``), with a progress bar, resumable.

Output folder::

    results.csv          one row per task (``worker.ROW_KEYS`` + paper_energy_MJ, paper_duration_s); rows are
                         appended as tasks finish, so an interrupted study resumes by skipping the keys already
                         there; at the end the file is rewritten in the spec's task order
    results.json         {"study", "title", "wind", "rows"}
    trajectories/*.json  time series of every plan (for the figures)
    *.png                figures (see :mod:`.figures`)

An ensemble study (a spec with ``ensemble:``, :mod:`.ensemble`) adds the odds to every row (``.ensemble.ROW_KEYS``),
``ensemble/*.json`` (each task's fan: every member's cumulative energy along the route, its flight time, state of
charge and failure), ``members.csv`` (one row per task and member) and the fan chart and state-of-charge
histogram of every route.
"""

from __future__ import annotations

import csv
import json
import math
import os
import sys
from pathlib import Path

from . import worker
from .ensemble import fan_path
from .spec import StudySpec

CSV_KEYS = (*worker.ROW_KEYS, "paper_energy_MJ", "paper_duration_s")
_NUMERIC = {"origin_lat", "origin_lon", "destination_lat", "destination_lon", "energy_MJ", "duration_s",
            "distance_nm", "max_power_kW", "resim_miss_m", "solve_time_ms", "paper_energy_MJ", "paper_duration_s"}
_TEXT = {"ensemble_nominal", "ensemble_risk", "ensemble_plan"}


def csv_keys(spec: StudySpec) -> tuple:
    """The columns of a study's results.csv: an ensemble study adds its odds."""
    if spec.ensemble is None:
        return CSV_KEYS
    from .ensemble import ROW_KEYS
    return (*CSV_KEYS, *ROW_KEYS)


def _safe(key: str) -> str:
    return key.replace("|", "__")


def read_rows(path) -> list[dict]:
    """Rows of a results.csv with numbers parsed (an ensemble study's odds too; a half-written last line is
    dropped)."""
    path = Path(path)
    if not path.is_file():
        return []
    rows = []
    with open(path, newline="") as fh:
        for r in csv.DictReader(fh):
            if None in r or any(r.get(k) is None for k in CSV_KEYS):
                continue  # truncated line of an interrupted run
            try:
                for k in _NUMERIC | (set(r) - set(CSV_KEYS) - _TEXT):
                    r[k] = float(r[k]) if r[k] != "" else math.nan
                r["iterations"] = int(r["iterations"])
            except ValueError:
                continue
            rows.append(r)
    return rows


def _paper(spec: StudySpec, row: dict) -> dict:
    r = next(rt for rt in spec.routes if rt.name == row["route"])
    pub = r.paper.get(row["mode"]) if row["speed"] == "fixed" else None
    return {"paper_energy_MJ": pub[0] if pub else math.nan, "paper_duration_s": pub[1] if pub else math.nan}


def run_study(spec: StudySpec, out, config, jobs: int = 1, scheduler: str | None = None, figures: bool = True,
              resume: bool = True, progress: bool | None = None) -> list[dict]:
    """Run (or resume) ``spec`` into folder ``out``; returns the rows in task order."""
    from tqdm import tqdm

    out = Path(out)
    (out / "trajectories").mkdir(parents=True, exist_ok=True)
    if spec.ensemble is not None:
        from .ensemble import read_ensemble
        wind, data, analysis = read_ensemble(spec, config), None, None
        (out / "ensemble").mkdir(exist_ok=True)
    else:
        wind, data, analysis = spec.wind.build(config.aircraft.cruise_altitude_m)
    keys = csv_keys(spec)
    payload = worker.wind_payload(wind)
    csv_path = out / "results.csv"
    tasks = spec.tasks()
    if not resume and csv_path.exists():
        csv_path.unlink()
    done = {r["key"]: r for r in read_rows(csv_path)}
    if csv_path.exists() and done:
        # rewrite without any truncated tail, so appends start on a fresh line
        _write_csv(csv_path, list(done.values()), keys)
    elif csv_path.exists():
        csv_path.unlink()
    todo = [t for t in tasks if t["key"] not in done]
    new_file = not csv_path.exists()
    fh = open(csv_path, "a", newline="")
    w = csv.DictWriter(fh, fieldnames=keys)
    if new_file:
        w.writeheader()
        fh.flush()
    bar = tqdm(total=len(tasks), initial=len(tasks) - len(todo), desc=spec.name, unit="plan",
               disable=(not sys.stderr.isatty()) if progress is None else not progress, file=sys.stderr)

    def record(res: dict) -> None:
        row = {**res["row"], **_paper(spec, res["row"])}
        if res["trajectory"] is not None:
            with open(out / "trajectories" / f"{_safe(row['key'])}.json", "w") as tf:
                json.dump(res["trajectory"], tf)
        if res.get("ensemble") is not None and res["ensemble"]["fan"] is not None:
            with open(fan_path(out, row["key"]), "w") as ef:
                json.dump({**res["ensemble"]["fan"], "candidates": res["ensemble"]["candidates"]}, ef)
        w.writerow(row)
        # flushed, the row survives the study being interrupted or killed (the OS holds it); an fsync
        # per row would guard against a power cut too, at 1.8 ms a row - half the time of a plan
        fh.flush()
        done[row["key"]] = row
        bar.update(1)

    try:
        if not todo:
            pass
        elif scheduler:
            _run_dask(todo, payload, config, scheduler, record)
        elif jobs > 1:
            _run_pool(todo, payload, config, jobs, record)
        else:
            worker.init_worker(config, payload)
            for t in todo:
                record(worker.solve_task(t, payload, config))
    finally:
        bar.close()
        fh.flush()
        os.fsync(fh.fileno())
        fh.close()
    rows = [done[t["key"]] for t in tasks]
    for r in rows:  # normalise types of freshly computed rows to what the CSV holds
        r["iterations"] = int(r["iterations"])
    _write_csv(csv_path, rows, keys)
    if spec.ensemble is not None:
        from .ensemble import write_members
        write_members(rows, out)
    with open(out / "results.json", "w") as jf:
        json.dump({"study": spec.name, "title": spec.title, "wind": wind.describe(),
                   "analysis": analysis.as_json_dict() if analysis is not None else None,
                   "rows": [{k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in r.items()}
                            for r in rows]}, jf, indent=1)
    if figures and spec.ensemble is not None:
        from . import figures as fig
        from .ensemble import ensemble_figures
        fig.routes_map(rows, out, wind.mean(), out / "routes_map.png", f"{spec.title} (the member mean)",
                       t_s=spec.ensemble.departures_s[0])
        ensemble_figures(spec, rows, out)
    elif figures:
        from . import figures as fig
        fig.study_figures(spec, rows, out, wind, data, analysis)
    return rows


def _write_csv(path: Path, rows: list[dict], keys=CSV_KEYS) -> None:
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in keys})
    os.replace(tmp, path)


def _run_pool(todo, payload, config, jobs, record) -> None:
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    # spawn: a fresh interpreter per worker (no forked CasADi/threads state); each builds its Planner once
    with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn"),
                             initializer=worker.init_worker, initargs=(config, payload)) as ex:
        futs = [ex.submit(worker.solve_task_pool, t) for t in todo]
        try:
            for f in as_completed(futs):
                record(f.result())
        except BaseException:
            for f in futs:
                f.cancel()
            raise


def _run_dask(todo, payload, config, scheduler, record) -> None:
    from distributed import Client, as_completed   # dask[distributed] is a dependency (setup.py)
    from .spec import SpecError

    try:
        client = Client(scheduler, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise SpecError(f"--scheduler {scheduler}: cannot connect to a Dask scheduler ({exc})") from None
    with client:
        pf = client.scatter(payload, broadcast=True)
        cf = client.scatter(config, broadcast=True)
        futs = [client.submit(worker.solve_task, t, pf, cf, pure=False)
                for t in todo]
        for f in as_completed(futs):
            record(f.result())
