r"""Path tracking (beyond the paper): the elastic tip follows a desired path in the cost,

.. math::  \Omega = w_\phi \delta^2 + w_\tau |\tau|^2 + w_e |p_e(q) - \sigma_d(t)|^2,

with u = ddtheta in full, so the arm may lead the rigid tip to cancel the deflection. The ends
are the path's, as tip positions at rest (docs/model.md, section 6).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..model.arm import FlexibleArm
from .constraints.limits import URDF_RANGE, JointLimits
from .costs import CostSum, TipDeflection, TipTracking, TorqueEffort, WeightedTerm
from .ends import Tip
from .paths import TipPath
from .point_to_point import _check_arm, _weights, limit_constraints, resolve_ends
from .problem import Problem
from .weights import PathWeights

__all__ = ["PathTracking", "check_path", "path_cost"]


def check_path(arm: object, path: object) -> None:
    """``path`` a TipPath and ``arm`` a FlexibleArm, the path's points of the arm's task
    dimension Z, or an InputError naming the one that is not."""
    if not isinstance(path, TipPath):
        raise InputError(f"path must be a pinflex.paths.TipPath, got {type(path).__name__}")
    _check_arm(arm)
    if path.dimension != arm.task_dimension:
        raise InputError(f"path dimension {path.dimension} differs from the arm's task dimension "
                         f"{arm.task_dimension} (2: a planar arm's XY plane, 3: space)")


def path_cost(weights: PathWeights, path: TipPath, deflection_measure: str = "dynamic") -> CostSum:
    """Eq. 44's deflection (of ``deflection_measure``, :class:`~pinflex.ocp.costs.TipDeflection`),
    torque and (elastic-tip) tracking terms."""
    return CostSum((WeightedTerm("deflection", float(weights.w_phi),
                                 TipDeflection(deflection_measure)),
                    WeightedTerm("torque", float(weights.w_tau), TorqueEffort()),
                    WeightedTerm("tracking", float(weights.w_e), TipTracking(path))))


class PathTracking(Problem):
    """Rest-to-rest motion along ``path`` (a :class:`pinflex.paths.TipPath`, whose duration is
    the motion's) with the elastic tip tracked in the cost. Other parameters as
    :class:`~pinflex.ocp.point_to_point.PointToPoint` (``deflection_measure`` too), with
    :class:`PathWeights`. The problem
    depends on time through sigma_d: along an optimum dH/dt = -2 w_e e . dsigma_d/dt."""

    weights_type = PathWeights
    kind = "path_tracking"

    def __init__(self, arm: FlexibleArm, path: TipPath, weights: PathWeights | None = None,
                 goal_angles: np.ndarray | None = None,
                 torque_limit: float | np.ndarray | None = None,
                 torque_smoothing: float = 0.0,
                 speed_limit: float | np.ndarray | None = None,
                 speed_barrier: float = 1e-3, speed_penalty: float = 1e3,
                 joint_limits: JointLimits = URDF_RANGE,
                 deflection_measure: str = "dynamic") -> None:
        check_path(arm, path)
        weights = _weights(weights, PathWeights)
        super().__init__(arm, *resolve_ends(arm, Tip(*path.start), Tip(*path.end), goal_angles),
                         path.duration, path_cost(weights, path, deflection_measure),
                         limit_constraints(arm, torque_limit, torque_smoothing, speed_limit,
                                           speed_barrier, speed_penalty, joint_limits))

    @property
    def path(self) -> TipPath:
        return self.reference_path

    def describe(self) -> str:
        w = self.weights
        return (f"elastic-tip tracking of {self.path!r}, weights w_phi={w.w_phi:g}, "
                f"w_tau={w.w_tau:g}, w_e={w.w_e:g}{self._limits_text()}; start "
                f"({self.start.note}), goal ({self.goal.note})")
