r"""The paper's path problem (Eq. 28-34): the rigid tip held on the path by a constraint,
sigma(theta(t)) = sigma_d(t) (:class:`~pinflex.ocp.constraints.RigidTipOnPath`), with the
running cost of Eq. 44. Since the deflection is at right angles to the last link, the elastic
tip's error is then |delta| itself and w_e acts as a second weight on delta^2.

**The singular start.** At the stretched pose zeta has rank one: the configurations that put
the tip on the path shrink to a point, and the constraint's multiplier (and with it the
costates) grows without bound as t -> 0. The paper's own start is therefore nudged along the
path (:func:`pinflex.paper.cases.paper_path`'s ``start_angle``).

**Ends.** The start is fixed at its inverse kinematics, at rest; the goal is a
:class:`~pinflex.ocp.ends.PathEnd` (docs/model.md, section 6).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError, SingularPoseError
from ..model.arm import FlexibleArm
from .constraints import Constraints, RigidTipOnPath
from .constraints.limits import URDF_RANGE, JointLimits, joint_limit
from .ends import JointEnd, PathEnd, Pose, Tip, resolve_end
from .evaluation import Evaluation
from .path_tracking import check_path, path_cost
from .paths import TipPath
from .point_to_point import _weights
from .problem import Problem
from .weights import PathWeights

__all__ = ["PathConstrained"]


class PathConstrained(Problem):
    """Rest-to-rest motion with the rigid tip held on ``path`` (paper Eq. 28-34).

    ``constraint_rate`` omega_c >= 0 adds Baumgarte stabilisation (default 0: the constraint
    holds at acceleration level from the consistent start), ``regularisation`` the relative
    size of the regularisation of Pontryagin's minimiser (its price is reported as the cost
    term 'path_penalty'). ``deflection_measure`` as in
    :class:`~pinflex.ocp.point_to_point.PointToPoint`. Torque and speed limits are not
    available here; ``joint_limits`` as for :class:`~pinflex.ocp.point_to_point.PointToPoint`
    (the URDF's range by default)."""

    weights_type = PathWeights
    kind = "path_constrained"

    def __init__(self, arm: FlexibleArm, path: TipPath, weights: PathWeights | None = None,
                 goal_angles: np.ndarray | None = None,
                 torque_limit: float | np.ndarray | None = None,
                 torque_smoothing: float = 0.0,
                 speed_limit: float | np.ndarray | None = None,
                 speed_barrier: float = 1e-3, speed_penalty: float = 1e3,
                 constraint_rate: float = 0.0, regularisation: float = 1e-12,
                 joint_limits: JointLimits = URDF_RANGE,
                 deflection_measure: str = "dynamic") -> None:
        if torque_limit is not None or speed_limit is not None:
            raise InputError("torque and speed limits are not available in the constrained "
                             "formulation; use PathTracking (the elastic one)")
        check_path(arm, path)
        if arm.n_joints < 3:
            raise InputError(f"the arm has {arm.n_joints} joints: holding its tip on a planar "
                             "path leaves no freedom to optimise (it needs at least 3)")
        if arm.n_joints <= arm.task_dimension:
            raise InputError(f"the arm has {arm.n_joints} joints: holding its tip on a path in "
                             f"{arm.task_dimension} dimensions leaves no freedom to optimise")
        weights = _weights(weights, PathWeights)
        start = resolve_end(arm, Tip(*path.start), "start")
        if start.singular:
            position = tuple(start.position.round(4).tolist())
            raise SingularPoseError(f"the path starts at {position}, a singular pose of the arm, "
                                    "where the rigid tip cannot be held on a path; start it "
                                    "later along the path (paper_path(start_angle=...)) or use "
                                    "PathTracking", position)
        reference = start.theta if goal_angles is None else arm._vector(
            goal_angles, arm.n_joints, "goal_angles")
        constraint = RigidTipOnPath(path, constraint_rate, regularisation)
        super().__init__(arm, JointEnd(start.theta, start.position, start.target, Pose.ON_PATH),
                         PathEnd.at(arm, Tip(*path.end), reference), path.duration,
                         path_cost(weights, path, deflection_measure),
                         Constraints(path=constraint, joints=joint_limit(arm, joint_limits)))

    @property
    def path(self) -> TipPath:
        return self.constraints.path.path

    @property
    def constraint_rate(self) -> float:
        return self.constraints.path.rate

    @property
    def regularisation(self) -> float:
        return self.constraints.path.regularisation

    @property
    def free_joints(self) -> np.ndarray:
        return self.goal.free_joints

    def path_deviation(self, x: np.ndarray, t: np.ndarray) -> np.ndarray:
        """|sigma(theta) - sigma_d(t)| (m,) m: how well the rigid tip keeps to the path."""
        position = Evaluation(self.arm, self.create_data(), x, None, t).rigid_tip
        return np.linalg.norm(position - self.path.position(t), axis=1)

    def describe(self) -> str:
        w = self.weights
        return (f"rigid tip held on {self.path!r}, weights w_phi={w.w_phi:g}, "
                f"w_tau={w.w_tau:g}, w_e={w.w_e:g}; free joints at the end "
                f"{(self.free_joints + 1).tolist()}")
