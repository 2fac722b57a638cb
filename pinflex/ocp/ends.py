r"""The ends of a motion: what a user asks for (:class:`Tip`, :class:`Joints`) and what the
problem fixes there (:class:`JointEnd`, :class:`TipEnd`, :class:`PathEnd`).

Every end is at rest: theta' = 0, phi' = 0 and the beam at its static deflection
phi = phi_s(theta) (:mod:`pinflex.ocp.statics`; phi_s = 0 without gravity in the plane of motion),
an equilibrium that the holding torque tau_s(theta) keeps (docs/model.md, section 5). Its
position is fixed in one of three ways, and the transversality conditions of Pontryagin's
principle follow from which coordinates that leaves free (Bryson and Ho, *Applied Optimal
Control*, section 2.7):

- :class:`JointEnd`: theta fixed. 2n conditions, no multiplier.
- :class:`TipEnd`: the rigid tip fixed, sigma(theta) = p (Z conditions: Z = 2 on a planar arm,
  3 on a spatial one, ``arm.task_dimension``) with the joint angles
  free on the self-motion manifold. The end state moves on the manifold
  {x = (theta, phi_s(theta), 0, 0) : sigma(theta) = p}, whose tangents are (dtheta, S dtheta, 0,
  0) with zeta dtheta = 0, S = d phi_s / d theta; lambda^T dx = 0 on them puts the costate of
  the angles along the manifold in the row space of zeta = d sigma / d theta,
  lambda_theta + S^T lambda_phi = zeta^T nu, with the Z multipliers nu as unknown constants
  (paper Eq. 25-27, where S = 0). 2n + Z conditions, Z unknowns.
- :class:`PathEnd`: the goal of a motion whose rigid tip a constraint holds on a path. theta(T)
  is then free (lambda_theta + S^T lambda_phi = 0: the constraint keeps the tip on the path by
  itself), only the r = N - Z ``free_joints``' rates are fixed to zero (the constraint gives
  zeta theta' = sigma_d'(T) = 0), and the constrained rates' costates satisfy
  zeta lambda_dtheta = 0. 2n conditions.

Each end gives its conditions as residuals (:meth:`End.conditions`) and, for a transcription
that fixes variables instead, which joint angles, tip position and rates are fixed
(``fixed_theta``, ``tip_target``, :meth:`End.resting_rates`) and the deflection fixed with the
angles (:meth:`End.rest_deflection`).
"""

from __future__ import annotations

import enum
import itertools
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..model.arm import ArmData, FlexibleArm
from ..model.checks import number
from .kinematics import default_reference, inverse_kinematics
from .statics import StaticRest, gravity_loads_beam, static_rest

__all__ = ["End", "JointEnd", "Joints", "PathEnd", "Pose", "Tip", "TipEnd", "resolve_end"]


@dataclass(frozen=True)
class Tip:
    """An end given by the rigid tip's position sigma(theta) (m): (x, y) in the base XY plane
    for a planar arm, (x, y, z) in the base frame for a spatial one (z None for a planar arm:
    its tip functions have no z to hold, and a height would be a second, unchecked claim)."""

    x: float
    y: float
    z: float | None = None

    def __post_init__(self) -> None:
        for name in ("x", "y", "z"):
            if name == "z" and self.z is None:
                continue
            object.__setattr__(self, name, number(getattr(self, name), f"Tip {name}",
                                                  "a finite number (m)"))

    @property
    def position(self) -> np.ndarray:
        """(Z,) m: (x, y), or (x, y, z) where z is given."""
        values = [self.x, self.y] if self.z is None else [self.x, self.y, self.z]
        return np.array(values, dtype=float)

    def for_arm(self, arm: FlexibleArm, name: str) -> np.ndarray:
        """The position (Z,) m on ``arm``: a planar arm refuses z, a spatial one requires it."""
        if arm.is_planar and self.z is not None:
            raise InputError(f"{name} Tip z = {self.z!r}: a planar arm's tip moves in its base "
                             "XY plane; give Tip(x, y)")
        if not arm.is_planar and self.z is None:
            raise InputError(f"{name} Tip z is missing: a spatial arm's tip needs "
                             "Tip(x, y, z) (m)")
        return self.position


@dataclass(frozen=True)
class Joints:
    """An end given by the joint angles (rad)."""

    angles: tuple[float, ...]

    def __init__(self, *angles: float) -> None:
        if len(angles) == 1 and np.ndim(angles[0]) == 1:
            angles = tuple(angles[0])
        object.__setattr__(self, "angles", tuple(
            number(a, f"Joints angle {i}", "a finite number (rad)")
            for i, a in enumerate(angles, start=1)))


class Pose(enum.Enum):
    """Why an end's joint angles are fixed."""

    GIVEN = "joint angles given"
    STRETCHED = "stretched (singular) pose: its only inverse kinematics, fixed"
    SINGULAR = "singular pose: joint angles fixed at its inverse kinematics"
    NOT_REDUNDANT = "no redundancy: joint angles from inverse kinematics"
    ON_PATH = "on the path: joint angles fixed at its inverse kinematics"


def _read_only(end: End, *names: str) -> None:
    """Freeze an end's arrays: the ends are shared by a problem's variations."""
    for name in names:
        array = np.array(getattr(end, name), dtype=float)
        array.flags.writeable = False
        object.__setattr__(end, name, array)


class End(ABC):
    """An end of the motion, at rest. ``theta`` (N,) rad: the joint angles, fixed or (where
    they are free) the initial guess's; ``position`` (Z,) m: the rigid tip there;
    ``target``: what the user asked for (:class:`Tip` or :class:`Joints`)."""

    theta: np.ndarray
    position: np.ndarray
    target: Tip | Joints
    #: Unknown constants of the end's transversality conditions.
    n_multipliers: int = 0
    #: The joint angles are free on a self-motion manifold, so the inverse kinematics has
    #: branches to start from.
    angles_free: bool = False
    #: The pose is singular (the tip Jacobian loses rank).
    singular: bool = False

    @property
    def fixed_theta(self) -> np.ndarray | None:
        """The joint angles the end fixes, or None."""
        return None

    @property
    def tip_target(self) -> np.ndarray | None:
        """The rigid tip position (Z,) m the end fixes as sigma(theta) = p, or None."""
        return None

    def resting_rates(self, n_joints: int) -> np.ndarray:
        """Which joint rates the end fixes to zero, (N,) bool."""
        return np.ones(n_joints, dtype=bool)

    def rest_deflection(self, arm: FlexibleArm, data: ArmData) -> np.ndarray | None:
        """The modal coordinates (M,) m that the end fixes as plain values: phi_s at the fixed
        joint angles, or 0 where gravity leaves the beams straight in every pose; None where
        phi = phi_s(theta) moves with free joint angles (a transcription then needs rows)."""
        if self.fixed_theta is not None:
            return static_rest(arm, self.fixed_theta, data).phi[0]
        return None if gravity_loads_beam(arm) else np.zeros(arm.n_modes)

    def angle_costate(self, arm: FlexibleArm, data: ArmData, x: np.ndarray,
                      costate: np.ndarray) -> np.ndarray:
        """lambda_theta + S^T lambda_phi (N,): the costate of the joint angles along the rest
        manifold phi = phi_s(theta), S = d phi_s / d theta at the end's x (2n,)."""
        nj = arm.n_joints
        return _angle_costate(static_rest(arm, x[:nj], data), costate, nj, arm.nq)

    def toward(self, arm: FlexibleArm, reference: np.ndarray) -> End:
        """This end with its guess's joint angles the inverse kinematics nearest ``reference``
        (N,), where they are free; itself where they are fixed."""
        return self

    @abstractmethod
    def conditions(self, arm: FlexibleArm, data: ArmData, x: np.ndarray, costate: np.ndarray,
                   multipliers: np.ndarray, theta_price: np.ndarray | None = None) -> np.ndarray:
        """The end's boundary conditions (2 n_x / 2 + n_multipliers,) at the end's state x and
        costate (2n,) each, with its transversality multipliers. ``theta_price`` (N,): where
        the joint angles are free, the gradient in theta of an end cost that the caller adds
        (d phi/d theta at the goal, minus it at the start), which joins lambda_theta's
        transversality condition."""

    @property
    def kind(self) -> str:
        """'tip' where the rigid tip is held and the joint angles are free, else 'joints'
        (a description; the methods read the end's attributes, not this)."""
        return "tip" if self.angles_free else "joints"


@dataclass(frozen=True, eq=False)
class JointEnd(End):
    """theta fixed, at rest: x = [theta_end, phi_s(theta_end), 0, 0]."""

    theta: np.ndarray
    position: np.ndarray
    target: Tip | Joints
    pose: Pose = Pose.GIVEN

    def __post_init__(self) -> None:
        _read_only(self, "theta", "position")

    @property
    def singular(self) -> bool:
        return self.pose in (Pose.STRETCHED, Pose.SINGULAR)

    @property
    def fixed_theta(self) -> np.ndarray:
        return self.theta

    @property
    def note(self) -> str:
        return self.pose.value

    def conditions(self, arm, data, x, costate, multipliers, theta_price=None):
        nj, nq = arm.n_joints, arm.nq
        return np.concatenate([x[nj:nq] - self.rest_deflection(arm, data), x[nq:],
                               x[:nj] - self.theta])


@dataclass(frozen=True, eq=False)
class TipEnd(End):
    """sigma(theta) = p at rest, theta free on the self-motion manifold:
    lambda_theta + S^T lambda_phi = zeta^T nu (paper Eq. 25-27 with the static deflection's
    slope S = d phi_s / d theta), nu the Z = ``position.size`` multipliers."""

    theta: np.ndarray
    position: np.ndarray
    target: Tip | Joints
    angles_free = True
    note = "tip position; joint angles free (transversality)"

    def __post_init__(self) -> None:
        _read_only(self, "theta", "position")

    @property
    def n_multipliers(self) -> int:
        """Z: one multiplier per coordinate of the tip held."""
        return int(self.position.size)

    @property
    def tip_target(self) -> np.ndarray:
        return self.position

    def toward(self, arm: FlexibleArm, reference: np.ndarray) -> End:
        return resolve_end(arm, self.target, "goal", reference)

    def conditions(self, arm, data, x, costate, multipliers, theta_price=None):
        nj, nq = arm.n_joints, arm.nq
        theta = x[:nj]
        rest = static_rest(arm, theta, data)
        free = (_angle_costate(rest, costate, nj, nq)
                - arm.tip_jacobian(theta, data).T @ multipliers)
        if theta_price is not None:
            free = free - theta_price
        return np.concatenate([x[nj:nq] - rest.phi[0], x[nq:],
                               arm.rigid_tip(theta, data) - self.position, free])


@dataclass(frozen=True, eq=False)
class PathEnd(End):
    """The goal of a motion whose rigid tip a constraint holds on a path: at the static
    deflection, the ``free_joints``' rates zero, lambda_theta + S^T lambda_phi = 0 and
    zeta lambda_dtheta = 0."""

    theta: np.ndarray
    position: np.ndarray
    target: Tip | Joints
    free_joints: np.ndarray
    angles_free = True
    note = "on the path; joint angles free (the constraint holds the tip)"

    def __post_init__(self) -> None:
        _read_only(self, "theta", "position")

    @classmethod
    def at(cls, arm: FlexibleArm, target: Tip, reference: np.ndarray) -> PathEnd:
        """The path's end ``target`` with the inverse kinematics nearest ``reference`` as the
        guess, and as free joints the r = N - Z whose removal leaves the best conditioned
        columns of zeta there."""
        end = resolve_end(arm, target, "goal", reference)
        zeta = arm.tip_jacobian(end.theta, arm.create_data())
        nj = arm.n_joints
        free = max(itertools.combinations(range(nj), nj - arm.task_dimension),
                   key=lambda joints: np.linalg.svd(np.delete(zeta, joints, axis=1),
                                                    compute_uv=False)[-1])
        return cls(end.theta, end.position, target, np.array(free))

    def toward(self, arm: FlexibleArm, reference: np.ndarray) -> End:
        return PathEnd.at(arm, self.target, reference)

    def resting_rates(self, n_joints: int) -> np.ndarray:
        rates = np.zeros(n_joints, dtype=bool)
        rates[self.free_joints] = True
        return rates

    def conditions(self, arm, data, x, costate, multipliers, theta_price=None):
        nj, nq = arm.n_joints, arm.nq
        rest = static_rest(arm, x[:nj], data)
        free = _angle_costate(rest, costate, nj, nq)
        if theta_price is not None:
            free = free - theta_price
        return np.concatenate([x[nj:nq] - rest.phi[0], x[nq + nj:],
                               x[nq:nq + nj][self.free_joints],
                               free, arm.tip_jacobian(x[:nj], data) @ costate[nq:nq + nj]])


def _angle_costate(rest: StaticRest, costate: np.ndarray, nj: int, nq: int) -> np.ndarray:
    """lambda_theta + S^T lambda_phi at one end (N,)."""
    return costate[:nj] + rest.slope[0].T @ costate[nj:nq]


def resolve_end(arm: FlexibleArm, target: Tip | Joints, name: str,
                reference: np.ndarray | None = None) -> End:
    """The end that ``target`` stands for on ``arm``; ``reference`` (N,) picks the inverse
    kinematics of a tip target (the solution nearest it; by default the mid-range pose of
    :func:`~pinflex.ocp.kinematics.default_reference`).

    A tip position at a singular pose has a single inverse kinematics, and there the joint
    angles are not free at all: the stretched planar arm (theta = (atan2(y, x), 0, ..., 0))
    and any other pose where zeta loses rank are fixed in joint space, as is a tip end of an arm
    with no redundancy (N = Z). The reach test and the stretched pose are planar: a spatial
    arm's reach is its inverse kinematics within the joint limits."""
    data = arm.create_data()      # buffers of this call's own: ends are resolved in any thread
    if isinstance(target, Joints):
        theta = arm._vector(np.array(target.angles), arm.n_joints, f"{name} joint angles")
        return JointEnd(theta, arm.rigid_tip(theta, data), target)
    if not isinstance(target, Tip):
        raise InputError(f"{name} must be a pinflex.Tip or pinflex.Joints, got {target!r}")
    position = target.for_arm(arm, name)
    if reference is None:
        reference = default_reference(arm)
    if arm.is_planar:
        stretched = _stretched(arm, position, target, name, data)
        if stretched is not None:
            return stretched
    theta = inverse_kinematics(arm, position, reference)
    if theta is None:
        raise InputError(f"{name} tip position {tuple(position.tolist())} is not reachable by the "
                         "arm's inverse kinematics within its joint limits")
    if np.linalg.svd(arm.tip_jacobian(theta, data), compute_uv=False)[-1] < 1e-8:
        return JointEnd(theta, position, target, Pose.SINGULAR)
    if arm.n_joints == arm.task_dimension:
        return JointEnd(theta, position, target, Pose.NOT_REDUNDANT)
    return TipEnd(theta, position, target)


def _stretched(arm: FlexibleArm, position: np.ndarray, target: Tip, name: str,
               data: ArmData) -> JointEnd | None:
    """A planar arm's reach test (its stretched length, theta = 0) and its stretched end, or
    None for a tip inside the reach."""
    reach = float(np.linalg.norm(arm.rigid_tip(np.zeros(arm.n_joints), data)))
    distance = float(np.linalg.norm(position))
    if distance > reach * (1.0 + 1e-12):
        raise InputError(f"{name} tip position {tuple(position.tolist())} is out of reach: "
                         f"{distance:.4g} m from the base, the arm reaches {reach:.4g} m")
    if abs(distance - reach) <= 1e-9 * reach:
        theta = np.zeros(arm.n_joints)
        theta[0] = np.arctan2(position[1], position[0])
        return JointEnd(theta, position, target, Pose.STRETCHED)
    return None
