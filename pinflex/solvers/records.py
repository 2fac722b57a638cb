"""The strategy's records: what each seed and stage did (:class:`SeedTrial`,
:class:`StageRecord`), kept in a solution's diagnostics as their dicts (JSON), which tests and
reports read by field."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..methods.pontryagin import BVPResult
from ..ocp.problem import Problem

__all__ = ["SeedTrial", "Stage", "StageRecord", "failed_result", "seed_label", "stage_record",
           "trial_record"]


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


def seed_label(stage: str, start_branch: str) -> str:
    """A seed's stage (:class:`Stage`) and the branch it started from, in words."""
    return _LABELS[stage].format(start=start_branch)


@dataclass(frozen=True)
class SeedTrial:
    """One seed: its ``stage`` (:class:`Stage`), the branch it started from, the branch of its
    final joint angles ('' when it was not solved), whether it converged, its J, its
    continuation steps and solve_bvp's (or IPOPT's) account ``result``."""

    stage: str
    start_branch: str
    branch: str
    converged: bool
    cost: float | None
    final_joint_angles: list[float] | None
    continuation: list[dict]
    result: str

    @property
    def seed_branch(self) -> str:
        """The stage and start in words."""
        return seed_label(self.stage, self.start_branch)

    def as_dict(self) -> dict:
        """The record in ``diagnostics["branches"]``: the fields, and ``seed_branch``."""
        record = {"stage": self.stage, "start_branch": self.start_branch,
                  "seed_branch": self.seed_branch, **asdict(self)}
        if self.final_joint_angles is None:
            del record["final_joint_angles"]
        return record


def trial_record(stage: str, start_branch: str, problem: Problem, converged: bool,
                 cost: float | None, final: np.ndarray | None, result: str,
                 continuation: list[dict] | None = None) -> dict:
    """A :class:`SeedTrial`'s record, the branch read off the final joint angles ``final``."""
    return SeedTrial(stage, start_branch, "" if final is None else problem.branch_label(final),
                     converged, cost, None if final is None else final.tolist(),
                     continuation or [], result).as_dict()


@dataclass(frozen=True)
class StageRecord:
    """A solve_bvp stage: its outcome, mesh, residuals, time and evaluation counts."""

    success: bool
    message: str
    niter: int
    n_nodes: int
    max_residual: float
    max_residual_time: float
    bc_residual: float
    seconds: float
    rhs_calls: int
    rhs_nodes: int
    jacobian_calls: int
    jacobian_nodes: int
    seconds_rhs: float
    seconds_jacobian: float
    summary: str

    @classmethod
    def of(cls, result: BVPResult) -> StageRecord:
        counts = result.counts
        return cls(result.success, result.message, result.niter, result.n_nodes,
                   result.max_residual, result.max_residual_time, result.bc_residual,
                   result.seconds, counts.rhs, counts.rhs_nodes, counts.jacobian,
                   counts.jacobian_nodes, counts.seconds_rhs, counts.seconds_jacobian,
                   result.describe())


def stage_record(result: BVPResult) -> dict:
    """A :class:`StageRecord`'s record in the diagnostics."""
    return asdict(StageRecord.of(result))


def failed_result(trials: list[dict]) -> str:
    """Every seed's account, for a failure's diagnostics."""
    return "; ".join(f"branch {trial['branch']}: {trial['result']}" for trial in trials)
