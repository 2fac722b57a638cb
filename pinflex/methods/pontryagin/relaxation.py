"""What Pontryagin's transcription solves on the way to its problem: a continuation's step.

A :class:`Relaxation` holds the cost weights and the limits (their levels, and the smooth
treatment of each: the torque saturation's width, the speed barrier's weight and penalty) that
:class:`~.transcription.Pontryagin` uses in place of the problem's own. A continuation walks
relaxations of one problem (weights toward their targets, limits down from the free optimum's
peaks and then sharpened) and builds a new transcription for each step; the problem itself never
changes. ``Relaxation.of(problem)`` is the problem's own; a joint limit that engages when
reached (the URDF's range, :class:`~pinflex.ocp.constraints.JointLimit`) is part of it only
given the angles of a motion that reaches it (``Relaxation.of(problem, reached=theta)``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ...ocp.constraints import JointLimit, SpeedLimit, TorqueLimit
from ...ocp.constraints.limits import bounds_array, bounds_list
from ...ocp.problem import Problem

__all__ = ["Relaxation"]


@dataclass(frozen=True, eq=False)
class Relaxation:
    """Cost ``weights`` {term name: weight}, the ``torque``, ``speed`` and ``joints`` limits in
    force (None: none) with their treatment."""

    weights: dict[str, float]
    torque: TorqueLimit | None
    speed: SpeedLimit | None
    joints: JointLimit | None = None

    @classmethod
    def of(cls, problem: Problem, reached: np.ndarray | None = None) -> Relaxation:
        """The problem's own weights and limits. A joint limit with ``engage`` "when_reached"
        is in force only where the joint angles ``reached`` (m, N) rad, of a motion solved
        without it, reach it (:meth:`~pinflex.ocp.constraints.JointLimit.reached_by`): an
        inactive constraint leaves the optimum as it is."""
        c = problem.constraints
        joints = c.joints
        if joints is not None and joints.engage == "when_reached" and (
                reached is None or not joints.reached_by(reached)):
            joints = None
        return cls(dict(problem.costs.weights), c.torque, c.speed, joints)

    @property
    def limited(self) -> bool:
        """Some limit is in force."""
        return self.torque is not None or self.speed is not None or self.joints is not None

    def free(self) -> Relaxation:
        """The same without limits."""
        return replace(self, torque=None, speed=None, joints=None)

    def with_weights(self, weights: dict[str, float]) -> Relaxation:
        return replace(self, weights=dict(weights))

    def with_limits(self, torque: np.ndarray | None, smoothing: float,
                    speed: np.ndarray | None, barrier: float, penalty: float,
                    joint_range: np.ndarray | None = None) -> Relaxation:
        """The limits at the levels ``torque`` and ``speed`` (N,) and the joint limits' half
        ``joint_range`` (N,) about their middle (None: none), the torque saturation
        ``smoothing`` wide, the speed and joint barriers of weight ``barrier`` with their
        ``penalty``. The joint limits' middle is this relaxation's."""
        joints = None if joint_range is None else self.joints.around(joint_range, barrier,
                                                                       penalty)
        return replace(self, torque=None if torque is None else TorqueLimit(torque, smoothing),
                       speed=None if speed is None else SpeedLimit(speed, barrier, penalty),
                       joints=joints)

    @property
    def torque_limit(self) -> np.ndarray | None:
        return None if self.torque is None else self.torque.limit

    @property
    def speed_limit(self) -> np.ndarray | None:
        return None if self.speed is None else self.speed.limit

    @property
    def joint_range(self) -> np.ndarray | None:
        """The joint limits' half range (N,) rad, or None."""
        return None if self.joints is None else self.joints.half_range

    def limits_short_of(self, own: Relaxation) -> str:
        """'' when these limits are those of ``own`` (the problem's, :meth:`of`) or tighter,
        else what they are."""
        gaps = []
        for name in ("torque_limit", "speed_limit", "joint_range"):
            wanted, held = getattr(own, name), getattr(self, name)
            if wanted is not None and (held is None or np.any(held > wanted * (1.0 + 1e-9))):
                gaps.append(f"{name} {None if held is None else np.round(held, 4).tolist()} "
                            f"instead of {np.round(wanted, 4).tolist()}")
        return "; ".join(gaps)

    def to_dict(self) -> dict:
        """Plain data (JSON)."""
        torque, speed, joints = self.torque, self.speed, self.joints
        return {"weights": dict(self.weights),
                "joints": None if joints is None else {"lower": bounds_list(joints.lower),
                                                       "upper": bounds_list(joints.upper),
                                                       "barrier": joints.barrier,
                                                       "penalty": joints.penalty,
                                                       "engage": joints.engage},
                "torque": None if torque is None else {"limit": torque.limit.tolist(),
                                                       "smoothing": torque.smoothing},
                "speed": None if speed is None else {"limit": speed.limit.tolist(),
                                                     "barrier": speed.barrier,
                                                     "penalty": speed.penalty}}

    @classmethod
    def from_dict(cls, description: dict) -> Relaxation:
        torque, speed = description.get("torque"), description.get("speed")
        joints = description.get("joints")
        return cls(dict(description["weights"]),
                   None if torque is None else TorqueLimit(np.array(torque["limit"]),
                                                           torque["smoothing"]),
                   None if speed is None else SpeedLimit(np.array(speed["limit"]),
                                                         speed["barrier"], speed["penalty"]),
                   None if joints is None else JointLimit(
                       bounds_array(joints["lower"], -np.inf), bounds_array(joints["upper"], np.inf),
                       joints["barrier"], joints["penalty"], joints.get("engage", "always")))

