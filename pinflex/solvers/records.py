"""The strategy's records: what each seed and stage did, as plain data for the diagnostics
(JSON) that tests and reports read by key."""

from __future__ import annotations

import numpy as np

from ..methods.pontryagin import BVPResult
from ..ocp.problem import Problem

__all__ = ["Stage", "failed_result", "stage_record", "trial_record"]


class Stage:
    """What a seed's record in ``diagnostics["branches"]`` is, its ``stage``."""

    DIRECT_SEED = "direct_seed"              # a direct solution from a branch's guess
    FROM_DIRECT_SEED = "from_direct_seed"    # Pontryagin's coarse solve from the cheapest one
    WARM_START = "warm_start"                # ... from the user's guess
    WARM_START_AT_LIMITS = "warm_start_at_limits"   # ... from a direct guess at the limits
    BRANCH_SEED = "branch_seed"              # Pontryagin's coarse solve from a branch's guess


_LABELS = {Stage.DIRECT_SEED: "direct from {start}", Stage.FROM_DIRECT_SEED:
           "direct collocation ({start})", Stage.WARM_START: "warm start",
           Stage.WARM_START_AT_LIMITS: "direct warm start", Stage.BRANCH_SEED: "{start}"}


def trial_record(stage: str, start_branch: str, problem: Problem, converged: bool,
                 cost: float | None, final: np.ndarray | None, result: str,
                 continuation: list[dict] | None = None) -> dict:
    """One seed's record in ``diagnostics["branches"]``: its ``stage`` (:class:`Stage`), the
    branch it started from (``start_branch``), the branch of its final joint angles ``final``
    ('' when it was not solved), whether it converged, its J, its continuation steps and
    solve_bvp's account (``result``); ``seed_branch`` says the first two in words."""
    record = {"stage": stage, "start_branch": start_branch,
              "seed_branch": _LABELS[stage].format(start=start_branch),
              "branch": "" if final is None else problem.branch_label(final),
              "converged": converged, "cost": cost}
    if final is not None:
        record["final_joint_angles"] = final.tolist()
    record.update(continuation=continuation or [], result=result)
    return record


def stage_record(result: BVPResult) -> dict:
    """A solve_bvp stage: its outcome, mesh, residuals, time and evaluation counts."""
    counts = result.counts
    return {"success": result.success, "message": result.message, "niter": result.niter,
            "n_nodes": result.n_nodes, "max_residual": result.max_residual,
            "max_residual_time": result.max_residual_time, "bc_residual": result.bc_residual,
            "seconds": result.seconds, "rhs_calls": counts.rhs, "rhs_nodes": counts.rhs_nodes,
            "jacobian_calls": counts.jacobian, "jacobian_nodes": counts.jacobian_nodes,
            "seconds_rhs": counts.seconds_rhs, "seconds_jacobian": counts.seconds_jacobian,
            "summary": result.describe()}


def failed_result(trials: list[dict]) -> str:
    """Every seed's account, for a failure's diagnostics."""
    return "; ".join(f"branch {trial['branch']}: {trial['result']}" for trial in trials)
