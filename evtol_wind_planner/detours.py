"""Ways around keep-out zones: the obstacles, the visibility-graph candidates, ranked by a wind-triangle flight.

:func:`candidates` - shortest paths around the considered zones of a :class:`~.airspace.MissionAirspace`
(grown by a clearance), one per side of each zone the great circle crosses; :func:`fly_candidate` - one
flown at the airspeed in the wind at departure (no optimisation): its duration ranks it, its positions and
headings are the NLP's guess along it; :func:`ranked_candidates` - both, fastest first, with the rows of
``details["airspace_candidates"]``. Geometry in the frame's local metric projection (shapely), never degrees.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from shapely.geometry import LineString, Polygon

from . import geodesy
from .airspace import Candidate, MissionAirspace
from .baseline import BaselineInfeasible, wind_triangle
from .wind import WindField

__all__ = ["obstacles", "candidates", "fly_candidate", "ranked_candidates"]

CIRCLE_QUAD_SEGS = 4  # polygon approximation of circles for the visibility graph (circumscribed)


def obstacles(frame: MissionAirspace, clearance_m: float):
    """Each considered zone grown by ``clearance_m`` (circles circumscribed), merged where they touch."""
    grown = []
    for z in frame.zones:
        s = frame.shapes[z.name]
        if z.kind == "circle":
            c = s.centroid
            r = (z.radius_m + clearance_m) / math.cos(math.pi / (4 * CIRCLE_QUAD_SEGS))
            grown.append(c.buffer(r, quad_segs=CIRCLE_QUAD_SEGS))
        else:
            grown.append(s.buffer(clearance_m, quad_segs=2, join_style="mitre", mitre_limit=3.0))
    if not grown:
        return []
    return list(shapely.get_parts(shapely.union_all(grown)))


def candidates(frame: MissionAirspace, clearance_m: float, max_candidates: int, max_sided: int) -> list[Candidate]:
    """Shortest paths around the grown zones, one per side (left/right of the flight direction) of each
    obstacle the great circle crosses (at most ``max_sided`` of them, the first along the route), the
    shortest ``max_candidates`` distinct ones, shortest first. Each is a visibility-graph shortest path
    (shapely visibility tests, scipy Dijkstra) in which passing on one side is forced by a wall: a
    segment from the obstacle's centroid out across the other side, which no edge may cross."""
    obs = obstacles(frame, clearance_m)
    o, d = frame.o_xy, frame.d_xy
    route = LineString([o, d])
    u = (d - o) / np.linalg.norm(d - o)
    left = np.array([-u[1], u[0]])
    union = shapely.union_all(obs) if obs else Polygon()
    if obs and (shapely.contains_xy(union, *o) or shapely.contains_xy(union, *d)):
        return []
    nodes = [o, d] + [v for g in obs for v in np.asarray(g.exterior.coords)[:-1]]
    nodes = np.asarray(nodes)
    i, j = np.triu_indices(len(nodes), 1)
    segs = shapely.linestrings(np.stack([nodes[i], nodes[j]], axis=1))
    inner = union.buffer(-0.25)
    shapely.prepare(inner)
    base = ~shapely.intersects(segs, inner)
    weight = np.hypot(*(nodes[i] - nodes[j]).T)
    crossing = sorted([g for g in obs if g.intersects(route)],
                      key=lambda g: float((np.asarray(g.centroid.coords[0]) - o) @ u))[:max_sided]
    names = [_names_in(frame, g) for g in crossing]
    wall_len = 4.0 * float(np.linalg.norm(d - o))
    out: dict = {}
    for mask in range(1 << len(crossing)):
        walls, label = [], []
        for k, g in enumerate(crossing):
            side = 1.0 if (mask >> k) & 1 else -1.0   # +1: pass on the left of the obstacle
            c = np.asarray(g.centroid.coords[0])
            walls.append(LineString([c, c - side * wall_len * left]))
            label.append(f"{names[k]}:{'left' if side > 0 else 'right'}")
        free = base.copy()
        if walls:
            wall = shapely.union_all(walls)
            shapely.prepare(wall)
            free[base] = ~shapely.intersects(segs[base], wall)
        g = csr_matrix((weight[free], (i[free], j[free])), shape=(len(nodes),) * 2)
        dist, pred = dijkstra(g, directed=False, indices=0, return_predecessors=True)
        if not math.isfinite(dist[1]):
            continue
        k, seq = 1, [1]
        while k != 0:
            k = pred[k]
            seq.append(k)
        path = nodes[seq[::-1]]
        key = tuple(seq)   # the same polyline from another side choice
        if key not in out:
            out[key] = Candidate(", ".join(label) or "direct", path[:, 0], path[:, 1], float(dist[1]))
    return sorted(out.values(), key=lambda c: c.length_m)[:max_candidates]


def _names_in(frame: MissionAirspace, g) -> str:
    return "+".join(z.name for z in frame.zones if frame.shapes[z.name].intersects(g))


def fly_candidate(frame: MissionAirspace, cand: Candidate, wind: WindField, departure_time_s: float,
                  V_mps: float, n: int = 129) -> dict:
    """A candidate path flown at ``V_mps`` in the wind at departure (wind triangle, no optimisation):
    the estimated duration that ranks the candidates, and the positions and headings of the guess."""
    frac = np.linspace(0.0, 1.0, n)
    lat, lon = frame.sample_path(cand, frac)
    leg = geodesy.initial_course_rad(lat[:-1], lon[:-1], lat[1:], lon[1:])
    # the course at a point: the mean of the legs before and after it (the ends: their one leg)
    course = np.concatenate([leg[:1], leg[:-1] + 0.5 * geodesy.wrap_pi(leg[1:] - leg[:-1]), leg[-1:]])
    wn, we = wind.wind_mps(lat, lon, departure_time_s)
    try:
        heading, vgs = wind_triangle(np.full(n, V_mps), wn, we, course)
    except BaselineInfeasible:
        return {"duration_s": float("inf")}
    ds = frac * cand.length_m
    t = np.concatenate([[0.0], np.cumsum(np.diff(ds) / (0.5 * (vgs[:-1] + vgs[1:])))])
    return {"duration_s": float(t[-1]), "t": t, "frac": frac, "heading": np.unwrap(heading), "cand": cand,
            "lat": lat, "lon": lon}


def ranked_candidates(frame: MissionAirspace, wind: WindField, departure_time_s: float, V_mps: float,
                      clearance_m: float, max_candidates: int, max_sided: int, window: float):
    """The ways around the zones (:func:`candidates`), fastest first by their wind-triangle flight
    (:func:`fly_candidate`): (candidate, flight, its row of ``airspace_candidates``, skip) - skip when it cannot
    be flown or is slower than ``window`` (a fraction) beyond the fastest. None: there is no way around (an end
    point enclosed)."""
    cands = candidates(frame, clearance_m, max_candidates, max_sided)
    if not cands:
        return None
    flights = [fly_candidate(frame, c, wind, departure_time_s, V_mps) for c in cands]
    fastest = min(f["duration_s"] for f in flights)
    out = []
    for cand, fl in sorted(zip(cands, flights), key=lambda cf: cf[1]["duration_s"]):
        row = {"label": cand.label, "path_length_m": cand.length_m, "estimated_duration_s": fl["duration_s"]}
        skip = not math.isfinite(fl["duration_s"]) or fl["duration_s"] > fastest * (1 + window)
        out.append((cand, fl, row, skip))
    return out
