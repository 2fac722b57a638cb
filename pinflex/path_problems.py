r"""The path problem (the paper's example 2, MODEL.md section 6) in two formulations.

The desired tip path sigma_d(t) (:mod:`pinflex.paths`) is followed over its duration T,
rest to rest, with the running cost of paper Eq. 44 measured on the **elastic** tip,

.. math::  \Omega = w_\phi \delta^2 + w_\tau |\tau|^2 + w_e |p_e(q) - \sigma_d(t)|^2 .

- :class:`PathConstrained`, the paper's (Eq. 28-34): the rigid tip is held on the path,
  sigma(theta(t)) = sigma_d(t); r = N - Z joint accelerations are free. Since the deflection
  is at right angles to the last link, the elastic tip's error is then |delta| itself, and
  w_e acts as a second weight on delta^2.
- :class:`PathTracking`, beyond the paper: no kinematic constraint, u = ddtheta in full; the
  arm may lead the rigid tip so that the elastic tip follows the path.

Both depend on time through sigma_d: along an optimum H is not constant, but dH/dt =
dH/dt|explicit, which :class:`pinflex.Solution` checks (``hamiltonian_variation``).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from .arm import FlexibleArm
from .errors import InputError
from .paths import TipPath, path_from_dict
from .problems import PointToPoint, Tip, arm_from_dict, check_weights, inverse_kinematics

__all__ = ["PAPER_PATH_WEIGHTS", "PathConstrained", "PathTracking", "PathWeights"]


@dataclass(frozen=True)
class PathWeights:
    """Weights of the path problem's running cost (paper Eq. 44, w_x = w_y = w_e):
    w_phi (1/m^2), w_tau (1/(N m)^2), w_e (1/m^2)."""

    w_phi: float
    w_tau: float
    w_e: float

    def __post_init__(self) -> None:
        check_weights(self)


#: Weights of the paper's cases 5-8 (MODEL.md section 6). The paper gives numbers only for
#: case 8; for 5-7 the dominant weight is 100 times the others (see docs/results.md).
PAPER_PATH_WEIGHTS = {
    5: PathWeights(w_phi=1.0, w_tau=1.0, w_e=100.0),
    6: PathWeights(w_phi=100.0, w_tau=1.0, w_e=1.0),
    7: PathWeights(w_phi=1.0, w_tau=100.0, w_e=1.0),
    8: PathWeights(w_phi=1.0, w_tau=14.0, w_e=40.0),
}


class PathTracking(PointToPoint):
    r"""Rest-to-rest motion along a desired tip path sigma_d(t) with the **elastic** tip
    tracked in the cost, no kinematic constraint (beyond the paper):

    .. math::  \Omega = w_\phi \delta^2 + w_\tau |\tau|^2 + w_e |p_e(q) - \sigma_d(t)|^2,

    u = ddtheta in full (N controls), so the arm may lead the rigid tip to cancel the
    deflection. The ends are the path's: its start and end as tip positions, at rest and
    undeformed, the end's joint angles free on their self-motion manifold (transversality, as
    in :class:`PointToPoint`). The problem depends on time through sigma_d: H is not constant
    but obeys dH/dt = dH/dt|explicit = -2 w_e (p_e - sigma_d) . dsigma_d/dt
    (:meth:`hamiltonian_time_partial`).

    Parameters as :class:`PointToPoint`, with ``path`` (a :class:`pinflex.paths.TipPath`, whose
    duration is the motion's) in place of start, goal and duration, and
    :class:`PathWeights`.
    """

    time_varying = True
    _weights_type = PathWeights

    @staticmethod
    def _default_weights() -> PathWeights:
        return PathWeights(1.0, 1.0, 1.0)

    def __init__(self, arm: FlexibleArm, path: TipPath, weights: PathWeights | None = None,
                 goal_angles: np.ndarray | None = None,
                 torque_limit: float | np.ndarray | None = None,
                 torque_smoothing: float = 0.0,
                 speed_limit: float | np.ndarray | None = None,
                 speed_barrier: float = 1e-3, speed_penalty: float = 1e3) -> None:
        if not isinstance(path, TipPath):
            raise InputError(f"path must be a pinflex.paths.TipPath, got {type(path).__name__}")
        self.path = path
        super().__init__(arm, Tip(*path.start), Tip(*path.end), path.duration, weights,
                         goal_angles=goal_angles, torque_limit=torque_limit,
                         torque_smoothing=torque_smoothing, speed_limit=speed_limit,
                         speed_barrier=speed_barrier, speed_penalty=speed_penalty)

    def _arguments(self) -> dict:
        arguments = super()._arguments()
        for name in ("start", "goal", "duration"):
            del arguments[name]
        return dict(arguments, path=self.path)

    def desired_tip(self, t: np.ndarray) -> np.ndarray:
        """sigma_d(t), (m, 2) m."""
        return self.path.position(np.atleast_1d(t))

    def tracking_error(self, x: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """e = p_e(q) - sigma_d(t) (m, 2) m and d e / d q (m, 2, n)."""
        if t is None:
            raise InputError("a path problem depends on time: pass the times t")
        position, jacobian = self.arm.elastic_tip_batch(x[:, :self.arm.nq], self._data)
        return position - self.path.position(t), jacobian

    def _running_cost(self, x: np.ndarray, tau: np.ndarray, t: np.ndarray | None
                      ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        # the elastic tip once for both (it is a Pinocchio pass per node)
        error, jacobian = self.tracking_error(x, t)
        return self._gradient(x, error, jacobian), self._terms(x, tau, error)

    def cost_terms(self, x: np.ndarray, tau: np.ndarray,
                   t: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """The running cost's terms (deflection, torque, tracking) along a trajectory, (m,)."""
        return self._terms(x, tau, self.tracking_error(x, t)[0])

    def _gradient(self, x: np.ndarray, error: np.ndarray, jacobian: np.ndarray) -> np.ndarray:
        nj, nq = self.arm.n_joints, self.arm.nq
        gradient = np.zeros_like(x)
        gradient[:, nj:nq] = 2.0 * self.weights.w_phi * x[:, nj:nq].sum(axis=1)[:, None]
        gradient[:, :nq] += 2.0 * self.weights.w_e * np.einsum("ki,kij->kj", error, jacobian)
        if self.speed_limit is not None:
            gradient[:, nq:nq + nj] += self._speed_barrier(x[:, nq:nq + nj])[1]
        return gradient

    def _terms(self, x: np.ndarray, tau: np.ndarray, error: np.ndarray) -> dict[str, np.ndarray]:
        w = self.weights
        nj, nq = self.arm.n_joints, self.arm.nq
        terms = {"deflection": w.w_phi * x[:, nj:nq].sum(axis=1) ** 2,
                 "torque": w.w_tau * np.sum(tau**2, axis=1),
                 "tracking": w.w_e * np.sum(error**2, axis=1)}
        if self.speed_limit is not None:
            terms["speed_barrier"] = self._speed_barrier(x[:, nq:nq + nj])[0].sum(axis=1)
        return terms

    def hamiltonian_time_partial(self, x: np.ndarray, costate: np.ndarray,
                                 t: np.ndarray) -> np.ndarray:
        """dH/dt at fixed x, lambda, u: -2 w_e e . dsigma_d/dt, (m,)."""
        error, _ = self.tracking_error(x, t)
        return -2.0 * self.weights.w_e * np.sum(error * self.path.velocity(t), axis=1)

    def describe(self) -> str:
        w = self.weights
        limit = "" if self.torque_limit is None else f", |tau| <= {self.torque_limit.tolist()} N m"
        return (f"elastic-tip tracking of {self.path!r}, weights w_phi={w.w_phi:g}, "
                f"w_tau={w.w_tau:g}, w_e={w.w_e:g}{limit}; start ({self.start.note}), goal "
                f"({self.goal.note})")

    def to_dict(self) -> dict:
        description = super().to_dict()
        for name in ("start", "goal", "duration"):
            del description[name]
        return dict(description, kind="path_tracking", path=self.path.to_dict())

    @classmethod
    def from_dict(cls, description: dict) -> PathTracking:
        arm = arm_from_dict(description["arm"])
        return cls(arm, path_from_dict(description["path"]), PathWeights(**description["weights"]),
                   goal_angles=np.array(description["goal_angles"]),
                   torque_limit=description["torque_limit"],
                   torque_smoothing=description["torque_smoothing"],
                   speed_limit=description.get("speed_limit"),
                   speed_barrier=description.get("speed_barrier", 1e-3),
                   speed_penalty=description.get("speed_penalty", 1e3))

    def initial_guess(self, n_nodes: int = 101) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t, y, p): the rigid tip on the path (inverse kinematics at each node, drawn from
        the start's angles to the goal's by the path's own progress), no deflection, zero
        costates; the point-to-point guess where the inverse kinematics fails."""
        t = np.linspace(0.0, self.duration, n_nodes)
        points = self.path.position(t)
        progress = np.linalg.norm(np.diff(points, axis=0), axis=1).cumsum()
        progress = np.concatenate([[0.0], progress / max(progress[-1], 1e-300)])
        theta = np.empty((n_nodes, self.arm.n_joints))
        for k in range(n_nodes):
            reference = (1.0 - progress[k]) * self.start.theta + progress[k] * self.goal.theta
            solution = inverse_kinematics(self.arm, points[k], reference)
            if solution is None:
                return super().initial_guess(n_nodes)
            theta[k] = solution
        nj, nq = self.arm.n_joints, self.arm.nq
        y = np.zeros((2 * self.n_state, n_nodes))
        y[:nj] = theta.T
        y[nq:nq + nj] = np.gradient(theta, t, axis=0, edge_order=2).T
        return t, y, np.zeros(self.n_parameters)


@dataclass(frozen=True)
class _ConstrainedMinimiser:
    """The minimiser of H on the path constraint at a batch of nodes."""

    slope_phi: np.ndarray          # A = dR1/du (m, M, N)
    inverse_slope: np.ndarray      # B_u^-1 (m, N, N)
    g: np.ndarray                  # B_u^-1 (lambda_dtheta + A^T lambda_dphi) (m, N)
    mu: np.ndarray                 # the constraint's multiplier (m, Z)
    tau: np.ndarray                # (m, N)
    u: np.ndarray                  # (m, N)


class PathConstrained(PathTracking):
    r"""The paper's formulation: the rigid tip held on the path (paper Eq. 28-34).

    The constraint sigma(theta) = sigma_d(t) is imposed on the accelerations,

    .. math::  c = \zeta u + \dot\zeta \dot\theta - \ddot\sigma_d
               - K_d (\dot\sigma_d - \zeta \dot\theta) - K_p (\sigma_d - \sigma) = 0,

    which, from a start on the path at rest, holds the tip on it and leaves r = N - Z joint
    accelerations free. The paper names them u = ddtheta_1 and solves c = 0 for the others
    with zeta_2^-1 (Eq. 34); pinflex instead minimises H over the whole affine set {u : c = 0}
    with a multiplier mu (Z), which needs no split of zeta. In the torque variable (tau = tau0
    + B_u u, as in :class:`PointToPoint`), with C = zeta B_u^-1 and C tau = d the constraint:

    .. math::  \min_\tau w_\tau |\tau|^2 + g^T \tau \;\text{s.t.}\; C \tau = d,\quad
               \mu = -(C C^T + \epsilon I)^{-1} (2 w_\tau d + C g),\quad
               \tau^* = -(g + C^T \mu) / (2 w_\tau),

    and the costate equation gains the constraint's term, dlambda/dt = -dH/dx - mu^T dc/dx.

    **Regularisation.** epsilon = ``regularisation`` * trace(C C^T) / Z at the goal, a constant,
    so that the regularised solve is exactly the minimiser of H plus the penalty (w_tau /
    epsilon) |c|^2 ('path_penalty' in the cost terms): the problem stays a true optimal-control
    problem, H keeps its conservation law, and c = epsilon mu / (2 w_tau) is the price.
    :meth:`path_deviation` reports |sigma(theta) - sigma_d| along a solution.

    **The singular start.** At the stretched pose zeta has rank one: the configurations that
    put the tip on the path shrink to a point, the multiplier mu and with it the costates grow
    without bound as t -> 0, and no choice of coordinates removes that (it is the geometry of
    the constraint, not of its parametrisation). The paper's own start is therefore nudged along
    the path (:func:`pinflex.paths.paper_path`'s ``start_angle``, 0.05 rad = 5 mm of arc in
    :func:`pinflex.paper_case`), where the arm is bent enough for mu to stay bounded.

    **Stabilisation.** ``constraint_rate`` omega_c > 0 adds Baumgarte terms (K_p = omega_c^2,
    K_d = 2 omega_c) that pull a deviated tip back onto the path. Their gains enter the costate
    equations squared and make them stiff, so the default is 0: the constraint then holds at
    acceleration level from the consistent start, and the deviation stays at the level of
    epsilon and the collocation error.

    **Boundary conditions.** X(0) is the start at rest (2n). At T: phi = dphi = 0 (2M), the
    free joints' rates zero (r; the constraint holds zeta dtheta = dsigma_d/dt = 0 already),
    lambda_theta = 0 (N: theta(T) is free, as the constraint holds itself), and zeta
    lambda_dtheta = 0 (Z: the constrained rates are free for the same reason): 2n + 2M + r +
    N + Z = 4n. The free joints are the r whose removal leaves the best conditioned columns of
    zeta at the goal's inverse kinematics.
    """

    #: Seeded (as every problem) from a direct solution, here from its own guess only: its
    #: direct solves are dear (tens of IPOPT iterations), and that one finds the cheapest
    #: optimum of cases 5-8, which Pontryagin's solves from the goal's elbow branches miss
    #: (their J is 21-41 % higher in cases 5-7).
    direct_seed_branches = False

    def __init__(self, arm: FlexibleArm, path: TipPath, weights: PathWeights | None = None,
                 goal_angles: np.ndarray | None = None,
                 torque_limit: float | np.ndarray | None = None,
                 torque_smoothing: float = 0.0,
                 speed_limit: float | np.ndarray | None = None,
                 speed_barrier: float = 1e-3, speed_penalty: float = 1e3,
                 constraint_rate: float = 0.0, regularisation: float = 1e-12) -> None:
        if torque_limit is not None or speed_limit is not None:
            raise InputError("torque and speed limits are not available in the constrained "
                             "formulation; use PathTracking (the elastic one)")
        if isinstance(arm, FlexibleArm) and arm.n_joints < 3:
            raise InputError(f"the arm has {arm.n_joints} joints: holding its tip on a planar "
                             "path leaves no freedom to optimise (it needs at least 3)")
        super().__init__(arm, path, weights, goal_angles=goal_angles)
        if "singular" in self.start.note:
            raise InputError(f"the path starts at {tuple(self.start.position.round(4).tolist())}, a "
                             "singular pose of the arm, where the rigid tip cannot be held on "
                             "a path; start it later along the path (paper_path(start_angle="
                             "...)) or use PathTracking")
        for name, value, low in (("constraint_rate", constraint_rate, 0.0),
                                 ("regularisation", regularisation, 1e-300)):
            if not (isinstance(value, int | float) and np.isfinite(value) and value >= low):
                raise InputError(f"{name} must be a number >= {low:g}, got {value!r}")
        self.constraint_rate = float(constraint_rate)
        self.regularisation = float(regularisation)
        self.n_parameters = 0
        self.free_joints = self._free_joints()
        self.epsilon = self.regularisation * self._reference_gram()

    def _free_joints(self) -> np.ndarray:
        zeta = self.arm.tip_jacobian(self.goal.theta)
        nj, r = self.arm.n_joints, self.arm.n_joints - 2
        best = max(itertools.combinations(range(nj), r), key=lambda free: np.linalg.svd(
            np.delete(zeta, free, axis=1), compute_uv=False)[-1])
        return np.array(best)

    def _reference_gram(self) -> float:
        """trace(C C^T) / Z at the goal's inverse kinematics, at rest: the scale of epsilon."""
        arm = self.arm
        x = np.concatenate([self.goal.theta, np.zeros(self.n_state - arm.n_joints)])[None]
        slope_tau = arm.acceleration_control_affine_batch(x, self._data)[3][0]
        c_matrix = arm.tip_jacobian(self.goal.theta, self._data) @ np.linalg.inv(slope_tau)
        return float(np.trace(c_matrix @ c_matrix.T)) / c_matrix.shape[0]

    def _arguments(self) -> dict:
        return dict(super()._arguments(), constraint_rate=self.constraint_rate,
                    regularisation=self.regularisation)

    # ------------------------------------------------------------------ the canonical system
    def _gains(self) -> tuple[float, float]:
        return self.constraint_rate**2, 2.0 * self.constraint_rate

    def _constrained_minimiser(self, x: np.ndarray, costate: np.ndarray, t: np.ndarray
                               ) -> _ConstrainedMinimiser:
        arm, w_tau = self.arm, self.weights.w_tau
        nj, nq = arm.n_joints, arm.nq
        if t is None:
            raise InputError("a path problem depends on time: pass the times t")
        theta, dtheta = x[:, :nj], x[:, nq:nq + nj]
        _, tau0, slope_phi, slope_tau = arm.acceleration_control_affine_batch(x, self._data)
        tip = arm.rigid_tip_motion_batch(theta, dtheta, np.zeros_like(theta), self._data)
        target, rate, acceleration = self.path.evaluate(t)
        k_p, k_d = self._gains()
        required = (acceleration + k_d * (rate - tip["velocity"]) + k_p * (target - tip["position"])
                    - tip["acceleration"])                                # zeta u = required
        inverse = np.linalg.inv(slope_tau)
        lam_dtheta, lam_dphi = costate[:, nq:nq + nj], costate[:, nq + nj:]
        g = np.einsum("kij,kj->ki", inverse,
                      lam_dtheta + np.einsum("kmj,km->kj", slope_phi, lam_dphi))
        c_matrix = tip["jacobian"] @ inverse                              # (m, Z, N)
        d = required + np.einsum("kzj,kj->kz", c_matrix, tau0)
        gram = c_matrix @ np.swapaxes(c_matrix, 1, 2) + self.epsilon * np.eye(c_matrix.shape[1])
        mu = -np.linalg.solve(gram, (2.0 * w_tau * d
                                     + np.einsum("kzj,kj->kz", c_matrix, g))[..., None])[..., 0]
        tau = -(g + np.einsum("kzj,kz->kj", c_matrix, mu)) / (2.0 * w_tau)
        u = np.einsum("kij,kj->ki", inverse, tau - tau0)
        return _ConstrainedMinimiser(slope_phi, inverse, g, mu, tau, u)

    def _x_partials(self, x: np.ndarray, u: np.ndarray):
        """At (x, u): R1, R2 and their derivatives (AccelerationControlDerivatives), the
        constraint's K = dc/dx (m, Z, n_x) and zeta (m, Z, N). All are affine in u."""
        arm = self.arm
        nj, nq = arm.n_joints, arm.nq
        at_u = arm.acceleration_control_derivatives_batch(x, u, self._data)
        tip = arm.rigid_tip_motion_batch(x[:, :nj], x[:, nq:nq + nj], u, self._data,
                                         derivatives=True)
        k_p, k_d = self._gains()
        zeta = tip["jacobian"]
        constraint = np.zeros((len(x), zeta.shape[1], self.n_state))
        constraint[:, :, :nj] = (tip["acceleration_dtheta"] + k_d * tip["velocity_dtheta"]
                                 + k_p * zeta)
        constraint[:, :, nq:nq + nj] = tip["acceleration_ddtheta"] + k_d * zeta
        return at_u, constraint, zeta

    def _torque_price(self, control: _ConstrainedMinimiser, zeta: np.ndarray) -> np.ndarray:
        """g + B_u^-1 zeta^T mu: the price of torque in H, the constraint's share included
        (c depends on tau through u), (m, N)."""
        return control.g + np.einsum("kij,kzi,kz->kj", control.inverse_slope, zeta, control.mu)

    def canonical(self, x: np.ndarray, costate: np.ndarray, t: np.ndarray | None = None):
        nj, nq = self.arm.n_joints, self.arm.nq
        control = self._constrained_minimiser(x, costate, t)
        u, mu = control.u, control.mu
        at_u, constraint, zeta = self._x_partials(x, u)
        f = np.concatenate([x[:, nq:], u, at_u.ddphi], axis=1)
        gradient, terms = self._running_cost(x, control.tau, t)
        h_x = (np.einsum("kmi,km->ki", at_u.ddphi_dx, costate[:, nq + nj:])
               - np.einsum("kji,kj->ki", at_u.tau_dx, self._torque_price(control, zeta))
               + np.einsum("kz,kzi->ki", mu, constraint) + gradient)
        h_x[:, nq:nq + nj] += costate[:, :nj]
        h_x[:, nq + nj:] += costate[:, nj:nq]
        running = sum(terms.values()) + self._penalty(mu)
        return u, f, h_x, running

    def costate_jacobian(self, x: np.ndarray, costate: np.ndarray,
                         t: np.ndarray | None = None) -> np.ndarray:
        """d[f; -dH/dx] / d lambda (m, 2 n_x, n_x), exactly: for fixed x, g, mu, tau* and u*
        are affine in lambda, and R1_x, R2_x and K = dc/dx affine in u, so N + 1 passes at
        u* and u* + e_j give every column (as in :meth:`PointToPoint.costate_jacobian`)."""
        arm, w_tau = self.arm, self.weights.w_tau
        m, nj, nq, nx = len(x), arm.n_joints, arm.nq, self.n_state
        lam_dphi = costate[:, nq + nj:]
        control = self._constrained_minimiser(x, costate, t)
        inverse, slope_phi, mu, u = (control.inverse_slope, control.slope_phi, control.mu,
                                     control.u)
        base, constraint, zeta = self._x_partials(x, u)
        c_matrix = zeta @ inverse
        gram = c_matrix @ np.swapaxes(c_matrix, 1, 2) + self.epsilon * np.eye(zeta.shape[1])
        select = np.zeros((m, nj, nx))
        select[:, :, nq:nq + nj] = np.eye(nj)
        select[:, :, nq + nj:] = np.swapaxes(slope_phi, 1, 2)
        dg = inverse @ select                                             # (m, N, n_x)
        dmu = -np.linalg.solve(gram, c_matrix @ dg)                       # (m, Z, n_x)
        dtau = -(dg + np.swapaxes(c_matrix, 1, 2) @ dmu) / (2.0 * w_tau)
        du = inverse @ dtau                                               # (m, N, n_x)
        price = self._torque_price(control, zeta)
        dprice = dg + inverse @ np.swapaxes(zeta, 1, 2) @ dmu
        jacobian = np.zeros((m, 2 * nx, nx))
        jacobian[:, nq:nq + nj] = du
        jacobian[:, nq + nj:nx] = slope_phi @ du
        dh = (-np.swapaxes(base.tau_dx, 1, 2) @ dprice
              + np.swapaxes(constraint, 1, 2) @ dmu)
        dh[:, :, nq + nj:] += np.swapaxes(base.ddphi_dx, 1, 2)
        for j in range(nj):
            shifted = u.copy()
            shifted[:, j] += 1.0
            other, other_constraint, _ = self._x_partials(x, shifted)
            slope = (np.einsum("kmi,km->ki", other.ddphi_dx - base.ddphi_dx, lam_dphi)
                     - np.einsum("kni,kn->ki", other.tau_dx - base.tau_dx, price)
                     + np.einsum("kz,kzi->ki", mu, other_constraint - constraint))
            dh += slope[:, :, None] * du[:, j][:, None, :]
        dh[:, nq:nq + nj, :nj] += np.eye(nj)
        dh[:, nq + nj:, nj:nq] += np.eye(arm.n_modes)
        jacobian[:, nx:] = -dh
        return jacobian

    def _penalty(self, mu: np.ndarray) -> np.ndarray:
        """(w_tau / epsilon) |c|^2 = epsilon |mu|^2 / (4 w_tau): the regularised solve is the
        exact minimiser of H plus this penalty on the constraint, (m,)."""
        return self.epsilon * np.sum(mu**2, axis=1) / (4.0 * self.weights.w_tau)

    def cost_terms(self, x: np.ndarray, tau: np.ndarray,
                   t: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """The running cost's terms (deflection, torque, tracking) and the regularisation's
        penalty on the constraint ('path_penalty'), recomputed from tau, (m,)."""
        terms = super().cost_terms(x, tau, t)
        arm = self.arm
        nj, nq = arm.n_joints, arm.nq
        theta, dtheta = x[:, :nj], x[:, nq:nq + nj]
        _, tau0, _, slope_tau = arm.acceleration_control_affine_batch(x, self._data)
        u = np.linalg.solve(slope_tau, (tau - tau0)[..., None])[..., 0]
        terms["path_penalty"] = (self.weights.w_tau / self.epsilon
                                 * np.sum(self._constraint(theta, dtheta, u, t) ** 2, axis=1))
        return terms

    def _constraint(self, theta: np.ndarray, dtheta: np.ndarray, u: np.ndarray,
                    t: np.ndarray) -> np.ndarray:
        """c(theta, dtheta, u, t), (m, Z) m/s^2."""
        tip = self.arm.rigid_tip_motion_batch(theta, dtheta, u, self._data)
        target, rate, acceleration = self.path.evaluate(t)
        k_p, k_d = self._gains()
        return (tip["acceleration"] - acceleration - k_d * (rate - tip["velocity"])
                - k_p * (target - tip["position"]))

    def hamiltonian_time_partial(self, x: np.ndarray, costate: np.ndarray,
                                 t: np.ndarray) -> np.ndarray:
        """dH/dt at fixed x, lambda, u, mu: the tracking term's -2 w_e e . dsigma_d/dt and the
        constraint's -mu . (d^3 sigma_d/dt^3 + K_d d^2 sigma_d/dt^2 + K_p dsigma_d/dt), the
        path's third derivative by differences of its acceleration."""
        mu = self._constrained_minimiser(x, costate, t).mu
        _, rate, acceleration = self.path.evaluate(t)
        h = 1e-5 * self.duration
        # differences kept inside [0, T]: the path holds still beyond its ends
        low, high = np.clip(t - h, 0.0, self.duration), np.clip(t + h, 0.0, self.duration)
        jerk = ((self.path.acceleration(high) - self.path.acceleration(low))
                / (high - low)[:, None])
        k_p, k_d = self._gains()
        return (super().hamiltonian_time_partial(x, costate, t)
                - np.sum(mu * (jerk + k_d * acceleration + k_p * rate), axis=1))

    def path_deviation(self, x: np.ndarray, t: np.ndarray) -> np.ndarray:
        """|sigma(theta) - sigma_d(t)| (m,) m: how well the rigid tip keeps to the path."""
        nj = self.arm.n_joints
        position = self.arm.rigid_tip_motion_batch(
            x[:, :nj], np.zeros((len(x), nj)), np.zeros((len(x), nj)), self._data)["position"]
        return np.linalg.norm(position - self.path.position(t), axis=1)

    def boundary_residual(self, x0, costate0, x1, costate1, parameters):
        arm = self.arm
        nj, nq = arm.n_joints, arm.nq
        start = np.concatenate([self.start.theta, np.zeros(self.n_state - nj)])
        return np.concatenate([
            x0 - start,                                        # at rest on the path's start
            x1[nj:nq], x1[nq + nj:],                           # undeformed, at rest
            x1[nq:nq + nj][self.free_joints],                  # the free joints at rest
            costate1[:nj],                                     # theta(T) free
            arm.tip_jacobian(x1[:nj], self._data) @ costate1[nq:nq + nj],
        ])

    def describe(self) -> str:
        w = self.weights
        return (f"rigid tip held on {self.path!r}, weights w_phi={w.w_phi:g}, "
                f"w_tau={w.w_tau:g}, w_e={w.w_e:g}; free joints at the end "
                f"{(self.free_joints + 1).tolist()}")

    def to_dict(self) -> dict:
        return dict(super().to_dict(), kind="path_constrained",
                    constraint_rate=self.constraint_rate, regularisation=self.regularisation)

    @classmethod
    def from_dict(cls, description: dict) -> PathConstrained:
        return cls(arm_from_dict(description["arm"]), path_from_dict(description["path"]),
                   PathWeights(**description["weights"]),
                   goal_angles=np.array(description["goal_angles"]),
                   constraint_rate=description["constraint_rate"],
                   regularisation=description["regularisation"])
