"""Study specifications (YAML): a wind source, routes (listed or generated), modes and speed policies.

::

    name: ny                                  # output rows carry it; [A-Za-z0-9_.-]
    title: "New York, 24 Jan 2019 10:00 EST (Table 5, eqs. 26-27)"
    departure: 0                              # UNIX s or ISO 8601 (matters for time-varying grids)
    wind:                                     # exactly one of:
      paper: ny                               #   a named paper model: dfw | ny | dfw-simulated | calm
      # uniform: {north_mps: -16.92, east_mps: 10.83}
      # linear: {a_N: 1218, b_N: -691.3, c_N: 539.4, a_E: 380, b_E: -253.5, c_E: 153.9}   # rad
      # file: rap.grib2                       #   a GRIB2/NetCDF file (path relative to this spec), with
      #   use: fit                            #   fit (default): the analysed epoch's uniform/linear model
      #                                       #   grid: the gridded field itself (interpolated)
      #   model: auto                         #   fit only: auto | uniform | linear
      #   epoch: strongest                    #   strongest (in start..end) | ISO time | all (grid only)
      #   start: 2019-01-24T12:00Z            #   window (optional)
      #   end: 2019-01-24T16:00Z
      #   region: [40.2, 41.2, -74.8, -73.4]  #   crop (deg; optional)
      #   std_threshold_mps: 1.0  resolution_km: 10
    routes:                                   # each entry a route or a generator
      - {name: headwind, origin: [40.703869, -74.176071], destination: [40.203523, -74.176071],
         scenario: headwind, paper: {wind_optimal: [629.88, 4037.71], great_circle: [646.45, 4143.9]}}
      - generate: random                      # N random O-D pairs around a vertiport
        vertiport: [40.703869, -74.176071]
        n: 10
        length_nm: [10, 30]                   # uniform in [min, max]
        radius_nm: 0                          # origins within this distance of the vertiport (0: at it)
        seed: 1
      - generate: pairs                       # all ordered pairs of a vertiport list
        vertiports: {KEWR: [40.703869, -74.176071], KTEB: [40.850102, -74.060837]}
      - paper_routes: ny                      # the routes of one of the paper's cases, from paper.py
    modes: [wind_optimal, great_circle]
    speeds: [fixed, free]
    airspace: zones.geojson                   # optional: keep-out zones for every task (GeoJSON, path
                                              #   relative to this spec; README "Airspace")
    ensemble:                                 # optional (issue 21): the wind is an ensemble forecast file
      departures: [2025-01-16T00:00Z, 2025-01-16T03:00Z]   # ISO or UNIX s (default: [departure])
      nominal: mean                           #   the field planned in: mean | control | a member index
      risk: p95                               #   the battery verdict on: mean | p95 | worst
      plan: nominal                           #   nominal | robust
      profile: cruise                         #   cruise | full
      battery_kWh: 150                        #   optional: the usable capacity checked (else planner.yaml's;
                                              #   the cruise profile is checked only when it is given)

With ``ensemble:`` the wind must be ``file:`` - one ensemble file, or a directory or glob of one file per
member (``use`` and ``epoch`` do not apply: every epoch at the cruise altitude over the routes) - and every
task is a route x departure x mode x speed, planned in the nominal field and flown in every member
(:mod:`.ensemble`): the rows carry the odds, ``members.csv`` one row per task and member.

``paper:`` values are the published (energy MJ, duration s) the ``reproduce`` comparison prints.
``paper_routes: CASE`` (one of :data:`evtol_wind_planner.paper.CASES`) stands for that case's routes with
their names, scenarios and published numbers from :mod:`evtol_wind_planner.paper`, the one source of the
paper's routes: the shipped specs ``config/studies/*.yaml`` use it.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from .. import geodesy
from ..config import ConfigError
from ..mission import MODES, OPTIMISATION_MODES, SPEEDS
from ..paper import CASES
from ..paper import routes as paper_routes
from ..times import iso_utc
from ..wind import WIND_NAMES, LinearWind, WindError, paper_wind, uniform

__all__ = ["SpecError", "StudySpec", "Route", "load_spec", "spec_from_mapping", "WindSource", "EnsembleSection"]


class SpecError(ConfigError):
    """A study spec is malformed; the message names the file, the field, the value and what is allowed."""


@dataclass(frozen=True)
class Route:
    name: str
    origin_deg: tuple[float, float]
    destination_deg: tuple[float, float]
    scenario: str = ""
    paper: dict = field(default_factory=dict)   # {'wind_optimal': (E MJ, T s), 'great_circle': (...)}

    def length_nm(self) -> float:
        la1, lo1 = np.radians(self.origin_deg)
        la2, lo2 = np.radians(self.destination_deg)
        return float(geodesy.distance_m(la1, lo1, la2, lo2)) / geodesy.METERS_PER_NM


@dataclass(frozen=True)
class WindSource:
    kind: str                    # paper | uniform | linear | file
    options: dict
    base_dir: str = "."

    def describe(self) -> str:
        if self.kind == "paper":
            return f"paper model {self.options['paper']!r}"
        if self.kind == "file":
            o = self.options
            return f"file {o['file']} (use={o.get('use', 'fit')}, epoch={o.get('epoch', 'strongest')})"
        return f"{self.kind} {self.options}"

    def build(self, altitude_m: float):
        """(WindField, WindData or None, WindAnalysis or None) in the main process."""
        o = self.options
        if self.kind == "paper":
            return paper_wind(o["paper"]), None, None
        if self.kind == "uniform":
            return uniform(o["north_mps"], o["east_mps"], name="uniform"), None, None
        if self.kind == "linear":
            return LinearWind(**{k: float(o[k]) for k in ("a_N", "b_N", "c_N", "a_E", "b_E", "c_E")},
                              name=o.get("name", "linear")), None, None
        from ..weather import analyze, parse_iso, read_wind
        from ..weather.analysis import DEFAULT_STD_THRESHOLD_MPS

        path = o["file"] if os.path.isabs(o["file"]) else os.path.join(self.base_dir, o["file"])
        start = parse_iso(str(o["start"]), "wind.start") if o.get("start") is not None else None
        end = parse_iso(str(o["end"]), "wind.end") if o.get("end") is not None else None
        data = read_wind(path, region_deg=o.get("region"), start_s=start, end_s=end, altitude_m=altitude_m,
                         resolution_km=float(o.get("resolution_km", 10.0)))
        res = analyze(data, start, end, float(o.get("std_threshold_mps", DEFAULT_STD_THRESHOLD_MPS)))
        epoch = str(o.get("epoch", "strongest"))
        use = o.get("use", "fit")
        name = Path(path).name
        if use == "fit":
            if epoch not in ("strongest",):
                res = analyze(data, parse_iso(epoch, "wind.epoch"), parse_iso(epoch, "wind.epoch"), res.std_threshold_mps)
            model = o.get("model", "auto")
            return res.wind_field(name=f"{name}:{model if model != 'auto' else res.model}",
                                  model=None if model == "auto" else model), data, res
        if epoch == "all":
            return data.grid_wind(None, name=f"{name}:grid"), data, res
        idx = res.index if epoch == "strongest" else data.index_of(parse_iso(epoch, "wind.epoch"))
        return data.grid_wind(idx, name=f"{name}:grid"), data, res


@dataclass(frozen=True)
class EnsembleSection:
    """``ensemble:`` of a spec (module docstring): the departures and the choices of every task."""

    departures_s: tuple[float, ...]
    nominal: str = "mean"
    risk: str = "p95"
    plan: str = "nominal"
    profile: str = "cruise"
    battery_kWh: float | None = None

    def choices(self) -> dict:
        return {"nominal": self.nominal, "risk": self.risk, "plan": self.plan}


@dataclass(frozen=True)
class StudySpec:
    name: str
    title: str
    wind: WindSource
    routes: tuple[Route, ...]
    modes: tuple[str, ...]
    speeds: tuple[str, ...]
    departure_time_s: float = 0.0
    source: str = ""
    airspace_file: str = ""      # resolved path of the optional keep-out zones (GeoJSON); "" none
    ensemble: EnsembleSection | None = None

    def airspace(self):
        """The spec's :class:`~evtol_wind_planner.airspace.Airspace`, or None."""
        if not self.airspace_file:
            return None
        from ..airspace import Airspace

        return Airspace.load(self.airspace_file)

    def tasks(self) -> list[dict]:
        """One task per route x mode x speed (an ensemble study: x departure), in a fixed order; ``key``
        identifies its row."""
        out = []
        e = self.ensemble
        for r in self.routes:
            for dep in (e.departures_s if e is not None else (self.departure_time_s,)):
                for s in self.speeds:
                    for m in self.modes:
                        when = f"|{iso_utc(dep)}" if e is not None else ""
                        out.append({"key": f"{r.name}{when}|{m}|{s}", "route": r.name, "scenario": r.scenario,
                                    "mode": m, "speed": s, "origin_deg": tuple(r.origin_deg),
                                    "destination_deg": tuple(r.destination_deg), "departure_time_s": dep,
                                    **({"airspace_file": self.airspace_file} if self.airspace_file else {}),
                                    **({"ensemble": {**e.choices(), "profile": e.profile,
                                                     "battery_kWh": e.battery_kWh}} if e is not None else {})})
        return out


# -- parsing ------------------------------------------------------------------------------------------------
_NAME = re.compile(r"^[A-Za-z0-9_.\-]+$")


def _latlon(v, where: str) -> tuple[float, float]:
    try:
        la, lo = (float(x) for x in v)
    except (TypeError, ValueError):
        raise SpecError(f"{where}: expected [lat, lon] in degrees, got {v!r}") from None
    if not (math.isfinite(la) and math.isfinite(lo) and abs(la) <= 90 and abs(lo) <= 180):
        raise SpecError(f"{where}: {v!r} is not a latitude in [-90, 90] and longitude in [-180, 180] (deg)")
    return la, lo


def _route(d: dict, where: str) -> Route:
    if not isinstance(d, dict):
        raise SpecError(f"{where}: expected a mapping with name, origin, destination; got {d!r}")
    unknown = set(d) - {"name", "origin", "destination", "scenario", "paper"}
    if unknown:
        raise SpecError(f"{where}: unknown keys {sorted(unknown)}; allowed: name, origin, destination, scenario, paper")
    for k in ("name", "origin", "destination"):
        if k not in d:
            raise SpecError(f"{where}: missing {k!r}")
    name = str(d["name"])
    if not _NAME.match(name):
        raise SpecError(f"{where}: name {name!r} may contain only letters, digits, '_', '.', '-'")
    paper = {}
    for k, v in (d.get("paper") or {}).items():
        if k not in OPTIMISATION_MODES:
            raise SpecError(f"{where}.paper: key {k!r}; allowed {', '.join(OPTIMISATION_MODES)}")
        try:
            e, t = (float(x) for x in v)
        except (TypeError, ValueError):
            raise SpecError(f"{where}.paper.{k}: expected [energy MJ, duration s], got {v!r}") from None
        paper[k] = (e, t)
    return Route(name, _latlon(d["origin"], f"{where}.origin"), _latlon(d["destination"], f"{where}.destination"),
                 str(d.get("scenario", "")), paper)


def _paper_routes(d: dict, where: str) -> list[Route]:
    if set(d) != {"paper_routes"}:
        raise SpecError(f"{where}: unknown keys {sorted(set(d) - {'paper_routes'})}; paper_routes stands alone")
    case = d["paper_routes"]
    if case not in CASES:
        raise SpecError(f"{where}.paper_routes: {case!r}; choose one of {list(CASES)}")
    return [Route(r.name, r.origin_deg, r.destination_deg, r.scenario,
                  {m: v for m, v in (("wind_optimal", r.wind_optimal), ("great_circle", r.great_circle)) if v})
            for r in paper_routes(case)]


def _generate(d: dict, where: str) -> list[Route]:
    kind = d.get("generate")
    if kind == "random":
        allowed = {"generate", "vertiport", "n", "length_nm", "radius_nm", "seed", "prefix"}
        if set(d) - allowed:
            raise SpecError(f"{where}: unknown keys {sorted(set(d) - allowed)}; allowed {sorted(allowed)}")
        v = _latlon(d.get("vertiport"), f"{where}.vertiport")
        n = d.get("n")
        if not isinstance(n, int) or isinstance(n, bool) or n < 1:
            raise SpecError(f"{where}.n: expected a positive integer, got {n!r}")
        ln = d.get("length_nm")
        ln = [ln, ln] if isinstance(ln, (int, float)) else ln
        try:
            lmin, lmax = (float(x) for x in ln)
        except (TypeError, ValueError):
            raise SpecError(f"{where}.length_nm: expected a number or [min, max] in nm, got {d.get('length_nm')!r}") from None
        if not (0 < lmin <= lmax <= 100):
            raise SpecError(f"{where}.length_nm: [{lmin}, {lmax}] must satisfy 0 < min <= max <= 100 nm")
        radius = float(d.get("radius_nm", 0.0))
        if not (0 <= radius <= 50):
            raise SpecError(f"{where}.radius_nm: {radius!r} outside [0, 50] nm")
        rng = np.random.default_rng(int(d.get("seed", 0)))
        prefix = str(d.get("prefix", "rand"))
        lat0, lon0 = np.radians(v)
        out = []
        for i in range(n):
            r_m = radius * geodesy.METERS_PER_NM * math.sqrt(rng.uniform())
            la, lo = geodesy.destination_point(lat0, lon0, rng.uniform(0, 2 * math.pi), r_m)
            length = rng.uniform(lmin, lmax) * geodesy.METERS_PER_NM
            course = rng.uniform(0, 2 * math.pi)
            la2, lo2 = geodesy.destination_point(la, lo, course, length)
            out.append(Route(f"{prefix}-{i:03d}", (math.degrees(la), math.degrees(lo)),
                             (math.degrees(la2), math.degrees(lo2)), f"course {math.degrees(course):.0f} deg"))
        return out
    if kind == "pairs":
        vs = d.get("vertiports")
        if not isinstance(vs, dict) or len(vs) < 2:
            raise SpecError(f"{where}.vertiports: expected a mapping NAME: [lat, lon] with at least 2 entries")
        pts = {str(k): _latlon(p, f"{where}.vertiports.{k}") for k, p in vs.items()}
        return [Route(f"{a}-{b}", pa, pb, f"{a} to {b}") for a, pa in pts.items() for b, pb in pts.items() if a != b]
    raise SpecError(f"{where}.generate: {kind!r}; choose 'random' or 'pairs'")


def _wind(d, where: str, base_dir: str) -> WindSource:
    if not isinstance(d, dict) or not d:
        raise SpecError(f"{where}: expected a mapping with one of paper, uniform, linear, file")
    kinds = [k for k in ("paper", "uniform", "linear", "file") if k in d]
    if len(kinds) != 1:
        raise SpecError(f"{where}: give exactly one of paper, uniform, linear, file (got {sorted(d)})")
    k = kinds[0]
    if k == "paper":
        if d["paper"] not in WIND_NAMES:
            raise SpecError(f"{where}.paper: {d['paper']!r}; choose one of {list(WIND_NAMES)}")
        return WindSource("paper", {"paper": d["paper"]}, base_dir)
    if k == "uniform":
        u = d["uniform"]
        try:
            return WindSource("uniform", {"north_mps": float(u["north_mps"]), "east_mps": float(u["east_mps"])}, base_dir)
        except (TypeError, KeyError, ValueError):
            raise SpecError(f"{where}.uniform: expected {{north_mps: .., east_mps: ..}} (m/s), got {u!r}") from None
    if k == "linear":
        lin = d["linear"]
        keys = ("a_N", "b_N", "c_N", "a_E", "b_E", "c_E")
        if not isinstance(lin, dict) or set(keys) - set(lin):
            raise SpecError(f"{where}.linear: expected keys {list(keys)} (m/s, m/s per rad), got {lin!r}")
        return WindSource("linear", {kk: float(lin[kk]) for kk in keys}, base_dir)
    o = dict(d)
    allowed = {"file", "use", "model", "epoch", "start", "end", "region", "std_threshold_mps", "resolution_km"}
    if set(o) - allowed:
        raise SpecError(f"{where}: unknown keys {sorted(set(o) - allowed)}; allowed {sorted(allowed)}")
    if o.get("use", "fit") not in ("fit", "grid"):
        raise SpecError(f"{where}.use: {o['use']!r}; choose fit or grid")
    if o.get("model", "auto") not in ("auto", "uniform", "linear"):
        raise SpecError(f"{where}.model: {o['model']!r}; choose auto, uniform or linear")
    if o.get("region") is not None:
        try:
            o["region"] = [float(x) for x in o["region"]]
            assert len(o["region"]) == 4
        except (TypeError, ValueError, AssertionError):
            raise SpecError(f"{where}.region: expected [lat0, lat1, lon0, lon1] (deg), got {o['region']!r}") from None
    return WindSource("file", o, base_dir)


def spec_from_mapping(data, source: str = "<spec>", base_dir: str = ".") -> StudySpec:
    if not isinstance(data, dict):
        raise SpecError(f"{source}: expected a mapping at the top level")
    allowed = {"name", "title", "description", "wind", "routes", "modes", "speeds", "departure", "airspace",
               "ensemble"}
    if set(data) - allowed:
        raise SpecError(f"{source}: unknown keys {sorted(set(data) - allowed)}; allowed {sorted(allowed)}")
    name = str(data.get("name", Path(source).stem))
    if not _NAME.match(name):
        raise SpecError(f"{source}: name {name!r} may contain only letters, digits, '_', '.', '-'")
    if "wind" not in data:
        raise SpecError(f"{source}: missing 'wind'")
    wind = _wind(data["wind"], f"{source}: wind", base_dir)
    routes: list[Route] = []
    entries = data.get("routes")
    if not isinstance(entries, list) or not entries:
        raise SpecError(f"{source}: 'routes' must be a non-empty list")
    for i, e in enumerate(entries):
        where = f"{source}: routes[{i}]"
        if isinstance(e, dict) and "paper_routes" in e:
            routes += _paper_routes(e, where)
        else:
            routes += _generate(e, where) if isinstance(e, dict) and "generate" in e else [_route(e, where)]
    names = [r.name for r in routes]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise SpecError(f"{source}: route names must be unique; repeated {dup}")
    modes = tuple(data.get("modes", OPTIMISATION_MODES))
    speeds = tuple(data.get("speeds", ("fixed",)))
    for label, vals, allowed_vals in (("modes", modes, MODES), ("speeds", speeds, SPEEDS)):
        bad = [v for v in vals if v not in allowed_vals]
        if bad or not vals:
            raise SpecError(f"{source}: {label} {list(vals)!r}; allowed {list(allowed_vals)}")
    dep = _time(data.get("departure", 0.0), source, "departure")
    airspace_file = ""
    if data.get("airspace") is not None:
        from ..airspace import Airspace, AirspaceError

        f = data["airspace"]
        if not isinstance(f, str) or not f:
            raise SpecError(f"{source}: airspace: expected a GeoJSON file name, got {f!r}")
        airspace_file = f if os.path.isabs(f) else os.path.join(base_dir, f)
        try:
            Airspace.load(airspace_file)        # malformed zones fail the spec, not its tasks
        except AirspaceError as exc:
            raise SpecError(f"{source}: airspace: {exc}") from None
    ensemble = None if data.get("ensemble") is None else _ensemble(data["ensemble"], wind, float(dep), source)
    return StudySpec(name, str(data.get("title", name)), wind, tuple(routes), modes, speeds, float(dep), source,
                     airspace_file, ensemble)


def _time(v, source: str, where: str) -> float:
    """UNIX s of a spec time: a number, an ISO 8601 string or a YAML datetime."""
    if isinstance(v, str):
        from ..weather.data import parse_iso
        try:
            return parse_iso(v, where)
        except WindError as exc:
            raise SpecError(f"{source}: {exc}") from None
    if hasattr(v, "timestamp"):   # YAML parsed a datetime
        import datetime as _dt
        return (v if v.tzinfo else v.replace(tzinfo=_dt.timezone.utc)).timestamp()
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise SpecError(f"{source}: {where}: expected UNIX s or an ISO 8601 time, got {v!r}")
    return float(v)


def _ensemble(d, wind: WindSource, departure_s: float, source: str) -> EnsembleSection:
    """The ``ensemble:`` section, checked (module docstring)."""
    where = f"{source}: ensemble"
    if not isinstance(d, dict):
        raise SpecError(f"{where}: expected a mapping (departures, nominal, risk, plan, profile, battery_kWh), "
                        f"got {d!r}")
    allowed = {"departures", "nominal", "risk", "plan", "profile", "battery_kWh"}
    if set(d) - allowed:
        raise SpecError(f"{where}: unknown keys {sorted(set(d) - allowed)}; allowed {sorted(allowed)}")
    if wind.kind != "file":
        raise SpecError(f"{where}: the wind must be an ensemble forecast (wind: file: ...), got wind {wind.kind}")
    deps = d.get("departures", [departure_s])
    if not isinstance(deps, list) or not deps:
        raise SpecError(f"{where}.departures: expected a non-empty list of times, got {deps!r}")
    times = tuple(_time(v, source, f"ensemble.departures[{i}]") for i, v in enumerate(deps))
    if len(set(times)) != len(times):
        raise SpecError(f"{where}.departures: a departure is listed twice ({[iso_utc(t) for t in times]})")
    from ..config import EnsembleConfig
    from ..mission import PROFILES

    try:
        EnsembleConfig().with_choices(**{k: d[k] for k in ("nominal", "risk", "plan") if k in d})
    except ConfigError as exc:
        raise SpecError(f"{where}: {exc}") from None
    profile = d.get("profile", "cruise")
    if profile not in PROFILES:
        raise SpecError(f"{where}.profile: {profile!r}; choose one of {list(PROFILES)}")
    kwh = d.get("battery_kWh")
    if kwh is not None and (isinstance(kwh, bool) or not isinstance(kwh, (int, float)) or not 0 < kwh < math.inf):
        raise SpecError(f"{where}.battery_kWh: expected a positive number (kWh), got {kwh!r}")
    return EnsembleSection(times, str(d.get("nominal", "mean")), d.get("risk", "p95"), d.get("plan", "nominal"),
                           profile, None if kwh is None else float(kwh))


def load_spec(path) -> StudySpec:
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise SpecError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise SpecError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    return spec_from_mapping(data, str(path), str(path.parent))
