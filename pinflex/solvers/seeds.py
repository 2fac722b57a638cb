"""Seeding: the starting points of a cold solve, and the coarse Pontryagin solves from them.

At a redundant tip goal the joint angles are free on the goal's self-motion manifold, and
different starting points on it lead to different local optima; the seeds are one initial
guess per elbow sign pattern of the goal's inverse kinematics (plus the problem's own). A
direct seed solves a guess by direct collocation (whose basin of convergence is wide) and
Pontryagin's solver starts from the cheapest; a Pontryagin seed solves the guess itself at the
coarse tolerance, with a weight continuation if that fails.
"""

from __future__ import annotations

import itertools
import math
import multiprocessing
import threading
import warnings
from collections.abc import Callable
from concurrent.futures import TimeoutError as FuturesTimeout
from dataclasses import replace

import numpy as np

from ..errors import ConvergenceWarning
from ..methods import deadline
from ..methods.guesses import initial_guess
from ..methods.pontryagin import BVPResult, Pontryagin
from ..methods.pool import stop_pool, worker_pool
from ..ocp.kinematics import inverse_kinematics
from ..ocp.problem import Problem
from ..results.direct_solution import DirectSolution
from .bvp import probed_solve
from .continuation import weight_continuation
from .direct import solve_direct
from .records import Stage, trial_record

__all__ = ["SEED_INTERVALS", "SEED_ITERATIONS", "branch_candidates", "coarse_solves",
           "direct_seed", "direct_solution", "in_processes", "seeds_every_branch"]

Progress = Callable[[str], None]

#: The direct seeds' intervals: on 50 the constrained path problem's seed lands in dearer
#: optima (case 6: J = 0.01303 instead of 0.008017).
SEED_INTERVALS = 100
#: A seed that IPOPT has not solved in this many iterations is given up (the paper's cases take
#: a few tens at most).
SEED_ITERATIONS = 300


def seeds_every_branch(problem: Problem) -> bool:
    """Whether the direct seeds start from every branch's guess (and the cheapest is kept) or
    from the problem's own only: with the rigid tip held on a path its direct solves are dear
    (tens of IPOPT iterations), and its own seed finds the cheapest optimum of the paper's
    cases 5-8, which Pontryagin's solves from the goal's elbow branches miss (21-41 % dearer in
    cases 5-7)."""
    return problem.constraints.path is None


def branch_candidates(problem: Problem) -> list[Problem]:
    """``problem`` and, at a goal whose joint angles are free, one copy per other elbow sign
    pattern of the goal's inverse kinematics, each starting its guess from that solution.

    Only on a planar arm: there the signs of theta_2..theta_N are its elbow branches. A spatial
    arm's signs are not (the Panda's joint 4 is negative over its whole range, and the UR5's
    shoulder, elbow and wrist flips mix several joints), and 2^(N-1) = 32 or 64 seeds of a
    spatial arm would cost minutes each: it keeps the problem's own branch, which
    ``goal_angles`` picks."""
    if not problem.goal.angles_free or not problem.arm.is_planar:
        return [problem]
    problems, labels = [problem], {problem.branch_label()}
    for signs in itertools.product((1.0, -1.0), repeat=problem.arm.n_joints - 1):
        reference = np.concatenate([[problem.start.theta[0]], 0.8 * np.array(signs)])
        theta = inverse_kinematics(problem.arm, problem.goal.position, reference)
        if theta is None:
            continue
        candidate = problem.with_goal_angles(theta)
        if candidate.goal.angles_free and candidate.branch_label() not in labels:
            labels.add(candidate.branch_label())
            problems.append(candidate)
    return problems


def in_processes(function: Callable, arguments: list[tuple], workers: int) -> list:
    """[function(*a) for a in arguments], shared among ``workers`` processes forked from this
    one when there are several calls (serially where fork is unavailable). The workers inherit
    the calls rather than receive them pickled, so a problem with a user's callable travels;
    the results come back pickled. Each call's tasks sit under a key of their own, so threads
    that solve at once do not see each other's."""
    if workers <= 1 or len(arguments) <= 1 or "fork" not in multiprocessing.get_all_start_methods():
        return [function(*a) for a in arguments]
    key = object()
    with _TASKS_LOCK:
        _TASKS[id(key)] = (function, arguments)
    try:
        # the pool forks its workers when the tasks are submitted, after the table has them
        pool = worker_pool(min(workers, len(arguments)))
        try:
            futures = [pool.submit(_task, id(key), k) for k in range(len(arguments))]
            results = [future.result(timeout=_wait()) for future in futures]
        except FuturesTimeout:
            # a worker inside one long IPOPT iteration, past the limit it checks itself
            stop_pool(pool)
            raise deadline.TimeLimitReached("the solve's time limit was reached") from None
        except BaseException:
            stop_pool(pool)  # Ctrl-C: the workers, deaf to it inside IPOPT, are stopped here
            raise
        pool.shutdown()
        return results
    finally:
        with _TASKS_LOCK:
            del _TASKS[id(key)]


#: How long past the time limit the workers may take to stop by themselves (s).
STOP_GRACE = 1.0


def _wait() -> float | None:
    """How long to wait for a worker's result: until the time limit and the grace (None: no
    limit)."""
    left = deadline.remaining()
    return None if math.isinf(left) else max(left, 0.0) + STOP_GRACE


_TASKS: dict[int, tuple[Callable, list[tuple]]] = {}
_TASKS_LOCK = threading.Lock()


def _task(key: int, k: int) -> object:
    function, arguments = _TASKS[key]
    return function(*arguments[k])


def direct_solution(problem: Problem, intervals: int, tol: float,
                    max_iterations: int = 3000) -> DirectSolution:
    """solve_direct, its ConvergenceWarning kept back: the caller reports the outcome."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        return solve_direct(problem, intervals, tol=tol, max_iterations=max_iterations)


def _direct_seed(problem: Problem, intervals: int, tol: float,
                 max_iterations: int) -> DirectSolution:
    """:func:`direct_solution` without its problem, which the caller has (so that the result
    travels back from a worker whatever the problem holds)."""
    return replace(direct_solution(problem, intervals, tol, max_iterations), problem=None)


def direct_seed(problem: Problem, branches: bool, workers: int, say: Progress
                ) -> tuple[DirectSolution, list[dict]]:
    """The cheapest direct solution (:data:`SEED_INTERVALS` intervals, IPOPT tol 1e-6, at most
    :data:`SEED_ITERATIONS` iterations) from the problem's guess and, with ``branches``, from
    each other branch's (side by side in ``workers`` processes); (that solution, one trial
    record per seed). With none converged, the first is returned (and solve falls back on the
    branch seeds' Pontryagin solves)."""
    candidates = branch_candidates(problem) if branches else [problem]
    seeds = [replace(seed, problem=candidate) for candidate, seed in zip(candidates, in_processes(
        _direct_seed, [(c, SEED_INTERVALS, 1e-6, SEED_ITERATIONS) for c in candidates],
        workers))]
    nj, trials = problem.arm.n_joints, []
    for candidate, seed in zip(candidates, seeds):
        final = seed.x[-1, :nj]
        trials.append(trial_record(Stage.DIRECT_SEED, candidate.branch_label(), problem,
                                   seed.converged, seed.cost if seed.converged else None, final,
                                   seed.summary()))
        say(f"seed from branch {candidate.branch_label()}: {seed.summary()}, ends on "
            f"{problem.branch_label(final)}")
    converged = [seed for seed in seeds if seed.converged]
    return (min(converged, key=lambda seed: seed.cost) if converged else seeds[0]), trials


def coarse_solves(candidates: list[Pontryagin], tol: float, max_nodes: int, workers: int,
                  say: Progress) -> list[tuple[BVPResult, list[dict]]]:
    """:func:`coarse_solve` for each candidate, shared among ``workers`` processes (each then
    reports only when it is done)."""
    shared = workers > 1 and len(candidates) > 1
    return in_processes(coarse_solve, [(candidate, tol, max_nodes, None if shared else say)
                                       for candidate in candidates], workers)


def coarse_solve(canonical: Pontryagin, tol: float, max_nodes: int,
                 say: Progress | None) -> tuple[BVPResult, list[dict]]:
    """Pontryagin's solve at the coarse ``tol`` from the problem's default guess, and the
    weight continuation if it fails: (result, continuation steps)."""
    say = say or (lambda message: None)
    t, y, p = initial_guess(canonical.problem)
    direct = probed_solve(canonical, t, y, p, tol, max_nodes)
    steps = [{"weights": dict(canonical.relaxation.weights), "converged": direct.success}]
    if direct.success:
        return direct, steps
    return weight_continuation(canonical, t, y, p, tol, max_nodes, direct, steps, say)
