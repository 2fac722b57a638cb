"""What a sweep knows of one point: the measures of its solution (:data:`OBJECTIVES`,
:func:`point_metrics`) and its record, the plain dict that ``sweep.jsonl`` holds."""

from __future__ import annotations

import numpy as np
from scipy.integrate import simpson

from ...results.solution import Solution

#: The values of a record's ``status``.
STATUSES = ("converged", "failed")

#: The measures of a point that can be objectives (all minimised), with their units.
OBJECTIVES = {
    "peak_deflection_mm": "max |delta|, mm",
    "torque_energy": "int |tau|^2 dt, N^2 m^2 s",
    "peak_speed_rad_s": "max_i max |dtheta_i|, rad/s",
    "peak_torque_Nm": "max_i max |tau_i|, N m",
    "cost": "J",
    "torque_violation_Nm": "max_i excess of |tau_i| over the arm's limit, N m",
    "speed_violation_rad_s": "max_i excess of |dtheta_i| over the arm's limit, rad/s",
    "joint_violation_rad": ("max_i excess of theta_i beyond the URDF's position range and the "
                            "problem's joint limits, rad"),
}
DEFAULT_OBJECTIVES = ("peak_deflection_mm", "torque_energy", "peak_speed_rad_s")


def point_metrics(solution: Solution) -> dict:
    """The measures of :data:`OBJECTIVES` of one solution, plus converged, branch and
    violates_limits (any limit exceeded), as plain numbers."""
    violations = solution.limit_violations()
    torque_energy = float(simpson(np.sum(solution.tau**2, axis=1), x=solution.t))
    metrics = {
        "converged": bool(solution.converged), "branch": solution.branch,
        "cost": float(solution.cost),
        "peak_deflection_mm": 1e3 * solution.max_deflection,
        "torque_energy": torque_energy,
        "peak_speed_rad_s": float(np.max(solution.max_speed)),
        "peak_torque_Nm": float(np.max(solution.max_torque)),
        "torque_violation_Nm": float(np.max(violations["torque"])),
        "speed_violation_rad_s": float(np.max(violations["speed"])),
        "joint_violation_rad": float(np.max(violations["joints"])),
    }
    metrics["violates_limits"] = bool(metrics["torque_violation_Nm"] > 0
                                      or metrics["speed_violation_rad_s"] > 0
                                      or metrics["joint_violation_rad"] > 0)
    if "max_tracking_error_mm" in (full := solution.metrics()):
        metrics["max_tracking_error_mm"] = full["max_tracking_error_mm"]
    return metrics


def _failure(solution: Solution) -> str:
    """Why a solution did not converge, on one line."""
    return " ".join(str(solution.diagnostics.get("failure", "not converged")).split())


def _record(index: int, weights: dict, status: str, reason: str | None, metrics: dict,
            seconds: float, chain: int, warm: bool, solution: str | None) -> dict:
    # "converged" beside "status": explicit even where a point raised and has no metrics
    return {"index": index, "weights": dict(weights), "status": status,
            "converged": status == "converged", "reason": reason, "metrics": metrics,
            "seconds": seconds, "chain": chain, "warm_start": warm, "solution": solution,
            "resumed": False}
