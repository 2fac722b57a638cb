r"""The rigid tip held on a desired path, sigma(theta(t)) = sigma_d(t) (paper Eq. 28-34).

Imposed on the accelerations, from a start on the path at rest,

.. math::  c = \zeta u + \dot\zeta \dot\theta - \ddot\sigma_d
           - K_d (\dot\sigma_d - \zeta \dot\theta) - K_p (\sigma_d - \sigma) = 0,

which holds the tip on the path and leaves r = N - Z joint accelerations free. ``rate``
omega_c >= 0 adds Baumgarte terms (K_p = omega_c^2, K_d = 2 omega_c) that pull a deviated tip
back; ``regularisation`` scales the small multiple of the identity with which Pontryagin's
minimiser regularises the constraint's Gram matrix (its price is the cost term 'path_penalty';
see :mod:`pinflex.methods.pontryagin.minimisers`). Direct collocation holds the position itself,
sigma(theta_j) = sigma_d(t_j), at its points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...model.checks import non_negative
from ..paths import TipPath

__all__ = ["RigidTipOnPath"]


@dataclass(frozen=True, eq=False)
class RigidTipOnPath:
    """sigma(theta(t)) = sigma_d(t) along ``path``; ``rate`` omega_c (1/s), ``regularisation``
    (relative, > 0)."""

    path: TipPath
    rate: float = 0.0
    regularisation: float = 1e-12

    def __post_init__(self) -> None:
        for name, value, low in (("constraint_rate", self.rate, 0.0),
                                 ("regularisation", self.regularisation, 1e-300)):
            non_negative(value, name, low)

    @property
    def gains(self) -> tuple[float, float]:
        """(K_p, K_d) = (omega_c^2, 2 omega_c)."""
        return self.rate**2, 2.0 * self.rate

    def acceleration_residual(self, tip: dict, t: np.ndarray) -> np.ndarray:
        """c (m, Z) m/s^2 from the rigid tip's motion ``tip`` (position, velocity and
        acceleration at the accelerations u, :meth:`FlexibleArm.rigid_tip_motion_batch`)."""
        target, rate, acceleration = self.path.evaluate(t)
        k_p, k_d = self.gains
        return (tip["acceleration"] - acceleration - k_d * (rate - tip["velocity"])
                - k_p * (target - tip["position"]))

    def required_acceleration(self, tip: dict, t: np.ndarray) -> np.ndarray:
        """zeta u = this (m, Z) m/s^2 makes c = 0, from the tip's motion at u = 0."""
        target, rate, acceleration = self.path.evaluate(t)
        k_p, k_d = self.gains
        return (acceleration + k_d * (rate - tip["velocity"]) + k_p * (target - tip["position"])
                - tip["acceleration"])

    def time_partial(self, mu: np.ndarray, t: np.ndarray, duration: float) -> np.ndarray:
        """d(mu . c)/dt at fixed state and control, (m,): -mu . (d^3 sigma_d/dt^3 + K_d
        d^2 sigma_d/dt^2 + K_p d sigma_d/dt), the path's third derivative by differences of
        its acceleration kept inside [0, T] (the path holds still beyond its ends)."""
        _, rate, acceleration = self.path.evaluate(t)
        h = 1e-5 * duration
        low, high = np.clip(t - h, 0.0, duration), np.clip(t + h, 0.0, duration)
        jerk = ((self.path.acceleration(high) - self.path.acceleration(low))
                / (high - low)[:, None])
        k_p, k_d = self.gains
        return -np.sum(mu * (jerk + k_d * acceleration + k_p * rate), axis=1)
