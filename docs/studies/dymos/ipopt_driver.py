"""A minimal OpenMDAO driver that hands the problem to IPOPT through cyipopt (pyOptSparse has no PyPI wheel).

It mirrors ScipyOptimizeDriver: the same driver-scaled design variables, objective and constraints, and the
total derivatives from ``Driver._compute_totals``. The Jacobian's sparsity is the total coloring's (declare it
with ``driver.declare_coloring()``; without one the Jacobian is passed dense). IPOPT sees no Hessian: its
limited-memory quasi-Newton approximation is used (OpenMDAO computes no second derivatives).
"""
from __future__ import annotations

import numpy as np
from openmdao.core.driver import Driver
from openmdao.core.driver import RecordingDebugging

import cyipopt

INF = 1.0e20


class CyIpoptDriver(Driver):
    def _declare_options(self):
        self.options.declare("print_level", default=0, types=int)
        self.options.declare("maxiter", default=3000, types=int)
        self.options.declare("tol", default=1e-8, types=float)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.supports["optimization"] = True
        self.supports["inequality_constraints"] = True
        self.supports["equality_constraints"] = True
        self.supports["two_sided_constraints"] = True
        self.supports["linear_constraints"] = True
        self.supports["simultaneous_derivatives"] = True
        self.supports["total_jac_sparsity"] = True
        self.supports._read_only = True
        self.opt_settings = {}
        self.info = None

    def _setup_driver(self, problem):
        super()._setup_driver(problem)

    def _run_model(self):
        model = self._problem().model
        with RecordingDebugging(self._get_name(), self.iter_count, self):
            self.iter_count += 1
            with model._relevance.nonlinear_active("iter"):
                self._run_solve_nonlinear()

    def run(self):
        prob = self._problem()
        self.iter_count = 0
        self._check_for_missing_objective()
        self._run_model()
        coloring = None
        if self._coloring_info.coloring is None and self._coloring_info.dynamic:
            prob.get_total_coloring(self._coloring_info, run_model=False)
        coloring = self._coloring_info.coloring

        dvs = list(self._designvars)
        obj = list(self._objs)[0]
        cons = list(self._cons)
        dv_bounds = self._autoscaler.get_bounds_scaling("design_var")
        con_bounds = self._autoscaler.get_bounds_scaling("constraint")
        x0 = np.concatenate([np.atleast_1d(v) for v in self.get_design_var_values().values()])
        lb, ub = [], []
        for name in dvs:
            size = self._designvars[name]["size"]
            lo, hi = dv_bounds[name].lower, dv_bounds[name].upper
            lb.append(np.full(size, -INF) if lo is None else np.maximum(np.broadcast_to(lo, size), -INF))
            ub.append(np.full(size, INF) if hi is None else np.minimum(np.broadcast_to(hi, size), INF))
        lb, ub = np.concatenate(lb), np.concatenate(ub)
        cl, cu, sizes = [], [], []
        cvals = self.get_constraint_values()
        for name in cons:
            size = np.size(cvals[name])
            sizes.append(size)
            b = con_bounds[name]
            if b.equals is not None:
                e = np.broadcast_to(b.equals, size)
                cl.append(e)
                cu.append(e)
            else:
                cl.append(np.full(size, -INF) if b.lower is None else np.maximum(np.broadcast_to(b.lower, size), -INF))
                cu.append(np.full(size, INF) if b.upper is None else np.minimum(np.broadcast_to(b.upper, size), INF))
        cl, cu = np.concatenate(cl), np.concatenate(cu)
        n, m = x0.size, cl.size

        if coloring is not None:
            S = coloring.get_dense_sparsity().astype(bool)
            # coloring rows: its own order of responses; map them to [obj, cons...]
            rows_order = list(coloring._row_vars)
            row_sizes = dict(zip(coloring._row_vars, coloring._row_var_sizes))
            starts, k = {}, 0
            for r in rows_order:
                starts[r] = k
                k += row_sizes[r]
            ours = [self._responses[c]["source"] if c not in starts and c in self._responses else c for c in cons]
            blocks = []
            for c, src in zip(cons, ours):
                key = c if c in starts else src
                blocks.append(S[starts[key]:starts[key] + row_sizes[key]])
            S = np.vstack(blocks)
            assert S.shape == (m, n), (S.shape, m, n)
        else:
            S = np.ones((m, n), bool)
        rows, cols = np.nonzero(S)
        driver = self
        cache = {}

        def evaluate(x):
            if "x" in cache and np.array_equal(cache["x"], x):
                return
            self._vectors["design_var"].set_data(x, driver_scaling=True)
            self._set_design_vars(driver_scaling=True)
            self._run_model()
            cache["x"] = x.copy()
            cache["f"] = float(np.atleast_1d(list(self.get_objective_values().values())[0])[0])
            cv = self.get_constraint_values()
            cache["g"] = np.concatenate([np.atleast_1d(cv[c]).ravel() for c in cons])
            cache.pop("J", None)

        def jac(x):
            evaluate(x)
            if "J" not in cache:
                J = self._compute_totals(of=[obj] + cons, wrt=dvs, return_format="array")
                cache["grad"] = np.asarray(J[0]).ravel()
                cache["J"] = np.asarray(J[1:])
            return cache["J"]

        class Nlp:
            def objective(self, x):
                evaluate(x)
                return cache["f"]

            def gradient(self, x):
                jac(x)
                return cache["grad"]

            def constraints(self, x):
                evaluate(x)
                return cache["g"]

            def jacobian(self, x):
                return jac(x)[rows, cols]

            def jacobianstructure(self):
                return rows, cols

            def intermediate(self, *args):
                driver.info_iter = args[1]
                return True

        nlp = cyipopt.Problem(n=n, m=m, problem_obj=Nlp(), lb=lb, ub=ub, cl=cl, cu=cu)
        nlp.add_option("hessian_approximation", "limited-memory")
        nlp.add_option("print_level", self.options["print_level"])
        nlp.add_option("max_iter", self.options["maxiter"])
        nlp.add_option("tol", self.options["tol"])
        nlp.add_option("mu_strategy", "adaptive")
        nlp.add_option("nlp_scaling_method", "gradient-based")
        for k, v in self.opt_settings.items():
            nlp.add_option(k, v)
        x, info = nlp.solve(x0)
        evaluate(x)
        self.info = info
        self.result.success = info["status"] in (0, 1)
        return not self.result.success
