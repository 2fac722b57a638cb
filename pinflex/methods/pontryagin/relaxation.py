"""What Pontryagin's transcription solves on the way to its problem: a continuation's step.

A :class:`Relaxation` holds the cost weights and the limits (their levels, and the smooth
treatment of each: the torque saturation's width, the speed barrier's weight and penalty) that
:class:`~.transcription.Pontryagin` uses in place of the problem's own. A continuation walks
relaxations of one problem (weights toward their targets, limits down from the free optimum's
peaks and then sharpened) and builds a new transcription for each step; the problem itself never
changes. ``Relaxation.of(problem)`` is the problem's own.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ...ocp.constraints import JointLimit, SpeedLimit, TorqueLimit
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
    def of(cls, problem: Problem) -> Relaxation:
        """The problem's own weights and limits."""
        c = problem.constraints
        return cls(dict(problem.costs.weights), c.torque, c.speed, c.joints)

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

    def limits_short_of(self, problem: Problem) -> str:
        """'' when these limits are the problem's own or tighter, else what they are."""
        gaps = []
        own = Relaxation.of(problem)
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
                "joints": None if joints is None else {"lower": joints.lower.tolist(),
                                                       "upper": joints.upper.tolist(),
                                                       "barrier": joints.barrier,
                                                       "penalty": joints.penalty},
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
                   None if joints is None else JointLimit(np.array(joints["lower"]),
                                                          np.array(joints["upper"]),
                                                          joints["barrier"], joints["penalty"]))
