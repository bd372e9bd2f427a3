"""Command line: ``evtol-wind-planner plan | wind-analyze | study | reproduce``.

Bad arguments give one line on stderr naming the argument, and exit code 2.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys

from .config import ConfigError, load_config
from .mission import MODES, SPEEDS, Mission, MissionError
from .wind import PAPER_WINDS, WindError, paper_wind, uniform

WIND_NAMES = ("calm", *PAPER_WINDS)


class _Parser(argparse.ArgumentParser):
    """argparse that prints a single line (not the usage block) on error and exits 2."""

    def error(self, message):  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: error: {message}\n")


def parse_latlon(text: str, name: str) -> tuple[float, float]:
    try:
        lat_s, lon_s = text.split(",")
        lat, lon = float(lat_s), float(lon_s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{name}: expected LAT,LON in degrees, got {text!r}") from None
    if not (math.isfinite(lat) and math.isfinite(lon)):
        raise argparse.ArgumentTypeError(f"{name}: {text!r} is not finite")
    if abs(lat) > 90:
        raise argparse.ArgumentTypeError(f"{name}: latitude {lat!r} outside [-90, 90]")
    if abs(lon) > 180:
        raise argparse.ArgumentTypeError(f"{name}: longitude {lon!r} outside [-180, 180]")
    return lat, lon


def parse_wind(text: str):
    """``calm``, ``dfw``, ``ny``, ``dfw-simulated`` or ``uniform:WN,WE`` (m/s, toward north/east)."""
    if text.startswith("uniform:"):
        try:
            wn, we = (float(v) for v in text[len("uniform:"):].split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(f"--wind: expected uniform:WN,WE in m/s, got {text!r}") from None
        if not (math.isfinite(wn) and math.isfinite(we)):
            raise argparse.ArgumentTypeError(f"--wind: {text!r} is not finite")
        return uniform(wn, we)
    if text in WIND_NAMES:
        return paper_wind(text)
    raise argparse.ArgumentTypeError(f"--wind: {text!r} unknown; use one of {', '.join(WIND_NAMES)} or uniform:WN,WE")


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="evtol-wind-planner", description=__doc__.splitlines()[0])
    ap.add_argument("--config", metavar="FILE", help="planner settings YAML (default: the installed config/planner.yaml)")
    ap.add_argument("--aircraft", metavar="FILE", help="aircraft YAML (default: the installed config/aircraft.yaml)")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("plan", help="plan one mission and print its summary")
    p.add_argument("--origin", required=True, type=lambda s: parse_latlon(s, "--origin"), metavar="LAT,LON")
    p.add_argument("--destination", required=True, type=lambda s: parse_latlon(s, "--destination"), metavar="LAT,LON")
    p.add_argument("--wind", default="calm", type=parse_wind, metavar="NAME",
                   help=f"{', '.join(WIND_NAMES)} or uniform:WN,WE (m/s)")
    p.add_argument("--mode", default="wind_optimal", choices=MODES)
    p.add_argument("--speed", default="fixed", choices=SPEEDS)
    p.add_argument("--departure", type=float, default=0.0, metavar="EPOCH_S", help="departure time (UNIX s)")
    p.add_argument("--profile", default="cruise", choices=("cruise", "full"),
                   help="cruise: the paper's top-of-climb to top-of-descent; full: vertiport to vertiport")
    p.add_argument("--altitude", default=None, choices=("fixed", "optimal"),
                   help="profile full: cruise altitude fixed (aircraft.yaml) or optimal in the configured band "
                        "(default: planner.yaml full_mission.altitude)")
    p.add_argument("--battery-kWh", dest="battery_kWh", type=float, default=None, metavar="KWH",
                   help="usable battery capacity (kWh) to check the plan against (profile full: default "
                        "planner.yaml battery; cruise: no check unless given)")
    p.add_argument("--origin-elevation", type=float, default=None, metavar="M", help="origin vertiport, m MSL")
    p.add_argument("--destination-elevation", type=float, default=None, metavar="M",
                   help="destination vertiport, m MSL")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--trajectory", metavar="FILE", help="also write the time series as JSON")

    try:  # the studies extension adds wind-analyze, study, reproduce
        from .studies.cli import add_subcommands
    except ImportError:
        pass
    else:
        add_subcommands(sub)
    return ap


def _json_default(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    raise TypeError(type(v).__name__)


def _finite_or_none(d: dict) -> dict:
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in d.items()}


def cmd_plan(args, config) -> int:
    from .planner import Planner

    mission = Mission.from_degrees(args.origin, args.destination, departure_time_s=args.departure,
                                   origin_elevation_m=args.origin_elevation,
                                   destination_elevation_m=args.destination_elevation)
    battery = None
    if args.battery_kWh is not None:
        if not (math.isfinite(args.battery_kWh) and args.battery_kWh > 0):
            raise MissionError(f"--battery-kWh: {args.battery_kWh!r} must be a positive number")
        battery = dataclasses.replace(config.planner.battery, usable_capacity_kWh=args.battery_kWh)
    result = Planner(config).plan(mission, args.wind, args.mode, args.speed, profile=args.profile,
                                  altitude=args.altitude, battery=battery)
    summary = _finite_or_none(result.summary_dict())
    if args.trajectory and result.trajectory is not None:
        with open(args.trajectory, "w") as fh:
            json.dump(result.trajectory.as_dict(), fh)
    if args.json:
        print(json.dumps(summary, default=_json_default))
    else:
        print(f"{result.status}: {result.message}")
        for k, v in summary.items():
            if k == "phases":
                for ph in v:
                    print(f"  {'phase':>14}: {ph['name']:<17} {ph['energy_MJ']:9.3f} MJ {ph['duration_s']:8.1f} s")
            else:
                print(f"  {k:>14}: {v}")
    return 0 if result.ok else 1


def main(argv=None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    try:
        config = load_config(args.aircraft, args.config)
        if args.command == "plan":
            return cmd_plan(args, config)
        return args.func(args, config)
    except (ConfigError, MissionError, WindError) as exc:
        print(f"evtol-wind-planner: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
