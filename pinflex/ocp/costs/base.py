"""The running-cost term: its value and gradients over a batch of points."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from ..evaluation import Evaluation

__all__ = ["CostTerm", "TermDerivatives"]


@dataclass(frozen=True)
class TermDerivatives:
    """A term's value l (m,) and its gradients at fixed torque: dl/dx (m, 2n) and dl/dtau
    (m, N), or None where l does not depend on tau."""

    value: np.ndarray
    state: np.ndarray
    torque: np.ndarray | None = None


class CostTerm(ABC):
    r"""A running-cost term l(x, tau, t) >= 0, batched over the m points of an
    :class:`~pinflex.ocp.evaluation.Evaluation`; a problem weighs and sums its terms,
    :math:`\Omega = \sum_i w_i l_i`.

    Subclasses give :meth:`calc` and :meth:`calc_diff` (the value and its gradients in x and
    tau, read from the evaluation's shared arm quantities). Both methods of pinflex use a term
    unchanged: direct collocation through its gradients (the torque's by the chain rule through
    tau = R2(x, u)), Pontryagin's principle through its state gradient, which needs the term to
    be free of tau unless it is exactly |tau|^2 (``torque_quadratic``: the minimiser of H over
    tau is then a linear solve).
    """

    #: l depends on the torques.
    depends_on_torque: bool = False
    #: l = |tau|^2 exactly.
    torque_quadratic: bool = False
    #: l depends on t explicitly (then :meth:`time_partial` gives dl/dt).
    time_varying: bool = False
    #: The desired tip path the term tracks, if any: the problem's reference path (its
    #: initial guess, its tracking measures, a desired path in the plots).
    reference_path = None

    @abstractmethod
    def calc(self, points: Evaluation) -> np.ndarray:
        """l at the points, (m,)."""

    @abstractmethod
    def calc_diff(self, points: Evaluation) -> TermDerivatives:
        """l and its gradients at the points."""

    def time_partial(self, points: Evaluation) -> np.ndarray:
        """dl/dt at fixed x and tau, (m,): zero unless the term depends on t."""
        return np.zeros(len(points.x))
