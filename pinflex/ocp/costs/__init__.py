"""Running-cost terms, one per module, and their weighted sum."""

from .base import CostTerm, TermDerivatives
from .deflection import TipDeflection
from .joint_speed import JointSpeed
from .sum import CostSum, WeightedTerm
from .torque import TorqueEffort
from .tracking import TipTracking

__all__ = ["CostSum", "CostTerm", "JointSpeed", "TermDerivatives", "TipDeflection", "TipTracking",
           "TorqueEffort", "WeightedTerm"]
