"""Peaks of a trajectory, shared by the Pontryagin and the direct solutions."""

from __future__ import annotations

import numpy as np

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
        """max |delta_f| over the flexible links (m)."""
        return float(np.max(np.abs(self.deflections)))

    @property
    def max_speed(self) -> np.ndarray:
        """max |dtheta_i| (rad/s), (N,)."""
        return np.max(np.abs(self.dtheta), axis=0)

    @property
    def max_torque(self) -> np.ndarray:
        """max |tau_i| (N m), (N,)."""
        return np.max(np.abs(self.tau), axis=0)
