r"""Direct collocation: the same optimal-control problems as an NLP, solved by IPOPT.

Hermite-Simpson in separated form (order 4 in the states), on a mesh of K intervals
t_0 < ... < t_K, with the states and controls w = [x, u] (u = ddtheta, the paper's control) at
the 2K + 1 collocation points: the nodes and the interval midpoints t_{k+1/2}. On interval k
(h = t_{k+1} - t_k, f = f(x, u) = [dq, u, R1(x, u)]):

.. math::  x_{k+1} - x_k - \tfrac{h}{6} (f_k + 4 f_{k+1/2} + f_{k+1}) = 0 \quad\text{(Simpson)},
           \qquad x_{k+1/2} - \tfrac12 (x_k + x_{k+1}) - \tfrac{h}{8} (f_k - f_{k+1}) = 0
           \quad\text{(Hermite)},

and the cost is Simpson's rule of the running cost Omega(x, R2(x, u), t) over the same points.
The ends are the problem's: a joint end fixes theta, a tip end adds sigma(theta) = p as two
constraints, and both are at rest and undeformed (for the rigid tip held on a path,
:class:`~pinflex.PathConstrained`, the rigid tip sits on the path at every point instead and
only its free joints' rates are fixed at the end, as in its Pontryagin form). Every Jacobian is
built from :meth:`pinflex.FlexibleArm.acceleration_control_derivatives_batch`, sparse with a
structure fixed at set-up; the Hessian is IPOPT's limited-memory quasi-Newton one.

Limits are plain NLP bounds: |tau_i| <= tau_max as bounds on the constraint rows R2(x, u),
|dtheta_i| <= v_max as bounds on the variables, |e| <= e_max (a path problem's tracking error)
as bounds on |e|^2.

**Costates from the multipliers.** With IPOPT's Lagrangian f + nu^T c, stationarity in the
midpoint variables and the nodes gives, to the order of the scheme, lambda(t_{k+1/2}) = -nu_k
(nu_k: the Simpson rows' multipliers) and lambda' = 3 mu_k / (2 h) (mu_k: the Hermite rows'),
so lambda(t_k) ~ -nu_k - 3/4 mu_k and lambda(t_{k+1}) ~ -nu_k + 3/4 mu_k. A tip end's
transversality multipliers follow from lambda_theta = zeta^T nu_end by least squares. These are
the estimates with which :func:`pinflex.solve` warm-starts Pontryagin's solver from a direct
solution.

IPOPT comes from casadi (its bundled build, with MUMPS), driven through casadi callbacks to
the functions here: casadi's own algorithmic differentiation is not used.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from .errors import ConvergenceWarning, InputError
from .path_problems import PathConstrained, PathTracking
from .problems import PointToPoint
from .solution import TrajectoryMeasures

__all__ = ["DirectSolution", "HermiteSimpson", "solve_direct"]


class HermiteSimpson:
    """The NLP of ``problem`` on ``mesh``: variables, bounds, cost and constraints with their
    derivatives. ``mesh`` is a number of uniform intervals or the increasing node times (s)
    from 0 to the problem's duration.

    Variables z = [w_0, w_{1/2}, w_1, ..., w_K], w = [x (2n), u (N)]: (2K + 1)(2n + N).
    Constraint rows: per interval [Simpson (2n), Hermite (2n)]; then the tip ends' sigma(theta)
    - p (2 each); then, for :class:`~pinflex.PathConstrained`, sigma(theta_j) - sigma_d(t_j)
    (2 per point after the first); then the limit rows at every point, in units of their
    limits: tau_i / tau_max,i in [-1, 1] and |e|^2 / e_max^2 <= 1.
    """

    def __init__(self, problem: PointToPoint, mesh: int | np.ndarray = 100,
                 tracking_limit: float | None = None) -> None:
        if not isinstance(problem, PointToPoint):
            raise InputError(f"direct collocation takes a pinflex problem, got "
                             f"{type(problem).__name__}")
        self.problem = problem
        self.torque_limit, self.speed_limit = problem.torque_limit, problem.speed_limit
        # the limits become bounds; the cost is the problem's without its speed barrier
        self.cost_problem = problem.without_limits() if (
            self.torque_limit is not None or self.speed_limit is not None) else problem
        self.constrained = isinstance(problem, PathConstrained)
        if self.constrained:
            # the constraint is exact here: the cost is Eq. 44's without the PMP form's
            # regularisation penalty
            self.cost_problem = PathTracking(problem.arm, problem.path, problem.weights)
        if tracking_limit is not None:
            if not isinstance(problem, PathTracking):
                raise InputError("tracking_limit needs a path problem (PathTracking)")
            if not (isinstance(tracking_limit, int | float) and np.isfinite(tracking_limit)
                    and tracking_limit > 0):
                raise InputError(f"tracking_limit must be a positive distance in m, got "
                                 f"{tracking_limit!r}")
        self.tracking_limit = tracking_limit
        self.nodes = self._mesh(mesh, problem.duration)
        arm = problem.arm
        self.arm = arm
        self.nx, self.nu = arm.nx, arm.n_joints
        self.width = self.nx + self.nu
        self.h = np.diff(self.nodes)
        k = self.h.size
        self.n_intervals = k
        self.times = np.empty(2 * k + 1)
        self.times[0::2] = self.nodes
        self.times[1::2] = self.nodes[:-1] + 0.5 * self.h
        self.n_points = self.times.size
        self.n_variables = self.n_points * self.width
        # Simpson's weights of the running cost
        self.quadrature = np.zeros(self.n_points)
        self.quadrature[0:-1:2] += self.h / 6.0
        self.quadrature[2::2] += self.h / 6.0
        self.quadrature[1::2] = 4.0 * self.h / 6.0
        self.tip_ends = [(0 if name == "start" else self.n_points - 1, end.position)
                         for name, end in (("start", problem.start), ("goal", problem.goal))
                         if end.kind == "tip" and not self.constrained]
        self._data = arm.create_data()
        self._bounds()
        self._structure()
        self._cache: dict[str, tuple[bytes, object]] = {}

    @staticmethod
    def _mesh(mesh: int | np.ndarray, duration: float) -> np.ndarray:
        if isinstance(mesh, int | np.integer):
            if mesh < 2:
                raise InputError(f"the mesh needs at least 2 intervals, got {mesh}")
            return np.linspace(0.0, duration, int(mesh) + 1)
        nodes = np.asarray(mesh, dtype=float)
        if (nodes.ndim != 1 or nodes.size < 3 or not np.all(np.isfinite(nodes))
                or np.any(np.diff(nodes) <= 0.0) or abs(nodes[0]) > 1e-12
                or abs(nodes[-1] - duration) > 1e-9 * duration):
            raise InputError(f"mesh must be increasing node times from 0 to the duration "
                             f"{duration:g} s (at least 3), or a number of intervals")
        return nodes

    # ------------------------------------------------------------------ layout
    def split(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """States (P, 2n) and controls (P, N) at the collocation points."""
        w = z.reshape(self.n_points, self.width)
        return w[:, :self.nx], w[:, self.nx:]

    def join(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.hstack([x, u]).ravel()

    def _bounds(self) -> None:
        problem, arm = self.problem, self.arm
        nj, nq, nx = arm.n_joints, arm.nq, self.nx
        lower = np.full((self.n_points, self.width), -np.inf)
        upper = np.full((self.n_points, self.width), np.inf)
        if self.speed_limit is not None:
            lower[:, nq:nq + nj] = -self.speed_limit
            upper[:, nq:nq + nj] = self.speed_limit
        rest = np.zeros(nx - nj)
        lower[0, nj:nx] = upper[0, nj:nx] = rest              # at rest, undeformed
        if self.constrained:
            lower[-1, nj:nq] = upper[-1, nj:nq] = 0.0
            lower[-1, nq + nj:nx] = upper[-1, nq + nj:nx] = 0.0
            free = nq + problem.free_joints
            lower[-1, free] = upper[-1, free] = 0.0
        else:
            lower[-1, nj:nx] = upper[-1, nj:nx] = rest
        for row, end in ((0, problem.start), (-1, problem.goal)):
            if end.kind == "joints" or (self.constrained and row == 0):
                lower[row, :nj] = upper[row, :nj] = end.theta
        self.lower, self.upper = lower.ravel(), upper.ravel()

        rows_lower, rows_upper = [np.zeros(2 * nx * self.n_intervals)], []
        rows_lower.append(np.zeros(2 * len(self.tip_ends)))
        if self.constrained:
            rows_lower.append(np.zeros(2 * (self.n_points - 1)))
        rows_upper = [bound.copy() for bound in rows_lower]
        # the limit rows in units of their limits, so that IPOPT's tolerances are relative
        if self.torque_limit is not None:
            rows_lower.append(np.full(self.n_points * nj, -1.0))
            rows_upper.append(np.full(self.n_points * nj, 1.0))
        if self.tracking_limit is not None:
            rows_lower.append(np.full(self.n_points, -np.inf))
            rows_upper.append(np.ones(self.n_points))
        self.constraint_lower = np.concatenate(rows_lower)
        self.constraint_upper = np.concatenate(rows_upper)
        self.n_constraints = self.constraint_lower.size

    def _structure(self) -> None:
        """The constraint Jacobian's nonzero (row, column) pairs, in the order
        :meth:`constraint_jacobian` returns its values."""
        nx, width, nj = self.nx, self.width, self.nu
        rows, cols = [], []

        def block(row0: int, n_rows: int, point: int, n_cols: int = width) -> None:
            r, c = np.meshgrid(row0 + np.arange(n_rows), point * width + np.arange(n_cols),
                               indexing="ij")
            rows.append(r.ravel())
            cols.append(c.ravel())

        for k in range(self.n_intervals):
            for kind in range(2):                      # Simpson, Hermite
                row0 = (2 * k + kind) * nx
                for point in (2 * k, 2 * k + 1, 2 * k + 2):
                    block(row0, nx, point)
        row = 2 * nx * self.n_intervals
        self._tip_rows = row
        for point, _ in self.tip_ends:
            block(row, 2, point, nj)
            row += 2
        self._path_rows = row
        if self.constrained:
            for point in range(1, self.n_points):
                block(row, 2, point, nj)
                row += 2
        self._torque_rows = row
        if self.torque_limit is not None:
            for point in range(self.n_points):
                block(row, nj, point)
                row += nj
        self._tracking_rows = row
        if self.tracking_limit is not None:
            for point in range(self.n_points):
                block(row, 1, point, self.arm.nq)
                row += 1
        self.jacobian_rows = np.concatenate(rows)
        self.jacobian_cols = np.concatenate(cols)
        upper = np.triu_indices(width)
        offsets = (np.arange(self.n_points) * width)[:, None]
        self.hessian_rows = (offsets + upper[0]).ravel()
        self.hessian_cols = (offsets + upper[1]).ravel()

    # ------------------------------------------------------------------ evaluations
    def _values(self, z: np.ndarray) -> dict:
        key = z.tobytes()
        cached = self._cache.get("values")
        if cached is not None and cached[0] == key:
            return cached[1]
        x, u = self.split(z)
        ddphi, tau = self.arm.acceleration_control_batch(x, u, self._data)
        values = {"x": x, "u": u, "tau": tau,
                  "f": np.concatenate([x[:, self.arm.nq:], u, ddphi], axis=1)}
        self._cache["values"] = (key, values)
        return values

    def _derivatives(self, z: np.ndarray):
        key = z.tobytes()
        cached = self._cache.get("derivatives")
        if cached is not None and cached[0] == key:
            return cached[1]
        x, u = self.split(z)
        result = self.arm.acceleration_control_derivatives_batch(x, u, self._data)
        self._cache["derivatives"] = (key, result)
        return result

    def objective(self, z: np.ndarray) -> float:
        """J = sum_j w_j Omega(x_j, tau_j, t_j), Simpson's rule."""
        return sum(self.cost_terms(z).values())

    def cost_terms(self, z: np.ndarray) -> dict[str, float]:
        """J split by the running cost's terms."""
        values = self._values(z)
        terms = self.cost_problem.cost_terms(values["x"], values["tau"], self.times)
        return {name: float(self.quadrature @ value) for name, value in terms.items()}

    def objective_gradient(self, z: np.ndarray) -> np.ndarray:
        """dJ/dz (n_variables,): Omega's state gradient at fixed tau plus its torque term
        through R2's derivatives."""
        x, u = self.split(z)
        zero = np.zeros(self.n_constraints)
        return self._nonlinear_gradient(x, u, 1.0, zero, self._derivatives(z)).ravel()

    def _nonlinear_gradient(self, x: np.ndarray, u: np.ndarray, sigma: float,
                            multipliers: np.ndarray, d=None) -> np.ndarray:
        """d/dw_j of the Lagrangian sigma J + multipliers^T c, point by point (P, 2n + N),
        without the terms linear in w (they do not reach the Hessian, which is block diagonal
        because every row couples the points only linearly)."""
        d = d if d is not None else self.arm.acceleration_control_derivatives_batch(
            x, u, self._data)
        nx, nj, nq = self.nx, self.nu, self.arm.nq
        state, _ = self.cost_problem._running_cost(x, d.tau, self.times)
        torque = 2.0 * self.cost_problem.weights.w_tau * d.tau                  # dOmega/dtau
        price = (sigma * self.quadrature)[:, None] * torque                    # (P, N)
        modal = self._modal_price(multipliers)                                 # (P, M)
        if self.torque_limit is not None:
            price = price + (multipliers[self._torque_rows:self._tracking_rows].reshape(-1, nj)
                             / self.torque_limit)
        gradient = np.empty((self.n_points, self.width))
        gradient[:, :nx] = (sigma * self.quadrature[:, None] * state
                            + np.einsum("kn,kni->ki", price, d.tau_dx)
                            + np.einsum("km,kmi->ki", modal, d.ddphi_dx))
        gradient[:, nx:] = (np.einsum("kn,knj->kj", price, d.tau_du)
                            + np.einsum("km,kmj->kj", modal, d.ddphi_du))
        row = self._tip_rows
        for point, _ in self.tip_ends:
            zeta = self.arm.tip_jacobian(x[point, :nj], self._data)
            gradient[point, :nj] += zeta.T @ multipliers[row:row + 2]
            row += 2
        if self.constrained:
            path = multipliers[self._path_rows:self._torque_rows].reshape(-1, 2)
            zeta = self._path_tip(x)["jacobian"]
            gradient[1:, :nj] += np.einsum("kij,ki->kj", zeta, path)
        if self.tracking_limit is not None:
            error, jacobian = self.problem.tracking_error(x, self.times)
            weight = multipliers[self._tracking_rows:] / self.tracking_limit**2
            gradient[:, :nq] += 2.0 * weight[:, None] * np.einsum("ki,kij->kj", error, jacobian)
        return gradient

    def _path_tip(self, x: np.ndarray) -> dict[str, np.ndarray]:
        """The rigid tip's position (P - 1, 2) and Jacobian zeta (P - 1, 2, N) at the points
        after the first, where the constrained path problem holds it on the path."""
        theta = x[1:, :self.nu]
        still = np.zeros_like(theta)
        return self.arm.rigid_tip_motion_batch(theta, still, still, self._data)

    def _modal_price(self, multipliers: np.ndarray) -> np.ndarray:
        """The defect rows' multipliers on R1(w_j), summed over the rows at each point (P, M):
        Simpson's -h/6 (-4h/6 at the midpoint), Hermite's -h/8 at the left node, +h/8 at the
        right."""
        nx, k = self.nx, self.n_intervals
        defect = multipliers[:2 * nx * k].reshape(k, 2, nx)[:, :, self.nx - self.arm.n_modes:]
        simpson, hermite = defect[:, 0], defect[:, 1]
        h = self.h[:, None]
        price = np.zeros((self.n_points, self.arm.n_modes))
        price[0:-1:2] += -h / 6.0 * simpson - h / 8.0 * hermite
        price[1::2] = -4.0 * h / 6.0 * simpson
        price[2::2] += -h / 6.0 * simpson + h / 8.0 * hermite
        return price

    def lagrangian_hessian(self, z: np.ndarray, sigma: float,
                           multipliers: np.ndarray) -> np.ndarray:
        """The Hessian of sigma J + multipliers^T c: its block-diagonal upper triangles at
        (:attr:`hessian_rows`, :attr:`hessian_cols`), by forward differences of the analytic
        point gradients (one batched evaluation per variable of a point, 2n + N + 1 in all)."""
        x, u = self.split(z)
        w = z.reshape(self.n_points, self.width)
        base = self._nonlinear_gradient(x, u, sigma, multipliers)
        blocks = np.empty((self.n_points, self.width, self.width))
        steps = 1e-7 * np.maximum(1.0, np.abs(w))
        for i in range(self.width):
            shifted = w.copy()
            shifted[:, i] += steps[:, i]
            grad = self._nonlinear_gradient(shifted[:, :self.nx], shifted[:, self.nx:], sigma,
                                            multipliers)
            blocks[:, i] = (grad - base) / steps[:, i:i + 1]
        blocks = 0.5 * (blocks + np.swapaxes(blocks, 1, 2))
        upper = np.triu_indices(self.width)
        return blocks[:, upper[0], upper[1]].ravel()

    def constraints(self, z: np.ndarray) -> np.ndarray:
        """The constraint rows (n_constraints,), in the order of the class docstring."""
        values = self._values(z)
        x, f = values["x"], values["f"]
        a, m, b = x[0:-1:2], x[1::2], x[2::2]
        fa, fm, fb = f[0:-1:2], f[1::2], f[2::2]
        h = self.h[:, None]
        defects = np.empty((self.n_intervals, 2, self.nx))
        defects[:, 0] = b - a - h / 6.0 * (fa + 4.0 * fm + fb)
        defects[:, 1] = m - 0.5 * (a + b) - h / 8.0 * (fa - fb)
        rows = [defects.ravel()]
        nj = self.nu
        for point, position in self.tip_ends:
            rows.append(self.arm.rigid_tip(x[point, :nj], self._data) - position)
        if self.constrained:
            tip = self._path_tip(x)["position"]
            rows.append((tip - self.problem.desired_tip(self.times[1:])).ravel())
        if self.torque_limit is not None:
            rows.append((values["tau"] / self.torque_limit).ravel())
        if self.tracking_limit is not None:
            error, _ = self.problem.tracking_error(x, self.times)
            rows.append(np.sum(error**2, axis=1) / self.tracking_limit**2)
        return np.concatenate(rows)

    def constraint_jacobian(self, z: np.ndarray) -> np.ndarray:
        """The values of dc/dz at (:attr:`jacobian_rows`, :attr:`jacobian_cols`)."""
        x, _ = self.split(z)
        d = self._derivatives(z)
        arm, nx, nj, nq = self.arm, self.nx, self.nu, self.arm.nq
        p = self.n_points
        # df/dw at every point, (P, 2n, 2n + N)
        df = np.zeros((p, nx, self.width))
        df[:, :nq, nq:nx] = np.eye(nq)
        df[:, nq:nq + nj, nx:] = np.eye(nj)
        df[:, nq + nj:, :nx] = d.ddphi_dx
        df[:, nq + nj:, nx:] = d.ddphi_du
        identity = np.zeros((nx, self.width))
        identity[:, :nx] = np.eye(nx)
        h = self.h[:, None, None]
        dfa, dfm, dfb = df[0:-1:2], df[1::2], df[2::2]
        blocks = np.empty((self.n_intervals, 2, 3, nx, self.width))
        blocks[:, 0, 0] = -identity - h / 6.0 * dfa
        blocks[:, 0, 1] = -4.0 * h / 6.0 * dfm
        blocks[:, 0, 2] = identity - h / 6.0 * dfb
        blocks[:, 1, 0] = -0.5 * identity - h / 8.0 * dfa
        blocks[:, 1, 1] = identity
        blocks[:, 1, 2] = -0.5 * identity + h / 8.0 * dfb
        values = [blocks.ravel()]
        for point, _ in self.tip_ends:
            values.append(arm.tip_jacobian(x[point, :nj], self._data).ravel())
        if self.constrained:
            values.append(self._path_tip(x)["jacobian"].ravel())
        if self.torque_limit is not None:
            values.append((np.concatenate([d.tau_dx, d.tau_du], axis=2)
                           / self.torque_limit[:, None]).ravel())
        if self.tracking_limit is not None:
            error, jacobian = self.problem.tracking_error(x, self.times)
            values.append((2.0 * np.einsum("ki,kij->kj", error, jacobian)
                           / self.tracking_limit**2).ravel())
        return np.concatenate(values)

    # ------------------------------------------------------------------ guesses and costates
    def initial_guess(self) -> np.ndarray:
        """The problem's own guess (quintic joints, or the rigid tip on the path) at the
        points, with u its joint accelerations."""
        t, y, _ = self.problem.initial_guess(max(201, self.n_points))
        x = np.array([np.interp(self.times, t, row) for row in y[:self.nx]]).T
        nq, nj = self.arm.nq, self.nu
        rates = y[nq:nq + nj]
        u = np.array([np.interp(self.times, t, np.gradient(row, t, edge_order=2))
                      for row in rates]).T
        return self.join(x, u)

    def from_trajectory(self, t: np.ndarray, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Variables interpolated from a trajectory sampled at t (a solution of a neighbour)."""
        fraction = t / t[-1]
        s = self.times / self.times[-1]
        xs = np.array([np.interp(s, fraction, column) for column in x.T]).T
        us = np.array([np.interp(s, fraction, column) for column in u.T]).T
        return self.join(xs, us)

    def costate_estimate(self, z: np.ndarray, multipliers: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray]:
        """lambda at the points (P, 2n) and the tip goal's transversality multipliers, from
        the defect multipliers (see the module docstring)."""
        nx = self.nx
        defect = multipliers[:2 * nx * self.n_intervals].reshape(self.n_intervals, 2, nx)
        simpson, hermite = defect[:, 0], defect[:, 1]
        costate = np.empty((self.n_points, nx))
        costate[1::2] = -simpson
        left = -simpson - 0.75 * hermite          # lambda at each interval's first node
        right = -simpson + 0.75 * hermite         # ... and at its last
        costate[0] = left[0]
        costate[-1] = right[-1]
        costate[2:-1:2] = 0.5 * (right[:-1] + left[1:])
        parameters = []
        x, _ = self.split(z)
        nj = self.nu
        for end, row in ((self.problem.start, 0), (self.problem.goal, -1)):
            if end.kind == "tip" and not self.constrained:
                zeta = self.arm.tip_jacobian(x[row, :nj], self._data)
                parameters.append(np.linalg.lstsq(zeta.T, costate[row, :nj], rcond=None)[0])
        return costate, (np.concatenate(parameters) if parameters else np.zeros(0))


@dataclass
class DirectSolution(TrajectoryMeasures):
    """A direct-collocation solution. Arrays at the 2K + 1 collocation points: t (P,) s,
    x (P, 2n), u (P, N) rad/s^2, tau (P, N) N m, delta (P,) m, costate (P, 2n) estimated from
    the multipliers; parameters: the tip ends' transversality multipliers (estimated). cost J
    (Simpson's rule of the running cost on the collocation points) and cost_terms; converged
    (IPOPT's own verdict); diagnostics: IPOPT's status, iterations, evaluations, seconds, the
    largest constraint violation."""

    problem: PointToPoint
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    tau: np.ndarray
    costate: np.ndarray
    parameters: np.ndarray
    cost: float
    cost_terms: dict
    converged: bool
    diagnostics: dict = field(default_factory=dict)

    @property
    def delta(self) -> np.ndarray:
        arm = self.problem.arm
        return self.x[:, arm.n_joints:arm.nq].sum(axis=1)

    def summary(self) -> str:
        d = self.diagnostics
        verdict = "converged" if self.converged else "NOT converged"
        return (f"direct collocation {verdict} ({d.get('status')}): J = {self.cost:.6g}, "
                f"{d.get('iterations')} IPOPT iterations, {d.get('seconds', 0.0):.2f} s, "
                f"{d.get('intervals')} intervals, largest constraint violation "
                f"{d.get('constraint_violation', float('nan')):.2e}")

    def __repr__(self) -> str:
        return f"<pinflex.DirectSolution: {self.summary()}>"


def solve_direct(problem: PointToPoint, mesh: int | np.ndarray = 100, tol: float = 1e-8,
                 max_iterations: int = 3000, tracking_limit: float | None = None,
                 guess: object | None = None, verbose: bool = False) -> DirectSolution:
    """Solve ``problem`` by Hermite-Simpson collocation on ``mesh`` (intervals, or node times)
    with IPOPT to ``tol`` (its scaled KKT tolerance).

    The problem's torque and speed limits are hard bounds here (no smoothing, no barrier), and
    ``tracking_limit`` (m) bounds a path problem's tracking error |e|. ``guess``, a
    :class:`pinflex.Solution` or :class:`DirectSolution` of a neighbouring problem, replaces
    the problem's default guess. A run that IPOPT does not call a success returns
    ``converged = False``, warns with :class:`pinflex.ConvergenceWarning`, and says why in
    ``diagnostics``.
    """
    if not (0.0 < tol < 1.0):
        raise InputError(f"tol must lie in (0, 1), got {tol!r}")
    if not (isinstance(max_iterations, int) and max_iterations >= 1):
        raise InputError(f"max_iterations must be a positive integer, got {max_iterations!r}")
    nlp = HermiteSimpson(problem, mesh, tracking_limit)
    if guess is None:
        z0 = nlp.initial_guess()
    else:
        if not hasattr(guess, "x") or guess.x.shape[1] != nlp.nx:
            raise InputError("guess must be a pinflex.Solution or DirectSolution of a problem "
                             f"on an arm with {nlp.nx} states")
        z0 = nlp.from_trajectory(guess.t, guess.x, guess.u)
    start = time.perf_counter()
    z, multipliers, stats = _ipopt(nlp, z0, tol, max_iterations, verbose)
    seconds = time.perf_counter() - start
    x, u = nlp.split(z)
    tau = nlp._values(z)["tau"]
    costate, parameters = nlp.costate_estimate(z, multipliers)
    residual = nlp.constraints(z)
    violation = float(np.max(np.maximum(nlp.constraint_lower - residual,
                                        residual - nlp.constraint_upper), initial=0.0))
    converged = bool(stats["success"])
    diagnostics = {"status": stats["return_status"], "iterations": int(stats["iter_count"]),
                   "seconds": seconds, "intervals": nlp.n_intervals,
                   "constraint_violation": violation, "tol": tol,
                   "evaluations": {name: int(stats.get(f"n_call_{name}", 0))
                                   for name in ("nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g")}}
    terms = nlp.cost_terms(z)
    solution = DirectSolution(problem, nlp.times.copy(), x.copy(), u.copy(), tau, costate,
                              parameters, sum(terms.values()), terms, converged, diagnostics)
    if not converged:
        warnings.warn(f"pinflex.solve_direct did not converge: {solution.summary()}",
                      ConvergenceWarning, stacklevel=2)
    return solution


def _ipopt(nlp: HermiteSimpson, z0: np.ndarray, tol: float, max_iterations: int,
           verbose: bool) -> tuple[np.ndarray, np.ndarray, dict]:
    """IPOPT (casadi's) on the NLP through callbacks: (z, constraint multipliers, stats)."""
    import casadi

    n, m = nlp.n_variables, nlp.n_constraints
    cost = _callback(casadi, "pinflex_cost", [n], 1, lambda z: nlp.objective(z[0]),
                     (np.zeros(n, dtype=int), np.arange(n)), nlp.objective_gradient)
    constraints = _callback(casadi, "pinflex_constraints", [n], m,
                            lambda z: nlp.constraints(z[0]),
                            (nlp.jacobian_rows, nlp.jacobian_cols), nlp.constraint_jacobian)
    hessian = _callback(casadi, "pinflex_lagrangian_hessian", [n, 0, 1, m], n,
                        lambda a: nlp.lagrangian_hessian(a[0], float(a[2][0]), a[3]),
                        (nlp.hessian_rows, nlp.hessian_cols))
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
    solver = casadi.nlpsol("pinflex_direct", "ipopt", {"x": z, "f": cost(z),
                                                      "g": constraints(z)}, options)
    lower = np.where(np.isfinite(nlp.lower), nlp.lower, -casadi.inf)
    upper = np.where(np.isfinite(nlp.upper), nlp.upper, casadi.inf)
    result = solver(x0=np.clip(z0, nlp.lower, nlp.upper), lbx=lower, ubx=upper,
                    lbg=nlp.constraint_lower, ubg=nlp.constraint_upper)
    return (np.asarray(result["x"]).ravel(), np.asarray(result["lam_g"]).ravel(),
            solver.stats())


def _callback(casadi, name: str, sizes: list[int], n_out: int, function, pattern,
              jacobian=None):
    """A casadi Function of dense column inputs of ``sizes`` computed by ``function`` (numpy
    in, numpy out). Its output is sparse on ``pattern`` (rows, cols) when the output is a matrix
    (n_out columns then), or dense (n_out, 1) with ``jacobian`` giving the values of its
    Jacobian on ``pattern``. casadi keeps no reference to the Python objects: the caller must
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
            values = np.atleast_1d(self.evaluate([np.asarray(a).ravel() for a in arg]))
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
