"""The joint speeds squared, |dtheta|^2 (rad^2/s^2)."""

from __future__ import annotations

import numpy as np

from ..evaluation import Evaluation
from .base import CostTerm, TermDerivatives

__all__ = ["JointSpeed"]


class JointSpeed(CostTerm):
    """l = |dtheta|^2 = sum_i dtheta_i^2."""

    def calc(self, points: Evaluation) -> np.ndarray:
        return np.sum(points.dtheta**2, axis=1)

    def calc_diff(self, points: Evaluation) -> TermDerivatives:
        arm = points.arm
        nj, nq = arm.n_joints, arm.nq
        state = np.zeros_like(points.x)
        state[:, nq:nq + nj] = 2.0 * points.dtheta
        return TermDerivatives(self.calc(points), state)
