"""The end of a solve: the refined solution wrapped in a :class:`pinflex.Solution`, or the
failure, said as such (``converged = False``, the reason in the diagnostics and a
:class:`pinflex.ConvergenceWarning`)."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..methods import deadline
from ..methods.failures import STAGE_FAILURES
from ..methods.guesses import initial_guess
from ..methods.pontryagin import BVPResult, Pontryagin
from ..ocp.problem import Problem
from ..results.solution import Solution
from .records import stage_record
from .refinement import refine

__all__ = ["Failure", "Settings", "failure", "finish", "guess_solution", "solution_of"]

Progress = Callable[[str], None]


@dataclass(frozen=True)
class Settings:
    """A solve's tolerances, mesh bounds, workers, progress callback and start time."""

    tol: float
    coarse_tol: float
    max_nodes: int
    coarse_max_nodes: int
    workers: int
    say: Progress
    start: float


class Failure:
    """Why a solve failed: the values of ``diagnostics["failure_kind"]``."""

    NO_BRANCH = "no_branch_converged"
    LIMITS_DIVERGED = "limit_continuation_failed"
    LIMITS_SHORT = "limit_continuation_short"
    REFINEMENT = "refinement_failed"
    NUMERICAL = "numerical_failure"
    TIME_LIMIT = "time_limit"


def finish(canonical: Pontryagin, coarse: BVPResult, run: Settings,
           diagnostics: dict) -> Solution:
    """Refine a coarse solution to ``run.tol`` and wrap it (or the failure) in a Solution."""
    problem = canonical.problem
    run.say(f"best: branch {problem.branch_label(coarse.y[:problem.arm.n_joints, -1])}; "
            f"refining to tol {run.tol:g}")
    fine, stages = refine(canonical, coarse, run.tol, run.coarse_tol, run.max_nodes, run.workers,
                          run.say)
    diagnostics["refinement"] = stage_record(fine)
    diagnostics["refinement_stages"] = stages
    diagnostics["seconds"] = time.perf_counter() - run.start
    run.say(f"done in {diagnostics['seconds']:.1f} s: {fine.describe()}")
    if not fine.success:
        return failure(canonical, fine, diagnostics, Failure.REFINEMENT,
                       "the refinement to tol did not converge")
    return solution_of(canonical, fine, True, diagnostics)


def sample_times(problem: Problem, mesh: np.ndarray) -> np.ndarray:
    """The mesh joined with a uniform grid, without the near-duplicates that the union of two
    grids holds (they would wreck Simpson's weights)."""
    times = np.union1d(mesh, np.linspace(0.0, problem.duration, 601))
    keep = np.concatenate([[True], np.diff(times) > 1e-9 * problem.duration])
    keep[-1] = True
    times = times[keep]
    if times.size > 2 and times[-1] - times[-2] <= 1e-9 * problem.duration:
        times = np.delete(times, -2)
    return times


def solution_of(canonical: Pontryagin, result: BVPResult, converged: bool,
                diagnostics: dict) -> Solution:
    """A BVP result of ``canonical`` as a Solution of its problem and relaxation, sampled on
    :func:`sample_times`."""
    problem = canonical.problem
    t = sample_times(problem, result.t)
    y = result.interpolant(t)
    nx = problem.n_state
    return Solution(problem, t, y[:nx].T.copy(), y[nx:].T.copy(), result.parameters,
                    converged=converged, branch=problem.branch_label(y[:problem.arm.n_joints, -1]),
                    diagnostics=diagnostics, relaxation=canonical.relaxation)


def failure(canonical: Pontryagin, result: BVPResult | str, diagnostics: dict, kind: str,
            reason: str) -> Solution:
    """The failed solve as a Solution: the last result (or, where there is none, the default
    guess) with ``converged = False``, the ``kind`` (:class:`Failure`) and ``reason`` in the
    diagnostics (:func:`pinflex.solve` warns of it, once, as it returns)."""
    detail = result if isinstance(result, str) else result.describe()
    if deadline.remaining() <= 0.0:        # whatever stage it stopped, the clock stopped it
        kind, reason = Failure.TIME_LIMIT, f"the time limit was reached ({reason})"
    diagnostics["failure"] = f"{reason}: {detail}"
    diagnostics["failure_kind"] = kind
    if not isinstance(result, str):
        try:
            return solution_of(canonical, result, False, diagnostics)
        except STAGE_FAILURES as exc:      # the last iterate cannot be evaluated: show the guess
            diagnostics["failure"] += f" (its last iterate cannot be evaluated: {exc})"
    return guess_solution(canonical, diagnostics)


def guess_solution(canonical: Pontryagin, diagnostics: dict) -> Solution:
    """The problem's default initial guess as a failed Solution (:func:`pinflex.solve` has
    checked that the problem can be evaluated there)."""
    problem = canonical.problem
    t, y, p = initial_guess(problem)
    nx = problem.n_state
    return Solution(problem, t, y[:nx].T.copy(), y[nx:].T.copy(), p, converged=False,
                    branch=problem.branch_label(), diagnostics=diagnostics,
                    relaxation=canonical.relaxation)
