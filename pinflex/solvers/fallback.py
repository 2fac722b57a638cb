"""The direct fallback: when the seeds or the limit continuation fail, direct collocation of
the problem itself (its limits as hard bounds), and Pontryagin's coarse solve from that."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from ..methods.failures import STAGE_FAILURES
from ..methods.pontryagin import BVPResult, Pontryagin, Relaxation
from ..ocp.problem import Problem
from ..results.direct_solution import DirectSolution
from .bvp import warm_start
from .continuation import start_at_limits
from .seeds import direct_solution

__all__ = ["Rescue", "direct_rescue"]

Progress = Callable[[str], None]


@dataclass
class Rescue:
    """What the fallback found: the direct solution, Pontryagin's coarse solve from it
    ((transcription, result), or None where that failed) and the account (JSON-ready)."""

    direct: DirectSolution
    pontryagin: tuple[Pontryagin, BVPResult] | None
    info: dict = field(default_factory=dict)


def direct_rescue(problem: Problem, tol: float, max_nodes: int, say: Progress) -> Rescue:
    """Direct collocation of ``problem`` on 100 intervals at IPOPT tol 1e-8 (its limits as
    bounds), then the coarse Pontryagin solve from it (at the limits, by the sharpening walk,
    where the problem has any)."""
    direct = direct_solution(problem, 100, 1e-8)
    say(f"  {direct.summary()}")
    rescue = Rescue(direct, None, {"direct": direct.summary()})
    if not direct.converged:
        return rescue
    try:
        rescue.pontryagin = _pontryagin_from(problem, direct, tol, max_nodes, say, rescue.info)
    except STAGE_FAILURES as exc:      # the direct solution stands, whatever happens after it
        rescue.info["result"] = f"numerical failure ({type(exc).__name__}: {exc})"
    return rescue


def _pontryagin_from(problem: Problem, direct: DirectSolution, tol: float, max_nodes: int,
                     say: Progress, info: dict) -> tuple[Pontryagin, BVPResult] | None:
    """Pontryagin's coarse solve from a converged direct solution, or None; its account into
    ``info``."""
    if not Relaxation.of(problem, direct.theta).limited:
        canonical = Pontryagin(problem)
        result = warm_start(canonical, direct, tol, max_nodes)
        info["result"] = result.describe()
        return (canonical, result) if result.success else None
    rescued, more = start_at_limits(problem, direct, tol, max_nodes, say)
    info.update(more)
    return rescued if rescued[1].success else None
