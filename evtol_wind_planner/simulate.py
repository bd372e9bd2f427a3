"""Independent re-simulation of every plan, and the one verdict on it (:func:`resim_verdict`).

Cruise (:class:`Resimulator`): the optimised controls T(t), theta(t), phi(t) - reported at the collocation
samples - are interpolated by the polynomial through each interval's samples (quadratic for Hermite-Simpson:
node, midpoint, node) and the *full* equations of motion, eqs. 1-4 with the airspeed a state (not the
quasi-steady elimination the NLP uses), are integrated by CVODES (BDF/Adams with adaptive steps, tight
tolerances) together with the energy int P dt. Nothing of the collocation (its defects, its quadrature, its
scaling) is reused; only the wind expression and the power model are shared, being the model itself.

Whole mission (:class:`MissionResimulator`): the rotor force (north, east, up) rebuilt from the reported T,
theta, phi and heading is interpolated per phase and Newton's law for the air-relative velocity in Cartesian
north/east/up components, m dv/dt = F - D - m g e_up (- m dW/dt with the wind-rate terms), is integrated by
CVODES with the positions and the energy, phase after phase.

The verdict: the miss at the destination (3-D at the destination pad for the whole mission) and the relative
energy difference against ``checks.max_resim_miss_fraction`` and ``checks.max_resim_energy_rel``.

The integrators are built once per (sample grid, wind structure) and take the controls, end time and wind
as parameters; for analytic (linear/uniform) winds the right-hand side is a plain SX expression, so a
check costs a few milliseconds. A gridded field is flown as the block of its own spline where the plan
goes (:func:`~evtol_wind_planner.wind_window.grid_crop`: the same field, exactly, in pure SX), never as the
window the optimizer saw.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import geodesy
from .atmosphere import STANDARD_GRAVITY_MPS2, density_expression, density_kgpm3
from .config import ChecksConfig, Config
from .height_blend import phase_wind, wind_block_size, wind_rate_mps2
from .power import (CASADI, FLIGHT_NEWTON_STEPS, drag_N, level_flight_sin_alpha, power_terms, trim_force_N,
                    wind_rate_along_across)
from .wind import GridWind, WindField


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


def resim_verdict(miss_m: float, energy_rel: float, route_m: float, checks: ChecksConfig,
                  where: str = "the destination") -> str:
    """Why a re-simulation rejects a plan ("" when it does not): a miss at ``where`` beyond
    ``checks.max_resim_miss_fraction`` of the route, or an energy beyond ``checks.max_resim_energy_rel`` (or
    either not finite). The one verdict of every profile."""
    tol_m = checks.max_resim_miss_fraction * route_m
    if not math.isfinite(miss_m) or miss_m > tol_m:
        return f"re-simulation misses {where} by {miss_m:.1f} m (tolerance {tol_m:.1f} m); plan rejected"
    if not math.isfinite(energy_rel) or abs(energy_rel) > checks.max_resim_energy_rel:
        return (f"re-simulation energy differs from the plan's by {100 * energy_rel:+.3f} % "
                f"(tolerance {100 * checks.max_resim_energy_rel:g} %); plan rejected")
    return ""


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
            along, across = wind_rate_along_across(*wind_rate_mps2(wind, lat_dot, lon_dot), psi, CASADI)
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


class MissionResimulator:
    """Independent 3-D re-simulation of a whole mission (the module docstring), one integrator per phase."""

    def __init__(self, nlp, wind_template: WindField, config: Config):
        """``nlp``: the :class:`~evtol_wind_planner.mission_ocp.MissionNlp` whose phases (meshes, blends) it flies."""
        self.config = config
        ac = config.aircraft
        sym = ca.MX if isinstance(wind_template, GridWind) else ca.SX    # MX for CasADi's bspline node
        self.integrators = []
        for ph in nlp.phases:
            ss = ph.scheme.sample_s()
            groups = ph.scheme.sample_groups()
            n = ss.size
            y = sym.sym("y", 7)      # lat, lon, h, v_N, v_E, v_up (air-relative), E (MJ)
            s = sym.sym("s")
            # the rotor force (north, east, up), interpolated per interval like the cruise's controls; run()
            # builds its samples from the reported thrust, pitch, roll and heading
            knots = ph.ocp.knots
            p = sym.sym("p", 3 * n + 2 + wind_block_size(wind_template, knots))
            Fn, Fe, fz = (piecewise_lagrange(s, p[i * n:(i + 1) * n], ss, groups) for i in range(3))
            t0, tf = p[3 * n], p[3 * n + 1]
            lat, lon, h, vn, ve, vu = y[0], y[1], y[2], y[3], y[4], y[5]
            wind, dw_dh = phase_wind(wind_template, knots, lat, lon, t0 + tf * s, h, p[3 * n + 2:])
            R = geodesy.EARTH_RADIUS_M + h
            lat_dot, lon_dot = (vn + wind[0]) / R, (ve + wind[1]) / (R * ca.cos(lat))
            dwn = dwe = 0.0
            if config.planner.model.include_wind_rate_terms:    # the air velocity changes by a - dW/dt
                dwn, dwe = wind_rate_mps2(wind, lat_dot, lon_dot, dw_dh, vu)
            rho = density_expression(h)
            T = ca.sqrt(Fn ** 2 + Fe ** 2 + fz ** 2)
            v = ca.sqrt(vn ** 2 + ve ** 2 + vu ** 2 + config.planner.full_mission.airspeed_floor_mps ** 2)
            d_over_v = ac.drag_area_m2 * 0.5 * rho * v
            m, g = ac.mass_kg, STANDARD_GRAVITY_MPS2
            Pw = power_terms(v, T, (Fn * vn + Fe * ve + fz * vu) / (T * v), rho, ac, CASADI,
                             FLIGHT_NEWTON_STEPS).total_W
            ode = tf * ca.vertcat(lat_dot, lon_dot, vu, (Fn - d_over_v * vn) / m - dwn, (Fe - d_over_v * ve) / m - dwe,
                                  (fz - d_over_v * vu) / m - g, Pw / 1e6)
            edges = [float(ss[gr[-1]]) for gr in groups]
            chk = config.planner.checks
            self.integrators.append(ca.integrator(
                "resim_" + ph.name, "cvodes", {"x": y, "t": s, "p": p, "ode": ode}, 0.0, edges,
                {"reltol": chk.resim_rtol, "abstol": chk.resim_atol, "max_num_steps": 100000}))

    def run(self, outs, winds, y0):
        y = np.asarray(y0, float)
        for k, o in enumerate(outs):
            F = trim_force_N(o["thrust"], o["pitch"], o["roll"], o["psi"])
            pp = np.concatenate([*F, [o["t0"], o["duration_s"]], winds[k].parameter_vector()])
            y = np.asarray(self.integrators[k](x0=y, p=pp)["xf"])[:, -1]
        return y
