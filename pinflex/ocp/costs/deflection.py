"""The tip deflection squared, delta^2 = (sum_j phi_j)^2 (m^2)."""

from __future__ import annotations

import numpy as np

from ..evaluation import Evaluation
from .base import CostTerm, TermDerivatives

__all__ = ["TipDeflection"]


class TipDeflection(CostTerm):
    """l = delta^2 with delta = sum_j phi_j, the elastic tip's offset from the rigid one at
    right angles to the last link (mode shapes are 1 at the tip; docs/model.md, section 1)."""

    def calc(self, points: Evaluation) -> np.ndarray:
        return points.phi.sum(axis=1) ** 2

    def calc_diff(self, points: Evaluation) -> TermDerivatives:
        delta = points.phi.sum(axis=1)
        arm = points.arm
        state = np.zeros_like(points.x)
        state[:, arm.n_joints:arm.nq] = 2.0 * delta[:, None]
        return TermDerivatives(delta**2, state)
