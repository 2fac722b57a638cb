"""The optimal-control problem, composed of parts: ends, running-cost terms, constraints, paths.

A problem says what is solved (:class:`Problem`); the methods of :mod:`pinflex.methods` say how.
"""

from . import paths
from .constraints import (
    Constraints,
    JointLimit,
    RigidTipOnPath,
    SpeedLimit,
    TorqueLimit,
    joint_range_of,
)
from .costs import (
    CostSum,
    CostTerm,
    JointSpeed,
    TermDerivatives,
    TipDeflection,
    TipTracking,
    TorqueEffort,
    WeightedTerm,
)
from .ends import End, JointEnd, Joints, PathEnd, Pose, Tip, TipEnd, resolve_end
from .evaluation import Evaluation
from .jerk import JointJerk
from .kinematics import inverse_kinematics
from .path_constrained import PathConstrained
from .path_tracking import PathTracking
from .paths import CircularArc, FunctionPath, Line, SampledPath, TipPath
from .point_to_point import PointToPoint
from .problem import Problem
from .weights import PathWeights, Weights

__all__ = [
    "CircularArc", "Constraints", "CostSum", "CostTerm", "End", "Evaluation", "FunctionPath",
    "JointEnd", "JointJerk", "JointLimit", "JointSpeed", "Joints", "Line", "PathConstrained",
    "PathEnd",
    "PathTracking",
    "PathWeights", "PointToPoint", "Pose", "Problem", "RigidTipOnPath", "SampledPath",
    "SpeedLimit", "TermDerivatives", "Tip", "TipDeflection", "TipEnd", "TipPath", "TipTracking",
    "TorqueEffort", "TorqueLimit", "WeightedTerm", "Weights", "inverse_kinematics",
    "joint_range_of", "paths", "resolve_end",
]
