r"""Pontryagin's maximum principle as a two-point boundary-value problem for ``solve_bvp``.

For a problem

.. math::  \min_u J = \int_0^T L(t, x, u)\,dt, \quad \dot x = f(t, x, u), \quad
           \psi(x(0), \lambda(0), x(T), \lambda(T), p) = 0,

with the Hamiltonian :math:`H = L + \lambda^T f` strictly convex in u, the necessary conditions
are :math:`u^* = \arg\min_u H` and the canonical system

.. math::  \dot x = \partial H / \partial \lambda = f(x, u^*), \qquad
           \dot\lambda = -\partial H / \partial x \,|_{u^*},

a BVP in y = [x; lambda] of size 2 n_x with 2 n_x + n_p boundary conditions (n_p unknown
constants p, such as the multipliers of end-point constraints in transversality conditions).

A problem supplies u* and, at u*, f, dH/dx and L (:meth:`CanonicalProblem.canonical`), all
vectorised over the mesh nodes; this module builds the canonical system, its Jacobian by forward
differences of that analytic first-order right-hand side (all perturbations in one batched
call; the costate columns exactly where the problem gives them), the boundary conditions'
Jacobian by central differences, and runs ``solve_bvp``. On large meshes the evaluations are
shared among forked worker processes. A problem whose f or L depends on t (``time_varying``)
has no constant Hamiltonian; dH/dt = dH/dt|explicit holds instead.
"""

from __future__ import annotations

import itertools
import multiprocessing
import os
import time
from abc import ABC, abstractmethod
from concurrent.futures import Executor
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_bvp
from scipy.interpolate import make_interp_spline

from ...errors import InputError
from .. import deadline
from ..failures import STAGE_FAILURES, IterateDiverged, judged_arithmetic
from ..pool import worker_pool

__all__ = ["BVPResult", "CanonicalProblem", "CanonicalSystem", "OptimalControlProblem",
           "default_workers", "rate_scale", "solve_canonical"]


class CanonicalProblem(ABC):
    """What the indirect method needs of a problem, its canonical equations; every array is
    batched over m nodes (:class:`pinflex.methods.pontryagin.Pontryagin` makes one of a
    :class:`pinflex.Problem`).

    Attributes: ``n_state`` (n_x), ``n_control`` (n_u), ``n_parameters`` (n_p), ``duration`` (T).
    """

    n_state: int
    n_control: int
    n_parameters: int = 0
    duration: float

    @abstractmethod
    def canonical(self, x: np.ndarray, costate: np.ndarray, t: np.ndarray | None = None
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(u*, f, dH/dx, L) at x, costate (m, n_x) and times t (m,) s: shapes (m, n_u),
        (m, n_x), (m, n_x), (m,).

        u* = argmin_u H(t, x, u, lambda); f, L and the partial dH/dx (u held fixed, which at
        u* is the total derivative) are evaluated at u*. An autonomous problem ignores t
        (and may be called with None).
        """

    @abstractmethod
    def boundary_residual(self, x0: np.ndarray, costate0: np.ndarray, x1: np.ndarray,
                          costate1: np.ndarray, parameters: np.ndarray) -> np.ndarray:
        """The 2 n_x + n_p boundary conditions psi = 0, (2 n_x + n_p,)."""

    #: Optional: ``costate_jacobian(x, costate, t)`` -> d rhs / d costate (m, 2 n_x, n_x), when
    #: a problem can give it exactly; the state columns are then the only ones differenced.
    costate_jacobian = None

    #: True when f or L depend on t explicitly; H is then not constant along an optimum but
    #: obeys dH/dt = dH/dt|explicit.
    time_varying: bool = False

    def optimal_control(self, x: np.ndarray, costate: np.ndarray,
                        t: np.ndarray | None = None) -> np.ndarray:
        """u* along a trajectory, (m, n_u)."""
        return self.canonical(x, costate, t)[0]

    def hamiltonian(self, x: np.ndarray, costate: np.ndarray,
                    t: np.ndarray | None = None) -> np.ndarray:
        """H(t, x, u*, lambda) = L + lambda^T f along a trajectory, (m,)."""
        _, f, _, running = self.canonical(x, costate, t)
        return running + np.sum(costate * f, axis=1)


#: The former name of :class:`CanonicalProblem`.
OptimalControlProblem = CanonicalProblem


@dataclass
class EvaluationCounts:
    """How often solve_bvp asked for the right-hand side, its Jacobian and the BCs."""

    rhs: int = 0
    rhs_nodes: int = 0
    jacobian: int = 0
    jacobian_nodes: int = 0
    boundary: int = 0
    seconds_rhs: float = 0.0
    seconds_jacobian: float = 0.0


class CanonicalSystem:
    """The canonical equations of a problem in ``solve_bvp``'s conventions (z of shape (2 n_x, m)).

    solve_bvp sees scaled variables z = y / scale (``scale`` (2 n_x,), default ones). Its error
    test, |residual_i| / (1 + |dz_i/dt|) < tol, then holds each component to its own size: with
    scale_i the size of dy_i/dt, a fast costate of amplitude 1e3 is held to 1e-6 of that, not to
    1e-6 absolute where it crosses zero.
    """

    def __init__(self, problem: CanonicalProblem, scale: np.ndarray | None = None,
                 relative_step: float = 1e-7, workers: int = 1,
                 jacobian_stride: int | None = None) -> None:
        self.problem = problem
        self.n = 2 * problem.n_state
        self.scale = np.ones(self.n) if scale is None else np.asarray(scale, dtype=float)
        self.relative_step = relative_step
        self.counts = EvaluationCounts()
        self.workers = workers
        if jacobian_stride is not None and not (
                isinstance(jacobian_stride, int | np.integer)
                and not isinstance(jacobian_stride, bool) and jacobian_stride >= 1):
            raise InputError(f"jacobian_stride must be a positive integer or None, got "
                             f"{jacobian_stride!r}")
        self.jacobian_stride = jacobian_stride
        self._node_jacobian: tuple[np.ndarray, np.ndarray] | None = None
        self._pool: Executor | None = None

    # The mesh is split among processes only when a call evaluates the problem at this many
    # points (nodes times evaluations per node: a Jacobian makes about 15 per node): below, the
    # transfer of the arrays costs more than the evaluation.
    PARALLEL_EVALUATIONS = 1500

    def _rhs(self, z: np.ndarray, t: np.ndarray) -> np.ndarray:
        nx = self.problem.n_state
        y = z * self.scale[:, None]
        _, f, h_x, _ = self.problem.canonical(y[:nx].T, y[nx:].T, t)
        return np.vstack([f.T, -h_x.T]) / self.scale[:, None]

    def _split(self, method: str, z: np.ndarray, t: np.ndarray, per_node: int = 1) -> np.ndarray:
        """``method`` over the columns (nodes) of z at times t, shared among ``workers``
        processes when it makes ``per_node`` evaluations of the problem per node: this one
        takes the first part while the others take theirs."""
        m = z.shape[1]
        if (self.workers <= 1 or m * per_node < self.PARALLEL_EVALUATIONS
                or not self._start_pool()):
            return getattr(self, method)(z, t)
        bounds = np.linspace(0, m, self.workers + 1).astype(int)
        futures = [self._pool.submit(_evaluate_in_worker, method, z[:, a:b], t[a:b])
                   for a, b in itertools.pairwise(bounds[1:])]
        parts = [getattr(self, method)(z[:, :bounds[1]], t[:bounds[1]])]
        return np.concatenate(parts + [f.result() for f in futures], axis=-1)

    def _start_pool(self) -> bool:
        """A pool of workers forked from this process (so each holds a copy of the problem);
        False where fork is unavailable or the pool cannot start (then evaluate serially)."""
        if self._pool is not None:
            return True
        if "fork" not in multiprocessing.get_all_start_methods():
            self.workers = 1
            return False
        try:
            # workers that die with this process (a SIGKILL mid-refinement leaves none)
            self._pool = worker_pool(self.workers - 1, initializer=_adopt_in_worker,
                                     initargs=(self,))
        except (OSError, ValueError, AssertionError):
            self.workers = 1
            return False
        return True

    def close(self) -> None:
        """Stop the worker processes, if any."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    @staticmethod
    def _guard(y: np.ndarray) -> None:
        """Stop solve_bvp (by an exception that :func:`solve_canonical` turns into a failed
        result) at the solve's time limit, or at an iterate that left the finite numbers: from
        there, Newton's method cannot come back, and the model would refuse it anyway."""
        deadline.check()
        if not np.all(np.isfinite(y)):
            raise IterateDiverged("solve_bvp's iterate holds non-finite values")

    def fun(self, t: np.ndarray, y: np.ndarray, p: np.ndarray | None = None) -> np.ndarray:
        self._guard(y)
        start = time.perf_counter()
        out = self._split("_rhs", y, _times(t, y))
        self.counts.rhs += 1
        self.counts.rhs_nodes += y.shape[1]
        self.counts.seconds_rhs += time.perf_counter() - start
        return out

    def fun_jac(self, t: np.ndarray, y: np.ndarray, p: np.ndarray | None = None):
        """d rhs / dy, (n, n, m): forward differences, all perturbations in one batched call;
        the costate columns exactly instead when the problem has ``costate_jacobian``.

        With ``jacobian_stride`` s, only every s-th node (and the last) is evaluated and the
        nodes between are interpolated linearly in t; and when solve_bvp then asks for the
        interval midpoints of the same mesh, as it does next, they are the mean of their two
        nodes. That is an inexact Newton method: solve_bvp still tests the true residuals, so
        the solution is the same, and a Newton step may need another iteration (the
        interpolation error of the Jacobian is of order (omega s h)^2 / 8 for the fastest mode
        omega: below 1e-2 for s = 4 on a mesh fine enough for tol 1e-6).
        """
        self._guard(y)
        start = time.perf_counter()
        n, m = y.shape
        exact = self.problem.costate_jacobian
        columns = n // 2 if exact is not None else n
        if self.jacobian_stride and t is not None and m > 1:
            jacobian, evaluated = self._strided_jacobian(np.asarray(t, dtype=float), y,
                                                         columns + 1)
        else:
            jacobian = self._split("_jacobian", y, _times(t, y), per_node=columns + 1)
            evaluated = m
        self.counts.jacobian += 1
        self.counts.jacobian_nodes += evaluated * (columns + 1)
        self.counts.seconds_jacobian += time.perf_counter() - start
        if self.problem.n_parameters:
            return jacobian, np.zeros((n, self.problem.n_parameters, m))
        return jacobian

    def _strided_jacobian(self, t: np.ndarray, y: np.ndarray, per_node: int
                          ) -> tuple[np.ndarray, int]:
        """The Jacobian at every ``jacobian_stride``-th node, interpolated between, or at the
        midpoints of the last mesh from its nodes: (jacobian (n, n, m), nodes evaluated)."""
        last = self._node_jacobian
        self._node_jacobian = None
        if last is not None:
            nodes, node_jacobian = last
            if t.size == nodes.size - 1 and np.array_equal(t, nodes[:-1] + 0.5 * np.diff(nodes)):
                return 0.5 * (node_jacobian[..., :-1] + node_jacobian[..., 1:]), 0
        m = t.size
        picked = np.unique(np.concatenate([np.arange(0, m, self.jacobian_stride), [m - 1]]))
        jacobian = self._split("_jacobian", y[:, picked], t[picked], per_node=per_node)
        if picked.size < m:
            right = np.clip(np.searchsorted(picked, np.arange(m)), 1, picked.size - 1)
            left = right - 1
            weight = (t - t[picked[left]]) / (t[picked[right]] - t[picked[left]])
            jacobian = jacobian[..., left] * (1.0 - weight) + jacobian[..., right] * weight
        self._node_jacobian = (t.copy(), jacobian)
        return jacobian, picked.size

    def _jacobian(self, y: np.ndarray, t: np.ndarray) -> np.ndarray:
        n, m = y.shape
        exact = self.problem.costate_jacobian
        columns = n // 2 if exact is not None else n                  # differenced columns
        steps = self.relative_step * np.maximum(1.0, np.abs(y[:columns]))
        perturbed = np.repeat(y[:, None, :], columns + 1, axis=1)     # (n, columns + 1, m)
        index = np.arange(columns)
        perturbed[index, index + 1, :] += steps
        values = self._rhs(perturbed.reshape(n, -1), np.tile(t, columns + 1)).reshape(
            n, columns + 1, m)
        jacobian = np.empty((n, n, m))
        jacobian[:, :columns] = (values[:, 1:, :] - values[:, :1, :]) / steps[None, :, :]
        if exact is not None:
            nx, scale = n // 2, self.scale
            unscaled = y * scale[:, None]
            costate_columns = exact(unscaled[:nx].T, unscaled[nx:].T, t)   # (m, n, nx)
            jacobian[:, nx:] = (np.transpose(costate_columns, (1, 2, 0))
                                * scale[None, nx:, None] / scale[:, None, None])
        return jacobian

    def bc(self, za: np.ndarray, zb: np.ndarray, p: np.ndarray | None = None) -> np.ndarray:
        self.counts.boundary += 1
        nx = self.problem.n_state
        p = np.zeros(0) if p is None else p
        ya, yb = za * self.scale, zb * self.scale
        return self.problem.boundary_residual(ya[:nx], ya[nx:], yb[:nx], yb[nx:], p)

    def bc_jac(self, ya: np.ndarray, yb: np.ndarray, p: np.ndarray | None = None):
        """Central differences of the boundary conditions: (dbc/dya, dbc/dyb[, dbc/dp])."""
        p = np.zeros(0) if p is None else np.asarray(p, dtype=float)
        z = np.concatenate([ya, yb, p])
        n = self.n
        columns = []
        for i in range(z.size):
            step = 1e-7 * max(1.0, abs(z[i]))
            hi, lo = z.copy(), z.copy()
            hi[i] += step
            lo[i] -= step
            columns.append((self.bc(hi[:n], hi[n:2 * n], hi[2 * n:])
                            - self.bc(lo[:n], lo[n:2 * n], lo[2 * n:])) / (2.0 * step))
        jacobian = np.array(columns).T
        if self.problem.n_parameters:
            return jacobian[:, :n], jacobian[:, n:2 * n], jacobian[:, 2 * n:]
        return jacobian[:, :n], jacobian[:, n:2 * n]


_WORKER_SYSTEM: CanonicalSystem | None = None


def _adopt_in_worker(system: CanonicalSystem) -> None:
    global _WORKER_SYSTEM
    _WORKER_SYSTEM = system
    _WORKER_SYSTEM.workers = 1                    # a worker evaluates its part itself


def _evaluate_in_worker(method: str, z: np.ndarray, t: np.ndarray) -> np.ndarray:
    return getattr(_WORKER_SYSTEM, method)(z, t)


def _times(t: np.ndarray | None, y: np.ndarray) -> np.ndarray:
    """The nodes' times as an array (m,), also when the caller had none to give."""
    return np.full(y.shape[1], np.nan) if t is None else np.broadcast_to(t, (y.shape[1],))


def default_workers() -> int:
    """Processes for one solve: the CPUs this process may use, at most 4."""
    try:
        available = len(os.sched_getaffinity(0))
    except AttributeError:
        available = os.cpu_count() or 1
    return max(1, min(4, available))


class ScaledInterpolant:
    """y(t) = scale * z(t) from solve_bvp's interpolant z of the scaled variables: (2 n_x,) for
    a scalar t, (2 n_x, m) for times (m,). A class, not a closure, so results can be pickled
    (sent between processes)."""

    def __init__(self, interpolant: object, scale: np.ndarray) -> None:
        self.interpolant, self.scale = interpolant, scale

    def __call__(self, t: np.ndarray) -> np.ndarray:
        return self.interpolant(t) * (self.scale[:, None] if np.ndim(t) else self.scale)


@dataclass
class BVPResult:
    """solve_bvp's answer with the diagnostics a user needs to judge it.

    ``max_residual`` is the largest relative residual of the collocation (solve_bvp's measure,
    to compare with ``tol``) and ``max_residual_time`` the middle of the interval where it sits;
    ``bc_residual`` the largest absolute boundary-condition residual.
    """

    success: bool
    status: int
    message: str
    t: np.ndarray
    y: np.ndarray
    parameters: np.ndarray
    interpolant: object
    niter: int
    n_nodes: int
    max_residual: float
    max_residual_time: float
    bc_residual: float
    tol: float
    seconds: float
    counts: EvaluationCounts = field(default_factory=EvaluationCounts)
    residuals: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def describe(self) -> str:
        verdict = "converged" if self.success else "FAILED"
        return (f"solve_bvp {verdict} (status {self.status}: {self.message}); "
                f"{self.niter} iterations, {self.n_nodes} nodes, max relative residual "
                f"{self.max_residual:.2e} at t = {self.max_residual_time:.3f} s (tol {self.tol:g}), "
                f"boundary residual {self.bc_residual:.1e}, {self.seconds:.2f} s")


def solve_canonical(problem: CanonicalProblem, t: np.ndarray, y: np.ndarray,
                    parameters: np.ndarray | None = None, tol: float = 1e-6,
                    max_nodes: int = 20000, bc_tol: float | None = None,
                    scale: np.ndarray | None = None, workers: int = 1,
                    jacobian_stride: int | None = None) -> BVPResult:
    """Solve the canonical BVP of ``problem`` from the guess y (2 n_x, m) on the mesh t (m,).

    ``scale`` (2 n_x,) is the size of each component's rate (see :class:`CanonicalSystem`);
    :func:`rate_scale` estimates it from an earlier solution. ``workers`` > 1 shares the
    evaluations on large meshes among that many processes. The result is in y, unscaled.
    """
    system = CanonicalSystem(problem, scale, workers=workers, jacobian_stride=jacobian_stride)
    s = system.scale[:, None]
    p = None if not problem.n_parameters else np.asarray(parameters, dtype=float)
    start = time.perf_counter()
    try:
        with judged_arithmetic():           # a diverging iterate is judged by _guard
            sol = solve_bvp(system.fun, system.bc, t, np.asarray(y) / s, p=p,
                            fun_jac=system.fun_jac, bc_jac=system.bc_jac, tol=tol,
                            max_nodes=max_nodes, bc_tol=tol if bc_tol is None else bc_tol)
    except STAGE_FAILURES as exc:
        return _stopped(system, t, np.asarray(y, dtype=float), parameters, tol,
                        time.perf_counter() - start, exc)
    finally:
        system.close()
    seconds = time.perf_counter() - start
    residuals = np.asarray(sol.rms_residuals)
    worst = int(np.argmax(residuals)) if residuals.size else 0
    params = np.zeros(0) if sol.p is None else np.asarray(sol.p)
    bc_value = system.bc(sol.y[:, 0], sol.y[:, -1], params)
    unscaled = ScaledInterpolant(sol.sol, system.scale)
    return BVPResult(
        success=bool(sol.success), status=int(sol.status), message=str(sol.message),
        t=sol.x, y=sol.y * s, parameters=params, interpolant=unscaled, niter=int(sol.niter),
        n_nodes=int(sol.x.size), max_residual=float(residuals.max()) if residuals.size else 0.0,
        max_residual_time=float(0.5 * (sol.x[worst] + sol.x[worst + 1])) if sol.x.size > 1 else 0.0,
        bc_residual=float(np.max(np.abs(bc_value))), tol=tol, seconds=seconds,
        counts=system.counts, residuals=residuals)


#: Statuses beyond solve_bvp's own 0-3, for stages that pinflex stopped.
STATUS_NUMERICAL_FAILURE = 4
STATUS_TIME_LIMIT = 5


def _stopped(system: CanonicalSystem, t: np.ndarray, y: np.ndarray,
             parameters: np.ndarray | None, tol: float, seconds: float,
             exc: Exception) -> BVPResult:
    """The failed result of a solve stopped by ``exc`` (one of :data:`STAGE_FAILURES`): the
    guess it started from, its status and the reason."""
    if isinstance(exc, deadline.TimeLimitReached):
        status, message = STATUS_TIME_LIMIT, "stopped at the solve's time limit"
    else:
        status, message = (STATUS_NUMERICAL_FAILURE,
                           f"numerical failure ({type(exc).__name__}: {exc})")
    params = np.zeros(0) if parameters is None else np.asarray(parameters, dtype=float)
    guess = make_interp_spline(t, y, k=1, axis=1, check_finite=False)
    return BVPResult(success=False, status=status, message=message, t=np.asarray(t, dtype=float),
                     y=y, parameters=params, interpolant=guess,
                     niter=0, n_nodes=int(np.size(t)), max_residual=float("inf"),
                     max_residual_time=0.0, bc_residual=float("inf"), tol=tol, seconds=seconds,
                     counts=system.counts)


def rate_scale(problem: CanonicalProblem, t: np.ndarray, y: np.ndarray,
               floor: float = 1e-3) -> np.ndarray:
    """Per-component scale for :func:`solve_canonical`: the larger of max |y_i| and max |dy_i/dt|
    along a solution, and at least ``floor`` times the largest scale of its half (states or
    costates), so that a component that stays zero is not held to zero absolutely."""
    rhs = CanonicalSystem(problem)._rhs(y, t)
    size = np.maximum(np.abs(y).max(axis=1), np.abs(rhs).max(axis=1))
    nx = problem.n_state
    for half in (slice(0, nx), slice(nx, 2 * nx)):
        size[half] = np.maximum(size[half], floor * max(size[half].max(), 1e-12))
    return size
