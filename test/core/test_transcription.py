"""transcription.py: both collocation schemes on tiny optimal control problems with known answers.

The schemes see only the problem interface (``nx, nu, np, ng, point, path_lbg, path_ubg, path_node_only``), so
the problems here are written from scratch (:class:`TinyOcp`) and solved with a bare IPOPT. Truth:

* minimum-energy double integrator x'' = u from rest to rest over d in time T: u(t) = 6 d / T^2 (1 - 2 t / T),
  x(t) = d (3 tau^2 - 2 tau^3), cost 12 d^2 / T^3 - polynomials that both schemes represent exactly;
* x' = u, min int (x^2 + u^2) dt, x(0) = 1, x(T) = 0: x'' = x, x = sinh(T - t) / sinh(T), cost coth(T) - not a
  polynomial, so the error shrinks at the scheme's order (Hermite-Simpson 4; Radau degree d: 2d - 1);
* the same double integrator with |u| <= u_max: u = u_max sat(k (1 - 2 t / T)), k from x(T) = d (scipy brentq/quad);
* quadrature and defects on polynomials in s (exact up to the scheme's degree, and not one degree beyond).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from numpy.polynomial.chebyshev import chebpts2
from numpy.polynomial.legendre import Legendre
from scipy.integrate import quad
from scipy.optimize import brentq

from evtol_wind_planner.transcription import HermiteSimpson, RadauCollocation, make_scheme, mesh_edges


class TinyOcp:
    """x' = f(x, u, t), cost int L dt over t = T z s (p = [T]), path rows g(x, u, t)."""

    def __init__(self, nx, nu, f, L, g=None, lbg=(), ubg=(), node_only=()):
        self.nx, self.nu, self.np = nx, nu, 1
        x, u, z, p, s = ca.SX.sym("x", nx), ca.SX.sym("u", nu), ca.SX.sym("z"), ca.SX.sym("p", 1), ca.SX.sym("s")
        T = p[0] * z
        t = T * s
        gg = ca.vertcat(*g(x, u, t)) if g else ca.SX(0, 1)
        self.ng = gg.shape[0]
        self.point = ca.Function("point", [x, u, z, p, s], [T * ca.vertcat(*f(x, u, t)), T * L(x, u, t), gg])
        self.path_lbg, self.path_ubg = np.array(lbg, float), np.array(ubg, float)
        self.path_node_only = np.array(node_only, bool)


def _solve(scheme, ocp, T, x0, xf):
    """Fixed final time (z = 1), states pinned at both ends; returns (transcription, w, cost)."""
    tr = scheme.transcribe(ocp)
    nw = tr.w.shape[0]
    lbx, ubx = np.full(nw, -np.inf), np.full(nw, np.inf)
    lbx[tr.first_x] = ubx[tr.first_x] = x0
    lbx[tr.last_x] = ubx[tr.last_x] = xf
    lbx[tr.z_index] = ubx[tr.z_index] = 1.0
    solver = ca.nlpsol("tiny", "ipopt", {"x": tr.w, "p": tr.p, "f": tr.f, "g": tr.g},
                       {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes", "tol": 1e-14}})
    w0 = np.zeros(nw)
    w0[tr.z_index] = 1.0
    sol = solver(x0=w0, p=[T], lbx=lbx, ubx=ubx, lbg=tr.lbg, ubg=tr.ubg)
    assert solver.stats()["return_status"] == "Solve_Succeeded"
    return tr, np.ravel(sol["x"]), float(sol["f"])


DOUBLE_INTEGRATOR = TinyOcp(2, 1, lambda x, u, t: [x[1], u[0]], lambda x, u, t: u[0] ** 2)
LQ = TinyOcp(1, 1, lambda x, u, t: [u[0]], lambda x, u, t: x[0] ** 2 + u[0] ** 2)


@pytest.mark.parametrize("scheme", [HermiteSimpson(4), HermiteSimpson(3, clustering=0.7), RadauCollocation(3, 3),
                                    RadauCollocation(2, 3, clustering=0.5)], ids=["hs", "hs-clustered", "radau3",
                                                                                  "radau3-clustered"])
def test_minimum_energy_double_integrator_is_solved_exactly(scheme):
    T, d = 2.0, 3.0
    tr, w, J = _solve(scheme, DOUBLE_INTEGRATOR, T, [0.0, 0.0], [d, 0.0])
    assert J == pytest.approx(12 * d ** 2 / T ** 3, rel=1e-13)         # measured 7e-15 (radau3)
    s = tr.sample_s
    X = w[tr.x_index]
    np.testing.assert_allclose(X[:, 0], d * (3 * s ** 2 - 2 * s ** 3), rtol=0, atol=5e-14)   # measured 5e-15
    np.testing.assert_allclose(X[:, 1], 6 * d / T * (s - s ** 2), rtol=0, atol=5e-14)   # measured 8e-15
    U = (tr.u_samples @ w[tr.u_index])[:, 0]
    exact_u = 6 * d / T ** 2 * (1 - 2 * s)
    # Radau reports the first collocation point's control at s = 0 (there is no control variable at s = 0)
    first = 0 if isinstance(scheme, HermiteSimpson) else 1
    np.testing.assert_allclose(U[first:], exact_u[first:], rtol=0, atol=1e-13)   # measured 1.5e-14


def _orders(errors):
    e = np.asarray(errors)
    return np.log2(e[:-1] / e[1:])


@pytest.mark.parametrize("make,order_cost,order_state", [
    (lambda N: HermiteSimpson(N), 4.0, 4.0),           # measured cost orders 3.98, 4.00; states 3.75, 3.88
    (lambda N: RadauCollocation(N, 3), 5.0, 4.0),      # 4.98, 4.99; states (all samples) 3.91, 3.96
    (lambda N: RadauCollocation(N, 2), 3.0, 3.0),      # 2.99, 3.00; 2.85, 2.93
    (lambda N: RadauCollocation(N, 1), 1.0, 2.0),      # backward Euler: 0.91, 0.96; 1.91, 2.00
], ids=["hs", "radau3", "radau2", "radau1"])
def test_mesh_refinement_converges_at_the_schemes_order(make, order_cost, order_state):
    T = 1.5
    cost_err, state_err = [], []
    for N in (4, 8, 16):
        tr, w, J = _solve(make(N), LQ, T, [1.0], [0.0])
        cost_err.append(abs(J - 1.0 / math.tanh(T)))
        s = tr.sample_s
        state_err.append(np.max(np.abs(w[tr.x_index][:, 0] - np.sinh(T * (1 - s)) / math.sinh(T))))
    oc, os_ = _orders(cost_err), _orders(state_err)
    assert oc[-1] == pytest.approx(order_cost, abs=0.25)
    assert os_[-1] == pytest.approx(order_state, abs=0.25)
    assert np.all(np.diff(cost_err) < 0)


@pytest.mark.parametrize("scheme,tol", [(HermiteSimpson(32), 3e-3), (RadauCollocation(32, 3), 1e-5)],
                         ids=["hs", "radau3"])
def test_a_path_constraint_on_the_control_holds_at_every_sample_and_gives_the_saturated_optimum(scheme, tol):
    """|u| <= u_max (80 % of the unconstrained peak). The optimum saturates at both ends (Pontryagin:
    u = u_max sat(k (1 - 2 t / T)), antisymmetric, so v(T) = 0); k from x(T) = int (T - t) u dt = d. The kinks
    limit both schemes' accuracy (measured errors 3.6e-4 HS, 1.2e-6 Radau at 32 intervals)."""
    T, d = 2.0, 3.0
    u_max = 0.8 * 6 * d / T ** 2

    def u_opt(k):
        return lambda t: u_max * np.clip(k * (1 - 2 * t / T), -1.0, 1.0)

    def kinks(k):
        return [T / 2 * (1 - 1 / k), T / 2 * (1 + 1 / k)]

    k = brentq(lambda k: quad(lambda t: (T - t) * u_opt(k)(t), 0, T, points=kinks(k))[0] - d, 1.0 + 1e-6, 100.0)
    J_exact = quad(lambda t: u_opt(k)(t) ** 2, 0, T, points=kinks(k))[0]
    ocp = TinyOcp(2, 1, lambda x, u, t: [x[1], u[0]], lambda x, u, t: u[0] ** 2, g=lambda x, u, t: [u[0]],
                  lbg=[-u_max], ubg=[u_max], node_only=[False])
    tr, w, J = _solve(scheme, ocp, T, [0.0, 0.0], [d, 0.0])
    U = (tr.u_samples @ w[tr.u_index])[:, 0]
    assert np.max(np.abs(U)) <= u_max * (1 + 1e-7)           # measured 1e-8 relative (IPOPT's bound push)
    assert J > 12 * d ** 2 / T ** 3                            # dearer than the unconstrained optimum
    assert J == pytest.approx(J_exact, abs=tol)


QUADRATURE = [(HermiteSimpson(5, clustering=0.6), 3), (RadauCollocation(4, 3, clustering=0.6), 4),
              (RadauCollocation(4, 2, clustering=0.6), 2), (RadauCollocation(4, 1, clustering=0.6), 0)]


@pytest.mark.parametrize("scheme,degree", QUADRATURE, ids=["hs", "radau3", "radau2", "radau1"])
def test_cost_quadrature_is_exact_up_to_the_schemes_degree_and_not_beyond(scheme, degree):
    """int_0^1 s^k ds = 1 / (k + 1): Simpson exact to degree 3, Radau with d points to 2d - 2 (a non-uniform
    mesh, so the interval lengths are checked too). One degree more is not exact (errors measured 2e-5 HS,
    3e-6, 6e-4, 0.13 Radau d = 3, 2, 1)."""
    for k in range(degree + 2):
        ocp = TinyOcp(1, 1, lambda x, u, t: [0 * x[0]], lambda x, u, t, k=k: t ** k)
        tr = scheme.transcribe(ocp)
        w = np.zeros(tr.w.shape[0])
        w[tr.z_index] = 1.0
        J = float(ca.Function("f", [tr.w, tr.p], [tr.f])(w, [1.0]))
        if k <= degree:
            assert J == pytest.approx(1.0 / (k + 1), abs=1e-14)     # measured 2e-16
        else:
            assert abs(J - 1.0 / (k + 1)) > 1e-7


DEFECTS = [(HermiteSimpson(5, clustering=0.6), 3), (RadauCollocation(4, 3, clustering=0.6), 3),
           (RadauCollocation(4, 2, clustering=0.6), 2), (RadauCollocation(4, 1, clustering=0.6), 1)]


@pytest.mark.parametrize("scheme,degree", DEFECTS, ids=["hs", "radau3", "radau2", "radau1"])
def test_dynamics_defects_vanish_for_polynomial_states_of_the_schemes_degree(scheme, degree):
    """x(s) = s^q with x' = q s^(q-1): the Hermite cubic (HS) and the degree-d collocation polynomial (Radau)
    hold it exactly up to their degree; one degree more leaves a defect (measured >= 3e-4)."""
    for q in range(degree + 2):
        ocp = TinyOcp(1, 1, lambda x, u, t, q=q: [q * t ** (q - 1) if q else 0 * t], lambda x, u, t: 0 * t)
        tr = scheme.transcribe(ocp)
        w = np.zeros(tr.w.shape[0])
        w[tr.z_index] = 1.0
        w[tr.x_index[:, 0]] = tr.sample_s ** q
        g = np.ravel(ca.Function("g", [tr.w, tr.p], [tr.g])(w, [1.0]))[tr.defect_rows]
        if q <= degree:
            assert np.max(np.abs(g)) < 1e-13                            # measured 6e-15
        else:
            assert np.max(np.abs(g)) > 1e-4


def test_hermite_simpson_layout_samples_and_node_only_path_rows():
    N = 3
    hs = HermiteSimpson(N, clustering=0.4)
    e = hs.edges
    np.testing.assert_allclose(hs.sample_s(), np.sort(np.concatenate([e, 0.5 * (e[:-1] + e[1:])])), atol=0)
    assert [list(g) for g in hs.sample_groups()] == [[0, 1, 2], [2, 3, 4], [4, 5, 6]]
    # two path rows: an equality held at the nodes only, an inequality held everywhere
    ocp = TinyOcp(1, 1, lambda x, u, t: [u[0]], lambda x, u, t: u[0] ** 2, g=lambda x, u, t: [u[0], x[0]],
                  lbg=[0.5, -1.0], ubg=[0.5, 2.0], node_only=[True, False])
    tr = hs.transcribe(ocp)
    nx, ng = 1, 2
    assert tr.g.shape[0] == N * (2 * nx + 2 * ng) + ng
    block = 2 * nx + 2 * ng
    for i in range(N):
        b = i * block
        np.testing.assert_array_equal(tr.lbg[b:b + 2 * nx], 0.0)           # the defects
        np.testing.assert_array_equal(tr.ubg[b:b + 2 * nx], 0.0)
        np.testing.assert_array_equal(tr.lbg[b + 2 * nx:b + block], [0.5, -1.0, -np.inf, -1.0])   # node, midpoint
        np.testing.assert_array_equal(tr.ubg[b + 2 * nx:b + block], [0.5, 2.0, np.inf, 2.0])
    np.testing.assert_array_equal(tr.lbg[-ng:], [0.5, -1.0])              # the last node
    # the midpoint control is the mean of its nodes
    M = tr.u_samples
    np.testing.assert_array_equal(M[1], [0.5, 0.5, 0.0, 0.0])
    np.testing.assert_array_equal(M[2], [0.0, 1.0, 0.0, 0.0])


@pytest.mark.parametrize("d", [1, 2, 3])
def test_radau_samples_are_the_legendre_gauss_radau_points(d):
    """The flipped LGR points on (0, 1]: the roots of P_d(x) + P_{d-1}(x) mapped by (1 - x) / 2 (x = -1 maps to 1)."""
    x = (Legendre.basis(d) + Legendre.basis(d - 1)).roots()
    tau = np.sort((1 - x) / 2)
    rc = RadauCollocation(3, d, clustering=0.3)
    e = rc.edges
    want = np.concatenate([[0.0], np.concatenate([e[i] + tau * (e[i + 1] - e[i]) for i in range(3)])])
    np.testing.assert_allclose(rc.sample_s(), want, rtol=0, atol=1e-15)
    assert [list(g) for g in rc.sample_groups()] == [list(range(i * d, (i + 1) * d + 1)) for i in range(3)]


@pytest.mark.parametrize("N", [1, 4, 16])
def test_mesh_edges_blend_uniform_and_chebyshev_lobatto(N):
    uniform = np.linspace(0.0, 1.0, N + 1)
    cgl = (chebpts2(N + 1) + 1) / 2 if N > 1 else uniform                # (1 - cos(pi i / N)) / 2, ascending
    np.testing.assert_allclose(mesh_edges(N, 0.0), uniform, rtol=0, atol=1e-15)
    np.testing.assert_allclose(mesh_edges(N, 1.0), cgl, rtol=0, atol=1e-15)
    np.testing.assert_allclose(mesh_edges(N, 0.5), 0.5 * (uniform + cgl), rtol=0, atol=1e-15)
    e = mesh_edges(N, 0.5)
    np.testing.assert_allclose(e, 1 - e[::-1], atol=1e-15)                 # symmetric
    if N >= 4:   # clustered toward both ends: the end intervals shorter than the middle ones
        h = np.diff(e)
        assert h[0] < 1.0 / N < h[N // 2] and h[-1] == pytest.approx(h[0], abs=1e-15)


def test_make_scheme_by_name_and_an_unknown_name_is_refused():
    hs = make_scheme("hermite_simpson", 6, clustering=0.5)
    assert isinstance(hs, HermiteSimpson) and hs.N == 6
    i = np.arange(7)
    np.testing.assert_allclose(hs.edges, 0.5 * i / 6 + 0.25 * (1 - np.cos(np.pi * i / 6)), rtol=0, atol=1e-15)
    r = make_scheme("radau", 5, radau_degree=2)
    assert isinstance(r, RadauCollocation) and (r.N, r.d) == (5, 2)
    with pytest.raises(ValueError, match="'trapezoid'.*hermite_simpson, radau"):
        make_scheme("trapezoid", 4)


class TinyAlgebraicOcp(TinyOcp):
    """The double integrator with its cost on an algebraic variable a (na = 1): L = a^2, the path row a - u = 0
    at every sample - the minimum-energy problem again."""

    def __init__(self):
        self.nx, self.nu, self.na, self.np = 2, 1, 1, 1
        x, u, z, p, s, a = (ca.SX.sym(n, k) for n, k in (("x", 2), ("u", 1), ("z", 1), ("p", 1), ("s", 1), ("a", 1)))
        T = p[0] * z
        self.ng = 1
        self.point = ca.Function("point", [x, u, z, p, s, a], [T * ca.vertcat(x[1], u[0]), T * a[0] ** 2, a[0] - u[0]])
        self.path_lbg, self.path_ubg, self.path_node_only = np.zeros(1), np.zeros(1), np.zeros(1, bool)


def test_hermite_simpson_algebraic_variables_have_their_own_value_at_every_sample():
    """An OCP with ``na`` > 0 (full_mission.induced_velocity: implicit): one variable per sample, nodes and
    midpoints, in ``a_index``; the double integrator's optimum is unchanged; Radau refuses it."""
    T, d = 2.0, 3.0
    ocp = TinyAlgebraicOcp()
    tr, w, J = _solve(HermiteSimpson(4), ocp, T, [0.0, 0.0], [d, 0.0])
    assert J == pytest.approx(12 * d ** 2 / T ** 3, rel=1e-12)
    assert tr.a_index.shape == (tr.sample_s.size, 1)
    every = set(tr.a_index.ravel()) | set(tr.x_index.ravel()) | set(tr.u_index.ravel()) | {tr.z_index}
    assert len(every) == tr.w.shape[0]      # each variable in exactly one role
    U = (tr.u_samples @ w[tr.u_index])[:, 0]
    np.testing.assert_allclose(w[tr.a_index[:, 0]], U, rtol=0, atol=1e-12)    # midpoints: the controls' mean
    assert HermiteSimpson(4).transcribe(DOUBLE_INTEGRATOR).a_index is None
    with pytest.raises(ValueError, match="hermite_simpson only"):
        RadauCollocation(2, 3).transcribe(ocp)
