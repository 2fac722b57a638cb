"""The direct fallback: when the seeds or the limit continuation fail, direct collocation of
the problem itself (its limits as hard bounds), and Pontryagin's coarse solve from that."""

from __future__ import annotations

from collections.abc import Callable

from ..methods.pontryagin import BVPResult, Pontryagin
from ..ocp.problem import Problem
from .bvp import warm_start
from .continuation import start_at_limits
from .seeds import direct_solution

__all__ = ["direct_rescue"]

Progress = Callable[[str], None]


def direct_rescue(problem: Problem, tol: float, max_nodes: int, say: Progress
                  ) -> tuple[tuple[Pontryagin, BVPResult] | None, dict]:
    """Direct collocation of ``problem`` on 100 intervals at IPOPT tol 1e-8 (its limits as
    bounds), then the coarse Pontryagin solve from it (at the limits, by the sharpening walk,
    where the problem has any): ((transcription solved, coarse result) or None, diagnostics)."""
    direct = direct_solution(problem, 100, 1e-8)
    say(f"  {direct.summary()}")
    info = {"direct": direct.summary()}
    if not direct.converged:
        return None, info
    if not problem.limited:
        canonical = Pontryagin(problem)
        result = warm_start(canonical, direct, tol, max_nodes)
        info["result"] = result.describe()
        return ((canonical, result) if result.success else None), info
    rescued, more = start_at_limits(problem, direct, tol, max_nodes, say)
    info.update(more)
    return (rescued if rescued[1].success else None), info
