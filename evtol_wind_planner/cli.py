"""Command line: ``evtol-wind-planner plan | arrival-window | wind-analyze | study | reproduce``.

Bad arguments give one line on stderr naming the argument, and exit code 2.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys

from .airspace import Airspace, AirspaceError
from .config import ConfigError, load_config
from .mission import MODES, SPEEDS, Mission, MissionError, PadSettings, StartState
from .odds import ENSEMBLE_PLANS, RISKS, report_values, settings
from .studies.cli import add_subcommands
from .times import iso_utc, parse_iso_s
from .wind import WIND_NAMES, WindError, paper_wind, uniform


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


class WindFile(str):
    """A ``--wind`` argument naming a GRIB2/NetCDF file (or a directory / glob of one file per ensemble
    member): read once the route is known (its region)."""


def _is_wind_source(text: str) -> bool:
    import glob

    return os.path.isfile(text) or os.path.isdir(text) or (any(c in text for c in "*?[") and bool(glob.glob(text)))


def parse_wind(text: str):
    """``calm``, ``dfw``, ``ny``, ``dfw-simulated``, ``uniform:WN,WE`` (m/s, toward north/east) or the path
    of a GRIB2/NetCDF forecast file (a directory or a glob pattern: an ensemble, one file per member)."""
    if text not in WIND_NAMES and not text.startswith("uniform:") and _is_wind_source(text):
        return WindFile(text)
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
    raise argparse.ArgumentTypeError(f"--wind: {text!r} unknown; use one of {', '.join(WIND_NAMES)}, uniform:WN,WE "
                                     f"or the path of a GRIB2/NetCDF file")


def parse_time(text: str, name: str) -> float:
    """UNIX seconds, or an ISO 8601 UTC time (``2026-12-17T14:05:00Z``)."""
    try:
        v = float(text)
    except ValueError:
        try:
            return parse_iso_s(text, name)
        except ValueError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{name}: {text!r} is not finite")
    return v


def _add_in_flight(p, arrival: bool = True) -> None:
    """The in-flight arguments (issue 19): a start state at --origin, and (``plan``) an arrival slot."""
    g = p.add_argument_group("in flight", "plan from a state at --origin (any --start-* given)"
                             + (" and/or to an arrival slot" if arrival else ""))
    g.add_argument("--start-heading", type=float, metavar="DEG", help="true heading of the state, deg from north")
    g.add_argument("--start-airspeed", type=float, metavar="MPS", help="horizontal airspeed of the state (m/s)")
    g.add_argument("--start-altitude", type=float, metavar="M", help="altitude of the state, m MSL (default: the "
                                                                     "cruise altitude)")
    g.add_argument("--start-climb-rate", type=float, default=0.0, metavar="MPS", help="vertical rate, m/s up")
    g.add_argument("--start-time", type=lambda s: parse_time(s, "--start-time"), metavar="T",
                   help="the state's time: UNIX s or ISO 8601 UTC (default: --departure)")
    g.add_argument("--start-soc", type=float, metavar="X", help="state of charge 0-1 of the state")
    if not arrival:
        return
    g.add_argument("--arrival-time", type=lambda s: parse_time(s, "--arrival-time"), metavar="T",
                   help="required time of arrival (top of descent for cruise, touchdown for full): UNIX s or ISO "
                        "8601 UTC; the plan is the energy-optimal one that meets it, airspeed free")
    g.add_argument("--arrival-window", type=float, default=0.0, metavar="S",
                   help="+-S seconds about --arrival-time (default 0: within arrival.exact_within_s, 1 s)")


def _add_mission(p) -> None:
    """The route, wind, profile and constraint arguments ``plan`` and ``arrival-window`` share."""
    p.add_argument("--origin", required=True, type=lambda s: parse_latlon(s, "--origin"), metavar="LAT,LON")
    p.add_argument("--destination", required=True, type=lambda s: parse_latlon(s, "--destination"), metavar="LAT,LON")
    p.add_argument("--wind", default="calm", type=parse_wind, metavar="NAME|FILE",
                   help=f"{', '.join(WIND_NAMES)}, uniform:WN,WE (m/s), or a GRIB2/NetCDF forecast file (all its "
                        f"epochs over the route: at the cruise altitude; --profile full: at its levels from the "
                        f"lower pad to the top of the altitude band and one beyond; an ensemble - one file, or a "
                        f"directory or glob of one file per member - is planned in its nominal field and flown in "
                        f"every member: --ensemble-*)")
    p.add_argument("--wind-resolution-km", type=float, default=10.0, metavar="KM",
                   help="--wind FILE: the regular lat/lon grid the file is resampled to (default 10 km)")
    p.add_argument("--mode", default="wind_optimal", choices=MODES)
    p.add_argument("--speed", default="fixed", choices=SPEEDS)
    p.add_argument("--departure", type=float, default=None, metavar="EPOCH_S",
                   help="departure time (UNIX s); default 0, or the first epoch of a --wind FILE")
    p.add_argument("--profile", default="cruise", choices=("cruise", "full"),
                   help="cruise: the paper's top-of-climb to top-of-descent; full: vertiport to vertiport")
    p.add_argument("--altitude", default=None, choices=("fixed", "optimal"),
                   help="profile full: cruise altitude fixed (aircraft.yaml) or optimal in the configured band "
                        "(default: planner.yaml full_mission.altitude)")
    p.add_argument("--battery-kWh", dest="battery_kWh", type=float, default=None, metavar="KWH",
                   help="usable battery capacity (kWh) to check the plan against (profile full: default "
                        "planner.yaml battery; cruise: no check unless given)")
    p.add_argument("--fato-radius", type=float, default=None, metavar="M",
                   help="profile full: both vertiports' FATO radius (m; default planner.yaml full_mission.fato_radius_m)")
    p.add_argument("--surface-slope", type=float, default=None, metavar="X",
                   help="profile full: their approach/departure surfaces' slope, horizontal per vertical (default 8)")
    p.add_argument("--origin-bearing", type=float, default=None, metavar="DEG",
                   help="profile full: the origin pad's published departure bearing (deg true, the course flown out "
                        "of it): within its surface extent the path leaves within --sector-half-width of it")
    p.add_argument("--destination-bearing", type=float, default=None, metavar="DEG",
                   help="profile full: the destination pad's published approach bearing (deg true, the course flown "
                        "into it - the aircraft comes from the reciprocal side)")
    p.add_argument("--sector-half-width", type=float, default=None, metavar="DEG",
                   help="profile full: the bearings' sector half-width (deg; default planner.yaml "
                        "full_mission.sector_half_width_rad, 30 deg)")
    p.add_argument("--origin-elevation", type=float, default=None, metavar="M", help="origin vertiport, m MSL")
    p.add_argument("--destination-elevation", type=float, default=None, metavar="M",
                   help="destination vertiport, m MSL")
    p.add_argument("--ensemble-nominal", metavar="mean|control|N", default=None,
                   help="an ensemble --wind: the field planned in - the member mean, the control or member index N "
                        "(default: planner.yaml ensemble.nominal)")
    p.add_argument("--ensemble-risk", default=None, choices=RISKS,
                   help="an ensemble --wind: the battery's verdict on the members' mean, 95 %% value at risk or worst "
                        "energy (default: planner.yaml ensemble.risk)")
    p.add_argument("--ensemble-plan", default=None, choices=ENSEMBLE_PLANS,
                   help="an ensemble --wind: plan in the nominal field, or robust - in the mean and in every member, "
                        "keeping the plan of lowest risk (default: planner.yaml ensemble.plan)")
    p.add_argument("--airspace", metavar="FILE", help="keep-out zones: a GeoJSON FeatureCollection (README 'Airspace')")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="evtol-wind-planner", description=__doc__.splitlines()[0])
    ap.add_argument("--config", metavar="FILE", help="planner settings YAML (default: the installed config/planner.yaml)")
    ap.add_argument("--aircraft", metavar="FILE", help="aircraft YAML (default: the installed config/aircraft.yaml)")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("plan", help="plan one mission and print its summary")
    _add_mission(p)
    _add_in_flight(p)
    p.add_argument("--trajectory", metavar="FILE", help="also write the time series as JSON")

    a = sub.add_parser("arrival-window", help="the feasible arrival window and the energy of each arrival time "
                                              "(a scheduler's input)")
    _add_mission(a)
    _add_in_flight(a, arrival=False)
    a.add_argument("--points", type=int, default=None, metavar="N",
                   help="arrival times across the window (default: planner.yaml arrival.curve_points, 9)")
    a.add_argument("--plot", metavar="FILE", help="also draw energy against arrival time (PNG)")

    add_subcommands(sub)  # wind-analyze, study, reproduce
    return ap


def _json_default(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    raise TypeError(type(v).__name__)


def _finite_or_none(d: dict) -> dict:
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in d.items()}


def airspace_summary(result) -> dict:
    """The airspace keys of a result: zones considered (0 without an airspace), the closest approach to an
    active zone along the re-simulated path (m; negative inside; None without one), and the candidates."""
    d = result.details
    out = {"zones_considered": int(d.get("zones_considered", 0)), "min_zone_clearance_m": d.get("min_zone_clearance_m")}
    if "airspace_candidates" in d:
        num = lambda v: float(v) if math.isfinite(v) else None  # noqa: E731
        out["airspace_candidates"] = [{k: (num(v) if k in ("energy_MJ", "path_length_m") else v) for k, v in c.items()}
                                      for c in d["airspace_candidates"]]
    return out


def mission_inputs(args, config):
    """(mission, wind, airspace, battery, ensemble settings) of the shared mission arguments; the in-flight
    ones (``plan``) make the mission's start state and arrival window."""
    from .ensemble import EnsembleWind

    wind, departure = args.wind, args.departure
    if isinstance(wind, WindFile):
        wind = forecast_over_route(wind, args.origin, args.destination, config, args.wind_resolution_km,
                                   _heights_flown_m(args, config))
        if departure is None:
            departure = float(wind.epochs_s[0]) if wind.epochs_s is not None else 0.0
    choices = {"nominal": args.ensemble_nominal, "risk": args.ensemble_risk, "plan": args.ensemble_plan}
    ensemble = settings(config, choices)   # a bad choice: ConfigError naming the flag's key
    if isinstance(wind, EnsembleWind):
        wind.nominal(ensemble.nominal_choice())   # an index beyond the members: WindError naming it
    mission = Mission.from_degrees(args.origin, args.destination, departure_time_s=departure or 0.0,
                                   origin_elevation_m=args.origin_elevation,
                                   destination_elevation_m=args.destination_elevation)
    mission = dataclasses.replace(mission, **_pads(args))
    airspace = Airspace.load(args.airspace) if args.airspace else None
    battery = None
    if args.battery_kWh is not None:
        if not (math.isfinite(args.battery_kWh) and args.battery_kWh > 0):
            raise MissionError(f"--battery-kWh: {args.battery_kWh!r} must be a positive number")
        battery = dataclasses.replace(config.planner.battery, usable_capacity_kWh=args.battery_kWh)
    return _in_flight(args, mission, config), wind, airspace, battery, ensemble


def _pads(args) -> dict:
    """The pads' PadSettings from --fato-radius / --surface-slope (both pads), --origin-bearing /
    --destination-bearing and --sector-half-width (degrees here, radians inside); a bad value a MissionError
    naming its flag."""
    out = {}
    for end in ("origin", "destination"):
        bearing = getattr(args, f"{end}_bearing", None)
        half = getattr(args, "sector_half_width", None) if bearing is not None else None
        if args.fato_radius is None and args.surface_slope is None and bearing is None:
            continue
        for flag, v in ((f"--{end}-bearing", bearing), ("--sector-half-width", half)):
            if v is not None and not math.isfinite(v):
                raise MissionError(f"{flag}: {v!r} deg is not a finite number")
        try:
            out[f"{end}_pad"] = PadSettings(fato_radius_m=args.fato_radius, surface_slope=args.surface_slope,
                                            bearing_rad=None if bearing is None else math.radians(bearing),
                                            sector_half_width_rad=None if half is None else math.radians(half))
        except MissionError as e:
            if "_rad" not in str(e):
                raise
            flag = f"--{end}-bearing" if "bearing_rad" in str(e) else "--sector-half-width"
            raise MissionError(f"{flag}: {e}") from e
    return out


def _in_flight(args, mission: Mission, config) -> Mission:
    """The mission from a start state at its origin (any --start-* given) and to an arrival slot."""
    if getattr(args, "start_heading", None) is not None or getattr(args, "start_airspeed", None) is not None \
            or getattr(args, "start_time", None) is not None or getattr(args, "start_soc", None) is not None \
            or getattr(args, "start_altitude", None) is not None:
        if args.start_heading is None or args.start_airspeed is None:
            raise MissionError("--start-heading and --start-airspeed: a start state needs both")
        t = args.start_time if args.start_time is not None else mission.departure_time_s
        mission = mission.from_state(StartState(
            mission.origin_lat, mission.origin_lon,
            args.start_altitude if args.start_altitude is not None else config.aircraft.cruise_altitude_m, t,
            airspeed_mps=args.start_airspeed, heading_rad=math.radians(args.start_heading),
            climb_rate_mps=args.start_climb_rate, soc=args.start_soc))
    if getattr(args, "arrival_time", None) is not None:
        w = args.arrival_window
        if not (math.isfinite(w) and w >= 0):
            raise MissionError(f"--arrival-window: {w!r} must be a number of seconds >= 0")
        mission = (mission.with_arrival(args.arrival_time - w, args.arrival_time + w) if w > 0 else
                   mission.with_arrival(args.arrival_time - config.planner.arrival.exact_within_s,
                                        args.arrival_time + config.planner.arrival.exact_within_s))
    return mission


def cmd_plan(args, config) -> int:
    from .planner import Planner

    mission, wind, airspace, battery, ensemble = mission_inputs(args, config)
    result = Planner(config).plan(mission, wind, args.mode, args.speed, airspace=airspace, profile=args.profile,
                                  altitude=args.altitude, battery=battery, ensemble=ensemble)
    summary = _finite_or_none({**result.summary_dict(), **airspace_summary(result)})
    forecast = {k: result.details[k] for k in ("wind_epochs_used_s", "wind_levels_used_m", "warnings")
                if result.details.get(k)}
    summary.update(_finite_or_none({k: result.details.get(k) for k in
                                    ("arrival_time_s", "earliest_arrival_s", "latest_arrival_s")}))
    summary["start_state"] = result.details.get("start_state")
    if "altitude_candidates" in result.details:    # altitude: optimal, every altitude tried (NaN: not converged)
        forecast["altitude_candidates"] = [_finite_or_none(c) for c in result.details["altitude_candidates"]]
    odds = report_values(result)
    candidates = odds.pop("ensemble_candidates", None)
    odds = _finite_or_none(odds)
    if candidates is not None:
        odds["ensemble_candidates"] = candidates
    if args.trajectory and result.trajectory is not None:
        with open(args.trajectory, "w") as fh:
            json.dump(result.trajectory.as_dict(), fh)
    if args.json:
        print(json.dumps({**summary, **forecast, **odds}, default=_json_default))
    else:
        print(f"{result.status}: {result.message}")
        for k, v in {**summary, **forecast, **odds}.items():
            if k == "airspace_candidates":
                for c in v:
                    print(f"  {'candidate':>14}: {c['label']}: {c['status']} {c['energy_MJ']} MJ")
                continue
            if k == "altitude_candidates":
                for c in v:
                    h, e = (("-" if c[k] is None else f"{c[k]:.{n}f}") for k, n in (("altitude_m", 1), ("energy_MJ", 3)))
                    print(f"  {'altitude':>14}: {h} m: {c['status']} {e} MJ ({c['start']})")
                continue
            if k == "ensemble_candidates":
                for c in v:
                    print(f"  {'candidate':>14}: {c['candidate']}: {c['status']} mean {c['energy_mean_MJ']} MJ, "
                          f"p95 {c['energy_p95_MJ']} MJ, max {c['energy_max_MJ']} MJ")
                continue
            if k == "phases":
                for ph in v:
                    print(f"  {'phase':>14}: {ph['name']:<17} {ph['energy_MJ']:9.3f} MJ {ph['duration_s']:8.1f} s")
                continue
            print(f"  {k:>14}: {v}")
    return 0 if result.ok else 1


#: arrival-window on an ensemble --wind: the window and curve of its nominal field alone
ARRIVAL_ENSEMBLE_WARNING = ("ensemble of {n} members: the arrival window and its energies are those of the nominal "
                            "field ({nominal}); the members' odds per arrival time are not built")


def cmd_arrival_window(args, config) -> int:
    from .arrival import arrival_curve
    from .planner import Planner

    from .ensemble import EnsembleWind

    mission, wind, airspace, battery, ensemble = mission_inputs(args, config)
    if args.points is not None and args.points < 2:
        raise MissionError(f"--points: {args.points!r} must be at least 2")
    warning = None
    if isinstance(wind, EnsembleWind):    # the window of the nominal field: the curve's odds are not built
        warning = ARRIVAL_ENSEMBLE_WARNING.format(n=len(wind), nominal=ensemble.nominal)
        wind = wind.nominal(ensemble.nominal_choice())
    curve = arrival_curve(Planner(config), mission, wind, args.mode, args.profile, args.points, airspace,
                          args.altitude, battery)
    if warning:
        curve["warnings"] = [warning]
    if args.plot:
        from .studies.figures import arrival_curve_figure

        arrival_curve_figure(curve, args.plot, f"{args.profile} {args.mode}: energy against arrival time")
    out = {**_finite_or_none({k: v for k, v in curve.items() if k != "curve"}), "curve": curve["curve"]}
    if args.json:
        print(json.dumps(out, default=_json_default))
    else:
        print(f"earliest {iso_utc(curve['earliest_arrival_s']) if math.isfinite(curve['earliest_arrival_s']) else '-'}"
              f", latest {iso_utc(curve['latest_arrival_s']) if math.isfinite(curve['latest_arrival_s']) else '-'}"
              f" (bound by {curve['latest_bound']})")
        for c in curve["curve"]:
            e = "-" if c["energy_MJ"] is None else f"{c['energy_MJ']:9.2f} MJ"
            soc = "-" if c["soc_at_landing"] is None else f"{100 * c['soc_at_landing']:5.1f} %"
            print(f"  {iso_utc(c['arrival_time_s'])}  {c['status']:<20} {e}  soc at landing {soc}")
    return 0 if curve["curve"] and all(c["status"] in ("OK", "OK_RETRIED") for c in curve["curve"]) else 1


def _heights_flown_m(args, config):
    """profile full: the (lowest, highest) heights MSL the mission can fly (the lower pad, the top of the
    altitude band); profile cruise: None (it flies the cruise altitude)."""
    if args.profile != "full":
        return None
    from .profiles.full import heights_flown_m

    return heights_flown_m(config, args.origin_elevation, args.destination_elevation)


def forecast_over_route(path: str, origin_deg, destination_deg, config, resolution_km: float, span_m=None):
    """The file's gridded field - every epoch, at the cruise altitude - over the route's bounding box and
    a margin of half the route length (at least 20 km) on every side: a GridWind, or an EnsembleWind of
    every member for an ensemble (``path`` a file, or a directory / glob of one file per member).

    ``span_m`` = (lowest, highest) height flown, m MSL (profile full: the lower pad, the top of the altitude
    band): the file's own levels over it and the next level beyond each end, the cruise altitude among them
    (read there exactly, as without a span) - so that the climb, the cruise and the descent each fly their own
    height's wind, and altitude: optimal has a candidate at every level."""
    from .geodesy import EARTH_RADIUS_M
    from .weather.forecast import read_forecast

    lat0, lat1 = sorted((origin_deg[0], destination_deg[0]))
    lon0, lon1 = sorted((origin_deg[1], destination_deg[1]))
    route_m = Mission.from_degrees(origin_deg, destination_deg).distance_m(config.aircraft.cruise_altitude_m)
    pad = max(20_000.0, 0.5 * route_m)
    dlat = math.degrees(pad / EARTH_RADIUS_M)
    dlon = math.degrees(pad / (EARTH_RADIUS_M * math.cos(math.radians(0.5 * (lat0 + lat1)))))
    return read_forecast(path, (lat0 - dlat, lat1 + dlat, lon0 - dlon, lon1 + dlon),
                         (config.aircraft.cruise_altitude_m,), resolution_km, span_m=span_m)


def main(argv=None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    try:
        config = load_config(args.aircraft, args.config)
        if args.command == "plan":
            return cmd_plan(args, config)
        if args.command == "arrival-window":
            return cmd_arrival_window(args, config)
        return args.func(args, config)
    except (ConfigError, MissionError, WindError, AirspaceError) as exc:
        print(f"evtol-wind-planner: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
