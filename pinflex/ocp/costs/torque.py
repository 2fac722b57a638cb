"""The joint torques squared, |tau|^2 ((N m)^2)."""

from __future__ import annotations

import numpy as np

from ..evaluation import Evaluation
from .base import CostTerm, TermDerivatives

__all__ = ["TorqueEffort"]


class TorqueEffort(CostTerm):
    """l = |tau|^2 = sum_i tau_i^2."""

    depends_on_torque = True
    torque_quadratic = True

    def calc(self, points: Evaluation) -> np.ndarray:
        return np.sum(points.tau**2, axis=1)

    def calc_diff(self, points: Evaluation) -> TermDerivatives:
        return TermDerivatives(self.calc(points), np.zeros_like(points.x), 2.0 * points.tau)
