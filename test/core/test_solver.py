"""solver.py: the one IPOPT wrapper on NLPs with known solutions, its status mapping and its options.

Truth by hand: the Rosenbrock function (a - x)^2 + b (y - x^2)^2 has its minimum 0 at (a, a^2); the QP
min x^2 + 2 y^2 s.t. x + y = c has x = 2c/3, y = c/3, f = 2c^2/3 and the multiplier -4c/3 of the constraint
(CasADi's convention: grad f + J^T lam_g = 0); with the bound y >= 1.5 (c = 3) x = y = 1.5, f = 6.75, lam_g = -3
and the bound's multiplier -3 (negative at a lower bound).
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

from evtol_wind_planner.config import load_config
from evtol_wind_planner.ocp import OMEGA_REF_RADPS, OcpSpec
from evtol_wind_planner.solver import IPOPT_STATUS, Z_BOUNDS, NlpSolver, SolverCache, ipopt_options
from evtol_wind_planner.wind import calm

INF2 = [np.inf, np.inf]
NINF2 = [-np.inf, -np.inf]


@pytest.fixture(scope="module")
def cfg():
    return load_config()


def _rosenbrock():
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 2)
    return {"x": x, "p": p, "f": (p[0] - x[0]) ** 2 + p[1] * (x[1] - x[0] ** 2) ** 2, "g": ca.SX(0, 1)}


def _qp():
    x, c = ca.SX.sym("x", 2), ca.SX.sym("c")
    return {"x": x, "p": c, "f": x[0] ** 2 + 2 * x[1] ** 2, "g": x[0] + x[1] - c}


def test_rosenbrock_converges_to_its_minimum_and_a_warm_start_from_it_takes_no_iteration(cfg):
    s = NlpSolver("rosen", _rosenbrock(), ipopt_options(cfg))
    a, b = 1.5, 100.0
    r = s.solve([a, b], [-1.2, 1.0], NINF2, INF2, [], [])
    assert (r.status, r.ipopt_status) == ("OK", "Solve_Succeeded")
    np.testing.assert_allclose(r.w, [a, a * a], rtol=0, atol=1e-8)       # measured 1e-13
    assert r.objective == pytest.approx(0.0, abs=1e-15)                   # measured 6e-27
    assert r.iterations > 5 and r.solve_time_s > 0                        # measured 23 iterations
    np.testing.assert_array_equal(r.p, [a, b])
    warm = s.solve([a, b], r.w, NINF2, INF2, [], [], r.lam_x, r.lam_g)
    assert warm.status == "OK" and warm.iterations == 0                   # measured 0
    np.testing.assert_allclose(warm.w, [a, a * a], atol=1e-8)


def test_qp_solution_and_multipliers_and_a_warm_start_uses_them(cfg):
    s = NlpSolver("qp", _qp(), ipopt_options(cfg))
    c = 3.0
    r = s.solve([c], [0.0, 0.0], NINF2, INF2, [0.0], [0.0])
    assert r.status == "OK"
    np.testing.assert_allclose(r.w, [2 * c / 3, c / 3], atol=1e-9)
    assert r.objective == pytest.approx(2 * c * c / 3, rel=1e-9)
    np.testing.assert_allclose(r.lam_g, [-4 * c / 3], rtol=1e-8)
    # an active bound y >= 1.5: IPOPT's interior point takes a few iterations from the solution without its
    # multipliers (measured 3) and at most one with them (measured 1): the warm solver gets the duals
    lbx = [-np.inf, 1.5]
    b = s.solve([c], [0.0, 0.0], lbx, INF2, [0.0], [0.0])
    np.testing.assert_allclose(b.w, [1.5, 1.5], atol=1e-7)               # measured 1e-8 (bound push)
    assert b.objective == pytest.approx(6.75, rel=1e-7)
    np.testing.assert_allclose(b.lam_g, [-3.0], rtol=1e-6)
    np.testing.assert_allclose(b.lam_x, [0.0, -3.0], atol=1e-6)
    cold = s.solve([c], b.w, lbx, INF2, [0.0], [0.0])
    warm = s.solve([c], b.w, lbx, INF2, [0.0], [0.0], b.lam_x, b.lam_g)
    assert warm.status == cold.status == "OK"
    assert warm.iterations <= 1 < cold.iterations
    # only one multiplier given: a cold start (both are needed for a warm one)
    half = s.solve([c], b.w, lbx, INF2, [0.0], [0.0], b.lam_x, None)
    assert half.iterations == cold.iterations


def test_status_mapping_max_iterations_infeasible_invalid_number_and_wall_time(cfg):
    r = NlpSolver("r1", _rosenbrock(), ipopt_options(cfg, max_iter=1)).solve([1.5, 100.0], [-1.2, 1.0], NINF2, INF2,
                                                                             [], [])
    assert (r.status, r.ipopt_status, r.iterations) == ("MAX_ITERATIONS", "Maximum_Iterations_Exceeded", 1)
    # x^2 + y^2 <= 1 and x + y >= 3 have no common point (the line is 3 / sqrt(2) > 1 from the origin)
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p")
    nlp = {"x": x, "p": p, "f": x[0] ** 2 + x[1] ** 2, "g": ca.vertcat(x[0] ** 2 + x[1] ** 2, x[0] + x[1])}
    r = NlpSolver("inf", nlp, ipopt_options(cfg)).solve([0.0], [0.1, 0.1], NINF2, INF2, [-np.inf, 3.0], [1.0, np.inf])
    assert (r.status, r.ipopt_status) == ("INFEASIBLE", "Infeasible_Problem_Detected")
    # sqrt of a negative number at the start: a status IPOPT_STATUS does not name is SOLVER_ERROR
    nlp = {"x": x, "p": p, "f": ca.sqrt(x[0]) + x[1] ** 2, "g": ca.SX(0, 1)}
    r = NlpSolver("nan", nlp, ipopt_options(cfg)).solve([0.0], [-1.0, 0.1], NINF2, INF2, [], [])
    assert r.ipopt_status not in IPOPT_STATUS and r.status == "SOLVER_ERROR"
    r = NlpSolver("wall", _rosenbrock(), ipopt_options(cfg, max_wall_time_s=1e-9)).solve([1.5, 100.0], [-1.2, 1.0],
                                                                                         NINF2, INF2, [], [])
    assert (r.status, r.ipopt_status) == ("TIMEOUT", "Maximum_WallTime_Exceeded")


def test_ipopt_options_cold_and_warm(cfg):
    ip = cfg.planner.ipopt
    other = "monotone" if ip.mu_strategy == "adaptive" else "adaptive"
    cold, warm = ipopt_options(cfg, 7.5, mu_strategy=other, max_iter=33, extra={"bound_push": 0.2})
    c, w = cold["ipopt"], warm["ipopt"]
    assert (c["tol"], c["acceptable_tol"], c["acceptable_constr_viol_tol"]) == (ip.tol, ip.acceptable_tol,
                                                                               ip.acceptable_constr_viol_tol)
    assert c["mu_strategy"] == other and c["max_iter"] == 33 and c["linear_solver"] == ip.linear_solver
    assert c["max_wall_time"] == w["max_wall_time"] == 7.5        # the request's limit reaches both
    assert c["bound_push"] == w["bound_push"] == 0.2              # ``extra`` reaches both
    assert "warm_start_init_point" not in c
    assert "mu_init" not in c                                     # IPOPT's own 0.1 unless asked
    seeded_cold, seeded_warm = ipopt_options(cfg, mu_init=1e-4)
    assert seeded_cold["ipopt"]["mu_init"] == 1e-4 and seeded_warm["ipopt"]["mu_init"] == 1e-6   # cold only
    # the warm start: IPOPT's warm-start point, a small barrier, and the configured barrier strategy
    assert w["warm_start_init_point"] == "yes" and w["mu_init"] == 1e-6 and w["mu_strategy"] == ip.mu_strategy
    assert w["warm_start_bound_push"] <= 1e-6 and w["warm_start_mult_bound_push"] <= 1e-6
    assert cold["expand"] and not cold["error_on_fail"]           # a failed solve is a result, not an exception
    plain_cold, plain_warm = ipopt_options(cfg)
    assert plain_cold["ipopt"]["max_iter"] == ip.max_iter and "max_wall_time" not in plain_cold["ipopt"]
    assert "max_wall_time" not in plain_warm["ipopt"]


def test_a_solver_built_from_a_configuration_obeys_its_iteration_limit(cfg):
    few = cfg.with_planner(ipopt=dataclasses.replace(cfg.planner.ipopt, max_iter=3))
    r = NlpSolver("r3", _rosenbrock(), ipopt_options(few)).solve([1.5, 100.0], [-1.2, 1.0], NINF2, INF2, [], [])
    assert r.status == "MAX_ITERATIONS" and r.iterations == 3


def test_solver_cache_builds_each_structure_once_and_the_collocation_bounds(cfg):
    cache = SolverCache(cfg)
    spec = OcpSpec("wind_optimal", "fixed", calm().structure_key(), False)
    a = cache.get(spec, calm())
    assert cache.get(spec, calm()) is a and len(cache) == 1
    assert cache.structure(spec) == (spec, cfg.planner.transcription)
    assert cache.get(spec, calm(), max_wall_time_s=5.0) is not a and len(cache) == 2
    # the bounds of a cruise solve: both end positions pinned, the heading free, the turn rate and z bounded
    N = cfg.planner.transcription.segments
    assert a.sample_s.size == 2 * N + 1                         # Hermite-Simpson: nodes and midpoints
    lbx, ubx = a.bounds((0.6, -0.8), 50.0)
    ix = a.tr.x_index
    np.testing.assert_array_equal(lbx[ix[0, :2]], [0.0, 0.0])
    np.testing.assert_array_equal(ubx[ix[0, :2]], [0.0, 0.0])
    np.testing.assert_array_equal(lbx[ix[-1, :2]], [0.6, -0.8])
    np.testing.assert_array_equal(ubx[ix[-1, :2]], [0.6, -0.8])
    assert np.all(np.isinf(lbx[ix[:, 2]])) and np.all(np.isinf(lbx[ix[1:-1, 0]]))
    w_max = cfg.planner.limits.max_turn_rate_radps / OMEGA_REF_RADPS
    np.testing.assert_allclose(ubx[a.tr.u_index], w_max)
    np.testing.assert_allclose(lbx[a.tr.u_index], -w_max)
    assert (lbx[a.tr.z_index], ubx[a.tr.z_index]) == Z_BOUNDS
    # pack and unpack: the states and (node-consistent) controls at the samples come back
    s = a.sample_s
    X = np.column_stack([0.6 * s, -0.8 * s, 0.3 + s])
    U = np.column_stack([np.sin(3 * s)])
    nodes = np.sin(3 * s[0::2])
    U[1::2, 0] = 0.5 * (nodes[:-1] + nodes[1:])                # the midpoint control is the mean of its nodes
    X2, U2, z = a.unpack(a.pack(X, U, 1.25))
    np.testing.assert_allclose(X2, X, atol=0)
    np.testing.assert_allclose(U2, U, atol=1e-15)
    assert z == 1.25
