"""The whole mission's initial guess (``profile: full``): a time-consistent kinematic flight of the seven phases
(or, in flight, of the rest from a state), laid out in :class:`~evtol_wind_planner.mission_ocp.MissionNlp`'s
decision vector. Not feasible - IPOPT repairs it - but on the right side of every pad and surface.
"""

from __future__ import annotations

import math

import numpy as np

from . import geodesy
from .mission_ocp import H_REF_M, NU, VZ_REF_MPS, MissionNlp
from .ocp import ACCEL_REF_MPS2
from .wind import WindField

__all__ = ["mission_guess"]


def mission_guess(nlp: MissionNlp, mission, h_o, h_d, h_cruise, V_ref, winds: list[WindField], path=None, start=None):
    """A time-consistent kinematic guess (not feasible; IPOPT repairs it), and each phase's t_ref.

    Over the pads the air velocity is minus the wind (the position held); the transitions blend it
    linearly into the cruise's air velocity (V_ref along the crabbed course) - a straight line in the
    air-velocity plane, never the 180 deg turn through zero airspeed a heading state would need.
    ``path``: (fractions -> (lat, lon) rad, length m) of a way around keep-out zones (the great circle:
    None); the cruise's air velocity then follows the path's local course. ``start``: in flight, the
    state as in :meth:`MissionNlp.bounds` - the first phase leaves it, blending into the cruise's air velocity."""
    fm, lim = nlp.config.planner.full_mission, nlp.config.planner.limits
    h_vc = fm.vertical_climb_height_m
    # the transitions accelerate over ~0.9 of their longest duration: the optimum usually sits at that bound
    # (240 s / 300 s on the calm KEWR route); on the paper's routes the slowest of 16 plans then took 84
    # iterations instead of 162 (at half the acceleration limit), the median unchanged (~46)
    a = min(0.5 * lim.max_acceleration_mps2, V_ref / (0.9 * fm.transition_max_s))
    route = mission.distance_m(h_cruise) if path is None else path[1]
    t_acc = V_ref / a
    d_acc = 0.5 * a * t_acc ** 2
    wn, we = winds[nlp.cruise].wind_mps(mission.origin_lat, mission.origin_lon, mission.departure_time_s)
    course = mission.initial_course_rad()
    w_along = float(wn) * math.cos(course) + float(we) * math.sin(course)
    vg = max(V_ref + w_along, 0.3 * V_ref)
    d_cruise = max(route - 2 * d_acc, 0.2 * route)
    vz_climb = min(fm.max_climb_rate_mps, (h_cruise - h_o - h_vc) / t_acc + 0.5)
    vz_desc = min(0.8 * fm.max_descent_rate_mps, max((h_cruise - h_d - h_vc) / t_acc, 0.5))
    t_dep = mission.departure_time_s
    pads = []
    for la, lo, wf in ((mission.origin_lat, mission.origin_lon, winds[0]),
                       (mission.destination_lat, mission.destination_lon, winds[-1])):
        if start is not None and wf is winds[0]:      # in flight: the state's air velocity, not a pad's
            pads.append(np.array(start[:2], float))
            continue
        pn, pe = (float(np.ravel(c)[0]) for c in wf.wind_mps(la, lo, t_dep))
        pads.append(np.array([-pn, -pe]))
    crab = -math.asin(max(-0.9, min(0.9, (-float(wn) * math.sin(course) + float(we) * math.cos(course)) / V_ref)))
    v_cruise = V_ref * np.array([math.cos(course + crab), math.sin(course + crab)])
    if path is None:
        where = lambda f: geodesy.intermediate_point(mission.origin_lat, mission.origin_lon,  # noqa: E731
                                                     mission.destination_lat, mission.destination_lon, f)
        v_along = lambda f: v_cruise + 0 * np.asarray(f)[:, None]  # noqa: E731
    else:
        where = path[0]

        def v_along(f):     # V_ref along the path's local course (a centred difference of its samples)
            f = np.asarray(f, float)
            a, b = where(np.clip(f - 1e-3, 0, 1)), where(np.clip(f + 1e-3, 0, 1))
            c = geodesy.initial_course_rad(a[0], a[1], b[0], b[1])
            return V_ref * np.column_stack([np.cos(c), np.sin(c)])
    pad_o, pad_d = pads
    v_top_of_descent = v_along([1 - d_acc / route])[0]
    plan = {  # (duration, s -> fraction of route, s -> air velocity (n, 2), s -> h, vz)
        "takeoff_hover": (fm.hover_min_s, lambda s: 0 * s, lambda s: pad_o + 0 * s[:, None],
                          lambda s: h_o + 0 * s, 0.0),
        "vertical_climb": (h_vc / 2.0, lambda s: 0 * s, lambda s: pad_o + 0 * s[:, None],
                           lambda s: h_o + h_vc * s, 2.0),
        "transition_climb": (min(max(t_acc, (h_cruise - h_o - h_vc) / vz_climb), fm.transition_max_s),
                             lambda s: d_acc * s ** 2 / route,
                             lambda s: pad_o + (v_along([d_acc / route])[0] - pad_o) * s[:, None],
                             lambda s: h_o + h_vc + (h_cruise - h_o - h_vc) * s, vz_climb),
        "cruise": (d_cruise / vg, lambda s: (d_acc + d_cruise * s) / route,
                   lambda s: v_along((d_acc + d_cruise * s) / route),
                   lambda s: h_cruise + 0 * s, 0.0),
        "descent": (min(max(t_acc, (h_cruise - h_d - h_vc) / vz_desc), fm.descent_max_s),
                    lambda s: (d_acc + d_cruise + d_acc * (1 - (1 - s) ** 2)) / route,
                    lambda s: v_top_of_descent + (pad_d - v_top_of_descent) * s[:, None],
                    lambda s: h_cruise - (h_cruise - h_d - h_vc) * s, -vz_desc),
        "vertical_descent": (h_vc / 1.0, lambda s: 1 + 0 * s, lambda s: pad_d + 0 * s[:, None],
                             lambda s: h_d + h_vc * (1 - s), -1.0),
        "landing_hover": (fm.hover_min_s, lambda s: 1 + 0 * s, lambda s: pad_d + 0 * s[:, None],
                          lambda s: h_d + 0 * s, 0.0),
    }
    if start is not None:
        plan.update(_from_state(nlp, plan, start, h_o, h_cruise, route, d_acc, d_cruise, vg, v_along))
    w0 = np.zeros(nlp.nw)
    t_refs = []
    for ph in nlp.phases:
        dur, frac, v_air, h, vz = plan[ph.name]
        s = ph.scheme.sample_s()
        f = np.clip(frac(s), 0, 1)
        lat, lon = where(f)
        xi_n, xi_e = mission.scale_position(lat, lon)
        va = v_air(s)
        X = np.column_stack([xi_n, xi_e, va / V_ref, np.asarray(h(s), float) / H_REF_M,
                             np.full(s.shape, vz) / VZ_REF_MPS])
        U = np.zeros((s.size, NU))
        if ph.name in ("transition_climb", "descent"):
            U[:, :2] = np.gradient(va, s * dur, axis=0) / ACCEL_REF_MPS2
        lw = np.zeros(ph.nw)
        lw[ph.tr.x_index] = X
        lw[ph.tr.u_index] = np.linalg.lstsq(ph.tr.u_samples, U, rcond=None)[0]
        lw[ph.tr.z_index] = 1.0
        if ph.tr.a_index is not None:     # eq. 10's root at the guess (full_mission.induced_velocity: implicit)
            lw[ph.tr.a_index[:, 0]] = ph.ocp.induced_ratio_guess(X, ph.tr.u_samples @ lw[ph.tr.u_index], V_ref)
        w0[ph.offset:ph.offset + ph.nw] = lw
        t_refs.append(dur)
    return w0, np.asarray(t_refs)

def _from_state(nlp: MissionNlp, plan, start, h0, h_cruise, route, d_acc, d_cruise, vg, v_along) -> dict:
    """The guess's first phase from a state in flight (:func:`mission_guess`): the transition from the state's
    height and air velocity to the cruise's, or the cruise from the state's air velocity."""
    fm = nlp.config.planner.full_mission
    v0 = np.array(start[:2], float)
    if nlp.names[0] == "transition_climb":
        T = min(max(abs(h_cruise - h0) / (0.8 * fm.max_climb_rate_mps), 30.0), fm.transition_max_s)
        v1 = v_along([d_acc / route])[0]
        d_tr = 0.5 * (np.hypot(*v0) + np.hypot(*v1)) * T
        d_cr = max(route - d_tr - d_acc, 0.2 * route)
        return {"transition_climb": (T, lambda s: d_tr * s / route, lambda s: v0 + (v1 - v0) * s[:, None],
                                     lambda s: h0 + (h_cruise - h0) * s, (h_cruise - h0) / T),
                "cruise": (d_cr / vg, lambda s: (d_tr + d_cr * s) / route,
                           lambda s: v_along((d_tr + d_cr * s) / route), lambda s: h_cruise + 0 * s, 0.0)}
    d_cr = max(route - d_acc, 0.2 * route)

    def v_cruise(s):       # from the state's air velocity into the cruise's over the first tenth
        blend = np.clip(np.asarray(s, float) / 0.1, 0.0, 1.0)[:, None]
        return v0 + (v_along((d_cr * s) / route) - v0) * blend
    return {"cruise": (d_cr / vg, lambda s: d_cr * s / route, v_cruise, lambda s: h0 + 0 * s, 0.0)}
