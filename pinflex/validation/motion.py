"""A solution's joint motion as a smooth function of time, and the clamp it moves.

The replay prescribes the joints, not the torques: :class:`JointMotion` interpolates the
solution's samples of theta, dtheta and u = ddtheta by one quintic Hermite polynomial per
interval and joint (scipy's ``BPoly.from_derivatives``: theta, dtheta, ddtheta matched at every
sample, so the error is O(h^6) in theta on the solution's grid of ~5 ms), and holds the final
pose after the end, ``theta(t) = theta(T)``, ``dtheta = ddtheta = 0`` for ``t > T``, the
residual-vibration window. :func:`_clamp_motion` turns joint angles into the planar motion of
the flexible link's clamp (frame N): the one place that knows where the beam is attached.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.interpolate import BPoly, PPoly

from ..errors import InputError
from ..model.arm import FlexibleArm

__all__ = ["ClampMotion", "JointMotion", "clamp_motion"]


@dataclass(frozen=True)
class ClampMotion:
    """The planar rigid motion of frame N at m instants, in the base XY plane.

    position (m, 2) m, angle (m,) rad (frame N's x axis from base x, unwrapped), velocity
    (m, 2) m/s, angular_velocity (m,) rad/s, acceleration (m, 2) m/s^2 (classical),
    angular_acceleration (m,) rad/s^2.
    """

    position: np.ndarray
    angle: np.ndarray
    velocity: np.ndarray
    angular_velocity: np.ndarray
    acceleration: np.ndarray
    angular_acceleration: np.ndarray


class JointMotion:
    """theta(t) on [t0, T] from samples (t (n,), theta, dtheta, ddtheta (n, N)), held after T.

    ``__call__(t)`` gives (theta, dtheta, ddtheta) at the times t (m,): each (m, N).
    """

    def __init__(self, t: np.ndarray, theta: np.ndarray, dtheta: np.ndarray,
                 ddtheta: np.ndarray) -> None:
        t = np.asarray(t, dtype=float)
        keep = np.concatenate(([True], np.diff(t) > 0.0))   # a repeated instant once
        if t.ndim != 1 or len(t) < 2 or not np.all(np.diff(t[keep]) > 0.0):
            raise InputError("a joint motion needs at least two increasing instants")
        self.start, self.end = float(t[0]), float(t[-1])
        #: the samples' instants: theta is a polynomial between them (and constant after the end)
        self.knots = t[keep].copy()
        samples = [np.asarray(a, dtype=float)[keep] for a in (theta, dtheta, ddtheta)]
        if not all(np.isfinite(a).all() for a in samples):
            raise InputError("the joint motion holds a value that is not finite")
        self.final = samples[0][-1].copy()
        self.n_joints = samples[0].shape[1]
        joints = [PPoly.from_bernstein_basis(BPoly.from_derivatives(
            t[keep], np.stack([a[:, i] for a in samples], 1))) for i in range(self.n_joints)]
        position = PPoly(np.stack([p.c for p in joints], axis=-1), joints[0].x)  # (k, m, N)
        self._orders = (position, position.derivative(1), position.derivative(2))

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        inside = np.clip(t, self.start, self.end)
        held = t > self.end
        values = []
        for order, spline in enumerate(self._orders):
            value = spline(inside)
            value[held] = self.final if order == 0 else 0.0
            values.append(value)
        return values[0], values[1], values[2]


def _clamp_motion(arm: FlexibleArm, t: np.ndarray, theta: np.ndarray, dtheta: np.ndarray,
                  ddtheta: np.ndarray) -> ClampMotion:
    """The motion of the flexible link's joint frame N under the joint motion (theta, dtheta,
    ddtheta) (m, N) at the times t (m,), by Pinocchio's forward kinematics of ``arm.model``.

    p_N = oMf[N].translation[:2], alpha_N = atan2(R[1, 0], R[0, 0]) unwrapped over the samples,
    (v, omega) and the classical acceleration from the frame's LOCAL_WORLD_ALIGNED velocity and
    acceleration. Only the last link may be flexible here: frame N is rigid on the joints.
    """
    model, data, frame = arm.model, arm.model.createData(), arm.flexible_frame
    m = len(np.atleast_1d(t))
    # the undeformed chain's coordinates (frame N rides no deformation: links 1..N-1 are rigid)
    joints = arm.coordinate_map[:, :arm.n_joints]
    theta, dtheta, ddtheta = (np.asarray(z) @ joints.T for z in (theta, dtheta, ddtheta))
    position, velocity, acceleration = np.empty((m, 2)), np.empty((m, 2)), np.empty((m, 2))
    angle, turn, turn_rate = np.empty(m), np.empty(m), np.empty(m)
    aligned = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for k in range(m):
        pin.forwardKinematics(model, data, theta[k], dtheta[k], ddtheta[k])
        placement = pin.updateFramePlacement(model, data, frame)
        spatial = pin.getFrameVelocity(model, data, frame, aligned)
        classical = pin.getFrameClassicalAcceleration(model, data, frame, aligned)
        position[k] = placement.translation[:2]
        angle[k] = np.arctan2(placement.rotation[1, 0], placement.rotation[0, 0])
        velocity[k], turn[k] = spatial.linear[:2], spatial.angular[2]
        acceleration[k], turn_rate[k] = classical.linear[:2], classical.angular[2]
    return ClampMotion(position, np.unwrap(angle), velocity, turn, acceleration, turn_rate)


def clamp_motion(arm: FlexibleArm, motion: JointMotion, t: np.ndarray) -> ClampMotion:
    """Frame N's motion at the times t (m,) under the joint motion ``motion``."""
    return _clamp_motion(arm, np.atleast_1d(t), *motion(t))
