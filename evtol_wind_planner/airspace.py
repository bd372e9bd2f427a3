"""Keep-out zones: GeoJSON in, smooth NLP constraints, the dense clearance check (the ways around them:
:mod:`evtol_wind_planner.detours`).

Zones
-----
A zone is a circle (centre, radius) or a simple polygon (convex or not, no holes) in WGS84, with a name,
an optional altitude band ``floor_m`` .. ``ceiling_m`` (m MSL) and an optional active window
``active_from`` .. ``active_until`` (UTC). The file format is a GeoJSON ``FeatureCollection`` (RFC 7946,
positions ``[lon, lat]`` in degrees)::

    {"type": "FeatureCollection", "features": [
      {"type": "Feature", "geometry": {"type": "Point", "coordinates": [-74.17, 40.45]},
       "properties": {"name": "TFR stadium", "radius_m": 5556, "floor_m": 0, "ceiling_m": 914,
                      "active_from": "2019-01-24T15:00:00Z", "active_until": 1548363600}},
      {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [[[-74.2, 40.3], ...]]},
       "properties": {"name": "helipad"}}]}

``name`` is required (a non-empty string); ``radius_m`` is required for a Point and not allowed for a
Polygon; ``floor_m``/``ceiling_m`` default to no limit; ``active_from``/``active_until`` are ISO 8601 with
an explicit UTC offset (``Z`` or ``+00:00``) or UNIX seconds, and default to "always". Other properties
are ignored (GeoJSON files carry styling). A malformed zone raises :class:`AirspaceError` naming the
feature (index and name), the field and the value; no zone is ever dropped silently.

Which zones a plan considers
----------------------------
A zone is *considered* for a mission when (a) the cruise altitude lies in its band, (b) its window
overlaps the plausible flight window ``[t0, t0 + checks.plausible_duration_factor x great-circle
duration]``, and (c) it intersects the reachable corridor: the ellipse with foci at the end points whose
paths are at most ``max_detour_factor`` times the route. Zones failing any of these cost nothing, not even
NLP size.

In the NLP a considered zone is enforced at every collocation point for the whole flight (conservative
in time: a zone active at any time of the plausible window is a wall throughout). The exact check - the
densely re-simulated track, each point at the time it is flown, against the zones active then - is
:meth:`MissionAirspace.check_track`.

Frames
------
Geometry (shapely 2.2) lives in a local azimuthal equidistant projection (pyproj 3.7) centred on the
route's midpoint, on the package's sphere of radius R_Earth + h (:mod:`evtol_wind_planner.geodesy`):
x east, y north, metres; never raw degrees. The NLP uses the exact spherical form: positions as
Earth-centred unit vectors p.

* circle: the chord condition R^2 |p - c|^2 >= (2 R sin((r + margin) / 2R))^2, smooth and exact on the
  sphere;
* polygon: convex pieces (shapely's constrained Delaunay triangles, then adjacent pieces merged while the
  union stays convex and has at most PIECE_EDGES edges - Hertel-Mehlhorn: at most 4x the fewest pieces).
  Each edge of a piece is a great-circle plane with outward unit normal n; with k edges, the signed
  distance e = R n.p - (margin + l ln k), and outside the piece iff max_i e_i >= -l ln k, written as the
  log-sum-exp l log sum exp(e_i / l) >= 0 (smooth; LSE <= max + l ln k, so LSE >= 0 guarantees
  max_i R n_i.p >= margin). A non-convex polygon is the union of its pieces: a point is outside it iff it
  is outside every piece, one constraint row per piece. Each piece grown by the margin is mitred: beyond a
  vertex of interior angle theta it reaches margin / sin(theta / 2). Convex pieces keep those angles to the
  polygon's own corners and the merged diagonals' ends; raw triangles of a thin polygon are slivers whose
  mitres reach kilometres (a 200 m x 20 km strip blocked a route 1.5 km away - the reason for the merge).

The NLP's structure is keyed by the number of circle slots and of polygon-piece slots, each rounded up to a
power of two; geometry is a parameter, so one built NLP serves every zone set of that size (unused slots
carry parameters that make their row the constant 1).
"""

from __future__ import annotations

import datetime as _dt
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely
import shapely.affinity
from pyproj import CRS, Transformer
from shapely.geometry import LineString, Point, Polygon

from . import geodesy

__all__ = ["AirspaceError", "Zone", "Airspace", "MissionAirspace", "Candidate", "TrackCheck",
           "CIRCLE_PARAMS", "PIECE_EDGES", "PIECE_PARAMS", "convex_pieces", "slot_count", "parse_time_s"]

CIRCLE_PARAMS = 5      # per circle slot: centre unit vector (3), chord threshold b (m^2), switch a (0 or 1)
PIECE_EDGES = 6        # edges of a polygon-piece slot (a convex piece with fewer: the rest contribute nothing)
PIECE_PARAMS = 4 * PIECE_EDGES   # per piece slot: outward edge normals (3 each), offsets (m, one each)


class AirspaceError(ValueError):
    """A zone (or an airspace document) is malformed; the message names the feature, field and value."""


def parse_time_s(value, where: str) -> float:
    """UNIX seconds from a number or an ISO 8601 string with an explicit UTC offset."""
    if isinstance(value, bool):
        raise AirspaceError(f"{where}: {value!r} is not a time (ISO 8601 with offset, or UNIX s)")
    if isinstance(value, (int, float)):
        if not math.isfinite(value):
            raise AirspaceError(f"{where}: {value!r} is not a finite UNIX time (s)")
        return float(value)
    if isinstance(value, str):
        try:
            t = _dt.datetime.fromisoformat(value.strip().replace("Z", "+00:00"))
        except ValueError:
            raise AirspaceError(f"{where}: {value!r} is not ISO 8601 (e.g. 2019-01-24T15:00:00Z)") from None
        if t.tzinfo is None:
            raise AirspaceError(f"{where}: {value!r} has no UTC offset; write e.g. {value}Z")
        return t.timestamp()
    raise AirspaceError(f"{where}: {value!r} is not a time (ISO 8601 with offset, or UNIX s)")


@dataclass(frozen=True)
class Zone:
    """One keep-out zone (SI and radians inside).

    ``kind`` ``circle``: centre ``lat_rad[0]``, ``lon_rad[0]``, ``radius_m``. ``polygon``: the exterior
    ring's vertices (not closed) in ``lat_rad``/``lon_rad``. Band and window default to no limit.
    """

    name: str
    kind: str
    lat_rad: tuple
    lon_rad: tuple
    radius_m: float = 0.0
    floor_m: float = -math.inf
    ceiling_m: float = math.inf
    active_from_s: float = -math.inf
    active_until_s: float = math.inf

    def in_band(self, altitude_m: float) -> bool:
        return self.floor_m <= altitude_m <= self.ceiling_m

    def active_during(self, t0_s: float, t1_s: float) -> bool:
        return self.active_from_s <= t1_s and self.active_until_s >= t0_s

    def active_at(self, t_s):
        t = np.asarray(t_s, float)
        return (t >= self.active_from_s) & (t <= self.active_until_s)

    def to_feature(self) -> dict:
        """The zone as a GeoJSON Feature (degrees, [lon, lat])."""
        props = {"name": self.name}
        for k, v in (("floor_m", self.floor_m), ("ceiling_m", self.ceiling_m),
                     ("active_from", self.active_from_s), ("active_until", self.active_until_s)):
            if math.isfinite(v):
                props[k] = v
        if self.kind == "circle":
            props["radius_m"] = self.radius_m
            geom = {"type": "Point", "coordinates": [math.degrees(self.lon_rad[0]), math.degrees(self.lat_rad[0])]}
        else:
            ring = [[math.degrees(lo), math.degrees(la)] for la, lo in zip(self.lat_rad, self.lon_rad)]
            geom = {"type": "Polygon", "coordinates": [ring + [ring[0]]]}
        return {"type": "Feature", "geometry": geom, "properties": props}


def _number(props: dict, key: str, where: str, required: bool = False, positive: bool = False):
    if key not in props or props[key] is None:
        if required:
            raise AirspaceError(f"{where}: missing property {key!r}")
        return None
    v = props[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise AirspaceError(f"{where}: {key} {v!r} is not a finite number")
    if positive and v <= 0:
        raise AirspaceError(f"{where}: {key} {v!r} must be > 0")
    return float(v)


def _position(pos, where: str) -> tuple[float, float]:
    """(lat, lon) in radians of a GeoJSON position [lon, lat(, alt)] in degrees."""
    if not isinstance(pos, (list, tuple)) or len(pos) not in (2, 3) or any(
            isinstance(c, bool) or not isinstance(c, (int, float)) or not math.isfinite(c) for c in pos):
        raise AirspaceError(f"{where}: position {pos!r} is not [lon, lat] in degrees")
    lon, lat = float(pos[0]), float(pos[1])
    if abs(lat) > 90 or abs(lon) > 180:
        raise AirspaceError(f"{where}: position {pos!r} outside lon [-180, 180], lat [-90, 90] (deg)")
    return math.radians(lat), math.radians(lon)


def zone_from_feature(feature, index: int) -> Zone:
    """One GeoJSON Feature -> :class:`Zone` (raises :class:`AirspaceError`)."""
    where = f"features[{index}]"
    if not isinstance(feature, dict) or feature.get("type") != "Feature":
        raise AirspaceError(f"{where}: expected a GeoJSON Feature object, got {str(feature)[:80]!r}")
    props = feature.get("properties") or {}
    if not isinstance(props, dict):
        raise AirspaceError(f"{where}: properties {props!r} is not an object")
    name = props.get("name")
    if not isinstance(name, str) or not name.strip():
        raise AirspaceError(f"{where}: property 'name' {name!r} must be a non-empty string")
    where = f"features[{index}] ({name!r})"
    geom = feature.get("geometry")
    if not isinstance(geom, dict):
        raise AirspaceError(f"{where}: geometry {geom!r} is not a GeoJSON geometry")
    kind = geom.get("type")
    floor = _number(props, "floor_m", where)
    ceiling = _number(props, "ceiling_m", where)
    floor = -math.inf if floor is None else floor
    ceiling = math.inf if ceiling is None else ceiling
    if floor >= ceiling:
        raise AirspaceError(f"{where}: floor_m {floor!r} must be below ceiling_m {ceiling!r}")
    t_from = parse_time_s(props["active_from"], f"{where}: active_from") \
        if props.get("active_from") is not None else -math.inf
    t_until = parse_time_s(props["active_until"], f"{where}: active_until") \
        if props.get("active_until") is not None else math.inf
    if t_from >= t_until:
        raise AirspaceError(f"{where}: active_from {props.get('active_from')!r} must be before active_until "
                            f"{props.get('active_until')!r}")
    common = dict(floor_m=floor, ceiling_m=ceiling, active_from_s=t_from, active_until_s=t_until)
    if kind == "Point":
        lat, lon = _position(geom.get("coordinates"), f"{where}: geometry.coordinates")
        radius = _number(props, "radius_m", where, required=True, positive=True)
        return Zone(name, "circle", (lat,), (lon,), radius, **common)
    if kind == "Polygon":
        if "radius_m" in props:
            raise AirspaceError(f"{where}: radius_m {props['radius_m']!r} given for a Polygon (only Points have a radius)")
        rings = geom.get("coordinates")
        if not isinstance(rings, list) or not rings:
            raise AirspaceError(f"{where}: geometry.coordinates {str(rings)[:80]!r} is not a list of rings")
        if len(rings) > 1:
            raise AirspaceError(f"{where}: polygon has {len(rings) - 1} hole(s); only simple polygons "
                                f"(one exterior ring) are allowed")
        ring = rings[0]
        if not isinstance(ring, list) or len(ring) < 4:
            raise AirspaceError(f"{where}: exterior ring {str(ring)[:80]!r} needs at least 4 positions "
                                f"(3 vertices and the closing one)")
        pts = [_position(p, f"{where}: geometry.coordinates[0][{k}]") for k, p in enumerate(ring)]
        if pts[0] != pts[-1]:
            raise AirspaceError(f"{where}: exterior ring is not closed (first {ring[0]!r} != last {ring[-1]!r})")
        pts = pts[:-1]
        shape = Polygon([(math.degrees(lo), math.degrees(la)) for la, lo in pts])
        if not shape.is_valid or shape.area <= 0:
            raise AirspaceError(f"{where}: polygon is not simple ({shapely.is_valid_reason(shape)})")
        return Zone(name, "polygon", tuple(p[0] for p in pts), tuple(p[1] for p in pts), 0.0, **common)
    raise AirspaceError(f"{where}: geometry.type {kind!r}; allowed Point (a circle with radius_m) or Polygon")


@dataclass(frozen=True)
class Airspace:
    """A set of keep-out zones (names unique)."""

    zones: tuple = ()
    source: str = ""

    def __post_init__(self):
        names = [z.name for z in self.zones]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise AirspaceError(f"{self.source or 'airspace'}: zone names must be unique; repeated {dup}")

    def __len__(self) -> int:
        return len(self.zones)

    @classmethod
    def from_geojson(cls, doc, source: str = "<geojson>") -> "Airspace":
        """From a GeoJSON FeatureCollection (a dict, or its JSON text)."""
        if isinstance(doc, (str, bytes)):
            try:
                doc = json.loads(doc)
            except json.JSONDecodeError as exc:
                raise AirspaceError(f"{source}: not valid JSON ({exc.msg} at line {exc.lineno} column {exc.colno})") from None
        if not isinstance(doc, dict) or doc.get("type") != "FeatureCollection":
            got = doc.get("type") if isinstance(doc, dict) else type(doc).__name__
            raise AirspaceError(f"{source}: type {got!r}; expected a GeoJSON FeatureCollection")
        feats = doc.get("features")
        if not isinstance(feats, list):
            raise AirspaceError(f"{source}: features {str(feats)[:80]!r} is not a list")
        zones = []
        for i, f in enumerate(feats):
            try:
                zones.append(zone_from_feature(f, i))
            except AirspaceError as exc:
                raise AirspaceError(f"{source}: {exc}") from None
        return cls(tuple(zones), source)

    @classmethod
    def load(cls, path) -> "Airspace":
        path = Path(path)
        try:
            text = path.read_text()
        except OSError as exc:
            raise AirspaceError(f"{path}: cannot be read ({exc.strerror or exc})") from None
        return cls.from_geojson(text, str(path))

    def to_geojson(self) -> dict:
        return {"type": "FeatureCollection", "features": [z.to_feature() for z in self.zones]}


def convex_pieces(polygon: Polygon, max_edges: int) -> list[Polygon]:
    """A simple polygon (local metric frame) as convex pieces of at most ``max_edges`` edges: shapely's
    constrained Delaunay triangles, then, diagonal by diagonal, two adjacent pieces merged while their
    union is convex (Hertel-Mehlhorn). Collinear vertices of a union are dropped."""
    tris = [Polygon(np.asarray(t.exterior.coords)[:3])
            for t in shapely.get_parts(shapely.constrained_delaunay_triangles(polygon))]
    scale = max(polygon.length, 1.0)
    key = lambda xy: (round(xy[0] / scale, 9), round(xy[1] / scale, 9))  # noqa: E731
    owner_of_edge, diagonals = {}, []
    for i, t in enumerate(tris):
        c = np.asarray(t.exterior.coords)[:3]
        for a, b in ((0, 1), (1, 2), (2, 0)):
            e = frozenset((key(c[a]), key(c[b])))
            if e in owner_of_edge:
                diagonals.append((owner_of_edge[e], i))
            else:
                owner_of_edge[e] = i
    piece = dict(enumerate(tris))
    root = list(range(len(tris)))

    def find(i):
        while root[i] != i:
            root[i] = root[root[i]]
            i = root[i]
        return i

    for i, j in diagonals:
        a, b = find(i), find(j)
        if a == b:
            continue
        u = shapely.simplify(piece[a].union(piece[b]), 0.0)
        if u.geom_type != "Polygon" or len(u.exterior.coords) - 1 > max_edges:
            continue
        if u.convex_hull.area - u.area > 1e-9 * u.area:
            continue
        piece[a] = u
        del piece[b]
        root[b] = a
    return list(piece.values())


def slot_count(n: int) -> int:
    """Round a number of zone parts up to 0, 1, 2, 4, 8, ... (the NLP structure's key)."""
    return 0 if n <= 0 else 1 << (int(n) - 1).bit_length()


# -- one mission's view of the airspace --------------------------------------------------------------------
@dataclass(frozen=True)
class Candidate:
    """A way around the zones: a polyline (local metric frame) and which side each zone is passed on."""

    label: str
    x_m: np.ndarray
    y_m: np.ndarray
    length_m: float


@dataclass(frozen=True)
class TrackCheck:
    """The dense check of a flown track against the zones active when each point is flown."""

    min_clearance_m: float          # closest approach to any active zone (negative: depth inside)
    closest_zone: str
    violations: tuple = ()          # ((zone name, intrusion depth m), ...), deepest first

    @property
    def ok(self) -> bool:
        return not self.violations


def _band_pieces(xy: np.ndarray, h: np.ndarray, active: np.ndarray, floor_m: float, ceiling_m: float) -> list:
    """The parts of a climbing/descending track inside an altitude band while a zone is active: each
    segment between two active samples cut where its (linear) altitude crosses the floor or the ceiling -
    a segment that climbs through the band between two samples outside it is inside it in between."""
    n = len(xy)
    inside = lambda i: floor_m <= h[i] <= ceiling_m  # noqa: E731
    if n == 1:
        return [Point(xy[0])] if active[0] and inside(0) else []
    pieces = []
    for i in range(n - 1):
        if not (active[i] and active[i + 1]):
            if active[i] and inside(i):          # a window edge: resolved to the sample spacing
                pieces.append(Point(xy[i]))
            continue
        h0, dh = h[i], h[i + 1] - h[i]
        if dh == 0.0:
            f0, f1 = (0.0, 1.0) if inside(i) else (1.0, 0.0)
        else:
            fa, fb = (floor_m - h0) / dh, (ceiling_m - h0) / dh
            f0, f1 = max(0.0, min(fa, fb)), min(1.0, max(fa, fb))
        if f0 <= f1:
            a, b = xy[i] + f0 * (xy[i + 1] - xy[i]), xy[i] + f1 * (xy[i + 1] - xy[i])
            pieces.append(LineString([a, b]) if np.any(a != b) else Point(a))
    if active[-1] and not active[-2] and inside(n - 1):
        pieces.append(Point(xy[-1]))
    return pieces


def _runs(xy: np.ndarray, on: np.ndarray):
    """The track's samples where ``on`` holds as one geometry: each contiguous run a polyline (a point if it
    does not move) - never a straight line joining two runs (a zone active, or in band, only at the start
    and the end of a flight must not see a chord across it)."""
    idx = np.flatnonzero(on)
    parts = []
    for run in np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1):
        pts = xy[run]
        parts.append(LineString(pts) if len(pts) > 1 and np.ptp(pts, axis=0).any() else Point(pts[0]))
    return parts[0] if len(parts) == 1 else shapely.GeometryCollection(parts)


@dataclass
class MissionAirspace:
    """The zones of an :class:`Airspace` as one mission sees them, in its local metric frame."""

    airspace: Airspace
    mission: object
    altitude_m: float
    window_s: tuple                  # plausible flight window (t0, t1), UNIX s
    margin_m: float
    smoothing_m: float
    max_detour_factor: float
    # an upper bound of the ground speed (m/s; inf: none): a zone can only be entered between the earliest
    # arrival at it, t0 + (distance from the origin) / max, and the latest departure from it that still
    # reaches the destination in the window, t1 - (distance to the destination) / max - a zone active only
    # outside that interval cannot be entered while active and is not considered
    max_ground_speed_mps: float = math.inf
    zones: list = field(init=False)  # considered zones (band, window, corridor, reachable while active)
    shapes: dict = field(init=False)  # zone name -> shapely geometry in the local frame (all zones in band)

    def __post_init__(self):
        m = self.mission
        self.R_m = geodesy.EARTH_RADIUS_M + self.altitude_m
        la_m, lo_m = geodesy.intermediate_point(m.origin_lat, m.origin_lon, m.destination_lat, m.destination_lon, 0.5)
        sphere = CRS.from_proj4(f"+proj=longlat +R={self.R_m!r} +no_defs +type=crs")
        local = CRS.from_proj4(f"+proj=aeqd +lat_0={math.degrees(float(la_m))!r} +lon_0={math.degrees(float(lo_m))!r} "
                               f"+R={self.R_m!r} +units=m +no_defs +type=crs")
        self._tf = Transformer.from_crs(sphere, local, always_xy=True)
        self._parts = None
        ox, oy = self.project(m.origin_lat, m.origin_lon)
        dx, dy = self.project(m.destination_lat, m.destination_lon)
        self.o_xy, self.d_xy = np.array([float(ox), float(oy)]), np.array([float(dx), float(dy)])
        self.shapes = {z.name: self._shape(z) for z in self.airspace.zones if z.in_band(self.altitude_m)}
        corridor = self.corridor()
        self.zones = [z for z in self.airspace.zones
                      if z.in_band(self.altitude_m) and z.active_during(*self._reachable_s(z))
                      and self.shapes[z.name].intersects(corridor)]

    def _reachable_s(self, z: "Zone") -> tuple[float, float]:
        """When the aircraft can be inside zone ``z`` at all (see ``max_ground_speed_mps``)."""
        t0, t1 = self.window_s
        v = self.max_ground_speed_mps
        if not math.isfinite(v) or v <= 0:
            return t0, t1
        shape = self.shapes[z.name]
        d_o = shape.distance(Point(*self.o_xy))
        d_d = shape.distance(Point(*self.d_xy))
        return t0 + d_o / v, t1 - d_d / v

    # -- projection -----------------------------------------------------------------------------------
    def project(self, lat_rad, lon_rad):
        """(x east, y north) in m of points in radians."""
        return self._tf.transform(np.degrees(lon_rad), np.degrees(lat_rad))

    def unproject(self, x_m, y_m):
        """(lat, lon) in radians of local points."""
        lon, lat = self._tf.transform(x_m, y_m, direction="INVERSE")
        return np.radians(lat), np.radians(lon)

    def _shape(self, z: Zone):
        if z.kind == "circle":
            x, y = self.project(z.lat_rad[0], z.lon_rad[0])
            return Point(float(x), float(y)).buffer(z.radius_m, quad_segs=32)
        x, y = self.project(np.asarray(z.lat_rad), np.asarray(z.lon_rad))
        return Polygon(np.column_stack([x, y]))

    def corridor(self):
        """The reachable region: paths no longer than ``max_detour_factor`` x the route (an ellipse)."""
        c = 0.5 * (self.o_xy + self.d_xy)
        half = 0.5 * float(np.hypot(*(self.d_xy - self.o_xy)))
        a = self.max_detour_factor * half
        b = math.sqrt(max(a * a - half * half, 0.0))
        ang = math.degrees(math.atan2(*(self.d_xy - self.o_xy)[::-1]))
        e = shapely.affinity.scale(Point(0.0, 0.0).buffer(1.0, quad_segs=32), a, b)
        return shapely.affinity.translate(shapely.affinity.rotate(e, ang, origin=(0, 0)), *c)

    # -- the NLP ---------------------------------------------------------------------------------------
    def parts(self):
        """(circles, pieces) of the considered zones: circles as (zone, centre lat, lon, radius m); convex
        polygon pieces as (zone, k x 3 array of vertex unit vectors, counter-clockwise or not)."""
        if self._parts is not None:
            return self._parts
        circles, pieces = [], []
        for z in self.zones:
            if z.kind == "circle":
                circles.append((z.name, z.lat_rad[0], z.lon_rad[0], z.radius_m))
                continue
            for piece in convex_pieces(self.shapes[z.name], PIECE_EDGES):
                xy = np.asarray(piece.exterior.coords)[:-1]
                la, lo = self.unproject(xy[:, 0], xy[:, 1])
                pieces.append((z.name, geodesy.unit_vector(la, lo)))
        self._parts = circles, pieces
        return self._parts

    def slots(self) -> tuple[int, int]:
        c, t = self.parts()
        return slot_count(len(c)), slot_count(len(t))

    def nlp_parameters(self, slots: tuple[int, int], extra_margin_m: dict | None = None) -> np.ndarray:
        """The zone parameters for an NLP with ``slots`` (circle slots, piece slots): see the module
        docstring; unused slots make their row the constant 1. ``extra_margin_m``: zone name -> metres
        added to the margin of that zone (the planner's tightening after a dense-check intrusion)."""
        extra = extra_margin_m or {}
        circles, pieces = self.parts()
        n_c, n_t = slots
        if len(circles) > n_c or len(pieces) > n_t:
            raise AirspaceError(f"{len(circles)} circles / {len(pieces)} polygon pieces exceed the slots {slots}")
        R = self.R_m
        out = np.zeros(n_c * CIRCLE_PARAMS + n_t * PIECE_PARAMS)
        for k, (name, la, lo, r) in enumerate(circles):
            chord = 2.0 * R * math.sin((r + self.margin_m + extra.get(name, 0.0)) / (2.0 * R))
            out[k * CIRCLE_PARAMS: (k + 1) * CIRCLE_PARAMS] = [*geodesy.unit_vector(la, lo), chord ** 2, 1.0]
        base = n_c * CIRCLE_PARAMS
        route_m = self.R_m * self.mission.central_angle_rad()
        E = PIECE_EDGES
        for k in range(n_t):
            blk = out[base + k * PIECE_PARAMS: base + (k + 1) * PIECE_PARAMS]
            if k >= len(pieces):
                blk[3 * E:] = -route_m        # normals 0: e_i = route length, the row is ~1
                continue
            name, v = pieces[k]
            n_edges = v.shape[0]
            centroid = v.mean(axis=0)
            for i in range(n_edges):
                n = np.cross(v[i], v[(i + 1) % n_edges])
                n /= np.linalg.norm(n)
                if n @ centroid > 0:
                    n = -n
                blk[3 * i: 3 * i + 3] = n
            blk[3 * E: 3 * E + n_edges] = self.margin_m + extra.get(name, 0.0) + self.smoothing_m * math.log(n_edges)
            blk[3 * E + n_edges:] = route_m   # normals 0: e_i = -route length, exp(e_i / l) = 0: no edge
        return out

    # -- the dense check -------------------------------------------------------------------------------
    def check_track(self, lat_rad, lon_rad, t_s, step_m: float = 10.0, altitude_m=None) -> TrackCheck:
        """Every zone in band against the track flown at the times ``t_s`` (the samples a zone is active
        at; a window's edges are resolved to the sample spacing). Shapely on the track's polyline in the
        local frame: a circle's clearance is the polyline's distance to the centre minus the radius (exact,
        negative inside); a polygon's is its distance to the polyline, and where they overlap the depth is
        the largest distance to the boundary of the overlap's points densified to ``step_m``.

        ``altitude_m`` (per sample, m MSL; a climbing and descending track): every zone is checked at the
        samples inside its band as well as its window, not only the zones in band at the frame's altitude."""
        x, y = self.project(np.asarray(lat_rad, float), np.asarray(lon_rad, float))
        xy = np.column_stack([np.atleast_1d(x), np.atleast_1d(y)])
        t = np.atleast_1d(np.asarray(t_s, float))
        h = None if altitude_m is None else np.broadcast_to(np.asarray(altitude_m, float), t.shape)
        best, best_name, bad = math.inf, "", []
        for z in self.airspace.zones:
            if h is None and z.name not in self.shapes:
                continue
            on = z.active_at(t)
            if h is not None:
                pieces = _band_pieces(xy, h, on, z.floor_m, z.ceiling_m)
                if not pieces:
                    continue
                track = pieces[0] if len(pieces) == 1 else shapely.GeometryCollection(pieces)
            elif not on.any():
                continue
            else:
                track = _runs(xy, on)
            shape = self.shapes.get(z.name) or self._shape(z)
            if z.kind == "circle":
                d = float(shapely.distance(track, shape.centroid)) - z.radius_m
            else:
                d = float(shapely.distance(track, shape))
                if d == 0.0:
                    inside = shapely.segmentize(shapely.intersection(track, shape), step_m)
                    d = -float(np.max(shapely.distance(shapely.points(shapely.get_coordinates(inside)), shape.exterior)))
            if d < best:
                best, best_name = d, z.name
            if d < 0:
                bad.append((z.name, -d))
        bad.sort(key=lambda v: -v[1])
        return TrackCheck(best if math.isfinite(best) else float("nan"), best_name, tuple(bad))

    def sample_path(self, cand: Candidate, fractions: np.ndarray):
        """(lat, lon) in radians at arc-length ``fractions`` of a candidate's polyline."""
        s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(cand.x_m), np.diff(cand.y_m)))])
        q = np.asarray(fractions) * s[-1]
        return self.unproject(np.interp(q, s, cand.x_m), np.interp(q, s, cand.y_m))

    def shape_of(self, name: str):
        return self.shapes[name]
