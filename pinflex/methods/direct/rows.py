r"""The constraint rows of the direct transcription, one group per part of the problem.

Each group knows its rows' bounds, the nonzero blocks of their Jacobian, their values and
Jacobian values at the variables, and what their multipliers add to the gradient of the
Lagrangian (for its Hessian by differences). :class:`~.hermite_simpson.HermiteSimpson` builds the
groups from the problem's parts and iterates them; a group never asks which kind of problem it
serves.

On interval k (h = t_{k+1} - t_k, f = [dq, u, R1(x, u)]), the defects (Betts, *Practical Methods
for Optimal Control*, section 4.6.5, separated Hermite-Simpson):

.. math::  x_{k+1} - x_k - \tfrac{h}{6} (f_k + 4 f_{k+1/2} + f_{k+1}) = 0, \qquad
           x_{k+1/2} - \tfrac12 (x_k + x_{k+1}) - \tfrac{h}{8} (f_k - f_{k+1}) = 0 .

With the joint jerk as the control the collocated state is X = [x, u] and f = [dq, u, R1(x, u),
v] (n_state rows); the other groups see x, u and tau only, never v.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from ...model.arm import AccelerationControlDerivatives
from ...ocp.paths import TipPath
from ...ocp.statics import static_rest

__all__ = ["Defects", "PathRows", "RestRows", "RowGroup", "TipEndRows", "TorqueRows",
           "TrackingRows"]


@dataclass
class Point:
    """The variables at the collocation points and what the arm gives there: x (P, 2n), u
    (P, N), tau (P, N), f (P, n_state) the collocated states' rates, the derivatives of R1 and
    R2 (or None), and with jerk the control v (P, N) rad/s^3 (None without)."""

    x: np.ndarray
    u: np.ndarray
    tau: np.ndarray
    f: np.ndarray
    derivatives: AccelerationControlDerivatives | None = None
    v: np.ndarray | None = None

    @property
    def state(self) -> np.ndarray:
        """The collocated states (P, n_state): x, or [x, u] with jerk."""
        return self.x if self.v is None else np.hstack([self.x, self.u])


class RowGroup(ABC):
    """Rows [row0, row0 + n_rows) of the NLP's constraints."""

    row0: int = 0
    n_rows: int = 0

    @abstractmethod
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of the rows, (n_rows,) each."""

    @abstractmethod
    def blocks(self, nlp) -> list[tuple[int, int, int, int]]:
        """The Jacobian's nonzero blocks (first row, rows, point, columns from the point's
        first variable), in the order of :meth:`jacobian`."""

    @abstractmethod
    def values(self, nlp, point: Point) -> np.ndarray:
        """The rows' values, (n_rows,)."""

    @abstractmethod
    def jacobian(self, nlp, point: Point) -> np.ndarray:
        """The Jacobian's values on :meth:`blocks`, flattened block by block."""

    def torque_price(self, nlp, multipliers: np.ndarray) -> np.ndarray | None:
        """What the rows' multipliers add to the price of tau at each point (P, N), or None."""
        return None

    def modal_price(self, nlp, multipliers: np.ndarray) -> np.ndarray | None:
        """What the rows' multipliers put on R1 = ddphi at each point (P, M), or None."""
        return None

    def add_gradient(self, nlp, point: Point, multipliers: np.ndarray,
                     gradient: np.ndarray) -> None:
        """Add the multipliers' terms of the Lagrangian's gradient (P, width) that are not
        linear in the variables and do not pass through tau or R1 (none by default)."""
        return

    def own(self, multipliers: np.ndarray) -> np.ndarray:
        return multipliers[self.row0:self.row0 + self.n_rows]


class Defects(RowGroup):
    """The Simpson and Hermite defects of every interval, 2 (n_state) rows each: of x (2n),
    and with jerk of u as well (u' = v)."""

    def __init__(self, nlp) -> None:
        self.n_rows = 2 * nlp.n_state * nlp.n_intervals

    def bounds(self):
        return np.zeros(self.n_rows), np.zeros(self.n_rows)

    def blocks(self, nlp):
        ns = nlp.n_state
        return [(self.row0 + (2 * k + kind) * ns, ns, point, nlp.width)
                for k in range(nlp.n_intervals) for kind in range(2)
                for point in (2 * k, 2 * k + 1, 2 * k + 2)]

    def values(self, nlp, point):
        x, f = point.state, point.f
        a, m, b = x[0:-1:2], x[1::2], x[2::2]
        fa, fm, fb = f[0:-1:2], f[1::2], f[2::2]
        h = nlp.h[:, None]
        defects = np.empty((nlp.n_intervals, 2, nlp.n_state))
        defects[:, 0] = b - a - h / 6.0 * (fa + 4.0 * fm + fb)
        defects[:, 1] = m - 0.5 * (a + b) - h / 8.0 * (fa - fb)
        return defects.ravel()

    def jacobian(self, nlp, point):
        d, nx, nj, nq, ns = point.derivatives, nlp.nx, nlp.nu, nlp.arm.nq, nlp.n_state
        df = np.zeros((nlp.n_points, ns, nlp.width))            # df/dw at every point
        df[:, :nq, nq:nx] = np.eye(nq)
        df[:, nq:nq + nj, nx:nx + nj] = np.eye(nj)
        df[:, nq + nj:nx, :nx] = d.ddphi_dx
        df[:, nq + nj:nx, nx:nx + nj] = d.ddphi_du
        df[:, nx:, nx + nj:] = np.eye(ns - nx)                  # with jerk: u' = v
        identity = np.zeros((ns, nlp.width))
        identity[:, :ns] = np.eye(ns)
        h = nlp.h[:, None, None]
        dfa, dfm, dfb = df[0:-1:2], df[1::2], df[2::2]
        blocks = np.empty((nlp.n_intervals, 2, 3, ns, nlp.width))
        blocks[:, 0, 0] = -identity - h / 6.0 * dfa
        blocks[:, 0, 1] = -4.0 * h / 6.0 * dfm
        blocks[:, 0, 2] = identity - h / 6.0 * dfb
        blocks[:, 1, 0] = -0.5 * identity - h / 8.0 * dfa
        blocks[:, 1, 1] = identity
        blocks[:, 1, 2] = -0.5 * identity + h / 8.0 * dfb
        return blocks.ravel()

    def modal_price(self, nlp, multipliers: np.ndarray) -> np.ndarray:
        """The defects' multipliers on R1(w_j), summed over the rows at each point (P, M):
        Simpson's -h/6 (-4h/6 at the midpoint), Hermite's -h/8 at the left node, +h/8 at the
        right."""
        nx, k, n_modes = nlp.nx, nlp.n_intervals, nlp.arm.n_modes
        defect = self.own(multipliers).reshape(k, 2, nlp.n_state)[:, :, nx - n_modes:nx]
        simpson, hermite = defect[:, 0], defect[:, 1]
        h = nlp.h[:, None]
        price = np.zeros((nlp.n_points, n_modes))
        price[0:-1:2] += -h / 6.0 * simpson - h / 8.0 * hermite
        price[1::2] = -4.0 * h / 6.0 * simpson
        price[2::2] += -h / 6.0 * simpson + h / 8.0 * hermite
        return price


class TipEndRows(RowGroup):
    """sigma(theta) - p = 0 at an end that fixes the rigid tip, Z = ``position.size`` rows at
    its point (2 planar, 3 spatial)."""

    def __init__(self, point: int, position: np.ndarray) -> None:
        self.point, self.position = point, position
        self.n_rows = int(position.size)

    def bounds(self):
        return np.zeros(self.n_rows), np.zeros(self.n_rows)

    def blocks(self, nlp):
        return [(self.row0, self.n_rows, self.point, nlp.nu)]

    def values(self, nlp, point):
        return nlp.arm.rigid_tip(point.x[self.point, :nlp.nu], nlp.data) - self.position

    def jacobian(self, nlp, point):
        return nlp.arm.tip_jacobian(point.x[self.point, :nlp.nu], nlp.data).ravel()

    def add_gradient(self, nlp, point, multipliers, gradient):
        zeta = nlp.arm.tip_jacobian(point.x[self.point, :nlp.nu], nlp.data)
        gradient[self.point, :nlp.nu] += zeta.T @ self.own(multipliers)


class RestRows(RowGroup):
    """phi - phi_s(theta) = 0 at an end whose joint angles are free under in-plane gravity, M
    rows at its point: the beam at its static deflection (:mod:`pinflex.ocp.statics`), its
    Jacobian [-S, I] in (theta, phi), S = d phi_s / d theta."""

    def __init__(self, nlp, point: int) -> None:
        self.point, self.n_rows = point, nlp.arm.n_modes

    def bounds(self):
        return np.zeros(self.n_rows), np.zeros(self.n_rows)

    def blocks(self, nlp):
        return [(self.row0, self.n_rows, self.point, nlp.arm.nq)]

    def _rest(self, nlp, point):
        return static_rest(nlp.arm, point.x[self.point, :nlp.nu], nlp.data)

    def values(self, nlp, point):
        return point.x[self.point, nlp.nu:nlp.arm.nq] - self._rest(nlp, point).phi[0]

    def jacobian(self, nlp, point):
        return np.hstack([-self._rest(nlp, point).slope[0], np.eye(self.n_rows)]).ravel()

    def add_gradient(self, nlp, point, multipliers, gradient):
        slope = self._rest(nlp, point).slope[0]
        gradient[self.point, :nlp.nu] -= slope.T @ self.own(multipliers)


class PathRows(RowGroup):
    """sigma(theta_j) - sigma_d(t_j) = 0 at every point after the first (the start lies on the
    path already), Z = ``arm.task_dimension`` rows each: the rigid tip held on ``path``."""

    def __init__(self, nlp, path: TipPath) -> None:
        self.path = path
        self.size = nlp.arm.task_dimension
        self.n_rows = self.size * (nlp.n_points - 1)

    def bounds(self):
        return np.zeros(self.n_rows), np.zeros(self.n_rows)

    def blocks(self, nlp):
        z = self.size
        return [(self.row0 + z * (j - 1), z, j, nlp.nu) for j in range(1, nlp.n_points)]

    def _tip(self, nlp, x: np.ndarray) -> dict[str, np.ndarray]:
        theta = x[1:, :nlp.nu]
        still = np.zeros_like(theta)
        return nlp.arm.rigid_tip_motion_batch(theta, still, still, nlp.data)

    def values(self, nlp, point):
        tip = self._tip(nlp, point.x)["position"]
        return (tip - self.path.position(np.atleast_1d(nlp.times[1:]))).ravel()

    def jacobian(self, nlp, point):
        return self._tip(nlp, point.x)["jacobian"].ravel()

    def add_gradient(self, nlp, point, multipliers, gradient):
        zeta = self._tip(nlp, point.x)["jacobian"]
        gradient[1:, :nlp.nu] += np.einsum("kij,ki->kj", zeta, self.own(multipliers).reshape(-1, self.size))


class TorqueRows(RowGroup):
    """tau_i / tau_max,i in [-1, 1] at every point (in units of the limit, so that IPOPT's
    tolerances are relative)."""

    def __init__(self, nlp, limit: np.ndarray) -> None:
        self.limit = limit
        self.n_rows = nlp.n_points * nlp.nu

    def bounds(self):
        return np.full(self.n_rows, -1.0), np.full(self.n_rows, 1.0)

    def blocks(self, nlp):
        columns = nlp.nx + nlp.nu                               # x and u, never v
        return [(self.row0 + j * nlp.nu, nlp.nu, j, columns) for j in range(nlp.n_points)]

    def values(self, nlp, point):
        return (point.tau / self.limit).ravel()

    def jacobian(self, nlp, point):
        d = point.derivatives
        return (np.concatenate([d.tau_dx, d.tau_du], axis=2) / self.limit[:, None]).ravel()

    def torque_price(self, nlp, multipliers):
        return self.own(multipliers).reshape(-1, nlp.nu) / self.limit


class TrackingRows(RowGroup):
    """|e_j|^2 / e_max^2 <= 1 at every point, e = p_e(q) - sigma_d(t): a bound on the elastic
    tip's tracking error."""

    def __init__(self, nlp, path: TipPath, limit: float) -> None:
        self.path, self.limit = path, limit
        self.n_rows = nlp.n_points

    def bounds(self):
        return np.full(self.n_rows, -np.inf), np.ones(self.n_rows)

    def blocks(self, nlp):
        return [(self.row0 + j, 1, j, nlp.arm.nq) for j in range(self.n_rows)]

    def _error(self, nlp, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        position, jacobian = nlp.arm.elastic_tip_batch(x[:, :nlp.arm.nq], nlp.data)
        return position - self.path.position(nlp.times), jacobian

    def values(self, nlp, point):
        error, _ = self._error(nlp, point.x)
        return np.sum(error**2, axis=1) / self.limit**2

    def jacobian(self, nlp, point):
        error, jacobian = self._error(nlp, point.x)
        return (2.0 * np.einsum("ki,kij->kj", error, jacobian) / self.limit**2).ravel()

    def add_gradient(self, nlp, point, multipliers, gradient):
        error, jacobian = self._error(nlp, point.x)
        weight = self.own(multipliers) / self.limit**2
        gradient[:, :nlp.arm.nq] += 2.0 * weight[:, None] * np.einsum("ki,kij->kj", error,
                                                                      jacobian)
