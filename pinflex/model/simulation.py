"""Time integration of the arm's equations of motion under a torque law."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import InputError, NonFiniteError, PinflexError
from .arm import FlexibleArm
from .checks import callable_or_none, count, positive, real_array

__all__ = ["Simulation", "simulate"]

TorqueLaw = Callable[[float, np.ndarray, np.ndarray], np.ndarray]
#: solve_ivp's integrators by name.
METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")


@dataclass(frozen=True)
class Simulation:
    """Time histories of a simulated motion (N joints, M modes, n = N + M, n_t samples).

    t (n_t,) s; q, dq (n_t, n); tau (n_t, N) N m; delta (n_t,) the last flexible link's tip
    deflection, m (``deflections`` all of them, (n_t, F));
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
    def deflections(self) -> np.ndarray:
        """Each flexible link's tip deflection (n_t, F), m, in chain order."""
        return self.q[:, self.arm.n_joints:] @ self.arm.deflection_matrix.T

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
    if not isinstance(arm, FlexibleArm):
        raise InputError(f"arm must be a FlexibleArm, got {type(arm).__name__}")
    q0 = arm._vector(q0, arm.nq, "q0")
    dq0 = arm._vector(dq0, arm.nq, "dq0")
    duration = positive(duration, "duration", what="number of seconds")
    n_samples = count(n_samples, "n_samples", 2)
    rtol, atol = positive(rtol, "rtol"), positive(atol, "atol")
    if not (isinstance(method, str) and method in METHODS):
        raise InputError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    callable_or_none(torque, "torque", "(t, q, dq) -> tau")
    zero = np.zeros(arm.n_joints)
    law = torque if torque is not None else (lambda t, q, dq: zero)
    data = arm.create_data()
    n = arm.nq

    def torque_at(t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        tau = real_array(law(t, q, dq), f"the torque law's value at t = {t:.6g} s")
        if tau.shape != (arm.n_joints,):
            raise InputError(f"the torque law returned shape {tau.shape} at t = {t:.6g} s, "
                             f"expected ({arm.n_joints},)")
        if not np.isfinite(tau).all():
            raise InputError(f"the torque law returned non-finite torques {tau} at t = {t:.6g} s")
        return tau

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        q, dq = y[:n], y[n:]
        return np.concatenate([dq, arm.forward_dynamics(q, dq, torque_at(t, q, dq), data)])

    t = np.linspace(0.0, duration, n_samples)
    try:
        with np.errstate(over="ignore", invalid="ignore"):
            result = solve_ivp(rhs, (0.0, duration), np.concatenate([q0, dq0]), method=method,
                               t_eval=t, rtol=rtol, atol=atol)
    except (ArithmeticError, np.linalg.LinAlgError, NonFiniteError) as exc:
        # the state ran off to where the mass matrix is singular or the numbers overflow
        raise PinflexError(f"simulation failed: the motion diverged ({type(exc).__name__}: "
                           f"{exc})") from None
    if not result.success:
        reached = result.t[-1] if len(result.t) else 0.0
        raise PinflexError(f"simulation failed at t = {reached:.4g} s: {result.message}")
    y = result.y.T
    q, dq = y[:, :n], y[:, n:]
    tau = np.array([torque_at(tk, qk, dqk) for tk, qk, dqk in zip(t, q, dq)])
    energies = np.array([arm.energy(qk, dqk, data) for qk, dqk in zip(q, dq)])
    return Simulation(
        arm=arm, t=t, q=q, dq=dq, tau=tau,
        delta=q[:, arm.n_joints:] @ arm.deflection_matrix[arm.tip_deflection_row],
        rigid_tip=np.array([arm.rigid_tip(qk[:arm.n_joints], data) for qk in q]),
        elastic_tip=np.array([arm.elastic_tip(qk, data) for qk in q]),
        kinetic=energies[:, 0], potential=energies[:, 1])
