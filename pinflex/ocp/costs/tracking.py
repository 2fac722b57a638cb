"""The elastic tip's tracking error squared, |p_e(q) - sigma_d(t)|^2 (m^2), paper Eq. 44."""

from __future__ import annotations

import numpy as np

from ..evaluation import Evaluation
from ..paths import TipPath
from .base import CostTerm, TermDerivatives

__all__ = ["TipTracking"]


class TipTracking(CostTerm):
    """l = |e|^2, e = p_e(q) - sigma_d(t): the elastic tip against the desired ``path``.

    dl/dq = 2 e^T dp_e/dq; dl/dt = -2 e . dsigma_d/dt (the term depends on time)."""

    time_varying = True

    def __init__(self, path: TipPath) -> None:
        self.path = self.reference_path = path

    def error(self, points: Evaluation) -> np.ndarray:
        """e (m, 2) m."""
        return points.elastic_tip[0] - self.path.position(points.times)

    def calc(self, points: Evaluation) -> np.ndarray:
        return np.sum(self.error(points) ** 2, axis=1)

    def calc_diff(self, points: Evaluation) -> TermDerivatives:
        error = self.error(points)
        jacobian = points.elastic_tip[1]
        state = np.zeros_like(points.x)
        state[:, :points.arm.nq] = 2.0 * np.einsum("ki,kij->kj", error, jacobian)
        return TermDerivatives(np.sum(error**2, axis=1), state)

    def time_partial(self, points: Evaluation) -> np.ndarray:
        return -2.0 * np.sum(self.error(points) * self.path.velocity(points.times), axis=1)
