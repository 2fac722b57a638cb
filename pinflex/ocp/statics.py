r"""The arm at rest: its static deflection, the deflection's slope in theta and the holding torque.

At rest (theta' = phi' = 0, u = theta'' = 0) the modal rows of B(q) q'' + h(q, q') = [tau; 0]
leave h_phi(theta, phi, 0) = 0: the beam sits where its elastic force balances gravity. At
fixed joint angles theta that is M equations for the **static deflection** phi_s(theta) (m),
solved by Newton's method on

.. math::  R_1(\theta, \phi) = -B_{\phi\phi}^{-1} h_\phi(\theta, \phi, 0) = 0,
           \qquad \phi \leftarrow \phi - (\partial R_1/\partial\phi)^{-1} R_1,

R1 the modal accelerations at rest with u = 0 and its phi-derivative from
:meth:`~pinflex.model.arm.FlexibleArm.acceleration_control_derivatives_batch` (at a root,
dR1/dphi = -B_pp^-1 dh_phi/dphi exactly: the derivative of B_pp^-1 multiplies h_phi = 0). The
root's slope (M, N) follows from the implicit-function theorem,

.. math::  S = \frac{d\phi_s}{d\theta} = -\Big(\frac{\partial h_\phi}{\partial\phi}\Big)^{-1}
           \frac{\partial h_\phi}{\partial\theta}
           = -\Big(\frac{\partial R_1}{\partial\phi}\Big)^{-1}\frac{\partial R_1}{\partial\theta},

and the torque that holds the pose is the joint rows' remainder, tau_s(theta) =
h_theta(theta, phi_s, 0) = R2 at that rest state with u = 0 (N m). For one flexible last link
the modal rows are linear in phi, K phi_s = a (R_N^T g)_y (docs/model.md, section 3), and one
Newton step is exact; a chain whose next joint rides a deformed tip makes them nonlinear, which
the iteration takes as it is. Where gravity loads no beam (:func:`gravity_loads_beam`: a planar
arm, every axis along z, without gravity in its XY plane, whose beams gravity along z does no
work on; or an arm without gravity) phi_s = 0, S = 0 and no arm call is made.

The ends of a motion sit at this rest (:mod:`pinflex.ocp.ends`), and the deflection cost may
measure the deflection from it (:class:`~pinflex.ocp.costs.TipDeflection`).
"""

from __future__ import annotations

import numpy as np

from ..errors import ModelError
from ..model.arm import ArmData, FlexibleArm

__all__ = ["StaticRest", "gravity_loads_beam", "holding_torque", "rest_state", "static_deflection",
           "static_rest"]

#: Newton's method stops when a step is below this, relative to max(|phi|, the scale below).
STEP_TOLERANCE = 1e-13
#: The smallest deflection scale (m) the step tolerance is relative to.
DEFLECTION_SCALE = 1e-9
#: Newton steps before the static deflection is refused.
MAX_ITERATIONS = 30


def gravity_loads_beam(arm: FlexibleArm) -> bool:
    """Gravity loads some beam, so a beam at rest may be deflected and phi_s must be solved: on
    a planar arm where gravity has a component in the base XY plane (its beams bend in that
    plane only), on a spatial arm wherever there is gravity (its beams bend in two directions
    and turn with the pose, so some pose loads them)."""
    gravity = np.asarray(arm.gravity, dtype=float)
    return bool(np.any((gravity[:2] if arm.is_planar else gravity) != 0.0))


class StaticRest:
    """The rest of ``arm`` at joint angles theta (m, N) rad: ``phi`` (m, M) m the static
    deflection, ``slope`` (m, M, N) m/rad its derivative d phi_s / d theta, ``delta`` (m, F) m
    the flexible links' static tip deflections D phi_s, and ``delta_slope`` (m, F, N) m/rad
    their gradients (D the arm's ``deflection_matrix``)."""

    def __init__(self, phi: np.ndarray, slope: np.ndarray, deflection_matrix: np.ndarray) -> None:
        self.phi, self.slope, self._deflection = phi, slope, deflection_matrix

    @property
    def delta(self) -> np.ndarray:
        return self.phi @ self._deflection.T

    @property
    def delta_slope(self) -> np.ndarray:
        return np.einsum("fi,kij->kfj", self._deflection, self.slope)


def static_rest(arm: FlexibleArm, theta: np.ndarray, data: ArmData | None = None) -> StaticRest:
    """phi_s(theta) and d phi_s / d theta at the m poses theta (m, N) rad (module docstring).

    Raises :class:`~pinflex.errors.ModelError` where Newton's method does not converge (the
    beam too soft for its load: the rest is unstable or there is none)."""
    theta = np.atleast_2d(np.asarray(theta, dtype=float))
    m, nj, nq, nm = len(theta), arm.n_joints, arm.nq, arm.n_modes
    if not gravity_loads_beam(arm):
        return StaticRest(np.zeros((m, nm)), np.zeros((m, nm, nj)), arm.deflection_matrix)
    x = np.zeros((m, arm.nx))
    x[:, :nj] = theta
    still = np.zeros((m, nj))
    residual = np.inf
    for _ in range(MAX_ITERATIONS):
        d = arm.acceleration_control_derivatives_batch(x, still, data)
        jacobian = d.ddphi_dx[:, :, nj:nq]                                  # dR1/dphi (m, M, M)
        try:
            step = np.linalg.solve(jacobian, d.ddphi[:, :, None])[:, :, 0]
        except np.linalg.LinAlgError:
            break
        residual = float(np.max(np.abs(d.ddphi)))
        scale = np.maximum(np.abs(x[:, nj:nq]).max(axis=1), DEFLECTION_SCALE)
        x[:, nj:nq] -= step
        if not np.all(np.isfinite(step)):
            break
        if np.all(np.abs(step).max(axis=1) <= STEP_TOLERANCE * scale):
            slope = -np.linalg.solve(jacobian, d.ddphi_dx[:, :, :nj])      # (m, M, N)
            return StaticRest(x[:, nj:nq].copy(), slope, arm.deflection_matrix)
    worst = theta[int(np.argmax(np.abs(x[:, nj:nq]).max(axis=1)))] if m else theta
    raise ModelError(f"the static deflection of the arm under gravity {arm.gravity.tolist()} "
                     f"m/s^2 did not converge in {MAX_ITERATIONS} Newton steps (at joint angles "
                     f"{np.round(worst, 6).tolist()} rad, modal acceleration residual "
                     f"{residual:.3g} m/s^2): the beam is too soft to rest under its load there")


def static_deflection(arm: FlexibleArm, theta: np.ndarray,
                      data: ArmData | None = None) -> np.ndarray:
    """phi_s(theta) (M,) m at one pose theta (N,) rad: h_phi(theta, phi_s, 0) = 0."""
    return static_rest(arm, np.asarray(theta, dtype=float)[None], data).phi[0]


def rest_state(arm: FlexibleArm, theta: np.ndarray, data: ArmData | None = None) -> np.ndarray:
    """x = [theta, phi_s(theta), 0, 0] (2n,): the arm at rest at joint angles theta (N,) rad."""
    theta = np.asarray(theta, dtype=float)
    x = np.zeros(arm.nx)
    x[:arm.n_joints] = theta
    x[arm.n_joints:arm.nq] = static_deflection(arm, theta, data)
    return x


def holding_torque(arm: FlexibleArm, theta: np.ndarray, data: ArmData | None = None) -> np.ndarray:
    """tau_s(theta) = h_theta(theta, phi_s(theta), 0) (N,) N m: the joint torques that hold the
    arm at rest at joint angles theta (N,) rad, its beam at the static deflection."""
    x = rest_state(arm, theta, data)
    return arm.acceleration_control(x, np.zeros(arm.n_joints), data)[1]
