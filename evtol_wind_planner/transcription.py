"""Direct collocation schemes that turn an optimal control problem into an NLP.

A scheme knows nothing of aircraft: it sees a problem with ``nx`` states, ``nu`` controls, one scaled
final-time variable ``z``, a parameter vector, and a CasADi function ``point(x, u, z, p, s) -> (dx/ds,
dJ/ds, g)`` on normalised time s in [0, 1]. A problem with ``na`` > 0 (an attribute; 0 when absent) has that
many algebraic variables at every sample (Hermite-Simpson only), a sixth argument of ``point``: values its
own path rows pin (an implicit model equation), not interpolated and with no dynamics. It returns the
decision-variable layout, the constraints and the objective; :mod:`evtol_wind_planner.solver` hands the result
to IPOPT.

Two schemes, swappable through ``config.planner.transcription.scheme``:

* :class:`HermiteSimpson` - separated Hermite-Simpson (Betts; Kelly 2017, Sec. 4): states and controls at
  the nodes and interval midpoints, Simpson quadrature of the cost; fourth-order accurate in the states.
* :class:`RadauCollocation` - Legendre-Gauss-Radau orthogonal collocation of degree d per interval, the
  family of schemes PSOPT uses (a local, h-refined version of its pseudospectral method).

Both evaluate the problem's function on all points at once (``Function.map``) so the NLP expands into
one SX graph with exact sparse derivatives.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np


@dataclass
class Transcribed:
    """An NLP and how to read its variables back."""

    w: ca.SX                  # decision variables
    p: ca.SX                  # parameters
    f: ca.SX                  # objective
    g: ca.SX                  # constraints (defects, path)
    lbg: np.ndarray
    ubg: np.ndarray
    sample_s: np.ndarray      # normalised times of the samples (sorted)
    x_index: np.ndarray       # (n_samples, nx) indices into w of the states at the samples
    u_index: np.ndarray       # (n_u, nu) indices into w of the control variables
    u_samples: np.ndarray     # (n_samples, n_u): controls at the samples = u_samples @ w[u_index]
    z_index: int              # index of z in w
    first_x: np.ndarray       # indices of the initial state
    last_x: np.ndarray        # indices of the final state
    defect_rows: np.ndarray   # rows of g that are dynamics defects
    a_index: np.ndarray | None = None   # (n_samples, na) indices into w of the algebraic variables (None: na = 0)


class HermiteSimpson:
    """Separated Hermite-Simpson with controls at the nodes and their mean at the midpoints.

    An independent midpoint control lets a control that enters the dynamics almost linearly (the
    acceleration of ``speed=free``) "ring" between node and midpoint values that the quadrature cannot
    see; interpolating it linearly (Kelly 2017, Sec. 4.2 discusses both choices) removes that mode.
    """

    name = "hermite_simpson"

    def __init__(self, segments: int, clustering: float = 0.0, start: tuple[int, float] | None = None):
        self.edges = mesh_edges(int(segments), clustering, *(start or (0, 0.0)))
        self.N = self.edges.size - 1

    def sample_s(self) -> np.ndarray:
        e = self.edges
        mids = 0.5 * (e[:-1] + e[1:])
        return np.insert(e, np.arange(1, e.size), mids)

    def sample_groups(self) -> list[np.ndarray]:
        """Sample indices of each interval (node, midpoint, node)."""
        return [np.arange(2 * i, 2 * i + 3) for i in range(self.N)]

    def path_rows(self, nx: int, ng: int, r: int) -> tuple[np.ndarray, np.ndarray]:
        """(rows of g, sample indices) of path row ``r`` in :meth:`transcribe`'s layout: per interval the
        defects (2 nx), the path rows at its start node and at its midpoint (ng each); the last node's at the
        end. Every sample has the row."""
        block = 2 * nx + 2 * ng
        rows = np.arange(self.N)[:, None] * block + 2 * nx + np.array([0, ng])[None, :] + r
        return np.concatenate([rows.ravel(), [self.N * block + r]]), np.arange(2 * self.N + 1)

    def transcribe(self, ocp) -> Transcribed:
        N, nx, nu, na = self.N, ocp.nx, ocp.nu, getattr(ocp, "na", 0)
        n_pts = 2 * N + 1
        # layout: [x0 u0 a0 xm0 am0 x1 u1 a1 xm1 am1 ... x_N u_N a_N z]: samples in time order, banded
        # Jacobian (a: the algebraic variables of the sample, none when na = 0)
        per = 2 * nx + nu + 2 * na
        nw = N * per + nx + nu + na + 1
        w = ca.SX.sym("w", nw)
        p = ca.SX.sym("p", ocp.np)
        node = lambda k: k * per + np.arange(nx)                  # noqa: E731
        ctrl = lambda k: k * per + nx + np.arange(nu)             # noqa: E731
        alg = lambda k: k * per + nx + nu + np.arange(na)         # noqa: E731
        mid = lambda k: k * per + nx + nu + na + np.arange(nx)    # noqa: E731
        alg_mid = lambda k: k * per + 2 * nx + nu + na + np.arange(na)    # noqa: E731
        x_index = np.vstack([node(k // 2) if k % 2 == 0 else mid(k // 2) for k in range(n_pts)])
        u_nodes = np.vstack([ctrl(k) for k in range(N + 1)])
        Xs = ca.horzcat(*[w[list(i)] for i in x_index])
        Un = ca.horzcat(*[w[list(i)] for i in u_nodes])
        Us = ca.horzcat(*[Un[:, k // 2] if k % 2 == 0 else 0.5 * (Un[:, k // 2] + Un[:, k // 2 + 1])
                          for k in range(n_pts)])
        z = w[-1]
        s = self.sample_s()
        F = ocp.point.map(n_pts)
        a_index = None
        if na:
            a_index = np.vstack([alg(k // 2) if k % 2 == 0 else alg_mid(k // 2) for k in range(n_pts)])
            dx, dJ, g = F(Xs, Us, z, p, ca.DM(s).T, ca.horzcat(*[w[list(i)] for i in a_index]))
        else:
            dx, dJ, g = F(Xs, Us, z, p, ca.DM(s).T)
        h = ca.DM(np.diff(self.edges)).T  # interval lengths (1, N)
        k, m, k1 = np.arange(0, n_pts - 1, 2), np.arange(1, n_pts, 2), np.arange(2, n_pts, 2)
        hx = ca.repmat(h, nx, 1)
        simpson = Xs[:, k1] - Xs[:, k] - hx / 6 * (dx[:, k] + 4 * dx[:, m] + dx[:, k1])
        midpoint = Xs[:, m] - 0.5 * (Xs[:, k] + Xs[:, k1]) - hx / 8 * (dx[:, k] - dx[:, k1])
        J = ca.sum2(h / 6 * (dJ[:, k] + 4 * dJ[:, m] + dJ[:, k1]))
        defects = ca.vertcat(simpson, midpoint)  # (2 nx, N)
        lbp, ubp = ocp.path_lbg, ocp.path_ubg
        # constraint order: per interval [defects (2nx), path at its start node and midpoint], last node path
        rows = []
        for i in range(N):
            rows += [defects[:, i], g[:, 2 * i], g[:, 2 * i + 1]]
        rows.append(g[:, -1])
        G = ca.vertcat(*rows)
        ng = ocp.ng
        block = 2 * nx + 2 * ng
        # path rows that are equalities in the controls (eq. 23) hold at the nodes only: with one control
        # per node, imposing them at the midpoints too would over-determine the NLP
        lbm = np.where(ocp.path_node_only, -np.inf, lbp)
        ubm = np.where(ocp.path_node_only, np.inf, ubp)
        lbg = np.concatenate([np.concatenate([np.zeros(2 * nx), lbp, lbm]) for _ in range(N)] + [lbp])
        ubg = np.concatenate([np.concatenate([np.zeros(2 * nx), ubp, ubm]) for _ in range(N)] + [ubp])
        defect_rows = np.concatenate([np.arange(i * block, i * block + 2 * nx) for i in range(N)])
        # controls at the samples: nodes are variables, midpoints the mean of their neighbours
        M = np.zeros((n_pts, N + 1))
        for j in range(n_pts):
            if j % 2 == 0:
                M[j, j // 2] = 1.0
            else:
                M[j, j // 2] = M[j, j // 2 + 1] = 0.5
        return Transcribed(w=w, p=p, f=J, g=G, lbg=lbg, ubg=ubg, sample_s=s, x_index=x_index,
                           u_index=u_nodes, u_samples=M, z_index=nw - 1, first_x=x_index[0],
                           last_x=x_index[-1], defect_rows=defect_rows, a_index=a_index)


class RadauCollocation:
    name = "radau"

    def __init__(self, segments: int, degree: int = 3, clustering: float = 0.0, start: tuple[int, float] | None = None):
        self.d = int(degree)
        self.edges = mesh_edges(int(segments), clustering, *(start or (0, 0.0)))
        self.N = self.edges.size - 1
        tau = np.asarray(ca.collocation_points(self.d, "radau"))
        self.tau = np.concatenate([[0.0], tau])
        d = self.d
        # state polynomial: Lagrange basis on all d+1 points; C[j, r] = dl_j/dtau at tau_r
        self.C = np.zeros((d + 1, d + 1))
        for j in range(d + 1):
            dp = np.polyder(_lagrange(self.tau, j))
            for r in range(d + 1):
                self.C[j, r] = dp(self.tau[r])
        # quadrature of the running cost from its values at the d collocation points only (the Radau
        # weights): B[j] = int_0^1 of the Lagrange basis on tau_1..tau_d. (Integrating the basis on all
        # d+1 points and dropping tau_0 is only right where that weight vanishes, d >= 2; for d = 1 it
        # halved the energy.)
        self.B = np.zeros(d + 1)
        for j in range(1, d + 1):
            self.B[j] = np.polyint(_lagrange(self.tau[1:], j - 1))(1.0)

    def sample_s(self) -> np.ndarray:
        e = self.edges
        pts = [0.0] + [e[i] + t * (e[i + 1] - e[i]) for i in range(self.N) for t in self.tau[1:]]
        return np.asarray(pts)

    def sample_groups(self) -> list[np.ndarray]:
        """Sample indices of each interval (its start and its d Radau points)."""
        return [np.arange(i * self.d, (i + 1) * self.d + 1) for i in range(self.N)]

    def path_rows(self, nx: int, ng: int, r: int) -> tuple[np.ndarray, np.ndarray]:
        """(rows of g, sample indices) of path row ``r`` in :meth:`transcribe`'s layout: per interval the d
        collocation defects (nx each), then the path rows of its d Radau points (ng each). The first sample
        (s = 0, not a collocation point) has none."""
        block = self.d * (nx + ng)
        rows = np.arange(self.N)[:, None] * block + self.d * nx + np.arange(self.d)[None, :] * ng + r
        return rows.ravel(), np.arange(1, self.N * self.d + 1)

    def transcribe(self, ocp) -> Transcribed:
        N, d, nx, nu = self.N, self.d, ocp.nx, ocp.nu
        if getattr(ocp, "na", 0):
            raise ValueError("algebraic variables (na > 0) are transcribed by hermite_simpson only")
        hs = np.diff(self.edges)
        n_col = N * d
        # layout: [x0, (x_ij, u_ij for j=1..d) for each interval, z]; x at an interval end is its last
        # Radau point (tau_d = 1), so continuity is built in. Controls and path constraints live on the
        # collocation points (the Radau points exclude s = 0, as in PSOPT's LGR scheme).
        nw = nx + n_col * (nx + nu) + 1
        w = ca.SX.sym("w", nw)
        p = ca.SX.sym("p", ocp.np)
        x0 = w[:nx]
        body = ca.reshape(w[nx: nx + n_col * (nx + nu)], nx + nu, n_col)
        Xc, Uc = body[:nx, :], body[nx:, :]
        z = w[-1]
        s = self.sample_s()
        F = ocp.point.map(n_col)
        dx, dJ, g = F(Xc, Uc, z, p, ca.DM(s[1:]).T)
        rows = []
        lbp, ubp = ocp.path_lbg, ocp.path_ubg
        lbg, ubg = [], []
        defect_rows = []
        J = 0
        ng = ocp.ng
        row = 0
        for i in range(N):
            xs = [x0 if i == 0 else Xc[:, i * d - 1]] + [Xc[:, i * d + j] for j in range(d)]
            for r in range(1, d + 1):
                xp = sum(self.C[j, r] * xs[j] for j in range(d + 1))
                rows.append(xp - hs[i] * dx[:, i * d + r - 1])
                defect_rows.append(np.arange(row, row + nx))
                row += nx
                lbg.append(np.zeros(nx))
                ubg.append(np.zeros(nx))
            rows.append(ca.vec(g[:, i * d: (i + 1) * d]))
            lbg += [lbp] * d
            ubg += [ubp] * d
            row += ng * d
            J += hs[i] * sum(self.B[r] * dJ[:, i * d + r - 1] for r in range(1, d + 1))
        x_index = np.vstack([np.arange(nx)] + [nx + c * (nx + nu) + np.arange(nx) for c in range(n_col)])
        u_index = np.vstack([nx + c * (nx + nu) + nx + np.arange(nu) for c in range(n_col)])
        # the control reported at s = 0 is that of the first collocation point
        u_samples = np.vstack([np.eye(n_col)[0], np.eye(n_col)])
        return Transcribed(w=w, p=p, f=J, g=ca.vertcat(*rows), lbg=np.concatenate(lbg), ubg=np.concatenate(ubg),
                           sample_s=s, x_index=x_index, u_index=u_index, u_samples=u_samples, z_index=nw - 1,
                           first_x=x_index[0], last_x=x_index[-1], defect_rows=np.concatenate(defect_rows))


def _lagrange(nodes, j) -> np.poly1d:
    """The Lagrange basis polynomial of node j on ``nodes``."""
    poly = np.poly1d([1.0])
    for r, t in enumerate(nodes):
        if r != j:
            poly *= np.poly1d([1.0, -t]) / (nodes[j] - t)
    return poly


def mesh_edges(segments: int, clustering: float, start_intervals: int = 0, start_fraction: float = 0.0) -> np.ndarray:
    """Interval edges on [0, 1]: uniform for ``clustering`` 0, cosine-clustered toward both ends for 1.

    Blends s_i = i/N with the Chebyshev-Gauss-Lobatto points (1 - cos(pi i/N))/2. Clustering resolves the
    short speed transients at both ends of a ``speed=free`` plan (the airspeed is pinned there) without
    refining the long cruise in between. ``start_intervals`` > 0 puts that many more, uniform intervals on
    the first ``start_fraction`` of the flight (a plan from a state in flight: the turn from its heading is
    over in seconds) and the ``segments`` on the rest.
    """
    u = np.linspace(0.0, 1.0, segments + 1)
    e = (1 - clustering) * u + clustering * 0.5 * (1 - np.cos(np.pi * u))
    if start_intervals <= 0:
        return e
    head = np.linspace(0.0, start_fraction, int(start_intervals) + 1)
    return np.concatenate([head, start_fraction + (1.0 - start_fraction) * e[1:]])


def make_scheme(name: str, segments: int, radau_degree: int = 3, clustering: float = 0.0,
                start: tuple[int, float] | None = None):
    """A scheme by name; ``start`` (intervals, fraction): the refinement of :func:`mesh_edges` at the start."""
    if name == "hermite_simpson":
        return HermiteSimpson(segments, clustering, start)
    if name == "radau":
        return RadauCollocation(segments, radau_degree, clustering, start)
    raise ValueError(f"transcription scheme {name!r} unknown (hermite_simpson, radau)")
