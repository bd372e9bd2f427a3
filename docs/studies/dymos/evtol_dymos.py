"""An independent Dymos model of the calm NY full mission (vertiport to vertiport), for issue 20 item 4.

Nothing is imported from evtol_wind_planner: the aircraft numbers are read from config/aircraft.yaml and the
physics is written again here (numpy, complex-step safe):

* point mass in the vertical plane of the route (calm air, a straight meridian: the lateral motion of our
  3-D model is zero by symmetry, measured |v_E| < 1e-22 m/s in our plan), states x (ground arc at sea
  level, m), h (m), v (horizontal airspeed, m/s), v_z (m/s), E (J); controls a = dv/dt, a_z = dv_z/dt;
  dx/dt = v R_E / (R_E + h) (our eqs. 3-4 at altitude h);
* rotor force F = m a + D v/|v| + m g e_up, D = f rho |v|^2 / 2, |v| = sqrt(v^2 + v_z^2 + floor^2),
  T = |F|, V sin(alpha) = F.v / T; induced velocity from the quartic of eq. 10 (Newton from the alpha = 0
  root, 10 steps); P = kappa T v_i + T V sin(alpha) + rho A (Omega R)^3 sigma C_d F_P / 8 (eq. 16 as printed);
* ISA density; VRS margin: 0.25 v_h + softplus(|v| - v_h, width 0.5) + v_z >= 0 (v_h the hover induced
  velocity at rho(h)); thrust tilt tan^2 <= tan^2(30 deg) outside the cruise; 0 <= P <= P_max.

Phases: vertical climb (0 -> 15.24 m), climbing transition (<= 240 s, to 487.68 m, ends at v = V_ref,
v_z = 0), cruise (v = V_ref, h fixed: a = a_z = 0), descent (<= 300 s, to 15.24 m over the pad, v = 0),
vertical descent (to 0 m, v_z = 0). The two 15 s hovers are fixed: 2 x 15 s x P_hover(rho(0)) added to the
objective as a constant. Limits as ours: |a| <= 1, |a_z| <= 1, |v_z| <= 5.08, |v| <= V_ref in the
transitions (speed=fixed cap), v_z >= 0 in the climb and <= 0 in the descent (monotone_altitude).

Run:  .venv-dymos/bin/python docs/studies/dymos/evtol_dymos.py --help
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np
import openmdao.api as om
import dymos as dm
import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", "..", ".."))

# -- the aircraft and the mission (our config files, read, not imported) ----------------------------------
AC = yaml.safe_load(open(os.path.join(ROOT, "config", "aircraft.yaml")))
M = AC["mass_kg"]
G0 = 9.80665
N_ROTOR = AC["rotor_count"]
A_ROTOR = AC["rotor_disk_area_m2"]
F_DRAG = AC["drag_area_m2"]
KAPPA = AC["induced_power_factor"]
TIP = AC["rotor_speed_radps"] * AC["rotor_radius_m"]
PROFILE_COEF = A_ROTOR * TIP ** 3 * AC["solidity"] * AC["mean_blade_drag_coefficient"] * AC["profile_power_factor"] / 8
P_MAX = AC["max_power_W"]
V_REF = AC["cruise_airspeed_mps"]
H_CRUISE = AC["cruise_altitude_m"]
R_E = 6371008.8
LAT_O, LAT_D = 40.703869, 40.203523          # the NY route of issue 20 (same longitude: due south)
L_ROUTE = R_E * math.radians(LAT_O - LAT_D)  # ground arc at sea level (m)
H_VC = 15.24
FLOOR = 0.01
TAN_MAX = math.tan(0.5236)
VRS_VH, VRS_CLEAR_VH, VRS_SLOPE, VRS_SMOOTH = 0.25, 1.0, 1.0, 0.5
VZ_MAX = 5.08
HOVER_S = 15.0
NEWTON = 10


def density(h):
    T = 288.15 - 0.0065 * h
    e = G0 / (287.05287 * 0.0065)
    return 101325.0 * (T / 288.15) ** e / (287.05287 * T)


def power(v, vz, a, az, h, newton=NEWTON):
    """(P W, T N, Fx, Fz, v_i) of the point mass (module docstring); numpy, complex-step safe."""
    rho = density(h)
    V = np.sqrt(v * v + vz * vz + FLOOR ** 2)
    dv = F_DRAG * 0.5 * rho * V
    Fx = dv * v + M * a
    Fz = dv * vz + M * (G0 + az)
    T = np.sqrt(Fx * Fx + Fz * Fz)
    vsa = (Fx * v + Fz * vz) / T                       # V sin(alpha)
    vh = np.sqrt(T / (N_ROTOR * 2.0 * rho * A_ROTOR))
    mu, ms = V / vh, vsa / vh
    w = np.sqrt(2.0 / (mu * mu + np.sqrt(mu ** 4 + 4.0)))
    for _ in range(newton):
        g = w ** 4 + 2 * ms * w ** 3 + mu * mu * w * w - 1.0
        dg = 4 * w ** 3 + 6 * ms * w * w + 2 * mu * mu * w
        w = w - g / dg
    vi = w * vh
    P = KAPPA * T * vi + T * vsa + rho * PROFILE_COEF
    return P, T, Fx, Fz, vi


def vrs_margin(v, vz, h):
    rho = density(h)
    vh = np.sqrt(M * G0 / (N_ROTOR * 2.0 * rho * A_ROTOR))
    Vh = np.sqrt(v * v + FLOOR ** 2)
    x = (Vh - VRS_CLEAR_VH * vh) / VRS_SMOOTH
    return VRS_VH * vh + VRS_SLOPE * VRS_SMOOTH * np.log(1 + np.exp(x)) + vz


P_HOVER = float(power(0.0, 0.0, 0.0, 0.0, 0.0)[0])


class PointMassODE(om.ExplicitComponent):
    def initialize(self):
        self.options.declare("num_nodes", types=int)

    def setup(self):
        nn = self.options["num_nodes"]
        for name, units in (("h", "m"), ("v", "m/s"), ("vz", "m/s"), ("a", "m/s**2"), ("az", "m/s**2")):
            self.add_input(name, np.zeros(nn), units=units)
        for name, units in (("xdot", "m/s"), ("hdot", "m/s"), ("vdot", "m/s**2"), ("vzdot", "m/s**2"),
                            ("P", "W"), ("P_frac", None), ("tilt2", None), ("vrs", "m/s"), ("T", "N")):
            self.add_output(name, np.zeros(nn), units=units)
        self.declare_coloring(wrt="*", method="cs", show_summary=False)

    def compute(self, inputs, outputs):
        h, v, vz, a, az = (inputs[k] for k in ("h", "v", "vz", "a", "az"))
        P, T, Fx, Fz, _ = power(v, vz, a, az, h)
        outputs["xdot"] = v * R_E / (R_E + h)
        outputs["hdot"] = vz
        outputs["vdot"] = a
        outputs["vzdot"] = az
        outputs["P"] = P
        outputs["P_frac"] = P / P_MAX
        outputs["tilt2"] = Fx * Fx / (Fz * Fz) / TAN_MAX ** 2
        outputs["vrs"] = vrs_margin(v, vz, h)
        outputs["T"] = T


PHASES = ("vclimb", "trans", "cruise", "desc", "vdesc")


def build(seg, order=3, cap=True, monotone=True, az_limit=1.0, tilt=True, a_limit=1.0, rate_continuity=False,
          trans_max=240.0, desc_max=300.0, transcription="gl", optimizer="ipopt", cruise_seg=2, allnodes=False):
    """seg: dict phase -> segments. Returns (problem, trajectory, phases)."""
    p = om.Problem(reports=False)
    traj = dm.Trajectory()
    phases = {}
    for name in PHASES:
        tx = (dm.GaussLobatto if transcription == "gl" else dm.Radau)(
            num_segments=seg.get(name, cruise_seg), order=order, compressed=True)
        ph = dm.Phase(ode_class=PointMassODE, transcription=tx)
        vertical, cruise = name in ("vclimb", "vdesc"), name == "cruise"
        dur_hi = {"trans": trans_max, "desc": desc_max}.get(name, 1800.0)
        ph.set_time_options(fix_initial=(name == "vclimb"), duration_bounds=(2.0, dur_hi) if not cruise else (10, 5000),
                            duration_ref=100.0 if not vertical else 10.0, units="s")
        vlim = V_REF if (cap and name in ("trans", "desc")) else 95.0
        vz_lo = {"vclimb": 0.0, "trans": 0.0 if monotone else -VZ_MAX}.get(name, -VZ_MAX)
        vz_hi = {"vdesc": 0.0, "desc": 0.0 if monotone else VZ_MAX}.get(name, VZ_MAX)
        h_lo, h_hi = {"vclimb": (0.0, H_VC), "vdesc": (0.0, H_VC), "cruise": (None, None)}.get(name, (H_VC, H_CRUISE))
        ph.add_state("x", rate_source="xdot", units="m", ref=1e4, defect_ref=1e3,
                     fix_initial=name in ("vclimb", "vdesc"), lower=-1e3, upper=L_ROUTE + 1e3)
        ph.add_state("h", rate_source="hdot", units="m", ref=100.0, defect_ref=10.0, lower=h_lo, upper=h_hi,
                     fix_initial=name in ("vclimb", "cruise", "vdesc"), fix_final=name in ("vclimb", "vdesc"))
        ph.add_state("v", rate_source="vdot", units="m/s", ref=10.0, defect_ref=1.0, lower=-vlim, upper=vlim,
                     fix_initial=name in ("vclimb", "cruise", "vdesc"))
        ph.add_state("vz", rate_source="vzdot", units="m/s", ref=1.0, defect_ref=1.0, lower=vz_lo, upper=vz_hi,
                     fix_initial=name in ("vclimb", "cruise"), fix_final=name == "vdesc")
        ph.add_state("E", rate_source="P", units="J", ref=1e7, defect_ref=1e6, fix_initial=name == "vclimb")
        free_a = not (vertical or cruise)
        ph.add_control("a", units="m/s**2", opt=free_a, lower=-a_limit if free_a else None,
                       upper=a_limit if free_a else None, ref=1.0, continuity=True, rate_continuity=rate_continuity)
        ph.add_control("az", units="m/s**2", opt=not cruise, lower=-az_limit if not cruise else None,
                       upper=az_limit if not cruise else None, ref=1.0, continuity=True,
                       rate_continuity=rate_continuity)
        if not cruise:
            ph.add_path_constraint("P_frac", lower=0.0, upper=1.0)
            ph.add_path_constraint("vrs", lower=0.0, ref=5.0)
            if tilt:
                ph.add_path_constraint("tilt2", upper=1.0)
        if allnodes and not cruise:
            # the state bounds above hold at the state-discretisation nodes only (Gauss-Lobatto: the segment
            # ends); ours bounds every sample (nodes and midpoints are NLP variables). Path rows on the
            # collocation points too make them match.
            ph.add_path_constraint("vz", lower=vz_lo, upper=vz_hi, ref=1.0)
            ph.add_path_constraint("h", lower=h_lo, upper=h_hi, ref=100.0)
            if name in ("trans", "desc"):
                ph.add_path_constraint("v", lower=-vlim, upper=vlim, ref=10.0)
        if name == "desc":
            ph.add_boundary_constraint("x", loc="final", equals=L_ROUTE, ref=1e4)
            ph.add_boundary_constraint("h", loc="final", equals=H_VC, ref=100.0)
            ph.add_boundary_constraint("v", loc="final", equals=0.0, ref=10.0)
        ph.add_timeseries_output(["P", "T", "vrs", "tilt2"])
        traj.add_phase(name, ph)
        phases[name] = ph
    traj.link_phases(list(PHASES), vars=["*"])
    p.model.add_subsystem("traj", traj)
    p.model.add_subsystem("obj", om.ExecComp(f"E_total = E_final + {2 * HOVER_S * P_HOVER!r}",
                                             E_total={"units": "J"}, E_final={"units": "J"}))
    p.model.connect("traj.vdesc.timeseries.E", "obj.E_final", src_indices=[-1])
    p.model.add_objective("obj.E_total", ref=1e8)
    if optimizer == "ipopt":
        sys.path.insert(0, HERE)
        from ipopt_driver import CyIpoptDriver
        p.driver = CyIpoptDriver()
    else:
        p.driver = om.ScipyOptimizeDriver(optimizer="SLSQP", maxiter=1000, tol=1e-9, disp=False)
    p.driver.declare_coloring(show_summary=False, show_sparsity=False)
    p.setup(force_alloc_complex=True)
    for name in PHASES:
        phases[name].set_val("controls:a", 0.0) if name in ("vclimb", "vdesc", "cruise") else None
        if name == "cruise":
            phases[name].set_val("controls:az", 0.0)
    return p, traj, phases


def guess_naive(p, phases):
    """A kinematic guess (not ours): climb 5 s, 240 s accelerate-and-climb, cruise, 300 s descent, 8 s down."""
    t_tr, t_de = 230.0, 290.0
    d_acc = 0.5 * V_REF * 100.0 + V_REF * (t_tr - 100.0)      # accelerate over 100 s, then V_REF
    d_dec = V_REF * (t_de - 100.0) + 0.5 * V_REF * 100.0
    t_cr = (L_ROUTE - d_acc - d_dec) / V_REF
    plan = {"vclimb": (0.0, 6.0, [0, 0], [0, H_VC], [0, 0], [0, 3.0]),
            "trans": (6.0, t_tr, [0, d_acc], [H_VC, H_CRUISE], [0, V_REF], [3.0, 0.0]),
            "cruise": (6.0 + t_tr, t_cr, [d_acc, L_ROUTE - d_dec], [H_CRUISE] * 2, [V_REF] * 2, [0, 0]),
            "desc": (6.0 + t_tr + t_cr, t_de, [L_ROUTE - d_dec, L_ROUTE], [H_CRUISE, H_VC], [V_REF, 0], [-1.5, -1.5]),
            "vdesc": (6.0 + t_tr + t_cr + t_de, 9.0, [L_ROUTE] * 2, [H_VC, 0], [0, 0], [-1.7, 0])}
    e0 = 0.0
    for name, (t0, dur, x, h, v, vz) in plan.items():
        ph = phases[name]
        ph.set_time_val(initial=t0, duration=dur)
        ph.set_state_val("x", x)
        ph.set_state_val("h", h)
        ph.set_state_val("v", v)
        ph.set_state_val("vz", vz)
        e1 = e0 + dur * (400e3 if name in ("vclimb", "vdesc") else 200e3)
        ph.set_state_val("E", [e0, e1])
        e0 = e1
        if name in ("trans", "desc"):
            ph.set_control_val("a", [0.0, 0.0])
            ph.set_control_val("az", [0.0, 0.0])


def guess_from_ours(p, phases, npz):
    """Our planner's solution (ours.py --dump) interpolated onto the Dymos nodes."""
    d = np.load(npz)
    ours_k = {"vclimb": 1, "trans": 2, "cruise": 3, "desc": 4, "vdesc": 5}
    t_base = float(d["1_t"][0])
    e0 = 0.0
    R = R_E
    lat0 = math.radians(LAT_O)
    for name, k in ours_k.items():
        t = d[f"{k}_t"]
        s = (t - t[0]) / (t[-1] - t[0])
        ph = phases[name]
        ph.set_time_val(initial=t[0] - t_base, duration=t[-1] - t[0])
        x = (lat0 - d[f"{k}_lat"]) * R
        P = d[f"{k}_p_induced"] + d[f"{k}_p_parasite"] + d[f"{k}_p_profile"]
        E = e0 + np.concatenate([[0.0], np.cumsum(0.5 * (P[1:] + P[:-1]) * np.diff(t))])
        e0 = E[-1]
        for st, vals in (("x", x), ("h", d[f"{k}_h"]), ("v", -d[f"{k}_van"]), ("vz", d[f"{k}_vz"]), ("E", E)):
            ph.set_state_val(st, vals, time_vals=s)
        if name in ("trans", "desc"):
            ph.set_control_val("a", -d[f"{k}_an"], time_vals=s)
        if name != "cruise":
            ph.set_control_val("az", d[f"{k}_az"], time_vals=s)


def count_dvs(p):
    return int(sum(m["size"] for m in p.driver._designvars.values()))


def report(p, phases):
    out = {"energy_MJ": float(p.get_val("obj.E_total")[0]) / 1e6, "hovers_MJ": 2 * HOVER_S * P_HOVER / 1e6,
           "phases": {}}
    for name, ph in phases.items():
        t = ph.get_val("timeseries.time")
        E = ph.get_val("timeseries.E")
        out["phases"][name] = [round(float(E[-1, 0] - E[0, 0]) / 1e6, 6), round(float(t[-1, 0] - t[0, 0]), 4)]
    return out


def timeseries(phases):
    ts = {}
    for name, ph in phases.items():
        for k in ("time", "x", "h", "v", "vz", "E", "a", "az", "P", "T"):
            ts[f"{name}_{k}"] = np.asarray(ph.get_val(f"timeseries.{k}")).ravel()
        ts[f"{name}_nseg"] = np.array(ph.options["transcription"].grid_data.num_segments)
        ts[f"{name}_order"] = np.array(ph.options["transcription"].options["order"])
    return ts


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seg", default="4,12,2,12,4", help="segments vclimb,trans,cruise,desc,vdesc")
    ap.add_argument("--order", type=int, default=3)
    ap.add_argument("--transcription", default="gl", choices=("gl", "radau"))
    ap.add_argument("--optimizer", default="ipopt", choices=("ipopt", "slsqp"))
    ap.add_argument("--guess", default="naive", help="naive | path of ours.py --dump npz")
    ap.add_argument("--nocap", action="store_true")
    ap.add_argument("--nomono", action="store_true")
    ap.add_argument("--noaz", action="store_true", help="|a_z| <= 10 instead of 1")
    ap.add_argument("--notilt", action="store_true")
    ap.add_argument("--rate-continuity", action="store_true")
    ap.add_argument("--allnodes", action="store_true", help="state bounds as path rows at every node")
    ap.add_argument("--save", default=None, help="write the timeseries npz here")
    ap.add_argument("--label", default="")
    a = ap.parse_args(argv)
    seg = dict(zip(PHASES, (int(s) for s in a.seg.split(","))))
    t0 = time.perf_counter()
    p, traj, phases = build(seg, a.order, cap=not a.nocap, monotone=not a.nomono, az_limit=10.0 if a.noaz else 1.0,
                            tilt=not a.notilt, rate_continuity=a.rate_continuity, transcription=a.transcription,
                            optimizer=a.optimizer, cruise_seg=seg["cruise"],
                            allnodes=a.allnodes)
    (guess_naive if a.guess == "naive" else lambda p, ph: guess_from_ours(p, ph, a.guess))(p, phases)
    t1 = time.perf_counter()
    failed = p.run_driver()
    t2 = time.perf_counter()
    r = report(p, phases)
    r.update({"label": a.label, "seg": a.seg, "order": a.order, "transcription": a.transcription,
              "optimizer": a.optimizer, "guess": "naive" if a.guess == "naive" else "ours", "n_dv": count_dvs(p),
              "success": not failed, "build_s": round(t1 - t0, 2), "solve_s": round(t2 - t1, 2),
              "flags": [f for f in ("nocap", "nomono", "noaz", "notilt", "rate_continuity", "allnodes") if getattr(a, f)]})
    info = getattr(p.driver, "info", None)
    if info is not None:
        r["ipopt_status"] = int(info["status"])
        r["iterations"] = int(getattr(p.driver, "info_iter", -1))
        r["ipopt_msg"] = info["status_msg"].decode() if isinstance(info["status_msg"], bytes) else str(info["status_msg"])
    else:
        r["slsqp_msg"] = str(getattr(p.driver.result, "message", ""))
    if a.save:
        np.savez(a.save, **timeseries(phases), energy_J=r["energy_MJ"] * 1e6)
    print(json.dumps(r), flush=True)
    return r


if __name__ == "__main__":
    main()
