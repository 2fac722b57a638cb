r"""The speed limit inside Pontryagin's principle: a logarithmic barrier as a running-cost term.

.. math::  l_b = \mu \sum_i b(\dot\theta_i / v_i) + \rho \sum_i \max(|\dot\theta_i| / v_i - 1, 0)^2,
           \qquad b(s) = -\log(1 - s^2),

continued beyond |s| = 0.995 by its second-order Taylor expansion, so that a Newton iterate
outside the limit stays finite, and beyond the limit the penalty rho (which does not shrink
with mu) keeps a continuation's solutions from settling outside (Nocedal and Wright, *Numerical
Optimization*, section 19.6, for barriers in continuation). :func:`pinflex.solve` walks mu down.
"""

from __future__ import annotations

import numpy as np

from ...ocp.constraints import SpeedLimit
from ...ocp.costs import CostTerm, TermDerivatives
from ...ocp.evaluation import Evaluation

__all__ = ["SpeedBarrier"]

_EDGE = 0.995


class SpeedBarrier(CostTerm):
    """l_b of a :class:`~pinflex.ocp.constraints.SpeedLimit` (its limit v, barrier mu and
    penalty rho)."""

    def __init__(self, limit: SpeedLimit) -> None:
        self.limit = limit

    def per_joint(self, dtheta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The barrier of each joint (m, N) and its derivative in dtheta (m, N) s/rad."""
        v, mu, edge = self.limit.limit, self.limit.barrier, _EDGE
        s = dtheta / v
        a = np.abs(s)
        inside = a < edge
        safe = np.where(inside, s, 0.0)
        value = -np.log1p(-safe**2)
        slope = 2.0 * safe / (1.0 - safe**2)
        b0, b1 = -np.log1p(-edge**2), 2.0 * edge / (1.0 - edge**2)
        b2 = 2.0 * (1.0 + edge**2) / (1.0 - edge**2) ** 2
        excess = a - edge
        value = np.where(inside, value, b0 + b1 * excess + 0.5 * b2 * excess**2)
        slope = np.where(inside, slope, np.sign(s) * (b1 + b2 * excess))
        outside = np.maximum(a - 1.0, 0.0)
        rho = self.limit.penalty
        return (mu * value + rho * outside**2,
                (mu * slope + 2.0 * rho * np.sign(s) * outside) / v)

    def calc(self, points: Evaluation) -> np.ndarray:
        return self.per_joint(points.dtheta)[0].sum(axis=1)

    def calc_diff(self, points: Evaluation) -> TermDerivatives:
        value, slope = self.per_joint(points.dtheta)
        arm = points.arm
        state = np.zeros_like(points.x)
        state[:, arm.nq:arm.nq + arm.n_joints] = slope
        return TermDerivatives(value.sum(axis=1), state)
