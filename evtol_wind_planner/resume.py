"""The rest of a mission, warm from the active plan (``profile: full`` in flight; issue 20's in-flight re-plan).

A re-plan from a state in the climbing transition or the cruise flies that phase's rest and every phase after
it: the active plan's last five or four phases on the same meshes, but in another NLP - the state is the origin
of its route frame, the phase it is in is cut at the state, the objective is normalised by other phase time
scales. A cold solve of it took 30-81 IPOPT iterations on the NY headwind and calm 30 nm routes (even from the
optimum as the primal guess the barrier's start costs 22-37: the duals are what a warm start brings).
:func:`rest_start` maps the active solution, primal and dual, onto that NLP:

* primal: the cut phase's samples from the state on (s_old = s0 + (1 - s0) s), linear in the phase's
  normalised time, its time scale (1 - s0) of its duration; the later phases as they were; every position
  re-expressed in the new route frame from the sample's latitude and longitude;
* dual: the Lagrangian is J / sum(t_ref), so every multiplier is scaled by the ratio of the two sums; a row
  or bound in route-frame units (the position defects, continuity rows and bounds) by the ratio of the two
  frames' central angles (not by cos(lat_o)'s change, ~0.3 % east, nor by the airspeed scale's); the cut phase's path rows and bounds, one per sample, by (1 - s0), the ratio of its interval lengths
  in time (the quadrature weight each sample's multiplier stands for); its rows from the active interval
  nearest in time.

What it returns is a start point, not a solution: IPOPT's warm start (mu from 1e-6) re-converges from it - to
the active plan's rest where that is the best rest, else possibly to a local optimum near it (measured: 5-19
iterations, energies within 5e-9 of the cold rest's on the NY routes; from the calm route's climb 0.06-0.09 %
above a cheaper rest the cold solve found) -, and a warm solve that fails is re-solved cold by the caller
(profiles.solve_started).
"""

from __future__ import annotations

import numpy as np

from .mission_ocp import NX, PHASES, MissionNlp
from .ocp import P
from .solver import RawSolution

__all__ = ["RESTS", "rest_start"]

#: the rests of the mission that :func:`rest_start` maps onto: from the climbing transition or the cruise on
RESTS = (PHASES[PHASES.index("transition_climb"):], PHASES[PHASES.index("cruise"):])
#: the position states (xi_n, xi_e) in a phase's state vector, and a defect block's rows of them (Simpson's
#: then the midpoint's, NX each)
POSITION = np.array([0, 1])
POSITION_DEFECTS = np.concatenate([POSITION, NX + POSITION])
#: a state this far (in units of the phase's duration) before the phase's start is at its start: UNIX times
#: (~1.7e9 s) carry ~2e-7 s of rounding
S0_SLACK = 1e-6


def _row_starts(nlp: MissionNlp) -> list[tuple[int, int | None]]:
    """Per phase: (its first row in g, the first of its continuity rows with the phase before, or None) - the
    order MissionNlp builds g in."""
    row, out = 0, []
    for k, ph in enumerate(nlp.phases):
        g0 = row
        row += ph.tr.g.shape[0]
        out.append((g0, row if k > 0 else None))
        row += NX if k > 0 else 0
    return out


def _same_phases(active: MissionNlp, rest: MissionNlp) -> bool:
    if tuple(rest.names) not in RESTS or tuple(active.names) != PHASES:
        return False
    for ph in rest.phases:
        pa = active.phases[active.names.index(ph.name)]
        if (ph.scheme.name != "hermite_simpson" or pa.scheme.name != "hermite_simpson" or ph.nw != pa.nw
                or ph.tr.g.shape != pa.tr.g.shape or not np.array_equal(ph.scheme.edges, pa.scheme.edges)):
            return False
    return True


def rest_start(active: MissionNlp, raw: RawSolution, rest: MissionNlp, mission, V_ref_mps: float) -> RawSolution | None:
    """A warm start of ``rest`` (the NLP of the mission's rest from a state in the climbing transition or the
    cruise, :data:`RESTS`; ``mission`` flown from the state: its origin and departure time the state's) from
    ``raw``, a solution of ``active`` (the whole mission's NLP of the same structure), or None when the state
    is not inside the active plan's phase of that name or the phases differ. Only the returned ``p``'s phase
    time scales are meaningful (what the caller solves with)."""
    if not _same_phases(active, rest):
        return None
    Ka, Kr = len(active.names), len(rest.names)
    t_refs_a = raw.p[len(P):len(P) + Ka]
    durations = np.array([t_refs_a[k] * raw.w[ph.offset + ph.tr.z_index] for k, ph in enumerate(active.phases)])
    c = active.names.index(rest.names[0])      # the phase the state is in, cut there
    s0 = (mission.departure_time_s - raw.p[P["t0"]] - durations[:c].sum()) / durations[c]
    if -S0_SLACK <= s0 < 0.0:      # a state on the phase's first sample, to the UNIX time's rounding
        s0 = 0.0
    if not 0.0 <= s0 < 1.0:
        return None
    outs = active.phase_outputs(raw.w, raw.p)
    V_a = raw.p[P["V_ref"]]
    t_refs_r = np.concatenate([[(1.0 - s0) * durations[c]], t_refs_a[c + 1:]])
    scale = float(np.sum(t_refs_a) / np.sum(t_refs_r))          # the objective's normalisation
    frame = mission.central_angle_rad() / raw.p[P["L"]]           # route-frame units: new per old
    w, lam_x, lam_g = np.zeros(rest.nw), np.zeros(rest.nw), np.zeros(rest.lbg.size)
    rows_a, rows_r = _row_starts(active), _row_starts(rest)
    for k, ph in enumerate(rest.phases):
        ka = c + k
        pa, o = active.phases[ka], outs[ka]
        la = raw.w[pa.offset:pa.offset + pa.nw]
        xa, ua = la[pa.tr.x_index], la[pa.tr.u_index]            # (samples, NX), (nodes, NU)
        aa = None if pa.tr.a_index is None else la[pa.tr.a_index]  # (samples, na): implicit eq. 10's v_i / v_h
        lat, lon = o["lat"], o["lon"]
        s = ph.scheme.sample_s()
        if k == 0:     # the phase the state is in, from the state on
            s_a, s_r = pa.scheme.sample_s(), s0 + (1.0 - s0) * s
            at = lambda v, grid=s_a, q=s_r: np.interp(q, grid, v)  # noqa: E731
            xa = np.column_stack([at(xa[:, j]) for j in range(NX)])
            e = pa.scheme.edges
            ua = np.column_stack([np.interp(s0 + (1.0 - s0) * e, e, ua[:, j]) for j in range(ua.shape[1])])
            lat, lon = at(lat), at(lon)
            aa = None if aa is None else np.column_stack([at(aa[:, j]) for j in range(aa.shape[1])])
        xr = xa.copy()
        xr[:, 2:4] *= V_a / V_ref_mps
        xr[:, POSITION] = np.column_stack(mission.scale_position(lat, lon))
        lw = np.zeros(ph.nw)
        lw[ph.tr.x_index], lw[ph.tr.u_index] = xr, ua
        lw[ph.tr.z_index] = 1.0 if k == 0 else la[pa.tr.z_index]
        if aa is not None:
            lw[ph.tr.a_index] = aa
        w[ph.offset:ph.offset + ph.nw] = lw
        # the duals
        ga, gr = rows_a[ka][0], rows_r[k][0]
        n_g = ph.tr.g.shape[0]
        mult = raw.lam_g[ga:ga + n_g] * scale
        bounds = raw.lam_x[pa.offset:pa.offset + pa.nw] * scale
        bounds[pa.tr.x_index[:, POSITION]] *= frame      # the position bounds (the pads' holds) carry costates
        if k == 0:
            mult, bounds = _cut(ph, mult, bounds, s0)
        mult[_defect_rows(ph, POSITION_DEFECTS)] *= frame
        lam_g[gr:gr + n_g] = mult
        lam_x[ph.offset:ph.offset + ph.nw] = bounds
        if k > 0:       # continuity with the phase before
            ca_, cr = rows_a[ka][1], rows_r[k][1]
            cont = raw.lam_g[ca_:ca_ + NX] * scale
            cont[POSITION] *= frame
            lam_g[cr:cr + NX] = cont
    p = np.zeros(rest.np)
    p[len(P):len(P) + Kr] = t_refs_r
    return RawSolution(w=w, lam_x=lam_x, lam_g=lam_g, objective=float("nan"), status="OK",
                       ipopt_status="mapped from the active plan", iterations=0, solve_time_s=0.0, p=p)


def _defect_rows(ph, components: np.ndarray) -> np.ndarray:
    """Phase-local rows of g of these components of every interval's defects (Hermite-Simpson's layout:
    per interval Simpson's NX rows, the midpoint's NX, then the path rows)."""
    starts = ph.tr.defect_rows.reshape(ph.scheme.N, 2 * NX)[:, 0]
    return (starts[:, None] + components[None, :]).ravel()


def _cut(ph, mult: np.ndarray, bounds: np.ndarray, s0: float) -> tuple[np.ndarray, np.ndarray]:
    """The cut phase's multipliers (already scaled) on the mesh of its rest: each interval's rows from the active
    interval nearest in time, the path rows and the bounds scaled by (1 - s0)."""
    e, N = ph.scheme.edges, ph.scheme.N
    n_g = mult.size
    block = (n_g - ph.ocp.ng) // N
    mids = s0 + (1.0 - s0) * 0.5 * (e[:-1] + e[1:])
    src = np.clip(np.searchsorted(e, mids) - 1, 0, N - 1)
    out = np.empty_like(mult)
    for j, i in enumerate(src):
        out[j * block:(j + 1) * block] = mult[i * block:(i + 1) * block]
    out[N * block:] = mult[N * block:]
    path = np.ones(n_g, bool)
    path[ph.tr.defect_rows] = False
    out[path] *= 1.0 - s0
    # bounds: per sample, the nearest active sample in time; the duration variable's none
    s = ph.scheme.sample_s()
    nearest = np.abs(s[None, :] - (s0 + (1.0 - s0) * s)[:, None]).argmin(axis=1)
    b = np.zeros_like(bounds)
    b[ph.tr.x_index] = bounds[ph.tr.x_index[nearest]] * (1.0 - s0)
    if ph.tr.a_index is not None:
        b[ph.tr.a_index] = bounds[ph.tr.a_index[nearest]] * (1.0 - s0)
    nodes = nearest[::2] // 2
    b[ph.tr.u_index] = bounds[ph.tr.u_index[np.clip(nodes, 0, N)]] * (1.0 - s0)
    return out, b
