"""``pinflex.solve``: from a problem to a converged solution, without a hand-made guess.

The strategy, all automatic, as stages:

1. **Seeds** (:mod:`.seeds`). One guess per elbow branch of the goal's inverse kinematics; by
   default (``seed="direct"``) each is solved by direct collocation on 100 intervals and
   Pontryagin's solver starts from the cheapest, its costates estimated from the NLP's
   multipliers. ``seed="branches"`` solves each guess by Pontryagin's coarse solve instead, and
   is the fallback when no direct seed converges; ``branches=False`` keeps the problem's own
   branch. ``guess=`` (a neighbouring problem's solution) replaces the seeds by a warm start.
2. **Coarse solve** at ``coarse_tol``, with a weight continuation (:mod:`.continuation`) when a
   Pontryagin seed fails.
3. **Limits.** With torque, speed or joint limits, steps 1-2 solve the problem without them, and the
   limit continuation walks them down and sharpens them (:func:`.continuation.limit_continuation`).
4. **Direct fallback** (:mod:`.fallback`): when the seeds or the continuation fail, direct
   collocation with the limits as bounds, and Pontryagin's solve from it.
5. **Refinement** to ``tol`` on predicted meshes (:mod:`.refinement`).

A solve that does not converge returns a :class:`pinflex.Solution` with ``converged = False``,
``diagnostics["failure_kind"]`` (:class:`.outcome.Failure`) and the account in
``diagnostics["failure"]``, and warns with :class:`pinflex.ConvergenceWarning`.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from ..errors import InputError
from ..methods.pontryagin import BVPResult, Pontryagin, Relaxation, default_workers
from ..ocp.problem import Problem
from ..results.direct_solution import DirectSolution
from ..results.solution import Solution
from .arguments import solve_keywords
from .bvp import cost, warm_start
from .continuation import limit_continuation, start_at_limits
from .fallback import direct_rescue
from .outcome import Failure, Settings, failure, finish
from .records import Stage, failed_result, seed_label, trial_record
from .seeds import branch_candidates, coarse_solves, direct_seed, seeds_every_branch

__all__ = ["solve"]

Progress = Callable[[str], None]
#: A coarse solution: (the transcription it solves, its BVP result, its J).
Coarse = tuple[Pontryagin, BVPResult, float]


def solve(problem: Problem, tol: float = 1e-6, branches: bool = True,
          coarse_tol: float = 1e-2, max_nodes: int = 50000, coarse_max_nodes: int = 1000,
          workers: int | None = None, progress: Progress | None = None,
          guess: Solution | DirectSolution | None = None, fallback: bool = True,
          seed: str | None = None) -> Solution:
    """Solve ``problem`` by Pontryagin's principle; see the module docstring for the strategy.

    ``guess``: a solution of a neighbouring problem on the same arm (other weights, say), or a
    :class:`~pinflex.DirectSolution` of this one, to warm-start the coarse stage; if that
    fails, the seeds are tried as usual. ``seed``: "direct" (the default) or "branches"
    (module docstring).
    ``fallback``: when the seeds or the limit continuation fail, solve by direct collocation
    and start again from that. ``coarse_max_nodes`` bounds the coarse stage's mesh (a coarse
    solve that needs more is diverging). ``workers`` processes share the seeds and the
    evaluations on large meshes (default: the CPUs available, at most 4; 1 inside a pool of
    your own).
    """
    tol, coarse_tol, max_nodes, coarse_max_nodes, workers = solve_keywords(
        tol, coarse_tol, max_nodes, coarse_max_nodes, workers, branches, fallback, progress)
    seed = "direct" if seed is None else seed
    _check_arguments(problem, tol, coarse_tol, workers, seed)
    run = Settings(tol, coarse_tol, max_nodes, coarse_max_nodes,
                   default_workers() if workers is None else workers,
                   progress or (lambda message: None), time.perf_counter())
    limited = problem.limited
    trials: list[dict] = []
    best = None
    if isinstance(guess, DirectSolution) and limited:
        solved = _warm_start_at_limits(problem, guess, run, trials)
        if solved is not None:
            return solved
    elif guess is not None or seed == "direct":
        best = _warm_start(problem, guess, branches, run, trials)
    if best is None:                 # the branch seeds only without a warm start, or after it
        best = _branch_seeds(problem, branches, run, trials)
    diagnostics = {"branches": trials, "tol": tol, "coarse_tol": coarse_tol}
    if best is None:
        candidate, coarse = _free(problem), None
        kind, reason, failed = Failure.NO_BRANCH, "no branch converged at the coarse tolerance", \
            failed_result(trials)
    else:
        candidate, coarse, _ = best
        kind, reason, failed = "", "", None
    if best is not None and limited:
        candidate, coarse, kind, reason, failed = _limits(problem, candidate, coarse, run,
                                                          diagnostics)
    if reason and fallback:
        run.say(f"{reason}: falling back on direct collocation")
        rescued, info = direct_rescue(problem, run.coarse_tol, run.coarse_max_nodes, run.say)
        diagnostics["direct_fallback"] = {"reason": reason, "kind": kind, **info}
        if rescued is not None:
            (candidate, coarse), reason = rescued, ""
    if reason:
        diagnostics["seconds"] = time.perf_counter() - run.start
        return failure(candidate, failed, diagnostics, kind, reason)
    return finish(candidate, coarse, run, diagnostics)


def _check_arguments(problem: object, tol: float, coarse_tol: float, workers: object,
                     seed: object) -> None:
    if not isinstance(problem, Problem):
        raise InputError(f"solve() takes a pinflex problem, got {type(problem).__name__}")
    Pontryagin(problem)       # refuses, before any seed is solved, what the principle cannot take
    if not (0.0 < tol < 1.0 and 0.0 < coarse_tol < 1.0):
        raise InputError(f"tolerances must lie in (0, 1), got tol={tol!r}, coarse_tol={coarse_tol!r}")
    if workers is not None and not (isinstance(workers, int) and workers >= 1):
        raise InputError(f"workers must be a positive integer, got {workers!r}")
    if seed not in ("branches", "direct"):
        raise InputError(f"seed must be 'branches' or 'direct', got {seed!r}")


def _warm_start_at_limits(problem: Problem, guess: DirectSolution, run: Settings,
                          trials: list[dict]) -> Solution | None:
    """A direct solution already holds the limits: start at them, not from the free problem;
    the refined solution, or None when that fails."""
    (candidate, result), info = start_at_limits(problem, guess, run.coarse_tol,
                                                run.coarse_max_nodes, run.say)
    final = result.y[:problem.arm.n_joints, -1]
    trials.append({**trial_record(Stage.WARM_START_AT_LIMITS, problem.branch_label(), problem,
                                  result.success, None, final, info["result"],
                                  info["limit_continuation"]), **info})
    if not result.success:
        return None
    return finish(candidate, result, run, {"branches": trials, "tol": run.tol,
                                           "coarse_tol": run.coarse_tol})


def _free(problem: Problem) -> Pontryagin:
    """The problem's transcription without its limits: the seeds' and the coarse stage's (the
    limit continuation brings the limits in)."""
    return Pontryagin(problem, Relaxation.of(problem).free())


def _warm_start(problem: Problem, guess: Solution | DirectSolution | None, branches: bool,
                run: Settings, trials: list[dict]) -> Coarse | None:
    """The coarse solve from ``guess``, or from the cheapest direct seed without one (the
    seeds solve the problem without its limits)."""
    nj, stage, start = problem.arm.n_joints, Stage.WARM_START, ""
    if guess is None:
        unlimited = problem.without_limits()
        guess, seeds = direct_seed(unlimited, branches and seeds_every_branch(problem),
                                   run.workers, run.say)
        trials.extend(seeds)
        stage, start = Stage.FROM_DIRECT_SEED, problem.branch_label(guess.x[-1, :nj])
    label = seed_label(stage, start)
    if isinstance(guess, DirectSolution) and not guess.converged:
        trials.append(trial_record(stage, start, problem, False, None, None, guess.summary()))
        return None
    canonical = _free(problem)
    warm = warm_start(canonical, guess, run.coarse_tol, run.coarse_max_nodes)
    value = cost(canonical, warm) if warm.success else None
    trials.append(trial_record(stage, start, problem, warm.success, value, warm.y[:nj, -1],
                               warm.describe()))
    run.say(f"{label}: " + (f"J = {value:.6g}" if warm.success
                            else "failed; trying the default guesses"))
    return (canonical, warm, value) if warm.success else None


def _branch_seeds(problem: Problem, branches: bool, run: Settings, trials: list[dict]
                  ) -> Coarse | None:
    """Pontryagin's coarse solves from each branch's default guess, without the limits; the
    cheapest converged."""
    best = None
    candidates = branch_candidates(problem) if branches else [problem]
    run.say(f"coarse solves (tol {run.coarse_tol:g}) from the guesses on branch"
            f"{'es' if len(candidates) > 1 else ''} "
            + ", ".join(candidate.branch_label() for candidate in candidates))
    transcriptions = [_free(candidate) for candidate in candidates]
    results = coarse_solves(transcriptions, run.coarse_tol, run.coarse_max_nodes, run.workers,
                            run.say)
    for candidate, canonical, (result, steps) in zip(candidates, transcriptions, results):
        seed = candidate.branch_label()
        value = cost(canonical, result) if result.success else None
        final = result.y[:problem.arm.n_joints, -1]
        trials.append(trial_record(Stage.BRANCH_SEED, seed, candidate, result.success, value,
                                   final, result.describe(), steps))
        run.say(f"guess on branch {seed}: " + (
            f"J = {value:.6g}, ends on branch {candidate.branch_label(final)} at "
            f"{np.round(final, 3).tolist()}" if result.success else "failed"))
        if result.success and (best is None or value < best[2]):
            best = (canonical, result, value)
    return best


def _limits(problem: Problem, candidate: Pontryagin, coarse: BVPResult, run: Settings,
            diagnostics: dict) -> tuple[Pontryagin, BVPResult, str, str, BVPResult | None]:
    """The limit continuation from the free optimum: (transcription reached, its result,
    failure kind, reason and result; '' and None where it reached the limits)."""
    candidate, coarse, steps = limit_continuation(
        candidate, Relaxation.of(candidate.problem), coarse, run.coarse_tol,
        run.coarse_max_nodes, run.say)
    diagnostics["limit_continuation"] = steps
    if not coarse.success:
        return (candidate, coarse, Failure.LIMITS_DIVERGED,
                "the continuation to the limits did not converge", coarse)
    short = candidate.relaxation.limits_short_of(problem)
    if short:
        reached = candidate.relaxation
        diagnostics["limits_reached"] = {"torque_limit": reached.torque_limit,
                                         "speed_limit": reached.speed_limit,
                                         "joint_range": reached.joint_range}
        # the walk stopped before the limits asked for: a solution of a looser problem must
        # not pass for one of this one
        return (candidate, coarse, Failure.LIMITS_SHORT,
                f"the continuation stopped short of the limits: {short}", coarse)
    return candidate, coarse, "", "", None
