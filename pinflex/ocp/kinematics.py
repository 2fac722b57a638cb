"""Inverse kinematics of the rigid tip, for the ends and the initial guesses."""

from __future__ import annotations

import numpy as np

from ..model.arm import FlexibleArm

__all__ = ["inverse_kinematics"]


def inverse_kinematics(arm: FlexibleArm, position: np.ndarray, reference: np.ndarray,
                       iterations: int = 200, tol: float = 1e-12) -> np.ndarray | None:
    """Joint angles theta (N,) rad with sigma(theta) = position (2,) m, near ``reference``;
    None if none is found.

    Projected Newton steps: theta += zeta^+ (p - sigma) + (I - zeta^+ zeta)(reference - theta)
    / 2, which converges to a solution on the self-motion manifold close to the reference.
    """
    theta = np.array(reference, dtype=float)
    data = arm.create_data()
    for _ in range(iterations):
        error = position - arm.rigid_tip(theta, data)
        zeta = arm.tip_jacobian(theta, data)
        pinv = np.linalg.pinv(zeta, rcond=1e-10)
        step = pinv @ error
        null = (np.eye(arm.n_joints) - pinv @ zeta) @ (reference - theta)
        theta = theta + np.clip(step, -0.5, 0.5) + 0.5 * null
        if np.linalg.norm(error) < tol and np.linalg.norm(null) < 1e-9:
            break
    if np.linalg.norm(position - arm.rigid_tip(theta, data)) > 1e-10:
        return None
    return theta
