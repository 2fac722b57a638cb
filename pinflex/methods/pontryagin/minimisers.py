r"""The minimiser of the Hamiltonian over the torque, at fixed state, costate and time.

Pontryagin's control is tau (a change of variable from the paper's u = ddtheta: tau = tau0 +
B_u u with tau0 = R2(x, 0) and B_u = dR2/du, symmetric as a Schur complement of B). With the
running cost w_tau |tau|^2 + terms free of tau and A = dR1/du,

.. math::  H = w_\tau |\tau|^2 + g^T \tau + \dots, \qquad
           g = B_u^{-1} (\lambda_{\dot\theta} + A^T \lambda_{\dot\phi}),

so that the minimiser is, by the problem's constraints (docs/model.md, section 7):

- :class:`LinearMinimiser`, none: tau* = -g / (2 w_tau), u* = B_u^-1 (tau* - tau0);
- :class:`SaturatedMinimiser`, a torque limit: the same, clipped to the box (or smoothly
  saturated, of width ``smoothing``, for continuation);
- :class:`PathMinimiser`, the rigid tip held on a path: the equality-constrained minimiser on
  C tau = d (C = zeta B_u^-1, c = zeta u - required = 0), with the multiplier mu,

  .. math::  \mu = -(C C^T + \epsilon I)^{-1} (2 w_\tau d + C g), \qquad
             \tau^* = -(g + C^T \mu) / (2 w_\tau),

  epsilon = regularisation * trace(C C^T) / Z at the goal at rest, a constant, so that the
  regularised solve is exactly the minimiser of H plus the penalty (w_tau / epsilon) |c|^2
  ('path_penalty'): H keeps its conservation law and c = epsilon mu / (2 w_tau) is the price.

:func:`minimiser_for` picks one, in this one place. Each gives the control and the price of
torque in H (g, or g + B_u^-1 zeta^T mu with the constraint's share), their derivatives in the
costate for the exact costate columns of the Jacobian, and the constraint's own terms of dH/dx.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import InputError
from ...model.arm import AccelerationControlDerivatives, ArmData, FlexibleArm
from ...ocp.constraints import RigidTipOnPath, TorqueLimit
from ...ocp.problem import Problem

__all__ = ["Control", "LinearMinimiser", "PathMinimiser", "SaturatedMinimiser", "minimiser_for"]


@dataclass(frozen=True)
class Control:
    """The minimiser of H at a batch of m nodes: A = dR1/du (m, M, N), B_u (m, N, N), its inverse
    (or None), g (m, N), tau* and u* (m, N), the constraint's multiplier mu (m, Z) or None."""

    slope_phi: np.ndarray
    slope_tau: np.ndarray
    inverse_slope: np.ndarray | None
    g: np.ndarray
    tau: np.ndarray
    u: np.ndarray
    mu: np.ndarray | None = None


def costate_selection(slope_phi: np.ndarray, arm: FlexibleArm) -> np.ndarray:
    """d(lambda_dtheta + A^T lambda_dphi)/d lambda = [0 0 I A^T], (m, N, n_x)."""
    m, nj, nq = len(slope_phi), arm.n_joints, arm.nq
    select = np.zeros((m, nj, arm.nx))
    select[:, :, nq:nq + nj] = np.eye(nj)
    select[:, :, nq + nj:] = np.swapaxes(slope_phi, 1, 2)
    return select


class LinearMinimiser:
    """tau* = -g / (2 w_tau): no constraint on the torque."""

    def __init__(self, arm: FlexibleArm, data: ArmData, w_tau: float) -> None:
        self.arm, self.data, self.w_tau = arm, data, w_tau

    def torque(self, unconstrained: np.ndarray) -> np.ndarray:
        return unconstrained

    def torque_slope(self, unconstrained: np.ndarray) -> np.ndarray:
        """d tau* / d(-g / 2 w_tau), elementwise."""
        return np.ones_like(unconstrained)

    def control(self, x: np.ndarray, costate: np.ndarray, t: np.ndarray | None) -> Control:
        arm, nj, nq = self.arm, self.arm.n_joints, self.arm.nq
        _, tau0, slope_phi, slope_tau = arm.acceleration_control_affine_batch(x, self.data)
        rhs = costate[:, nq:nq + nj] + np.einsum("kmj,km->kj", slope_phi, costate[:, nq + nj:])
        # B_u is symmetric (a Schur complement of B), so B_u^-T = B_u^-1
        g = np.linalg.solve(slope_tau, rhs[..., None])[..., 0]
        tau = self.torque(-g / (2.0 * self.w_tau))
        u = np.linalg.solve(slope_tau, (tau - tau0)[..., None])[..., 0]
        return Control(slope_phi, slope_tau, None, g, tau, u)

    def price(self, control: Control, zeta: np.ndarray | None) -> np.ndarray:
        """The price of torque in H, (m, N): g."""
        return control.g

    def costate_derivatives(self, control: Control, select: np.ndarray, zeta: np.ndarray | None
                            ) -> tuple[np.ndarray, np.ndarray, None]:
        """(du/d lambda (m, N, n_x), d price/d lambda (m, N, n_x), d mu/d lambda or None), from
        select = d(lambda_dtheta + A^T lambda_dphi)/d lambda and the partials' zeta."""
        inverse = np.linalg.inv(control.slope_tau)
        dg = inverse @ select
        w = self.w_tau
        dtau = self.torque_slope(-control.g / (2.0 * w))[..., None] * (-dg / (2.0 * w))
        return inverse @ dtau, dg, None

    def partials(self, x: np.ndarray, u: np.ndarray
                 ) -> tuple[AccelerationControlDerivatives, np.ndarray | None, np.ndarray | None]:
        """R1, R2 and their derivatives at (x, u), and the constraint's dc/dx (m, Z, n_x) and
        zeta (m, Z, N), or None."""
        return self.arm.acceleration_control_derivatives_batch(x, u, self.data), None, None

    def penalty(self, control: Control) -> np.ndarray | None:
        """The running cost's share of the constraint's regularisation, (m,), or None."""
        return None

    def cost_terms(self, x: np.ndarray, tau: np.ndarray, t: np.ndarray | None
                   ) -> dict[str, np.ndarray]:
        """The constraint's terms of the running cost recomputed from tau (none here)."""
        return {}

    def time_partial(self, x: np.ndarray, costate: np.ndarray, t: np.ndarray) -> np.ndarray:
        """The constraint's share of dH/dt at fixed x, lambda and u, (m,)."""
        return np.zeros(len(x))


class SaturatedMinimiser(LinearMinimiser):
    """tau* = clip(-g / (2 w_tau), -limit, limit), or its smooth version of width ``smoothing``:
    s - eps softplus((s - L)/eps) + eps softplus((-s - L)/eps), which tends to the clip as eps
    -> 0."""

    def __init__(self, arm: FlexibleArm, data: ArmData, w_tau: float,
                 limit: TorqueLimit) -> None:
        super().__init__(arm, data, w_tau)
        self.limit, self.smoothing = limit.limit, limit.smoothing

    def torque(self, unconstrained: np.ndarray) -> np.ndarray:
        limit, eps = self.limit, self.smoothing
        if eps == 0.0:
            return np.clip(unconstrained, -limit, limit)
        return (unconstrained - eps * np.logaddexp(0.0, (unconstrained - limit) / eps)
                + eps * np.logaddexp(0.0, (-unconstrained - limit) / eps))

    def torque_slope(self, unconstrained: np.ndarray) -> np.ndarray:
        limit, eps = self.limit, self.smoothing
        if eps == 0.0:
            return (np.abs(unconstrained) < limit).astype(float)

        def sigmoid(z: np.ndarray) -> np.ndarray:
            return 0.5 * (1.0 + np.tanh(0.5 * z))

        return (1.0 - sigmoid((unconstrained - limit) / eps)
                - sigmoid((-unconstrained - limit) / eps))


class PathMinimiser(LinearMinimiser):
    """The minimiser on c = 0, the rigid tip held on ``constraint.path``; ``goal_theta`` fixes
    the scale of the regularisation epsilon."""

    def __init__(self, arm: FlexibleArm, data: ArmData, w_tau: float,
                 constraint: RigidTipOnPath, goal_theta: np.ndarray) -> None:
        super().__init__(arm, data, w_tau)
        self.constraint = constraint
        self.epsilon = constraint.regularisation * self._reference_gram(goal_theta)

    def _reference_gram(self, theta: np.ndarray) -> float:
        """trace(C C^T) / Z at theta, at rest: the scale of epsilon."""
        arm = self.arm
        x = np.concatenate([theta, np.zeros(arm.nx - arm.n_joints)])[None]
        slope_tau = arm.acceleration_control_affine_batch(x, self.data)[3][0]
        c_matrix = arm.tip_jacobian(theta, self.data) @ np.linalg.inv(slope_tau)
        return float(np.trace(c_matrix @ c_matrix.T)) / c_matrix.shape[0]

    def _gram(self, c_matrix: np.ndarray) -> np.ndarray:
        return c_matrix @ np.swapaxes(c_matrix, 1, 2) + self.epsilon * np.eye(c_matrix.shape[1])

    def control(self, x: np.ndarray, costate: np.ndarray, t: np.ndarray | None) -> Control:
        if t is None:
            raise InputError("a path problem depends on time: pass the times t")
        arm, w_tau = self.arm, self.w_tau
        nj, nq = arm.n_joints, arm.nq
        theta, dtheta = x[:, :nj], x[:, nq:nq + nj]
        _, tau0, slope_phi, slope_tau = arm.acceleration_control_affine_batch(x, self.data)
        tip = arm.rigid_tip_motion_batch(theta, dtheta, np.zeros_like(theta), self.data)
        required = self.constraint.required_acceleration(tip, t)          # zeta u = required
        inverse = np.linalg.inv(slope_tau)
        g = np.einsum("kij,kj->ki", inverse, costate[:, nq:nq + nj]
                      + np.einsum("kmj,km->kj", slope_phi, costate[:, nq + nj:]))
        c_matrix = tip["jacobian"] @ inverse                              # (m, Z, N)
        d = required + np.einsum("kzj,kj->kz", c_matrix, tau0)
        mu = -np.linalg.solve(self._gram(c_matrix), (2.0 * w_tau * d + np.einsum(
            "kzj,kj->kz", c_matrix, g))[..., None])[..., 0]
        tau = -(g + np.einsum("kzj,kz->kj", c_matrix, mu)) / (2.0 * w_tau)
        u = np.einsum("kij,kj->ki", inverse, tau - tau0)
        return Control(slope_phi, slope_tau, inverse, g, tau, u, mu)

    def price(self, control: Control, zeta: np.ndarray) -> np.ndarray:
        """g + B_u^-1 zeta^T mu: c depends on tau through u, so the torque's price in H includes
        the constraint's share."""
        return control.g + np.einsum("kij,kzi,kz->kj", control.inverse_slope, zeta, control.mu)

    def costate_derivatives(self, control: Control, select: np.ndarray, zeta: np.ndarray
                            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        inverse = control.inverse_slope
        c_matrix = zeta @ inverse
        dg = inverse @ select                                             # (m, N, n_x)
        dmu = -np.linalg.solve(self._gram(c_matrix), c_matrix @ dg)       # (m, Z, n_x)
        dtau = -(dg + np.swapaxes(c_matrix, 1, 2) @ dmu) / (2.0 * self.w_tau)
        dprice = dg + inverse @ np.swapaxes(zeta, 1, 2) @ dmu
        return inverse @ dtau, dprice, dmu

    def partials(self, x: np.ndarray, u: np.ndarray
                 ) -> tuple[AccelerationControlDerivatives, np.ndarray, np.ndarray]:
        """At (x, u): R1, R2 and their derivatives, the constraint's K = dc/dx (m, Z, n_x) and
        zeta (m, Z, N); all affine in u."""
        arm = self.arm
        nj, nq = arm.n_joints, arm.nq
        at_u = arm.acceleration_control_derivatives_batch(x, u, self.data)
        tip = arm.rigid_tip_motion_batch(x[:, :nj], x[:, nq:nq + nj], u, self.data,
                                         derivatives=True)
        k_p, k_d = self.constraint.gains
        zeta = tip["jacobian"]
        constraint = np.zeros((len(x), zeta.shape[1], arm.nx))
        constraint[:, :, :nj] = (tip["acceleration_dtheta"] + k_d * tip["velocity_dtheta"]
                                 + k_p * zeta)
        constraint[:, :, nq:nq + nj] = tip["acceleration_ddtheta"] + k_d * zeta
        return at_u, constraint, zeta

    def penalty(self, control: Control) -> np.ndarray:
        """(w_tau / epsilon) |c|^2 = epsilon |mu|^2 / (4 w_tau), (m,)."""
        return self.epsilon * np.sum(control.mu**2, axis=1) / (4.0 * self.w_tau)

    def cost_terms(self, x: np.ndarray, tau: np.ndarray, t: np.ndarray | None
                   ) -> dict[str, np.ndarray]:
        """'path_penalty', (w_tau / epsilon) |c|^2 with c from tau."""
        arm = self.arm
        nj, nq = arm.n_joints, arm.nq
        _, tau0, _, slope_tau = arm.acceleration_control_affine_batch(x, self.data)
        u = np.linalg.solve(slope_tau, (tau - tau0)[..., None])[..., 0]
        tip = arm.rigid_tip_motion_batch(x[:, :nj], x[:, nq:nq + nj], u, self.data)
        residual = self.constraint.acceleration_residual(tip, t)
        return {"path_penalty": self.w_tau / self.epsilon * np.sum(residual**2, axis=1)}

    def time_partial(self, x: np.ndarray, costate: np.ndarray, t: np.ndarray) -> np.ndarray:
        mu = self.control(x, costate, t).mu
        return self.constraint.time_partial(mu, t, self.constraint.path.duration)


def minimiser_for(problem: Problem, w_tau: float, data: ArmData,
                  torque: TorqueLimit | None) -> LinearMinimiser:
    """The minimiser of H that ``problem``'s constraints call for, with the torque limit
    ``torque`` in force (the one place it is chosen)."""
    arm, constraints = problem.arm, problem.constraints
    if constraints.path is not None:
        return PathMinimiser(arm, data, w_tau, constraints.path, problem.goal.theta)
    if torque is not None:
        return SaturatedMinimiser(arm, data, w_tau, torque)
    return LinearMinimiser(arm, data, w_tau)
