"""One batch of trajectory points and what the arm gives there, each computed once.

The cost terms and constraints of a problem all read the same points: an :class:`Evaluation`
holds the states x (m, 2n), torques tau (m, N) and times t (m,) of a batch, and computes the arm's
quantities they share (the elastic tip and its Jacobian, the rigid tip, the static rest) on
first use, with the caller's :class:`~pinflex.model.arm.ArmData`. It lives for one evaluation:
a method makes one per call, so nothing is stale and nothing is computed twice.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from ..errors import InputError
from ..model.arm import ArmData, FlexibleArm
from .statics import StaticRest, static_rest

__all__ = ["Evaluation"]


class Evaluation:
    """The points (x (m, 2n), tau (m, N) N m, t (m,) s or None) of one batch on ``arm``."""

    def __init__(self, arm: FlexibleArm, data: ArmData, x: np.ndarray, tau: np.ndarray | None,
                 t: np.ndarray | None) -> None:
        self.arm, self.data, self.x, self.tau, self.t = arm, data, x, tau, t

    @property
    def theta(self) -> np.ndarray:
        """(m, N) rad."""
        return self.x[:, :self.arm.n_joints]

    @property
    def phi(self) -> np.ndarray:
        """(m, M) modal coordinates, m."""
        return self.x[:, self.arm.n_joints:self.arm.nq]

    @property
    def dtheta(self) -> np.ndarray:
        """(m, N) rad/s."""
        nj, nq = self.arm.n_joints, self.arm.nq
        return self.x[:, nq:nq + nj]

    @property
    def times(self) -> np.ndarray:
        """t (m,) s; a term that depends on time refuses a batch without them."""
        if self.t is None:
            raise InputError("a problem that depends on time needs the times t")
        return self.t

    @cached_property
    def elastic_tip(self) -> tuple[np.ndarray, np.ndarray]:
        """p_e(q) (m, 2) m and d p_e / d q (m, 2, n)."""
        return self.arm.elastic_tip_batch(self.x[:, :self.arm.nq], self.data)

    @cached_property
    def rigid_tip(self) -> np.ndarray:
        """sigma(theta) (m, 2) m."""
        still = np.zeros_like(self.theta)
        return self.arm.rigid_tip_motion_batch(self.theta, still, still, self.data)["position"]

    @cached_property
    def rest(self) -> StaticRest:
        """The static deflection phi_s(theta) at the points' poses and its slope in theta
        (:mod:`pinflex.ocp.statics`)."""
        return static_rest(self.arm, self.theta, self.data)
