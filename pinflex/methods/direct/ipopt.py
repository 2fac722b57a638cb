"""IPOPT (casadi's bundled build, with MUMPS) on a :class:`~.hermite_simpson.HermiteSimpson`
NLP, through casadi callbacks to the NLP's own functions: casadi's algorithmic differentiation
is not used."""

from __future__ import annotations

import math

import numpy as np

from .. import deadline
from ..failures import STAGE_FAILURES, judged_arithmetic
from .hermite_simpson import HermiteSimpson

__all__ = ["run_ipopt"]


def run_ipopt(nlp: HermiteSimpson, z0: np.ndarray, tol: float, max_iterations: int,
           verbose: bool) -> tuple[np.ndarray, np.ndarray, dict]:
    """IPOPT on the NLP from z0 to ``tol``: (z, constraint multipliers, IPOPT's stats).

    IPOPT stops at the solve's time limit (:mod:`..deadline`; status
    "Maximum_WallTime_Exceeded"). An evaluation that fails numerically (:data:`STAGE_FAILURES`)
    gives IPOPT NaN, which it answers by a shorter step, or at the start by
    "Invalid_Number_Detected"; the first such failure is in ``stats["evaluation_failure"]``.
    """
    with judged_arithmetic():               # by IPOPT, and the failed evaluations below
        return _run(nlp, z0, tol, max_iterations, verbose)


def _run(nlp: HermiteSimpson, z0: np.ndarray, tol: float, max_iterations: int,
         verbose: bool) -> tuple[np.ndarray, np.ndarray, dict]:
    import casadi

    n, m = nlp.n_variables, nlp.n_constraints
    failed: list[str] = []
    cost = _callback(casadi, "pinflex_cost", [n], 1, lambda z: nlp.objective(z[0]),
                     (np.zeros(n, dtype=int), np.arange(n)), failed, nlp.objective_gradient)
    constraints = _callback(casadi, "pinflex_constraints", [n], m,
                            lambda z: nlp.constraints(z[0]),
                            (nlp.jacobian_rows, nlp.jacobian_cols), failed,
                            nlp.constraint_jacobian)
    hessian = _callback(casadi, "pinflex_lagrangian_hessian", [n, 0, 1, m], n,
                        lambda a: nlp.lagrangian_hessian(a[0], float(a[2][0]), a[3]),
                        (nlp.hessian_rows, nlp.hessian_cols), failed)
    z = casadi.MX.sym("z", n)
    options = {"hess_lag": hessian, "ipopt.tol": tol, "ipopt.max_iter": max_iterations,
               "ipopt.print_level": 5 if verbose else 0, "ipopt.sb": "yes",
               "print_time": verbose, "ipopt.mu_strategy": "adaptive",
               # the path rows (metres) beside the defects make the KKT matrix badly scaled:
               # with MUMPS's default pivot tolerance (1e-6) its steps on the constrained path
               # problem lost accuracy until IPOPT stopped ("error in step computation")
               "ipopt.mumps_pivtol": 1e-4,
               # J of the paper's cases spans 1e-3..30: scaled to order one at the guess, so
               # that IPOPT's Hessian regularisation is not large against the cost's curvature
               "ipopt.obj_scaling_factor": 1.0 / max(nlp.objective(z0), 1e-12)}
    if math.isfinite(deadline.remaining()):
        options["ipopt.max_wall_time"] = max(deadline.remaining(), 1e-3)
    solver = casadi.nlpsol("pinflex_direct", "ipopt", {"x": z, "f": cost(z),
                                                      "g": constraints(z)}, options)
    lower = np.where(np.isfinite(nlp.lower), nlp.lower, -casadi.inf)
    upper = np.where(np.isfinite(nlp.upper), nlp.upper, casadi.inf)
    result = solver(x0=np.clip(z0, nlp.lower, nlp.upper), lbx=lower, ubx=upper,
                    lbg=nlp.constraint_lower, ubg=nlp.constraint_upper)
    stats = solver.stats()
    if failed:
        stats["evaluation_failure"] = failed[0]
    return np.asarray(result["x"]).ravel(), np.asarray(result["lam_g"]).ravel(), stats


def _evaluate(evaluate, arguments: list, name: str, size: int, failed: list[str]) -> np.ndarray:
    """``evaluate``'s values at casadi's arguments; NaN (size,) where that fails numerically or
    the time limit has passed, the reason appended to ``failed``."""
    try:
        deadline.check()        # IPOPT itself checks max_wall_time between iterations only
        return np.atleast_1d(evaluate([np.asarray(a).ravel() for a in arguments]))
    except STAGE_FAILURES as exc:
        failed.append(f"{name}: {type(exc).__name__}: {exc}")
        return np.full(size, np.nan)


def _callback(casadi, name: str, sizes: list[int], n_out: int, function, pattern,
              failed: list[str], jacobian=None):
    """A casadi Function of dense column inputs of ``sizes`` computed by ``function`` (numpy
    in, numpy out). Its output is sparse on ``pattern`` (rows, cols) when the output is a matrix
    (n_out columns then), or dense (n_out, 1) with ``jacobian`` giving the values of its
    Jacobian on ``pattern``. An evaluation that fails numerically returns NaN and appends its
    reason to ``failed``. casadi keeps no reference to the Python objects: the caller must
    hold the returned one while the solver lives."""
    rows, cols = pattern
    order = np.lexsort((rows, cols))                     # casadi's column-major order
    sparsity = casadi.Sparsity.triplet(n_out, sizes[0] if jacobian is not None else n_out,
                                       rows[order].tolist(), cols[order].tolist())

    class Function(casadi.Callback):
        def __init__(self, function_name: str, inputs: list[int], output, evaluate,
                     derivative=None) -> None:
            casadi.Callback.__init__(self)
            self.inputs, self.output, self.evaluate = inputs, output, evaluate
            self.derivative = derivative
            self.construct(function_name, {"enable_fd": False})

        def get_n_in(self) -> int:
            return len(self.inputs)

        def get_n_out(self) -> int:
            return 1

        def get_sparsity_in(self, i: int):
            return casadi.Sparsity.dense(self.inputs[i], 1)

        def get_sparsity_out(self, i: int):
            return self.output

        def eval(self, arg):
            values = _evaluate(self.evaluate, arg, self.name(), self.output.nnz(), failed)
            if self.output is sparsity:
                values = values[order]
            return [casadi.DM(self.output, values)]

        def has_jacobian(self) -> bool:
            return self.derivative is not None

        def has_jac_sparsity(self, oind: int, iind: int) -> bool:
            return self.derivative is not None

        def get_jac_sparsity(self, oind: int, iind: int, symmetric: bool):
            return sparsity          # or casadi takes the Jacobian to be dense

        def get_jacobian(self, jac_name, inames, onames, opts):
            self._jacobian = Function(jac_name, [sizes[0], n_out], sparsity,
                                      lambda a: self.derivative(a[0]))
            return self._jacobian

    if jacobian is not None:
        return Function(name, sizes, casadi.Sparsity.dense(n_out, 1), function, jacobian)
    return Function(name, sizes, sparsity, function)
