"""Subcommands ``wind-analyze``, ``study`` and ``reproduce`` of ``evtol-wind-planner`` (added by the core's
``build_parser`` through :func:`add_subcommands`). Each ``func(args, config)`` returns the exit code."""

from __future__ import annotations

import argparse
import json
import math
import sys


def parse_region(text: str) -> tuple[float, float, float, float]:
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError:
        vals = ()
    if len(vals) != 4 or not all(math.isfinite(v) for v in vals):
        raise argparse.ArgumentTypeError(f"expected LAT0,LAT1,LON0,LON1 in degrees, got {text!r}")
    lat0, lat1, lon0, lon1 = vals
    if not (-90 <= lat0 < lat1 <= 90 and -180 <= lon0 < lon1 <= 180):
        raise argparse.ArgumentTypeError(f"{text!r}: need -90 <= LAT0 < LAT1 <= 90, -180 <= LON0 < LON1 <= 180")
    return vals


def _iso(name):
    def parse(text):
        from ..weather.data import parse_iso
        from ..wind import WindError
        try:
            return parse_iso(text, name)
        except WindError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    return parse


def _positive(convert, what: str):
    """An argparse type: ``convert(text)`` (int or float), finite and > 0."""
    def parse(text):
        try:
            v = convert(text)
        except ValueError:
            v = 0
        if not (math.isfinite(v) and v > 0):
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
        return v
    return parse


def add_subcommands(sub) -> None:
    p = sub.add_parser("wind-analyze", help="strongest-wind epoch, statistics and linear fit of a GRIB2/NetCDF file")
    p.add_argument("file", metavar="FILE", help="GRIB2 or NetCDF wind file")
    p.add_argument("--start", type=_iso("--start"), metavar="ISO", help="window start (ISO 8601, UTC if no zone)")
    p.add_argument("--end", type=_iso("--end"), metavar="ISO", help="window end (inclusive)")
    p.add_argument("--region", type=parse_region, metavar="LAT0,LAT1,LON0,LON1", help="crop (degrees)")
    p.add_argument("--resolution-km", type=_positive(float, "a positive number"), default=10.0,
                   help="regular grid spacing (default 10 km, as the paper)")
    p.add_argument("--std-threshold", type=float, default=None, metavar="MPS",
                   help="uniform model when both components' std <= this (default 1.0 m/s)")
    p.add_argument("--figures", metavar="DIR", help="also write wind maps (Figs. 3, 5, 6 analogues) here")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_wind_analyze)

    p = sub.add_parser("study", help="run a study spec (YAML): routes x modes x speed policies")
    p.add_argument("spec", metavar="SPEC.yaml")
    p.add_argument("--out", metavar="DIR", help="output folder (default: study_<name>)")
    p.add_argument("--jobs", type=_positive(int, "a positive integer"), default=1, help="worker processes (default 1)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="dask.distributed scheduler address (tcp://host:8786)")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--no-resume", action="store_true", help="start over even if the output folder has rows")
    p.set_defaults(func=cmd_study)

    p = sub.add_parser("reproduce", help="run the paper's four case studies and compare with Tables 6 and 7")
    p.add_argument("--out", metavar="DIR", default="reproduce", help="output folder (default ./reproduce)")
    p.add_argument("--jobs", type=_positive(int, "a positive integer"), default=1, help="worker processes (default 1)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="dask.distributed scheduler address")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--json", action="store_true", help="print the comparison rows as JSON instead of a table")
    p.add_argument("--full-mission", action="store_true",
                   help="also plan every route vertiport to vertiport (profile full): cruise-only vs full-mission "
                        "energy and the battery margin per route (OUT/full_mission.md)")
    p.set_defaults(func=cmd_reproduce)


def cmd_wind_analyze(args, config) -> int:
    from ..weather import DEFAULT_STD_THRESHOLD_MPS, analyze, read_wind
    from ..wind import WindError

    thr = DEFAULT_STD_THRESHOLD_MPS if args.std_threshold is None else args.std_threshold
    try:
        data = read_wind(args.file, region_deg=args.region, start_s=args.start, end_s=args.end,
                         altitude_m=config.aircraft.cruise_altitude_m, resolution_km=args.resolution_km)
        result = analyze(data, args.start, args.end, thr)
    except WindError:
        raise
    except Exception as exc:  # noqa: BLE001 - a file no reader check foresaw (eccodes/netCDF/xarray internals):
        # one line naming the file and the library's complaint, exit 2, never a traceback
        text = (str(exc).strip().splitlines() or [""])[0]
        raise WindError(f"{args.file}: cannot be analysed ({type(exc).__name__}: {text})") from None
    if args.figures:
        from . import figures
        figures.wind_data_figures(data, result, args.figures)
    if args.json:
        print(json.dumps(result.as_json_dict()))
        return 0
    d = result.as_json_dict()
    print(f"{args.file}: strongest mean wind {d['mean_speed_mps']:.2f} m/s at {d['epoch']} "
          f"(of {data.n_time} epochs; grid {data.lat_deg.size}x{data.lon_deg.size})")
    print(f"level: {d['level']}")
    print(result.table())
    for k in ("wind_north", "wind_east"):
        c = d[k]
        print(f"{k}: W = {c['a']:.2f} {c['b']:+.2f}*lat {c['c']:+.2f}*lon (rad), R^2 = {c['r2']:.4f}")
    print(f"model: {d['model']} (threshold {thr:g} m/s on the component std)")
    return 0


def cmd_study(args, config) -> int:
    from .runner import run_study
    from .spec import load_spec

    spec = load_spec(args.spec)
    out = args.out or f"study_{spec.name}"
    table = run_study(spec, out, config, jobs=args.jobs, scheduler=args.scheduler,
                      figures=not args.no_figures, resume=not args.no_resume)
    failed = [r for r in table if r["status"] not in ("OK", "OK_RETRIED")]
    print(f"{spec.name}: {len(table)} rows ({len(failed)} not OK) -> {out}/results.csv, results.json")
    return 0 if not failed else 1


def cmd_reproduce(args, config) -> int:
    from .reproduce import format_comparison, reproduce

    rows = reproduce(args.out, config, jobs=args.jobs, scheduler=args.scheduler, figures=not args.no_figures)
    full = None
    if args.full_mission:
        from .full_mission import markdown
        from .reproduce import reproduce_full_mission

        full = reproduce_full_mission(args.out, config)
    if args.json:
        print(json.dumps(rows if full is None else {"cases": rows, "full_mission": full}))
    else:
        print(format_comparison(rows))
        if full is not None:
            print("\ncruise-only vs full mission (wind-optimal, fixed speed; margin = usable - energy - reserve):")
            print(markdown(full))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(2)
