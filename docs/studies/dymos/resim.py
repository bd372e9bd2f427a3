"""Re-simulate a plan's rotor-force history with scipy (independent of the collocation of both optimizers).

The rotor force F = m a + D v/|v| + m g e_up is rebuilt at every sample of the plan, interpolated by the
quadratic through each interval's three samples (Dymos Gauss-Lobatto order 3: start, collocation point, end;
ours, Hermite-Simpson: node, midpoint, node) and Newton's law m dv/dt = F - D v/|v| - m g e_up is integrated by
DOP853 (rtol 1e-11) with the position, altitude and energy int P(F, v) dt, phase after phase from the
origin pad. Reported: the miss at the destination pad (2-D: along-track and altitude, m) and the energy.

    .venv-dymos/bin/python docs/studies/dymos/resim.py dymos RUN.npz     # evtol_dymos.py --save
    .venv-dymos/bin/python docs/studies/dymos/resim.py ours OURS.npz     # ours.py --dump
"""
from __future__ import annotations

import json
import math
import os
import sys

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import evtol_dymos as e  # noqa: E402


def power_from_force(Fx, Fz, v, vz, h, newton=30):
    rho = e.density(h)
    V = math.sqrt(v * v + vz * vz + e.FLOOR ** 2)
    T = math.hypot(Fx, Fz)
    vsa = (Fx * v + Fz * vz) / T
    vh = math.sqrt(T / (e.N_ROTOR * 2 * rho * e.A_ROTOR))
    mu, ms = V / vh, vsa / vh
    w = math.sqrt(2 / (mu * mu + math.sqrt(mu ** 4 + 4)))
    for _ in range(newton):
        g = w ** 4 + 2 * ms * w ** 3 + mu * mu * w * w - 1
        w -= g / (4 * w ** 3 + 6 * ms * w * w + 2 * mu * mu * w)
    return e.KAPPA * T * w * vh + T * vsa + rho * e.PROFILE_COEF


def force(v, vz, a, az, h):
    rho = e.density(h)
    V = np.sqrt(v * v + vz * vz + e.FLOOR ** 2)
    dv = e.F_DRAG * 0.5 * rho * V
    return dv * v + e.M * a, dv * vz + e.M * (e.G0 + az)


def rhs(t, y, fx_poly, fz_poly):
    x, h, v, vz, E = y
    Fx, Fz = fx_poly(t), fz_poly(t)
    rho = e.density(h)
    V = math.sqrt(v * v + vz * vz + e.FLOOR ** 2)
    dv = e.F_DRAG * 0.5 * rho * V
    return [v * e.R_E / (e.R_E + h), vz, (Fx - dv * v) / e.M, (Fz - dv * vz) / e.M - e.G0,
            power_from_force(Fx, Fz, v, vz, h)]


# the limits the plans must keep between their samples too (monotone_altitude on): (vz_lo, vz_hi, h_lo)
LIMITS = {"vclimb": (0.0, e.VZ_MAX, -1e-3), "trans": (0.0, e.VZ_MAX, e.H_VC), "cruise": (-e.VZ_MAX, e.VZ_MAX, 0.0),
          "desc": (-e.VZ_MAX, 0.0, e.H_VC), "vdesc": (-e.VZ_MAX, 0.0, -1e-3)}


def fly(phases, y0, excess=None):
    """phases: list of (t (n,), Fx (n,), Fz (n,), groups [(i0, i1, i2), ...]); returns the final state.
    ``excess``: a dict filled with each phase's worst excursion beyond LIMITS on the flown path (m/s, m)."""
    y = np.asarray(y0, float)
    for (t, Fx, Fz, groups), name in zip(phases, e.PHASES):
        vz_lo, vz_hi, h_lo = LIMITS[name]
        worst = [0.0, 0.0, 0.0]
        for g in groups:
            tt = t[list(g)]
            if tt[-1] - tt[0] <= 0:
                continue
            cx = np.polyfit(tt - tt[0], Fx[list(g)], 2)
            cz = np.polyfit(tt - tt[0], Fz[list(g)], 2)
            sol = solve_ivp(rhs, (0.0, tt[-1] - tt[0]), y, method="DOP853", rtol=1e-11, atol=1e-9,
                            args=(lambda s, c=cx: np.polyval(c, s), lambda s, c=cz: np.polyval(c, s)),
                            dense_output=True)
            Y = sol.sol(np.linspace(0.0, tt[-1] - tt[0], 21))
            worst = [max(worst[0], float(np.max(Y[3] - vz_hi))), max(worst[1], float(np.max(vz_lo - Y[3]))),
                     max(worst[2], float(np.max(h_lo - Y[1])))]
            y = sol.y[:, -1]
        if excess is not None:
            excess[name] = [round(w, 4) for w in worst]
    return y


def dymos_phases(d):
    out = []
    for name in e.PHASES:
        t = d[f"{name}_time"]
        Fx, Fz = force(d[f"{name}_v"], d[f"{name}_vz"], d[f"{name}_a"], d[f"{name}_az"], d[f"{name}_h"])
        nseg, order = int(np.ravel(d[f"{name}_nseg"])[0]), int(np.ravel(d[f"{name}_order"])[0])
        groups = [tuple(range(i * order, (i + 1) * order)) for i in range(nseg)]
        out.append((t, Fx, Fz, groups))
    return out


def ours_phases(d):
    out = []
    for k in range(1, 6):
        t = d[f"{k}_t"]
        n = t.size
        groups = [(i, i + 1, i + 2) for i in range(0, n - 2, 2)]
        out.append((t, -d[f"{k}_Fn"], d[f"{k}_Fu"], groups))     # the route is due south: x along -north
    return out


def main(kind, path):
    d = np.load(path)
    if kind == "dymos":
        phases = dymos_phases(d)
        plan_J = float(d["energy_J"])
    else:
        phases = ours_phases(d)
        plan_J = float(sum(d[f"{k}_energy_J"] for k in range(7)))
    excess = {}
    yf = fly(phases, [0.0, 0.0, 0.0, 0.0, 0.0], excess)
    E = yf[4] + 2 * e.HOVER_S * e.P_HOVER
    r = {"kind": kind, "file": os.path.basename(path), "plan_MJ": plan_J / 1e6, "resim_MJ": E / 1e6,
         "energy_rel": (E - plan_J) / plan_J, "miss_along_m": yf[0] - e.L_ROUTE, "miss_h_m": yf[1],
         "final_v": yf[2], "final_vz": yf[3],
         "flown_excess_vz_over_max_vz_under_min_h_under_min": excess}
    print(json.dumps(r))
    return r


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
