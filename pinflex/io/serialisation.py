"""Problems as plain data (JSON) and back: the problem kinds pinflex writes, by a table.

A description names the arm by its URDF path (rebuilt from the file, so a reader needs it at the
same path), the ends as the user gave them, the weights by the paper's names and the limits;
:func:`problem_from_dict` rebuilds the same problem. A problem with parts no kind describes (a
user's own cost term, say) is refused rather than written without them.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..model.arm import FlexibleArm
from ..ocp.constraints.limits import URDF_RANGE, bounds_array, bounds_list
from ..ocp.ends import Joints, Tip
from ..ocp.path_constrained import PathConstrained
from ..ocp.path_tracking import PathTracking
from ..ocp.paths import path_from_dict
from ..ocp.point_to_point import PointToPoint
from ..ocp.problem import Problem

__all__ = ["problem_from_dict", "problem_to_dict"]


def problem_to_dict(problem: Problem) -> dict:
    """A plain description of ``problem`` from which :func:`problem_from_dict` rebuilds it."""
    writer = _WRITERS.get(problem.kind)
    names = set(problem.costs.weights)
    if writer is None or problem.weights_type is None or \
            names != set(problem.weights_type.TERMS.values()):
        raise InputError(f"this problem ({type(problem).__name__} with cost terms "
                         f"{sorted(names)}) has no file description: only the point-to-point "
                         "and path problems with their own terms are written")
    return {"kind": problem.kind, "arm": _arm_to_dict(problem.arm), **writer(problem),
            "weights": vars(problem.weights).copy(), "goal_angles": problem.goal.theta.tolist(),
            "deflection_measure": problem.deflection_measure,
            "jerk_weight": None if problem.jerk is None else problem.jerk.weight,
            **_limits_to_dict(problem)}


def problem_from_dict(description: dict) -> Problem:
    """The problem a :func:`problem_to_dict` description stands for."""
    kind = description.get("kind", "point_to_point")
    if kind not in _READERS:
        raise InputError(f"unknown problem kind {kind!r}: expected one of {sorted(_READERS)}")
    problem = _READERS[kind](description)
    joints = description.get("joint_limits")
    if joints is not None and joints.get("engage", "always") == "always":
        problem = problem.with_joint_limits(bounds_array(joints["lower"], -np.inf),
                                            bounds_array(joints["upper"], np.inf),
                                            joints["barrier"], joints["penalty"])
    if description.get("jerk_weight") is not None:
        problem = problem.with_jerk(description["jerk_weight"])
    return problem


def _joint_limits_from_dict(description: dict) -> str | None:
    """What the kinds' constructors take for the description's joint limits: the URDF's range
    ("urdf", re-read from the same file) or none (a given range is set afterwards, with its
    treatment). A description without the key (pinflex before the URDF's range) had none."""
    joints = description.get("joint_limits")
    return URDF_RANGE if joints is not None and joints.get("engage") == "when_reached" else None


def _arm_to_dict(arm: FlexibleArm) -> dict:
    return {"urdf": str(Path(arm.source).resolve()), "urdf_sha256": arm.source_sha256,
            **_per_link_settings(arm),
            "gravity": arm.gravity.tolist()}


def _per_link_settings(arm: FlexibleArm) -> dict:
    """n_modes, damping_ratio and geometric_stiffening as single values for one flexible link,
    as lists (chain order) for several, as :meth:`FlexibleArm.from_urdf` takes them."""
    settings = {"n_modes": [link.beam.modes_argument for link in arm.flexible_links],
                "damping_ratio": [link.beam.damping_ratio for link in arm.flexible_links],
                "geometric_stiffening": [link.beam.geometric_stiffening
                                         for link in arm.flexible_links]}
    if len(arm.flexible_links) == 1:
        return {key: values[0] for key, values in settings.items()}
    return settings


def _arm_from_dict(arm_info: dict) -> FlexibleArm:
    """The arm, from its URDF, which must be the file described (by its SHA-256, where the
    description has one): an edited URDF is another arm, and a trajectory of the old one
    recomputed on it would be wrong without a word."""
    # files written before geometric stiffening existed have none: the default (the URDF's)
    arm = FlexibleArm.from_urdf(arm_info["urdf"], n_modes=arm_info["n_modes"],
                                damping_ratio=arm_info["damping_ratio"],
                                gravity=tuple(arm_info["gravity"]),
                                geometric_stiffening=arm_info.get("geometric_stiffening"))
    expected = arm_info.get("urdf_sha256")
    if expected is not None and expected != arm.source_sha256:
        raise InputError(f"the arm's URDF {arm_info['urdf']} has changed since this was written "
                         "(its SHA-256 differs): it describes another arm now")
    return arm


def _limits_to_dict(problem: Problem) -> dict:
    torque, speed, joints = problem.torque_limit, problem.speed_limit, problem.constraints.joints
    return {"torque_limit": None if torque is None else torque.tolist(),
            "torque_smoothing": problem.torque_smoothing,
            "speed_limit": None if speed is None else speed.tolist(),
            "speed_barrier": problem.speed_barrier, "speed_penalty": problem.speed_penalty,
            "joint_limits": None if joints is None else {
                "lower": bounds_list(joints.lower), "upper": bounds_list(joints.upper),
                "barrier": joints.barrier, "penalty": joints.penalty, "engage": joints.engage}}


def _limits_from_dict(description: dict) -> dict:
    return {"torque_limit": description.get("torque_limit"),
            "torque_smoothing": description.get("torque_smoothing", 0.0),
            "speed_limit": description.get("speed_limit"),
            "speed_barrier": description.get("speed_barrier", 1e-3),
            "speed_penalty": description.get("speed_penalty", 1e3),
            "joint_limits": _joint_limits_from_dict(description)}


def _measure(description: dict) -> dict:
    return {"deflection_measure": description.get("deflection_measure", "dynamic")}


def _end_to_dict(target: Tip | Joints) -> dict:
    if isinstance(target, Tip):
        return {"tip": [target.x, target.y] + ([] if target.z is None else [target.z])}
    return {"joints": list(target.angles)}


def _end_from_dict(value: dict) -> Tip | Joints:
    if "tip" in value:
        return Tip(*value["tip"])
    return Joints(*value["joints"])


def _point_to_point(description: dict) -> Problem:
    return PointToPoint(_arm_from_dict(description["arm"]), _end_from_dict(description["start"]),
                        _end_from_dict(description["goal"]), description["duration"],
                        PointToPoint.weights_type(**description["weights"]),
                        goal_angles=np.array(description["goal_angles"]),
                        **_limits_from_dict(description), **_measure(description))


def _path_tracking(description: dict) -> Problem:
    return PathTracking(_arm_from_dict(description["arm"]), path_from_dict(description["path"]),
                        PathTracking.weights_type(**description["weights"]),
                        goal_angles=np.array(description["goal_angles"]),
                        **_limits_from_dict(description), **_measure(description))


def _path_constrained(description: dict) -> Problem:
    return PathConstrained(_arm_from_dict(description["arm"]),
                           path_from_dict(description["path"]),
                           PathConstrained.weights_type(**description["weights"]),
                           goal_angles=np.array(description["goal_angles"]),
                           constraint_rate=description["constraint_rate"],
                           regularisation=description["regularisation"],
                           joint_limits=_joint_limits_from_dict(description), **_measure(description))


_WRITERS: dict[str, Callable[[Problem], dict]] = {
    "point_to_point": lambda p: {"start": _end_to_dict(p.start.target),
                                 "goal": _end_to_dict(p.goal.target), "duration": p.duration},
    "path_tracking": lambda p: {"path": p.reference_path.to_dict()},
    "path_constrained": lambda p: {"path": p.reference_path.to_dict(),
                                   "constraint_rate": p.constraints.path.rate,
                                   "regularisation": p.constraints.path.regularisation},
}
_READERS: dict[str, Callable[[dict], Problem]] = {
    "point_to_point": _point_to_point, "path_tracking": _path_tracking,
    "path_constrained": _path_constrained,
}
