"""Build the NLP once per structure, solve it many times.

:class:`NlpSolver` is the one IPOPT wrapper of the package: a CasADi ``nlpsol`` pair (cold and warm
options, :func:`ipopt_options`) for any NLP - the cruise's :class:`CollocationSolver` and the whole
mission's :class:`~evtol_wind_planner.mission_ocp.MissionNlp` both solve through it.

A :class:`CollocationSolver` owns one IPOPT instance (CasADi ``nlpsol`` on an expanded SX graph, exact
sparse first and second derivatives) for one :class:`~evtol_wind_planner.ocp.OcpSpec` and one mesh. Per
solve only numbers change: the parameter vector (end points, scales, wind coefficients or grid values),
the bounds and the initial guess (cold from the great circle, or warm from a previous solution with its
multipliers). :class:`SolverCache` keeps them by key, so a planner process builds each NLP once.

IPOPT's return status is mapped onto the package's status codes (:data:`IPOPT_STATUS`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .config import Config
from .ocp import CruiseOcp, OcpSpec
from .transcription import Transcribed, make_scheme

IPOPT_STATUS = {
    "Solve_Succeeded": "OK",
    "Solved_To_Acceptable_Level": "OK",
    "Infeasible_Problem_Detected": "INFEASIBLE",
    "Maximum_Iterations_Exceeded": "MAX_ITERATIONS",
    "Maximum_CpuTime_Exceeded": "TIMEOUT",
    "Maximum_WallTime_Exceeded": "TIMEOUT",
}

Z_BOUNDS = (0.05, 20.0)  # t_f / t_ref; t_ref is the baseline's duration, so the optimum is near 1


@dataclass
class RawSolution:
    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    objective: float
    status: str            # one of the package's status codes
    ipopt_status: str
    iterations: int
    solve_time_s: float
    p: np.ndarray


def ipopt_options(config: Config, max_wall_time_s: float | None = None, *, mu_strategy: str | None = None,
                  max_iter: int | None = None, mu_init: float | None = None,
                  extra: dict | None = None) -> tuple[dict, dict]:
    """(cold, warm) ``nlpsol`` options from ``config.planner.ipopt``: ``mu_strategy`` and ``max_iter`` replace
    the configured ones for a cold start, ``mu_init`` IPOPT's initial barrier parameter of a cold start (None:
    IPOPT's 0.1), ``extra`` adds IPOPT options to both. A warm start (primal and
    dual, from a solution of the same NLP) starts the barrier at 1e-6 and uses the configured
    ``ipopt.mu_strategy``; ``max_wall_time_s`` (a request's limit) reaches both."""
    ip = config.planner.ipopt
    cold = {
        "expand": True,
        "print_time": False,
        "error_on_fail": False,
        "calc_lam_p": False,  # parameter multipliers: never used, one more derivative evaluation a solve
        "ipopt": {
            "tol": ip.tol,
            "acceptable_tol": ip.acceptable_tol,
            "acceptable_constr_viol_tol": ip.acceptable_constr_viol_tol,
            "max_iter": ip.max_iter if max_iter is None else int(max_iter),
            "mu_strategy": ip.mu_strategy if mu_strategy is None else mu_strategy,
            "print_level": ip.print_level,
            "linear_solver": ip.linear_solver,
            "sb": "yes",
            **(extra or {}),
        },
    }
    if mu_init is not None:
        cold["ipopt"]["mu_init"] = float(mu_init)
    if max_wall_time_s is not None:      # the request's solve-time limit (a timeout is reported, not hidden)
        cold["ipopt"]["max_wall_time"] = float(max_wall_time_s)
    warm = {**cold, "ipopt": {**cold["ipopt"], "warm_start_init_point": "yes", "warm_start_bound_push": 1e-9,
                              "warm_start_mult_bound_push": 1e-9, "mu_init": 1e-6, "mu_strategy": ip.mu_strategy}}
    return cold, warm


#: nlpsol's options for the derivatives it would otherwise generate, and the names it gives the ones it did
DERIVATIVES = {"grad_f": "nlp_grad_f", "jac_g": "nlp_jac_g", "hess_lag": "nlp_hess_l"}


class NlpSolver:
    """IPOPT on one NLP (``{"x", "p", "f", "g"}`` SX expressions), built once, cold and warm."""

    def __init__(self, name: str, nlp: dict, options: tuple[dict, dict]):
        cold, self._warm_options = options
        self._name, self._nlp = name, nlp
        self.nlpsol = ca.nlpsol(name, "ipopt", nlp, cold)
        self._nlpsol_warm = None

    @property
    def nlpsol_warm(self):
        """The warm-start solver, built on its first use from the cold one's gradient, Jacobian and Hessian
        (CasADi's options grad_f / jac_g / hess_lag): the same functions, without deriving them again.
        Deriving them is most of an NLP's build: for the full mission 1.9-2.6 s of each solver's (measured),
        0.27 s with them shared - a first plan (cold) builds one solver, not two."""
        if self._nlpsol_warm is None:
            derived = {key: self.nlpsol.get_function(f) for key, f in DERIVATIVES.items()}
            self._nlpsol_warm = ca.nlpsol(self._name + "_warm", "ipopt", self._nlp, {**self._warm_options, **derived})
        return self._nlpsol_warm

    def solve(self, p, w0, lbx, ubx, lbg, ubg, lam_x0=None, lam_g0=None) -> "RawSolution":
        """One solve: warm (primal and dual) when both multipliers are given, else cold from ``w0``."""
        args = dict(x0=w0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        solver = self.nlpsol
        if lam_x0 is not None and lam_g0 is not None:
            args.update(lam_x0=lam_x0, lam_g0=lam_g0)
            solver = self.nlpsol_warm
        t = time.perf_counter()
        sol = solver(**args)
        dt = time.perf_counter() - t
        st = solver.stats()
        ipopt_status = st.get("return_status", "unknown")
        return RawSolution(w=np.asarray(sol["x"]).ravel(), lam_x=np.asarray(sol["lam_x"]).ravel(),
                           lam_g=np.asarray(sol["lam_g"]).ravel(), objective=float(sol["f"]),
                           status=IPOPT_STATUS.get(ipopt_status, "SOLVER_ERROR"), ipopt_status=ipopt_status,
                           iterations=int(st.get("iter_count", -1)), solve_time_s=dt, p=np.asarray(p, float))


class CollocationSolver:
    """One NLP (problem x scheme x mesh), built once."""

    def __init__(self, spec: OcpSpec, wind_template, config: Config, max_wall_time_s: float | None = None):
        tc = config.planner.transcription
        self.spec = spec
        self.config = config
        self.ocp = CruiseOcp(spec, wind_template, config)
        self.scheme = make_scheme(tc.scheme, tc.segments, tc.radau_degree,
                                  tc.end_clustering if spec.speed == "free" else 0.0,
                                  (tc.start_intervals, tc.start_fraction) if spec.in_flight else None)
        t_build = time.perf_counter()
        self.tr: Transcribed = self.scheme.transcribe(self.ocp)
        nlp = {"x": self.tr.w, "p": self.tr.p, "f": self.tr.f, "g": self.tr.g}
        self.nlp = NlpSolver("evtol_cruise", nlp, ipopt_options(config, max_wall_time_s))
        # physical quantities at every sample in one call (result assembly)
        self.outputs = self.ocp.outputs.map(self.tr.sample_s.size)
        self.build_time_s = time.perf_counter() - t_build
        self.nw = self.tr.w.shape[0]

    @property
    def sample_s(self) -> np.ndarray:
        return self.tr.sample_s

    def bounds(self, xi_dest: tuple[float, float], V_ref: float):
        """lbx, ubx: initial state at the origin, final at the destination (airspeed pinned to V_ref at
        both ends when it is a state), controls, airspeed and z bounded."""
        lbx = np.full(self.nw, -np.inf)
        ubx = np.full(self.nw, np.inf)
        lu, uu = self.ocp.control_bounds()
        lbx[self.tr.u_index] = lu
        ubx[self.tr.u_index] = uu
        lx, ux = self.ocp.state_bounds(V_ref)
        lbx[self.tr.x_index] = lx
        ubx[self.tr.x_index] = ux
        lbx[self.tr.first_x[:2]] = ubx[self.tr.first_x[:2]] = 0.0
        lbx[self.tr.last_x[:2]] = ubx[self.tr.last_x[:2]] = xi_dest
        if self.ocp.nx == 4:
            lbx[self.tr.first_x[3]] = ubx[self.tr.first_x[3]] = 1.0
            lbx[self.tr.last_x[3]] = ubx[self.tr.last_x[3]] = 1.0
        lbx[self.tr.z_index], ubx[self.tr.z_index] = Z_BOUNDS
        return lbx, ubx

    def pack(self, X: np.ndarray, U: np.ndarray, z: float) -> np.ndarray:
        """Decision vector from states (n_samples, nx), controls (n_samples, nu) at the samples and z."""
        w = np.zeros(self.nw)
        w[self.tr.x_index] = X
        # each control variable takes the sample it is reported at (least squares of the sample map)
        w[self.tr.u_index] = np.linalg.lstsq(self.tr.u_samples, U, rcond=None)[0]
        w[self.tr.z_index] = z
        return w

    def unpack(self, w: np.ndarray):
        """States (n_samples, nx), controls (n_samples, nu) at the samples, and z."""
        return w[self.tr.x_index], self.tr.u_samples @ w[self.tr.u_index], float(w[self.tr.z_index])

    def solve(self, p, w0, lbx, ubx, lam_x0=None, lam_g0=None, lbg=None, ubg=None) -> RawSolution:
        """One solve; ``lbg``/``ubg`` replace the transcription's row bounds (None: its own)."""
        return self.nlp.solve(p, w0, lbx, ubx, self.tr.lbg if lbg is None else lbg,
                              self.tr.ubg if ubg is None else ubg, lam_x0, lam_g0)


class SolverCache:
    """Solvers by (spec, mesh, scheme, wall-time limit); each built on first use."""

    def __init__(self, config: Config):
        self.config = config
        self._solvers: dict = {}

    def get(self, spec: OcpSpec, wind_template, max_wall_time_s: float | None = None) -> CollocationSolver:
        key = (self.structure(spec), max_wall_time_s)
        s = self._solvers.get(key)
        if s is None:
            s = self._solvers[key] = CollocationSolver(spec, wind_template, self.config, max_wall_time_s)
        return s

    def structure(self, spec: OcpSpec) -> tuple:
        """What fixes the decision vector's layout: the problem and the transcription (mesh, scheme)."""
        return (spec, self.config.planner.transcription)

    def __len__(self) -> int:
        return len(self._solvers)
