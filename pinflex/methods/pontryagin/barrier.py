r"""Speed and joint limits inside Pontryagin's principle: logarithmic barriers as running-cost
terms. For a box |z_i - c_i| <= r_i on state components z (the joint speeds, c = 0 and r = v;
the joint angles, c and r the middle and half of [lower, upper]), with s_i = (z_i - c_i) / r_i,

.. math::  l_b = \mu \sum_i b(s_i) + \rho \sum_i \max(|s_i| - 1, 0)^2,
           \qquad b(s) = -\log(1 - s^2),

continued beyond |s| = 0.995 by its second-order Taylor expansion, so that a Newton iterate
outside the limit stays finite, and beyond the limit the penalty rho (which does not shrink
with mu) keeps a continuation's solutions from settling outside (Nocedal and Wright, *Numerical
Optimization*, section 19.6, for barriers in continuation). :func:`pinflex.solve` walks mu down.
"""

from __future__ import annotations

from abc import abstractmethod

import numpy as np

from ...ocp.constraints import JointLimit, SpeedLimit
from ...ocp.costs import CostTerm, TermDerivatives
from ...ocp.evaluation import Evaluation

__all__ = ["BoxBarrier", "JointBarrier", "SpeedBarrier"]

_EDGE = 0.995


class BoxBarrier(CostTerm):
    """l_b on the state components ``columns`` of the arm's state, centre c and half-range r
    (N,) each, barrier weight mu and penalty rho."""

    def __init__(self, centre: np.ndarray, half_range: np.ndarray, barrier: float,
                 penalty: float) -> None:
        self.centre, self.half_range = centre, half_range
        self.barrier, self.penalty = barrier, penalty

    @abstractmethod
    def columns(self, arm: object) -> slice:
        """Where the components lie in x."""

    def per_joint(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The barrier of each component (m, N) and its derivative in z (m, N)."""
        r, mu, edge = self.half_range, self.barrier, _EDGE
        s = (z - self.centre) / r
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
        rho = self.penalty
        return (mu * value + rho * outside**2,
                (mu * slope + 2.0 * rho * np.sign(s) * outside) / r)

    def calc(self, points: Evaluation) -> np.ndarray:
        return self.per_joint(points.x[:, self.columns(points.arm)])[0].sum(axis=1)

    def calc_diff(self, points: Evaluation) -> TermDerivatives:
        columns = self.columns(points.arm)
        value, slope = self.per_joint(points.x[:, columns])
        state = np.zeros_like(points.x)
        state[:, columns] = slope
        return TermDerivatives(value.sum(axis=1), state)


class SpeedBarrier(BoxBarrier):
    """l_b of a :class:`~pinflex.ocp.constraints.SpeedLimit` on the joint speeds."""

    def __init__(self, limit: SpeedLimit) -> None:
        super().__init__(np.zeros_like(limit.limit), limit.limit, limit.barrier, limit.penalty)
        self.limit = limit

    def columns(self, arm: object) -> slice:
        return slice(arm.nq, arm.nq + arm.n_joints)


class JointBarrier(BoxBarrier):
    """l_b of a :class:`~pinflex.ocp.constraints.JointLimit` on the joint angles."""

    def __init__(self, limit: JointLimit) -> None:
        super().__init__(limit.centre, limit.half_range, limit.barrier, limit.penalty)
        self.limit = limit

    def columns(self, arm: object) -> slice:
        return slice(0, arm.n_joints)
