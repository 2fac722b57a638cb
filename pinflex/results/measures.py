"""Peaks of a trajectory, shared by the Pontryagin and the direct solutions."""

from __future__ import annotations

import numpy as np

from ..ocp.statics import holding_torque

__all__ = ["TrajectoryMeasures"]


class TrajectoryMeasures:
    """Peaks of a trajectory with ``problem``, ``x`` (n_t, 2n), ``tau`` (n_t, N) and ``delta``
    (n_t,): shared by :class:`Solution` and :class:`pinflex.DirectSolution`."""

    @property
    def dtheta(self) -> np.ndarray:
        nq, nj = self.problem.arm.nq, self.problem.arm.n_joints
        return self.x[:, nq:nq + nj]

    @property
    def theta(self) -> np.ndarray:
        return self.x[:, : self.problem.arm.n_joints]

    @property
    def max_deflection(self) -> float:
        """max |delta| (m)."""
        return float(np.max(np.abs(self.delta)))

    @property
    def max_speed(self) -> np.ndarray:
        """max |dtheta_i| (rad/s), (N,)."""
        return np.max(np.abs(self.dtheta), axis=0)

    @property
    def max_torque(self) -> np.ndarray:
        """max |tau_i| (N m), (N,)."""
        return np.max(np.abs(self.tau), axis=0)

    @property
    def holding_torques(self) -> np.ndarray:
        """tau_s(theta) at the start's and the goal's joint angles (2, N) N m: the torques that
        hold the arm at rest there, before 0 and after T (:mod:`pinflex.ocp.statics`)."""
        arm = self.problem.arm
        data = arm.create_data()
        return np.array([holding_torque(arm, self.theta[k], data) for k in (0, -1)])

    @property
    def end_torque_jumps(self) -> np.ndarray:
        """tau(0+) - tau_s(theta(0)) and tau(T-) - tau_s(theta(T)) (2, N) N m: the steps of the
        torque where the motion leaves the hold and rejoins it. Under the paper's control
        u = ddtheta the torque is not a state and these are B_u u at the ends, which the
        optimum need not make zero (docs/model.md, section 5)."""
        return self.tau[[0, -1]] - self.holding_torques
