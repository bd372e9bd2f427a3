"""Independent re-simulation of every plan.

The optimised controls T(t), theta(t), phi(t) - reported at the collocation samples - are interpolated
by the polynomial through each interval's samples (quadratic for Hermite-Simpson: node, midpoint, node)
and the *full* equations of motion, eqs. 1-4 with the airspeed a state (not
the quasi-steady elimination the NLP uses), are integrated by CVODES (BDF/Adams with adaptive steps,
tight tolerances) together with the energy int P dt. Nothing of the collocation (its defects, its
quadrature, its scaling) is reused; only the wind expression and the power model are shared, being the
model itself. The check reports the miss distance at the destination and the relative energy difference.

The integrator is built once per (sample grid, wind structure) and takes the controls, end time and wind
as parameters; for analytic (linear/uniform) winds the right-hand side is a plain SX expression, so a
check costs a few milliseconds. A gridded field is flown as the block of its own spline where the plan
goes (:func:`~evtol_wind_planner.wind_window.grid_crop`: the same field, exactly, in pure SX), never as the
window the optimizer saw.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import geodesy
from .atmosphere import density_kgpm3
from .config import Config
from .power import CASADI, drag_N, level_flight_sin_alpha, power_terms, wind_rate_along_across
from .wind import WindField


@dataclass(frozen=True)
class ResimResult:
    miss_m: float
    energy_J: float
    energy_rel: float          # (resim - plan) / plan
    final_airspeed_mps: float
    final_lat: float
    final_lon: float
    # the re-simulated track at the integrator's output times (start included): the airspace check's input
    track_t_s: np.ndarray | None = None
    track_lat_rad: np.ndarray | None = None
    track_lon_rad: np.ndarray | None = None


def piecewise_lagrange(s, values, sample_s, groups):
    """The piecewise polynomial (in s) through ``values`` at ``sample_s``, one polynomial per group."""
    out = 0
    last = len(groups) - 1
    for i, g in enumerate(groups):
        nodes = sample_s[g]
        poly = 0
        for j, sj in enumerate(nodes):
            basis = 1
            for r, sr in enumerate(nodes):
                if r != j:
                    basis = basis * (s - sr) / (sj - sr)
            poly = poly + values[int(g[j])] * basis
        # the first and last pieces extend beyond [0, 1] (an adaptive integrator may probe there)
        lower = 1 if i == 0 else (s >= nodes[0])
        upper = 1 if i == last else (s < nodes[-1])
        out = out + lower * upper * poly
    return out


class Resimulator:
    def __init__(self, sample_s: np.ndarray, groups, wind_template: WindField, config: Config,
                 points_per_interval: int = 1):
        """``points_per_interval`` > 1 adds evenly spaced outputs inside every interval (a dense track for
        the airspace check); with the default 1 the outputs are the interval edges only."""
        self.config = config
        ac = config.aircraft
        self.sample_s = np.asarray(sample_s, float)
        n = self.sample_s.size
        rho = density_kgpm3(ac.cruise_altitude_m)
        R = geodesy.EARTH_RADIUS_M + ac.cruise_altitude_m
        n_wind = len(wind_template.parameter_vector())
        # a GridWind's full spline is an MX function; analytic fields and the pure-SX grid crops
        # (:func:`~evtol_wind_planner.wind_window.grid_crop`, the original field where the path goes) are SX
        sym = ca.MX if wind_template.kind == "grid" else ca.SX
        y = sym.sym("y", 5)             # lat, lon (rad), V (m/s), psi (rad), E (MJ)
        s = sym.sym("s")                # normalised time (the integrator's own time variable)
        p = sym.sym("p", 3 * n + 2 + n_wind)
        T = piecewise_lagrange(s, p[0:n], self.sample_s, groups)
        theta = piecewise_lagrange(s, p[n:2 * n], self.sample_s, groups)
        phi = piecewise_lagrange(s, p[2 * n:3 * n], self.sample_s, groups)
        t0, tf = p[3 * n], p[3 * n + 1]
        pw = p[3 * n + 2:]
        lat, lon, V, psi = y[0], y[1], y[2], y[3]
        t = t0 + tf * s
        wind = wind_template.function(lat, lon, t, pw)
        wn, we = wind[0], wind[1]
        lat_dot = (V * ca.cos(psi) + wn) / R                    # eq. 3
        lon_dot = (V * ca.sin(psi) + we) / (R * ca.cos(lat))    # eq. 4
        along = across = 0.0
        if config.planner.model.include_wind_rate_terms:
            rates = ca.vertcat(lat_dot, lon_dot, 1.0)
            dwn, dwe = ca.dot(wind[2:5], rates), ca.dot(wind[5:8], rates)
            along, across = wind_rate_along_across(dwn, dwe, psi, CASADI)
        m = ac.mass_kg
        V_dot = (T * ca.cos(phi) * ca.sin(theta) - drag_N(V, rho, ac)) / m - along    # eq. 1
        psi_dot = (T * ca.sin(phi) / m + across) / V                                # eq. 2
        P = power_terms(V, T, level_flight_sin_alpha(theta, phi, CASADI), rho, ac, CASADI).total_W  # eq. 16
        ode = tf * ca.vertcat(lat_dot, lon_dot, V_dot, psi_dot, P / 1e6)
        rtol, atol = config.planner.checks.resim_rtol, config.planner.checks.resim_atol
        dae = {"x": y, "t": s, "p": p, "ode": ode}
        # stop at every interval edge: the interpolated controls have kinks there, and stepping across
        # them costs CVODES many rejected steps
        edges = [float(self.sample_s[g[-1]]) for g in groups]
        starts = [float(self.sample_s[g[0]]) for g in groups]
        k = int(points_per_interval)
        grid = [a + (b - a) * j / k for a, b in zip(starts, edges) for j in range(1, k + 1)]
        self.grid_s = np.concatenate([[0.0], grid])
        self.integrator = ca.integrator("resim", "cvodes", dae, 0.0, grid,
                                        {"reltol": rtol, "abstol": atol, "max_num_steps": 100000,
                                         # the cruise dynamics are not stiff (slowest mode: airspeed,
                                         # ~35 s): Adams with fixed-point iteration, no Newton/Jacobian
                                         "linear_multistep_method": "adams",
                                         "nonlinear_solver_iteration": "functional"})
        self.R = R

    def run(self, thrust_N, pitch_rad, roll_rad, t0_s, duration_s, lat0, lon0, V0, psi0,
            wind: WindField, dest_lat, dest_lon, energy_plan_J) -> ResimResult:
        p = np.concatenate([thrust_N, pitch_rad, roll_rad, [t0_s, duration_s], wind.parameter_vector()])
        out = self.integrator(x0=[lat0, lon0, V0, psi0, 0.0], p=p)
        ys = np.asarray(out["xf"])
        yf = ys[:, -1]
        miss = float(geodesy.distance_m(yf[0], yf[1], dest_lat, dest_lon, self.config.aircraft.cruise_altitude_m))
        e = yf[4] * 1e6
        return ResimResult(miss_m=miss, energy_J=float(e), energy_rel=float((e - energy_plan_J) / energy_plan_J),
                           final_airspeed_mps=float(yf[2]), final_lat=float(yf[0]), final_lon=float(yf[1]),
                           track_t_s=t0_s + duration_s * self.grid_s,
                           track_lat_rad=np.concatenate([[lat0], ys[0]]),
                           track_lon_rad=np.concatenate([[lon0], ys[1]]))
