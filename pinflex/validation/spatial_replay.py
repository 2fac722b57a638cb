r"""A spatial arm's prescribed joint motion, the clamp it moves, the load beyond its tip, and
pinflex's own modal response to it: the pinflex side of the 3-D Exudyn validation (issue 15).

The joints follow :class:`CosineMotion`, theta(t) = theta_0 + A (1 - cos(pi t / T)) / 2 on
[0, T], held at theta_0 + A after T (the residual vibration) and at theta_0 before 0. Its
acceleration A pi^2 / (2 T^2) cos(pi t / T) steps at t = 0 and t = T, which excites every mode
the way a bang-bang joint command does.

With theta(t) given, pinflex's modal rows are an ODE in (phi, dphi) alone (acceleration
control, docs/model.md section 3): ddphi = R1([theta, phi, dtheta, dphi], ddtheta).
:func:`replay_spatial` integrates it from the static rest at theta_0 (:func:`static_rest`:
R1([theta_0, phi, 0, 0], 0) = 0, gravity on) and reports, in the clamp frame c, the tip
deflections along e1 and e2 (the rows of ``arm.deflection_matrix``) and the twist of the tip
(the beam's ``tip_coordinates()["twist"]`` row).

:func:`clamp_trajectory` is the clamp frame's pose from Pinocchio's rigid kinematics of
``arm.model`` (the tip joints at 0): the frame the Exudyn beam is clamped on.
:func:`tip_body` gathers everything beyond the tip (the wrists at their held angles) into one
rigid body in the clamp axes, as :func:`pinflex.model.chain.tip_load` does at the stretched pose.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from ..errors import InputError, PinflexError
from ..model.arm import FlexibleArm, FlexibleLink

__all__ = ["ClampTrajectory", "CosineMotion", "SpatialResponse", "TipBody", "clamp_placement",
           "clamp_trajectory", "replay_spatial", "static_rest", "tip_body", "twist_row"]


@dataclass(frozen=True)
class CosineMotion:
    """theta(t) = theta_0 + A (1 - cos(pi t / T)) / 2 on [0, T] (rad), constant outside.

    start (N,) rad is theta_0, amplitude (N,) rad is A, duration (s) is T. ``__call__(t)``
    gives (theta, dtheta, ddtheta) at the times t (m,) s, each (m, N) in rad, rad/s, rad/s^2.
    """

    start: np.ndarray
    amplitude: np.ndarray
    duration: float

    def __post_init__(self) -> None:
        start = np.asarray(self.start, dtype=float)
        amplitude = np.asarray(self.amplitude, dtype=float)
        if start.ndim != 1 or start.shape != amplitude.shape:
            raise InputError(f"a cosine motion needs a start and an amplitude of one shape (N,), "
                             f"got {start.shape} and {amplitude.shape}")
        if not (np.isfinite(start).all() and np.isfinite(amplitude).all()):
            raise InputError("a cosine motion's start and amplitude must be finite")
        if not (np.isfinite(self.duration) and self.duration > 0.0):
            raise InputError(f"a cosine motion's duration must be positive, got {self.duration!r}")
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "amplitude", amplitude)

    @property
    def knots(self) -> np.ndarray:
        """The instants where ddtheta steps: 0 and T (s)."""
        return np.array([0.0, float(self.duration)])

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        rate = np.pi / self.duration
        s = np.clip(t, 0.0, self.duration)
        moving = (t >= 0.0) & (t <= self.duration)
        shape = (1.0 - np.cos(rate * s)) / 2.0
        speed = np.where(moving, rate / 2.0 * np.sin(rate * s), 0.0)
        turn = np.where(moving, rate ** 2 / 2.0 * np.cos(rate * s), 0.0)
        return (self.start + np.outer(shape, self.amplitude), np.outer(speed, self.amplitude),
                np.outer(turn, self.amplitude))


@dataclass(frozen=True)
class ClampTrajectory:
    """The clamp frame c's pose at m instants: origin (m, 3) m and axes (m, 3, 3) in the base
    frame (columns: the beam axis x, e1, e2)."""

    position: np.ndarray
    rotation: np.ndarray


@dataclass(frozen=True)
class TipBody:
    """Everything beyond a flexible link's tip as one rigid body, in the clamp frame's axes at
    the undeformed tip (L along the beam): mass (kg), centre of mass (3,) m from the tip,
    inertia (3, 3) kg m^2 about the tip (not about the centre of mass)."""

    mass: float
    center: np.ndarray
    inertia: np.ndarray

    def spatial_inertia(self) -> np.ndarray:
        """The 6x6 mass matrix about the tip, ordered (linear, angular): [[m I, -m [c]x],
        [m [c]x, J_tip]], so that T = 1/2 nu^T M nu for the tip's twist nu = (v, w)."""
        cross = pin.skew(self.center)
        return np.block([[self.mass * np.eye(3), -self.mass * cross],
                         [self.mass * cross, self.inertia]])


@dataclass(frozen=True)
class SpatialResponse:
    """A tip response at m instants t (m,) s: the deflections along the clamp frame's e1 and e2
    ``deflection`` (m, 2) m, the twist of the tip about the beam axis ``twist`` (m,) rad, the
    run's ``wall`` time (s) and a label (``source``: "pinflex, 2 modes", "exudyn, 32 el., ...")."""

    t: np.ndarray
    deflection: np.ndarray
    twist: np.ndarray
    wall: float
    source: str = ""


def _spatial_link(arm: FlexibleArm) -> FlexibleLink:
    """The arm's only flexible link, which must bend in both directions and twist."""
    link = arm.flexible_links[0] if len(arm.flexible_links) == 1 else None
    beam = getattr(link, "beam", None)
    if beam is None or getattr(beam, "bending_z", None) is None or beam.torsion is None:
        raise InputError(f"the 3-D validation needs one flexible link bending in two planes and "
                         f"twisting; {arm!r} has none such")
    return link


def clamp_placement(arm: FlexibleArm) -> pin.SE3:
    """The clamp frame's placement in its link's joint frame: the link frame's origin, the clamp
    axes ``link.clamp_rotation``."""
    link = _spatial_link(arm)
    origin = arm.model.frames[link.frame].placement.translation
    return pin.SE3(np.array(link.clamp_rotation), np.array(origin))


def clamp_trajectory(arm: FlexibleArm, theta: np.ndarray) -> ClampTrajectory:
    """The clamp frame's pose for the joint angles theta (m, N) rad: oMc = oMi(theta) iMc by
    Pinocchio's forward kinematics of ``arm.model`` with the tip joints at 0 (the rigid motion
    the beam's clamp follows)."""
    link, placement = _spatial_link(arm), clamp_placement(arm)
    theta = np.atleast_2d(np.asarray(theta, dtype=float))
    model, data = arm.model, arm.model.createData()
    position, rotation = np.empty((len(theta), 3)), np.empty((len(theta), 3, 3))
    for k, q in enumerate(arm._rigid_configuration(theta)):
        pin.forwardKinematics(model, data, q)
        pose = data.oMi[link.pin_joint] * placement
        position[k], rotation[k] = pose.translation, pose.rotation
    return ClampTrajectory(position, rotation)


def tip_body(arm: FlexibleArm, theta: np.ndarray) -> TipBody:
    """The subtree beyond the first tip joint at the joint angles theta (N,) (the wrists at
    theta's values, the tip joints at 0) in that joint's frame (the clamp axes at the tip):
    its spatial inertia sum_j (tipMj . I_j), with J_tip = J_com + m ([c]^T [c])."""
    link = _spatial_link(arm)
    model, data = arm.model, arm.model.createData()
    pin.forwardKinematics(model, data, arm._rigid_configuration(np.asarray(theta, dtype=float)))
    tip = data.oMi[link.deflection_joint]
    total = pin.Inertia.Zero()
    for joint in model.subtrees[link.deflection_joint]:
        total += tip.actInv(data.oMi[joint]).act(model.inertias[joint])
    center = np.array(total.lever)
    about_tip = total.inertia + total.mass * (center @ center * np.eye(3) - np.outer(center, center))
    return TipBody(float(total.mass), center, np.array(about_tip))


def twist_row(arm: FlexibleArm) -> np.ndarray:
    """The tip twist as a row over the modal coordinates (M,): sum_k chi_k(L) theta_k."""
    link = _spatial_link(arm)
    row = np.zeros(arm.n_modes)
    row[link.modes] = link.beam.tip_coordinates()["twist"]
    return row


def static_rest(arm: FlexibleArm, theta: np.ndarray, tolerance: float = 1e-15) -> np.ndarray:
    """phi (M,) with R1([theta, phi, 0, 0], 0) = 0: the beam at rest under gravity with the
    joints held at theta (N,) rad, by Newton's method on dR1/dphi (converges in 2-3 steps: the
    rows are linear in phi but for the tip bodies' rotations)."""
    nj, nq = arm.n_joints, arm.nq
    phi = np.zeros(arm.n_modes)
    for _ in range(20):
        x = np.concatenate([theta, phi, np.zeros(nq)])
        rows = arm.acceleration_control_derivatives(x, np.zeros(nj))
        step = np.linalg.solve(rows.ddphi_dx[:, nj:nq], -rows.ddphi)
        phi = phi + step
        if np.linalg.norm(step) <= tolerance * max(1.0, float(np.linalg.norm(phi))):
            return phi
    raise PinflexError(f"the static rest at theta = {np.asarray(theta).tolist()} did not converge")


def replay_spatial(arm: FlexibleArm, motion: CosineMotion, t: np.ndarray, rtol: float = 1e-9,
                   atol: float = 1e-12) -> SpatialResponse:
    """pinflex's tip response at the increasing times t (m,) s >= 0 to the prescribed joint
    motion, from the static rest at motion(0): (phi, dphi)' = (dphi, R1(x(t), ddtheta(t)))
    by DOP853 (``rtol``, ``atol`` in m and m/s), one integration per interval between the
    motion's knots (ddtheta steps there)."""
    _spatial_link(arm)
    nm, t = arm.n_modes, np.asarray(t, dtype=float)
    if t.ndim != 1 or len(t) < 2 or np.any(np.diff(t) <= 0.0) or t[0] < 0.0:
        raise InputError("the replay needs increasing times from 0 s on")
    begin = time.perf_counter()

    def rhs(time_: float, y: np.ndarray) -> np.ndarray:
        theta, dtheta, ddtheta = motion(np.array([time_]))
        state = np.concatenate([theta[0], y[:nm], dtheta[0], y[nm:]])
        return np.concatenate([y[nm:], arm.acceleration_control(state, ddtheta[0])[0]])

    y = np.concatenate([static_rest(arm, motion(np.array([0.0]))[0][0]), np.zeros(nm)])
    bounds = np.unique(np.concatenate([[0.0], motion.knots[motion.knots < t[-1]], [t[-1]]]))
    phi = np.empty((len(t), nm))
    phi[t <= bounds[0]] = y[:nm]
    for a, b in itertools.pairwise(bounds):
        result = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=rtol, atol=atol,
                           dense_output=True)
        if not result.success:
            raise PinflexError(f"the {nm}-mode replay failed: {result.message}")
        inside = (t > a) & (t <= b)
        phi[inside] = result.sol(t[inside])[:nm].T
        y = result.sol(b)
    return SpatialResponse(t, phi @ arm.deflection_matrix.T, phi @ twist_row(arm),
                           time.perf_counter() - begin,
                           f"pinflex, {arm.flexible_links[0].beam.n_y} modes per plane")
