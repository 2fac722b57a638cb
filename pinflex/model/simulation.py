"""Time integration of the arm's equations of motion under a torque law."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import InputError, PinflexError
from .arm import FlexibleArm

__all__ = ["Simulation", "simulate"]

TorqueLaw = Callable[[float, np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Simulation:
    """Time histories of a simulated motion (N joints, M modes, n = N + M, n_t samples).

    t (n_t,) s; q, dq (n_t, n); tau (n_t, N) N m; delta (n_t,) tip deflection, m;
    rigid_tip, elastic_tip (n_t, 2) m; kinetic, potential (n_t,) J.
    """

    arm: FlexibleArm
    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    delta: np.ndarray
    rigid_tip: np.ndarray
    elastic_tip: np.ndarray
    kinetic: np.ndarray
    potential: np.ndarray

    @property
    def x(self) -> np.ndarray:
        """States [theta, phi, dtheta, dphi], (n_t, 2n)."""
        return np.hstack([self.q, self.dq])

    @property
    def total_energy(self) -> np.ndarray:
        return self.kinetic + self.potential


def simulate(arm: FlexibleArm, q0: np.ndarray, dq0: np.ndarray, duration: float,
             torque: TorqueLaw | None = None, n_samples: int = 301, rtol: float = 1e-10,
             atol: float = 1e-12, method: str = "DOP853") -> Simulation:
    """Integrate B(q) ddq + h(q, dq) = [tau(t, q, dq); 0] from (q0, dq0) over [0, duration] s.

    ``torque`` maps (t, q, dq) to the joint torques (N,), N m; None means free motion.
    The result is sampled at ``n_samples`` uniform times (dense output of ``solve_ivp``).
    Raises :class:`PinflexError` when the integrator fails.
    """
    q0 = arm._vector(q0, arm.nq, "q0")
    dq0 = arm._vector(dq0, arm.nq, "dq0")
    if not (np.isfinite(duration) and duration > 0.0):
        raise InputError(f"duration must be a positive number of seconds, got {duration!r}")
    if n_samples < 2:
        raise InputError(f"n_samples must be >= 2, got {n_samples!r}")
    zero = np.zeros(arm.n_joints)
    law = torque if torque is not None else (lambda t, q, dq: zero)
    data = arm.create_data()
    n = arm.nq

    def torque_at(t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        tau = np.asarray(law(t, q, dq), dtype=float)
        if tau.shape != (arm.n_joints,):
            raise InputError(f"the torque law returned shape {tau.shape}, expected "
                             f"({arm.n_joints},)")
        return tau

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        q, dq = y[:n], y[n:]
        return np.concatenate([dq, arm.forward_dynamics(q, dq, torque_at(t, q, dq), data)])

    t = np.linspace(0.0, float(duration), int(n_samples))
    result = solve_ivp(rhs, (0.0, float(duration)), np.concatenate([q0, dq0]), method=method,
                       t_eval=t, rtol=rtol, atol=atol)
    if not result.success:
        raise PinflexError(f"simulation failed at t = {result.t[-1]:.4g} s: {result.message}")
    y = result.y.T
    q, dq = y[:, :n], y[:, n:]
    tau = np.array([torque_at(tk, qk, dqk) for tk, qk, dqk in zip(t, q, dq)])
    energies = np.array([arm.energy(qk, dqk, data) for qk, dqk in zip(q, dq)])
    return Simulation(
        arm=arm, t=t, q=q, dq=dq, tau=tau, delta=q[:, arm.n_joints:].sum(axis=1),
        rigid_tip=np.array([arm.rigid_tip(qk[:arm.n_joints], data) for qk in q]),
        elastic_tip=np.array([arm.elastic_tip(qk, data) for qk in q]),
        kinetic=energies[:, 0], potential=energies[:, 1])
