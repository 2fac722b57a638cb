"""Constraints on a motion: torque, speed and joint-angle limits, the rigid tip held on a path."""

from __future__ import annotations

from dataclasses import dataclass

from .limits import (
    JointLimit,
    SpeedLimit,
    TorqueLimit,
    joint_range_of,
    limit_vector,
    urdf_joint_limit,
)
from .rigid_tip_on_path import RigidTipOnPath

__all__ = ["Constraints", "JointLimit", "RigidTipOnPath", "SpeedLimit", "TorqueLimit",
           "joint_range_of", "limit_vector", "urdf_joint_limit"]


@dataclass(frozen=True)
class Constraints:
    """A problem's constraints, each None where absent: ``torque``, ``speed`` and ``joints``
    (angle) limits, and ``path``, the rigid tip held on a path."""

    torque: TorqueLimit | None = None
    speed: SpeedLimit | None = None
    path: RigidTipOnPath | None = None
    joints: JointLimit | None = None
