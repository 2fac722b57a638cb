r"""Point to point (the paper's example 1): rest to rest between two ends in a given time,

.. math::  \Omega = w_\phi (\delta - \delta_s(\theta))^2 + w_\tau |\tau|^2 + w_v |\dot\theta|^2,
           \qquad \delta = \textstyle\sum_j \phi_j ,

delta_s the static deflection at the pose (0 without in-plane gravity; ``deflection_measure``
'total' measures delta itself, :class:`~pinflex.ocp.costs.TipDeflection`),

each end given in joint space (:class:`~pinflex.ocp.ends.Joints`) or as a tip position
(:class:`~pinflex.ocp.ends.Tip`; at a redundant tip end the joint angles are free on the
self-motion manifold, docs/model.md section 5), with optional torque and speed limits; the
joint angles kept within the URDF's position range unless told otherwise (``joint_limits``).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..model.arm import FlexibleArm
from .constraints import Constraints, SpeedLimit, TorqueLimit, limit_vector
from .constraints.limits import URDF_RANGE, JointLimits, joint_limit
from .costs import CostSum, JointSpeed, TipDeflection, TorqueEffort, WeightedTerm
from .ends import End, Joints, Tip, resolve_end
from .problem import Problem
from .weights import Weights

__all__ = ["PointToPoint", "limit_constraints", "resolve_ends"]


class PointToPoint(Problem):
    """Rest-to-rest motion of ``arm`` from ``start`` to ``goal`` in ``duration`` s.

    Parameters
    ----------
    arm : FlexibleArm
    start, goal : Tip or Joints
    duration : float, s
    weights : Weights
    goal_angles : (N,) array, optional
        The inverse-kinematics solution used for the initial guess at a tip goal (pins the
        branch the solver starts from); by default the one nearest the start.
    torque_limit : float or (N,) array, optional
        |tau_i| <= limit (:class:`~pinflex.ocp.constraints.TorqueLimit`); ``torque_smoothing``
        > 0 the width (N m) of Pontryagin's smooth saturation, for continuation.
    speed_limit : float or (N,) array, optional
        |dtheta_i| < limit (:class:`~pinflex.ocp.constraints.SpeedLimit`); ``speed_barrier``
        mu and ``speed_penalty`` the weights of Pontryagin's barrier and of its penalty beyond
        the limit when the problem's canonical system is built as it is
        (``Pontryagin(problem)``); :func:`pinflex.solve` walks its own, from the cost's size.
    joint_limits : "urdf" (default), None or (lower, upper)
        "urdf": the URDF's position range (``<limit lower upper>``, none on a continuous joint),
        a hard stop kept by both methods, which Pontryagin's treatment engages only when a
        motion solved without it reaches it (docs/model.md, sections 1.3 and 7); None: no joint
        limits; (lower, upper): lower_i <= theta_i <= upper_i instead (rad, numbers or (N,)
        each, -inf and +inf on a joint left free; :class:`~pinflex.ocp.constraints.JointLimit`),
        kept like the speed limit.
    deflection_measure : 'dynamic' or 'total'
        What the deflection term measures under in-plane gravity: delta - delta_s(theta), the
        deflection beyond the static sag (default), or delta (the two agree without in-plane
        gravity).
    """

    weights_type = Weights
    kind = "point_to_point"

    def __init__(self, arm: FlexibleArm, start: Tip | Joints, goal: Tip | Joints,
                 duration: float = 3.0, weights: Weights | None = None,
                 goal_angles: np.ndarray | None = None,
                 torque_limit: float | np.ndarray | None = None,
                 torque_smoothing: float = 0.0,
                 speed_limit: float | np.ndarray | None = None,
                 speed_barrier: float = 1e-3, speed_penalty: float = 1e3,
                 joint_limits: JointLimits = URDF_RANGE,
                 deflection_measure: str = "dynamic") -> None:
        _check_arm(arm)
        weights = _weights(weights, Weights)
        costs = CostSum((WeightedTerm("deflection", float(weights.w_phi),
                                      TipDeflection(deflection_measure)),
                         WeightedTerm("torque", float(weights.w_tau), TorqueEffort()),
                         WeightedTerm("speed", float(weights.w_v), JointSpeed())))
        super().__init__(arm, *resolve_ends(arm, start, goal, goal_angles), duration, costs,
                         limit_constraints(arm, torque_limit, torque_smoothing, speed_limit,
                                           speed_barrier, speed_penalty, joint_limits))

    def describe(self) -> str:
        w = self.weights
        return (f"point to point in {self.duration:g} s, weights w_phi={w.w_phi:g}, "
                f"w_tau={w.w_tau:g}, w_v={w.w_v:g}{self._limits_text()}; start "
                f"{self.start.position.round(4)} ({self.start.note}), goal "
                f"{self.goal.position.round(4)} ({self.goal.note})")


def _check_arm(arm: object) -> None:
    if not isinstance(arm, FlexibleArm):
        raise InputError(f"arm must be a FlexibleArm, got {type(arm).__name__}")


def resolve_ends(arm: FlexibleArm, start: Tip | Joints, goal: Tip | Joints,
                 goal_angles: np.ndarray | None) -> tuple[End, End]:
    """The two ends; the goal's guess is the inverse kinematics nearest ``goal_angles``, or
    by default nearest the start's angles."""
    start_end = resolve_end(arm, start, "start")
    reference = start_end.theta if goal_angles is None else arm._vector(
        goal_angles, arm.n_joints, "goal_angles")
    return start_end, resolve_end(arm, goal, "goal", reference)


def _weights(weights: object, kind: type) -> object:
    weights = weights if weights is not None else kind(1.0, 1.0, 1.0)
    if not isinstance(weights, kind):
        raise InputError(f"weights must be a pinflex.{kind.__name__}")
    return weights


def limit_constraints(arm: FlexibleArm, torque_limit: float | np.ndarray | None,
                      torque_smoothing: float, speed_limit: float | np.ndarray | None,
                      speed_barrier: float, speed_penalty: float,
                      joint_limits: JointLimits = URDF_RANGE) -> Constraints:
    """The torque, speed and joint limits of a problem's arguments (their treatment checked
    even where absent)."""
    torque = TorqueLimit(np.ones(arm.n_joints), torque_smoothing)
    speed = SpeedLimit(np.ones(arm.n_joints), speed_barrier, speed_penalty)
    return Constraints(
        torque=None if torque_limit is None else TorqueLimit(
            limit_vector(torque_limit, arm.n_joints, "torque_limit"), torque.smoothing),
        speed=None if speed_limit is None else SpeedLimit(
            limit_vector(speed_limit, arm.n_joints, "speed_limit"), speed.barrier, speed.penalty),
        joints=joint_limit(arm, joint_limits))

