r"""Optimal-control problems of a flexible arm: point to point (the paper's example 1).

State x = [theta, phi, dtheta, dphi] (2n), duration T, running cost (MODEL.md section 5)

.. math::  \Omega = w_\phi \delta^2 + w_\tau |\tau|^2 + w_v |\dot\theta|^2,
           \qquad \delta = \textstyle\sum_j \phi_j .

The paper's control is u = ddtheta, with ddphi = R1(x, u) and tau = R2(x, u) affine in u and
u -> tau invertible. pinflex minimises the Hamiltonian over tau instead, which is the same
problem (a change of control variable) but turns a torque bound into a plain box:
with g = B_u^-T (lambda_dtheta + A^T lambda_dphi), where B_u = dR2/du and A = dR1/du,

.. math::  H = w_\tau |\tau|^2 + g^T \tau + \dots \quad\Rightarrow\quad
           \tau^* = -g / (2 w_\tau) \;\text{(clipped to the bound, if any)},\quad
           u^* = B_u^{-1} (\tau^* - R2(x, 0)),

and, at fixed tau, dH/dx = dOmega/dx + [0, 0, lambda_theta, lambda_phi] + R1_x^T lambda_dphi
- R2_x^T g (R1_x, R2_x from :meth:`FlexibleArm.acceleration_control_derivatives_batch` at u*).

Ends are rest states; each end's position is given either in joint space (:class:`Joints`) or
as a tip position (:class:`Tip`). At a tip end with redundancy, the joint angles are free on
the self-motion manifold, and transversality (paper Eq. 25-27) says lambda_theta lies in the row
space of zeta = d sigma/d theta: pinflex writes it lambda_theta = zeta^T nu with the Z
multipliers nu as unknown parameters of the BVP. Per end that is N + 2M rest conditions, Z tip
conditions and N transversality conditions with Z unknowns: N + 2M + N = 2n net, 4n in all.

A tip position at a singular pose (the paper's start (1.4, 0), the stretched arm) has a single
inverse kinematics solution, theta = (atan2(y, x), 0, ..., 0): there the joint angles are not
free at all, rank zeta < Z makes the multiplier form degenerate, and pinflex fixes the end in
joint space instead (:attr:`PointToPoint.start` says so).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .arm import FlexibleArm, load_paper_arm
from .errors import InputError
from .paths import paper_path
from .pmp import OptimalControlProblem

__all__ = [
    "PAPER_WEIGHTS",
    "Joints",
    "PointToPoint",
    "ResolvedEnd",
    "Tip",
    "Weights",
    "inverse_kinematics",
    "paper_case",
    "problem_from_dict",
]


@dataclass(frozen=True)
class Tip:
    """An end given by the rigid tip's position sigma(theta) in the base XY plane (m)."""

    x: float
    y: float

    @property
    def position(self) -> np.ndarray:
        return np.array([self.x, self.y], dtype=float)


@dataclass(frozen=True)
class Joints:
    """An end given by the joint angles (rad)."""

    angles: tuple[float, ...]

    def __init__(self, *angles: float) -> None:
        if len(angles) == 1 and np.ndim(angles[0]) == 1:
            angles = tuple(angles[0])
        object.__setattr__(self, "angles", tuple(float(a) for a in angles))


@dataclass(frozen=True)
class Weights:
    """Weights of the running cost: w_phi (1/m^2), w_tau (1/(N m)^2), w_v (s^2/rad^2)."""

    w_phi: float
    w_tau: float
    w_v: float

    def __post_init__(self) -> None:
        check_weights(self)


def check_weights(weights: object) -> None:
    """Every weight of a weights dataclass finite and >= 0, and w_tau > 0."""
    for name in weights.__dataclass_fields__:
        value = getattr(weights, name)
        if not (isinstance(value, int | float) and np.isfinite(value) and value >= 0.0):
            raise InputError(f"weight {name} must be a finite number >= 0, got {value!r}")
    if weights.w_tau <= 0.0:
        raise InputError("w_tau must be > 0: it keeps the Hamiltonian strictly convex in the "
                         "control")


@dataclass(frozen=True)
class ResolvedEnd:
    """An end as the problem uses it: ``kind`` 'joints' or 'tip', the joint angles (given, or
    the inverse kinematics used as initial guess), the tip target, and a note for the user."""

    kind: str
    theta: np.ndarray
    position: np.ndarray
    note: str


def inverse_kinematics(arm: FlexibleArm, position: np.ndarray, reference: np.ndarray,
                       iterations: int = 200, tol: float = 1e-12) -> np.ndarray | None:
    """Joint angles theta with sigma(theta) = position, near ``reference``; None if none found.

    Projected Newton steps: theta += zeta^+ (p - sigma) + (I - zeta^+ zeta)(reference - theta)
    / 2, which converges to a solution on the self-motion manifold close to the reference.
    """
    theta = np.array(reference, dtype=float)
    data = arm.create_data()
    for _ in range(iterations):
        error = position - arm.rigid_tip(theta, data)
        zeta = arm.tip_jacobian(theta, data)
        pinv = np.linalg.pinv(zeta, rcond=1e-10)
        step = pinv @ error
        null = (np.eye(arm.n_joints) - pinv @ zeta) @ (reference - theta)
        theta = theta + np.clip(step, -0.5, 0.5) + 0.5 * null
        if np.linalg.norm(error) < tol and np.linalg.norm(null) < 1e-9:
            break
    if np.linalg.norm(position - arm.rigid_tip(theta, data)) > 1e-10:
        return None
    return theta


@dataclass(frozen=True)
class _Minimiser:
    """The minimiser of H at a batch of nodes: A = dR1/du, B_u = dR2/du, g, tau*, u*."""

    slope_phi: np.ndarray
    slope_tau: np.ndarray
    g: np.ndarray
    tau: np.ndarray
    u: np.ndarray


class PointToPoint(OptimalControlProblem):
    """Rest-to-rest motion of ``arm`` from ``start`` to ``goal`` in ``duration`` s.

    Parameters
    ----------
    arm : FlexibleArm
    start, goal : Tip or Joints
    duration : float, s
    weights : Weights
    goal_angles : (N,) array, optional
        The inverse-kinematics solution used for the initial guess at a tip goal (pins the
        branch the solver starts from); by default the one nearest the start.
    torque_limit : float or (N,) array, optional
        Enforce |tau_i| <= limit exactly (a saturated minimiser of H). ``torque_smoothing`` > 0
        replaces the saturation by a smooth one of that width (N m), for continuation.
    speed_limit : float or (N,) array, optional
        Keep |dtheta_i| < limit by a logarithmic barrier mu sum_i -log(1 - (dtheta_i/v_i)^2)
        added to the running cost (``speed_barrier`` = mu); :func:`pinflex.solve` walks mu down.
        Beyond 0.995 of the limit the barrier continues as its quadratic Taylor expansion, so
        that a Newton iterate outside the limit stays finite, and beyond the limit a penalty
        ``speed_penalty`` (|dtheta_i|/v_i - 1)^2 that does not shrink with mu keeps the
        solutions of the continuation from settling outside.
    """

    _weights_type = Weights
    #: How :func:`pinflex.solve` seeds a cold start: "direct" (coarse direct-collocation
    #: solutions, the cheapest kept; Pontryagin's coarse solves from the branch guesses as
    #: fallback) or "branches" (those coarse solves straight away).
    default_seed = "direct"
    #: Whether the "direct" seed solves from every branch's guess (and keeps the cheapest) or
    #: from the problem's own only.
    direct_seed_branches = True

    @staticmethod
    def _default_weights() -> Weights:
        return Weights(1.0, 1.0, 1.0)

    def __init__(self, arm: FlexibleArm, start: Tip | Joints, goal: Tip | Joints,
                 duration: float = 3.0, weights: Weights | None = None,
                 goal_angles: np.ndarray | None = None,
                 torque_limit: float | np.ndarray | None = None,
                 torque_smoothing: float = 0.0,
                 speed_limit: float | np.ndarray | None = None,
                 speed_barrier: float = 1e-3, speed_penalty: float = 1e3) -> None:
        if not isinstance(arm, FlexibleArm):
            raise InputError(f"arm must be a FlexibleArm, got {type(arm).__name__}")
        if not (isinstance(duration, int | float) and np.isfinite(duration) and duration > 0):
            raise InputError(f"duration must be a positive number of seconds, got {duration!r}")
        self.arm = arm
        self.duration = float(duration)
        self.weights = weights if weights is not None else self._default_weights()
        if not isinstance(self.weights, self._weights_type):
            raise InputError(f"weights must be a pinflex.{self._weights_type.__name__}")
        self.n_state = arm.nx
        self.n_control = arm.n_joints
        self.start_target, self.goal_target = start, goal
        self.start = self._resolve(start, "start", np.zeros(arm.n_joints))
        reference = self.start.theta if goal_angles is None else arm._vector(
            goal_angles, arm.n_joints, "goal_angles")
        self.goal = self._resolve(goal, "goal", reference)
        self.n_parameters = 2 * sum(end.kind == "tip" for end in (self.start, self.goal))
        self.torque_limit = None if torque_limit is None else self._limit(torque_limit,
                                                                          "torque_limit")
        if not (np.isfinite(torque_smoothing) and torque_smoothing >= 0.0):
            raise InputError(f"torque_smoothing must be >= 0, got {torque_smoothing!r}")
        self.torque_smoothing = float(torque_smoothing)
        self.speed_limit = None if speed_limit is None else self._limit(speed_limit, "speed_limit")
        if not (np.isfinite(speed_barrier) and speed_barrier > 0.0):
            raise InputError(f"speed_barrier must be > 0, got {speed_barrier!r}")
        self.speed_barrier = float(speed_barrier)
        if not (np.isfinite(speed_penalty) and speed_penalty >= 0.0):
            raise InputError(f"speed_penalty must be >= 0, got {speed_penalty!r}")
        self.speed_penalty = float(speed_penalty)
        self._data = arm.create_data()

    # ------------------------------------------------------------------ set-up
    def _limit(self, value: float | np.ndarray, name: str) -> np.ndarray:
        limit = np.broadcast_to(np.asarray(value, dtype=float), (self.arm.n_joints,)).copy()
        if not np.all(np.isfinite(limit) & (limit > 0)):
            raise InputError(f"{name} must be positive, got {value!r}")
        return limit

    def _resolve(self, end: Tip | Joints, name: str, reference: np.ndarray) -> ResolvedEnd:
        arm = self.arm
        if isinstance(end, Joints):
            theta = arm._vector(np.array(end.angles), arm.n_joints, f"{name} joint angles")
            return ResolvedEnd("joints", theta, arm.rigid_tip(theta), "joint angles given")
        if not isinstance(end, Tip):
            raise InputError(f"{name} must be a pinflex.Tip or pinflex.Joints, got {end!r}")
        position = end.position
        if not np.all(np.isfinite(position)):
            raise InputError(f"{name} tip position must be finite, got {tuple(position.tolist())}")
        reach = float(np.linalg.norm(arm.rigid_tip(np.zeros(arm.n_joints))))
        distance = float(np.linalg.norm(position))
        if distance > reach * (1.0 + 1e-12):
            raise InputError(f"{name} tip position {tuple(position.tolist())} is out of reach: "
                             f"{distance:.4g} m from the base, the arm reaches {reach:.4g} m")
        if abs(distance - reach) <= 1e-9 * reach:
            theta = np.zeros(arm.n_joints)
            theta[0] = np.arctan2(position[1], position[0])
            return ResolvedEnd("joints", theta, position,
                               "stretched (singular) pose: its only inverse kinematics, fixed")
        theta = inverse_kinematics(arm, position, reference)
        if theta is None:
            raise InputError(f"{name} tip position {tuple(position.tolist())} is not reachable by the "
                             "arm's inverse kinematics")
        if np.linalg.svd(arm.tip_jacobian(theta), compute_uv=False)[-1] < 1e-8:
            return ResolvedEnd("joints", theta, position,
                               "singular pose: joint angles fixed at its inverse kinematics")
        if arm.n_joints == 2:
            return ResolvedEnd("joints", theta, position,
                               "no redundancy: joint angles from inverse kinematics")
        return ResolvedEnd("tip", theta, position, "tip position; joint angles free "
                           "(transversality)")

    def branch_label(self, goal_angles: np.ndarray | None = None) -> str:
        """The inverse-kinematics branch of goal angles (by default the guess's): the signs of
        theta_2..theta_N, e.g. '+-' for the 3-link arm."""
        theta = self.goal.theta if goal_angles is None else goal_angles
        return "".join("+" if angle >= 0.0 else "-" for angle in theta[1:])

    def branch_problems(self) -> list[PointToPoint]:
        """This problem and, at a redundant tip goal, one copy per other elbow sign pattern of
        the goal's inverse kinematics, each starting from that solution."""
        if self.goal.kind != "tip":
            return [self]
        problems, labels = [self], {self.branch_label()}
        for signs in itertools.product((1.0, -1.0), repeat=self.arm.n_joints - 1):
            reference = np.concatenate([[self.start.theta[0]], 0.8 * np.array(signs)])
            theta = inverse_kinematics(self.arm, self.goal.position, reference)
            if theta is None:
                continue
            candidate = self.with_goal_angles(theta)
            if candidate.goal.kind == "tip" and candidate.branch_label() not in labels:
                labels.add(candidate.branch_label())
                problems.append(candidate)
        return problems

    def with_weights(self, weights: Weights) -> PointToPoint:
        """The same problem with other weights (continuation)."""
        return self._copy(weights=weights)

    def with_torque_smoothing(self, smoothing: float) -> PointToPoint:
        return self._copy(torque_smoothing=smoothing)

    def with_torque_limit(self, limit: float | np.ndarray | None,
                          smoothing: float = 0.0) -> PointToPoint:
        return self._copy(torque_limit=limit, torque_smoothing=smoothing)

    def with_speed_limit(self, limit: float | np.ndarray | None, barrier: float = 1e-3,
                         penalty: float = 1e3) -> PointToPoint:
        return self._copy(speed_limit=limit, speed_barrier=barrier, speed_penalty=penalty)

    def without_limits(self) -> PointToPoint:
        return self._copy(torque_limit=None, speed_limit=None)

    def with_goal_angles(self, goal_angles: np.ndarray) -> PointToPoint:
        return self._copy(goal_angles=goal_angles)

    def _arguments(self) -> dict:
        """The constructor's arguments that rebuild this problem."""
        return dict(arm=self.arm, start=self.start_target, goal=self.goal_target,
                    duration=self.duration, weights=self.weights, goal_angles=self.goal.theta,
                    torque_limit=self.torque_limit, torque_smoothing=self.torque_smoothing,
                    speed_limit=self.speed_limit, speed_barrier=self.speed_barrier,
                    speed_penalty=self.speed_penalty)

    def _copy(self, **changes) -> PointToPoint:
        arguments = self._arguments()
        arguments.update(changes)
        return type(self)(**arguments)

    def to_dict(self) -> dict:
        """A plain description (JSON) from which :meth:`from_dict` rebuilds the problem."""
        def end(target: Tip | Joints) -> dict:
            if isinstance(target, Tip):
                return {"tip": [target.x, target.y]}
            return {"joints": list(target.angles)}

        arm = self.arm
        return {"kind": "point_to_point",
                "arm": {"urdf": str(Path(arm.source).resolve()), "n_modes": arm.n_modes,
                        "damping_ratio": arm.beam.damping_ratio, "gravity": arm.gravity.tolist()},
                "start": end(self.start_target), "goal": end(self.goal_target),
                "duration": self.duration, "weights": vars(self.weights).copy(),
                "goal_angles": self.goal.theta.tolist(),
                "torque_limit": None if self.torque_limit is None else self.torque_limit.tolist(),
                "torque_smoothing": self.torque_smoothing,
                "speed_limit": None if self.speed_limit is None else self.speed_limit.tolist(),
                "speed_barrier": self.speed_barrier, "speed_penalty": self.speed_penalty}

    @classmethod
    def from_dict(cls, description: dict) -> PointToPoint:
        def end(value: dict) -> Tip | Joints:
            if "tip" in value:
                return Tip(*value["tip"])
            return Joints(*value["joints"])

        arm = arm_from_dict(description["arm"])
        return cls(arm, end(description["start"]), end(description["goal"]),
                   description["duration"], Weights(**description["weights"]),
                   goal_angles=np.array(description["goal_angles"]),
                   torque_limit=description["torque_limit"],
                   torque_smoothing=description["torque_smoothing"],
                   speed_limit=description.get("speed_limit"),
                   speed_barrier=description.get("speed_barrier", 1e-3),
                   speed_penalty=description.get("speed_penalty", 1e3))

    def describe(self) -> str:
        w = self.weights
        limit = "" if self.torque_limit is None else f", |tau| <= {self.torque_limit.tolist()} N m"
        if self.speed_limit is not None:
            limit += f", |dtheta| < {self.speed_limit.tolist()} rad/s"
        return (f"point to point in {self.duration:g} s, weights w_phi={w.w_phi:g}, "
                f"w_tau={w.w_tau:g}, w_v={w.w_v:g}{limit}; start {self.start.position.round(4)} "
                f"({self.start.note}), goal {self.goal.position.round(4)} ({self.goal.note})")

    # ------------------------------------------------------------------ the canonical system
    def _split(self, x: np.ndarray) -> tuple[np.ndarray, ...]:
        nj, nq = self.arm.n_joints, self.arm.nq
        return x[:, :nj], x[:, nj:nq], x[:, nq:nq + nj], x[:, nq + nj:]

    def _torque(self, unconstrained: np.ndarray) -> np.ndarray:
        """tau* from -g / (2 w_tau): itself, or saturated (smoothly when torque_smoothing > 0)."""
        if self.torque_limit is None:
            return unconstrained
        limit = self.torque_limit
        if self.torque_smoothing == 0.0:
            return np.clip(unconstrained, -limit, limit)
        eps = self.torque_smoothing
        # s - eps softplus((s - L)/eps) + eps softplus((-s - L)/eps): -> clip as eps -> 0
        return (unconstrained - eps * np.logaddexp(0.0, (unconstrained - limit) / eps)
                + eps * np.logaddexp(0.0, (-unconstrained - limit) / eps))

    def _minimiser(self, x: np.ndarray, costate: np.ndarray) -> _Minimiser:
        """tau* and u* at (x, lambda), with the affine terms they come from."""
        _, tau0, slope_phi, slope_tau = self.arm.acceleration_control_affine_batch(x, self._data)
        lam_dtheta, lam_dphi = self._split(costate)[2:]
        rhs = lam_dtheta + np.einsum("kmj,km->kj", slope_phi, lam_dphi)
        # B_u is symmetric (a Schur complement of B), so B_u^-T = B_u^-1
        g = np.linalg.solve(slope_tau, rhs[..., None])[..., 0]
        tau = self._torque(-g / (2.0 * self.weights.w_tau))
        u = np.linalg.solve(slope_tau, (tau - tau0)[..., None])[..., 0]
        return _Minimiser(slope_phi, slope_tau, g, tau, u)

    def canonical(self, x: np.ndarray, costate: np.ndarray, t: np.ndarray | None = None):
        arm = self.arm
        nj, nq = arm.n_joints, arm.nq
        lam_theta, lam_phi, _, lam_dphi = self._split(costate)
        control = self._minimiser(x, costate)
        g, tau, u = control.g, control.tau, control.u

        at_u = arm.acceleration_control_derivatives_batch(x, u, self._data)
        f = np.concatenate([x[:, nq:], u, at_u.ddphi], axis=1)
        gradient, terms = self._running_cost(x, tau, t)
        h_x = (np.einsum("kmi,km->ki", at_u.ddphi_dx, lam_dphi)
               - np.einsum("kji,kj->ki", at_u.tau_dx, g) + gradient)
        h_x[:, nq:nq + nj] += lam_theta
        h_x[:, nq + nj:] += lam_phi
        return u, f, h_x, sum(terms.values())

    def _running_cost(self, x: np.ndarray, tau: np.ndarray, t: np.ndarray | None
                      ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """(d(Omega - w_tau |tau|^2)/dx at fixed tau (m, n_x), Omega's terms (m,) each)."""
        return self._state_cost_gradient(x, t), self.cost_terms(x, tau, t)

    def _state_cost_gradient(self, x: np.ndarray, t: np.ndarray | None) -> np.ndarray:
        """d(Omega - w_tau |tau|^2)/dx at fixed tau, (m, n_x): the deflection, speed (and
        speed barrier) terms."""
        nj, nq = self.arm.n_joints, self.arm.nq
        _, phi, dtheta, _ = self._split(x)
        gradient = np.zeros_like(x)
        gradient[:, nj:nq] = 2.0 * self.weights.w_phi * phi.sum(axis=1)[:, None]
        gradient[:, nq:nq + nj] = 2.0 * self.weights.w_v * dtheta
        if self.speed_limit is not None:
            gradient[:, nq:nq + nj] += self._speed_barrier(dtheta)[1]
        return gradient

    def costate_jacobian(self, x: np.ndarray, costate: np.ndarray,
                         t: np.ndarray | None = None) -> np.ndarray:
        """d[f; -dH/dx] / d lambda at (x, lambda), (m, 2 n_x, n_x), exactly.

        For fixed x the canonical right-hand side depends on lambda only through the linear g,
        the torque law tau*(g) and u* = B_u^-1 (tau* - R2(x, 0)), and R1_x, R2_x are affine in
        u: R_x(x, u) = R_x(x, u*) + sum_j (u - u*)_j D_j with D_j = R_x(x, u* + e_j) -
        R_x(x, u*). So N + 1 derivative passes give the costate columns with no differencing.
        """
        arm, w = self.arm, self.weights
        m, nj, nq, nx = len(x), arm.n_joints, arm.nq, self.n_state
        lam_dphi = self._split(costate)[3]
        control = self._minimiser(x, costate)
        slope_phi, g, u = control.slope_phi, control.g, control.u
        inverse = np.linalg.inv(control.slope_tau)                        # B_u^-1 (m, N, N)
        # d g / d lambda = B_u^-1 [0 0 I A^T]
        select = np.zeros((m, nj, nx))
        select[:, :, nq:nq + nj] = np.eye(nj)
        select[:, :, nq + nj:] = np.swapaxes(slope_phi, 1, 2)
        dg = inverse @ select
        dtau = self._torque_slope(-g / (2.0 * w.w_tau))[..., None] * (-dg / (2.0 * w.w_tau))
        du = inverse @ dtau                                               # (m, N, n_x)

        base = arm.acceleration_control_derivatives_batch(x, u, self._data)
        jacobian = np.zeros((m, 2 * nx, nx))
        jacobian[:, nq:nq + nj] = du
        jacobian[:, nq + nj:nx] = slope_phi @ du
        # d(dH/dx)/d lambda
        dh = -np.swapaxes(base.tau_dx, 1, 2) @ dg                         # -R2_x^T dg
        dh[:, :, nq + nj:] += np.swapaxes(base.ddphi_dx, 1, 2)            # R1_x^T d lam_dphi
        for j in range(nj):
            shifted = u.copy()
            shifted[:, j] += 1.0
            other = arm.acceleration_control_derivatives_batch(x, shifted, self._data)
            d1 = np.einsum("kmi,km->ki", other.ddphi_dx - base.ddphi_dx, lam_dphi)
            d2 = np.einsum("kni,kn->ki", other.tau_dx - base.tau_dx, g)
            dh += (d1 - d2)[:, :, None] * du[:, j][:, None, :]
        dh[:, nq:nq + nj, :nj] += np.eye(nj)                             # lambda_theta
        dh[:, nq + nj:, nj:nq] += np.eye(self.arm.n_modes)               # lambda_phi
        jacobian[:, nx:] = -dh
        return jacobian

    def _torque_slope(self, unconstrained: np.ndarray) -> np.ndarray:
        """d tau* / d(-g / 2 w_tau), elementwise."""
        if self.torque_limit is None:
            return np.ones_like(unconstrained)
        limit = self.torque_limit
        if self.torque_smoothing == 0.0:
            return (np.abs(unconstrained) < limit).astype(float)
        eps = self.torque_smoothing

        def sigmoid(z: np.ndarray) -> np.ndarray:
            return 0.5 * (1.0 + np.tanh(0.5 * z))

        return (1.0 - sigmoid((unconstrained - limit) / eps)
                - sigmoid((-unconstrained - limit) / eps))

    _BARRIER_EDGE = 0.995

    def _speed_barrier(self, dtheta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """mu b(dtheta/v) and its derivative in dtheta, b(s) = -log(1 - s^2), continued past
        |s| = 0.995 by its second-order Taylor expansion."""
        v, mu, edge = self.speed_limit, self.speed_barrier, self._BARRIER_EDGE
        s = dtheta / v
        a = np.abs(s)
        inside = a < edge
        safe = np.where(inside, s, 0.0)
        value = -np.log1p(-safe**2)
        slope = 2.0 * safe / (1.0 - safe**2)
        b0, b1 = -np.log1p(-edge**2), 2.0 * edge / (1.0 - edge**2)
        b2 = 2.0 * (1.0 + edge**2) / (1.0 - edge**2) ** 2
        excess = a - edge
        value = np.where(inside, value, b0 + b1 * excess + 0.5 * b2 * excess**2)
        slope = np.where(inside, slope, np.sign(s) * (b1 + b2 * excess))
        outside = np.maximum(a - 1.0, 0.0)
        rho = self.speed_penalty
        return (mu * value + rho * outside**2,
                (mu * slope + 2.0 * rho * np.sign(s) * outside) / v)

    def hamiltonian_at(self, x: np.ndarray, u: np.ndarray, costate: np.ndarray,
                       t: np.ndarray | None = None) -> np.ndarray:
        """H(x, u, lambda) = Omega + lambda^T f for any joint accelerations u, (m,): straight
        from R1 and R2, independent of the minimisation in :meth:`canonical`."""
        ddphi, tau = self.arm.acceleration_control_batch(x, u, self._data)
        f = np.concatenate([x[:, self.arm.nq:], u, ddphi], axis=1)
        running = sum(self.cost_terms(x, tau, t).values())
        return running + np.sum(costate * f, axis=1)

    def cost_terms(self, x: np.ndarray, tau: np.ndarray,
                   t: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """The running cost's three terms along a trajectory, each (m,)."""
        w = self.weights
        _, phi, dtheta, _ = self._split(x)
        terms = {"deflection": w.w_phi * phi.sum(axis=1) ** 2,
                 "torque": w.w_tau * np.sum(tau**2, axis=1),
                 "speed": w.w_v * np.sum(dtheta**2, axis=1)}
        if self.speed_limit is not None:
            terms["speed_barrier"] = self._speed_barrier(dtheta)[0].sum(axis=1)
        return terms

    def boundary_residual(self, x0, costate0, x1, costate1, parameters):
        residuals = []
        offset = 0
        for end, x, costate in ((self.start, x0, costate0), (self.goal, x1, costate1)):
            nj = self.arm.n_joints
            residuals.append(x[nj:])                                    # at rest, undeformed
            theta = x[:nj]
            if end.kind == "joints":
                residuals.append(theta - end.theta)
            else:
                nu = parameters[offset:offset + 2]
                offset += 2
                residuals.append(self.arm.rigid_tip(theta, self._data) - end.position)
                residuals.append(costate[:nj] - self.arm.tip_jacobian(theta, self._data).T @ nu)
        return np.concatenate(residuals)

    # ------------------------------------------------------------------ initial guess
    def initial_guess(self, n_nodes: int = 101) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t, y, p): quintic rest-to-rest joint interpolation between the ends' angles, no
        deflection, zero costates and multipliers."""
        t = np.linspace(0.0, self.duration, n_nodes)
        s = t / self.duration
        blend = 10 * s**3 - 15 * s**4 + 6 * s**5
        rate = (30 * s**2 - 60 * s**3 + 30 * s**4) / self.duration
        change = self.goal.theta - self.start.theta
        nj, nq = self.arm.n_joints, self.arm.nq
        y = np.zeros((2 * self.n_state, n_nodes))
        y[:nj] = self.start.theta[:, None] + change[:, None] * blend
        y[nq:nq + nj] = change[:, None] * rate
        return t, y, np.zeros(self.n_parameters)


def arm_from_dict(arm_info: dict) -> FlexibleArm:
    return FlexibleArm.from_urdf(arm_info["urdf"], n_modes=arm_info["n_modes"],
                                 damping_ratio=arm_info["damping_ratio"],
                                 gravity=tuple(arm_info["gravity"]))


def problem_from_dict(description: dict) -> PointToPoint:
    """The problem a ``to_dict()`` description stands for (any kind pinflex writes)."""
    from . import path_problems  # the path problems build on this module's

    kinds = {"point_to_point": PointToPoint, "path_tracking": path_problems.PathTracking,
             "path_constrained": path_problems.PathConstrained}
    kind = description.get("kind", "point_to_point")
    if kind not in kinds:
        raise InputError(f"unknown problem kind {kind!r}: expected one of {sorted(kinds)}")
    return kinds[kind].from_dict(description)


# ---------------------------------------------------------------------------------------------
# The paper's cases
# ---------------------------------------------------------------------------------------------

#: Weights of the paper's cases 1-4 (MODEL.md section 5). The paper gives numbers only for
#: case 4; for 1-3 the dominant term is chosen to carry most of J (see docs/results.md).
PAPER_WEIGHTS = {
    1: Weights(w_phi=1e3, w_tau=1.0, w_v=1e-3),
    2: Weights(w_phi=1.0, w_tau=100.0, w_v=0.01),
    3: Weights(w_phi=1.0, w_tau=1.0, w_v=100.0),
    4: Weights(w_phi=50.0, w_tau=1.0, w_v=50.0),
}

PAPER_START, PAPER_GOAL, PAPER_DURATION = Tip(1.4, 0.0), Tip(1.27, 0.1), 3.0

FORMULATIONS = ("constrained", "elastic")

#: Where the constrained formulation starts the paper's arc (rad about its centre; 5 mm along
#: it): its own start is the stretched, singular pose (see pinflex.PathConstrained).
PAPER_START_NUDGE = 0.05


def paper_case(k: int, arm: FlexibleArm | None = None,
               formulation: str = "constrained") -> PointToPoint:
    """The paper's problem for case k: 1-4 point to point (MODEL.md section 5), 5-8 the path
    problem (section 6), in the paper's ``formulation`` (``"constrained"``: the rigid tip held
    on the path) or ``"elastic"`` (the elastic tip tracked in the cost, no constraint)."""
    if k not in range(1, 9):
        raise InputError(f"the paper has cases 1 to 8, got {k!r}")
    if formulation not in FORMULATIONS:
        raise InputError(f"formulation must be one of {FORMULATIONS}, got {formulation!r}")
    arm = arm or load_paper_arm()
    if k in PAPER_WEIGHTS:
        return PointToPoint(arm, PAPER_START, PAPER_GOAL, PAPER_DURATION, PAPER_WEIGHTS[k])
    from .path_problems import PAPER_PATH_WEIGHTS, PathConstrained, PathTracking

    if formulation == "elastic":
        return PathTracking(arm, paper_path(PAPER_DURATION), PAPER_PATH_WEIGHTS[k])
    return PathConstrained(arm, paper_path(PAPER_DURATION, start_angle=PAPER_START_NUDGE),
                           PAPER_PATH_WEIGHTS[k])
