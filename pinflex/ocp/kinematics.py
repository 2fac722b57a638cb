r"""Inverse kinematics of the rigid tip, for the ends and the initial guesses.

Tip positions have Z = ``arm.task_dimension`` coordinates (2 planar, 3 spatial); an arm with
N > Z joints has an (N - Z)-dimensional self-motion manifold, and the solution taken is the one
the projected Newton iteration reaches from a reference pose: the one nearest the reference
(locally). The joint angles stay within the URDF's position limits (``arm.lower_position_limit``,
``arm.upper_position_limit``; a continuous joint has none), the hard stops both methods keep.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..model.arm import FlexibleArm

__all__ = ["default_reference", "inverse_kinematics", "joint_bounds"]

#: The damping lambda (m) of the inverse kinematics' least-squares steps.
DAMPING = 1e-3
#: How far inside a finite joint limit (rad) the iteration keeps its iterates: a solution on
#: the stop itself would start a motion with the joint-limit constraint active at t = 0.
LIMIT_MARGIN = 1e-6


def joint_bounds(arm: FlexibleArm) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) (N,) rad: the URDF's position limits, -inf/+inf on a continuous joint."""
    lower = np.where(arm.continuous, -np.inf, arm.lower_position_limit).astype(float)
    upper = np.where(arm.continuous, np.inf, arm.upper_position_limit).astype(float)
    return lower, upper


def default_reference(arm: FlexibleArm) -> np.ndarray:
    """The pose (N,) rad the inverse kinematics starts from when nothing is given: theta = 0 on
    a planar arm (every planar J of record was solved from it), and on a spatial one the middle
    of each joint's finite range, 0 where a joint is unbounded (the Panda's q = 0 lies outside
    its joint 4 range, -3.07 to -0.07 rad)."""
    if arm.is_planar:
        return np.zeros(arm.n_joints)
    lower, upper = joint_bounds(arm)
    bounded = np.isfinite(lower) & np.isfinite(upper)
    return np.where(bounded, 0.5 * (np.where(bounded, lower, 0.0) + np.where(bounded, upper, 0.0)),
                    0.0)


def inverse_kinematics(arm: FlexibleArm, position: np.ndarray, reference: np.ndarray,
                       iterations: int = 200, tol: float = 1e-12) -> np.ndarray | None:
    """Joint angles theta (N,) rad with sigma(theta) = position (Z,) m, near ``reference`` (N,)
    and within the joint limits; None if none is found.

    Projected Newton steps: theta += zeta^# (p - sigma) + (I - zeta^+ zeta)(reference - theta)
    / 2, each clipped into the joint limits (minus :data:`LIMIT_MARGIN`), which converges to a
    solution on the self-motion manifold close to the reference. The reference itself is
    clipped into the limits first, and a joint at a limit that the step would push beyond it
    is held there for that step (its column left out of zeta: the others take up the task).
    zeta^# = zeta^T (zeta zeta^T + lambda^2 I)^-1 is the damped
    pseudo-inverse on a spatial arm, lambda = min(:data:`DAMPING`, |p - sigma|) m: a reference
    at a singular pose (the UR5's stretched mid-range q = 0) then still moves the tip towards
    p, where the plain pseudo-inverse's step along the lost direction is cut off, and near a
    solution the damping fades with the error (Newton's convergence is kept). A planar arm
    keeps the undamped zeta^+ of the planar solves of record (lambda = 0).
    """
    position = np.asarray(position, dtype=float)
    if position.shape != (arm.task_dimension,):
        raise InputError(f"inverse kinematics needs a tip position of {arm.task_dimension} "
                         f"coordinates, got shape {position.shape}")
    lower, upper = joint_bounds(arm)
    lower, upper = lower + LIMIT_MARGIN, upper - LIMIT_MARGIN
    reference = np.clip(np.array(reference, dtype=float), lower, upper)
    theta = reference.copy()
    data = arm.create_data()
    for _ in range(iterations):
        error = position - arm.rigid_tip(theta, data)
        damping = 0.0 if arm.is_planar else min(DAMPING, float(np.linalg.norm(error)))
        step, null = _projected_step(arm.tip_jacobian(theta, data), error, theta,
                                     reference, lower, upper, damping)
        theta = np.clip(theta + np.clip(step, -0.5, 0.5) + 0.5 * null, lower, upper)
        if np.linalg.norm(error) < tol and np.linalg.norm(null) < 1e-9:
            break
    if np.linalg.norm(position - arm.rigid_tip(theta, data)) > 1e-10:
        return None
    return theta


def _projected_step(zeta: np.ndarray, error: np.ndarray, theta: np.ndarray,
                    reference: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                    damping: float) -> tuple[np.ndarray, np.ndarray]:
    """(task step, null-space step) (N,) each of one iteration, the joints whose step would
    leave their range at a limit held (an active set, grown until no held joint is pushed)."""
    free = np.ones(theta.size, dtype=bool)
    step, null = np.zeros(theta.size), np.zeros(theta.size)
    for _ in range(theta.size):
        columns = zeta[:, free]
        pinv = np.linalg.pinv(columns, rcond=1e-10)
        step[:], null[:] = 0.0, 0.0
        if damping > 0.0:
            step[free] = columns.T @ np.linalg.solve(columns @ columns.T
                                                     + damping**2 * np.eye(error.size), error)
        else:
            step[free] = pinv @ error
        null[free] = (np.eye(int(free.sum())) - pinv @ columns) @ (reference - theta)[free]
        move = step + 0.5 * null
        blocked = free & (((theta <= lower) & (move < 0.0)) | ((theta >= upper) & (move > 0.0)))
        if not blocked.any():
            break
        free &= ~blocked
    return step, null
