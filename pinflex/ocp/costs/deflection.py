"""The tip deflections squared, sum_f delta_f^2, delta_f = sum_j phi_fj (m^2)."""

from __future__ import annotations

import numpy as np

from ..evaluation import Evaluation
from .base import CostTerm, TermDerivatives

__all__ = ["TipDeflection"]


class TipDeflection(CostTerm):
    """l = sum_f delta_f^2, delta = D phi the flexible links' tip deflections (each at right
    angles to its link; mode shapes are 1 at the tip; docs/model.md, section 1). With one
    flexible link, the paper's delta^2, delta = sum_j phi_j."""

    def calc(self, points: Evaluation) -> np.ndarray:
        delta = points.phi @ points.arm.deflection_matrix.T
        return np.sum(delta**2, axis=1)

    def calc_diff(self, points: Evaluation) -> TermDerivatives:
        arm = points.arm
        delta = points.phi @ arm.deflection_matrix.T                   # (m, F)
        state = np.zeros_like(points.x)
        state[:, arm.n_joints:arm.nq] = 2.0 * delta @ arm.deflection_matrix
        return TermDerivatives(np.sum(delta**2, axis=1), state)
