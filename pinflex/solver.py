"""``pinflex.solve``: from a problem to a converged solution, without a hand-made guess.

The strategy, all automatic:

1. **Seeds.** At a redundant tip goal the joint angles are free on the goal's self-motion
   manifold, and different starting points on it lead to different local optima. pinflex
   seeds one initial guess per elbow sign pattern of the goal's inverse kinematics (plus the
   solution nearest the start) and keeps the cheapest; the solution says which branch it is
   (signs of theta_2..theta_N at the goal). By default (``seed="direct"``) each guess is first
   solved by direct collocation (:func:`pinflex.solve_direct`, 100 intervals), whose basin of
   convergence is wide, and Pontryagin's solver starts from the cheapest direct solution, its
   costates estimated from the NLP's multipliers; ``seed="branches"`` solves each guess by
   Pontryagin's coarse solve of step 2 instead, and is the fallback when no direct solution
   converges. Pass ``branches=False`` to keep the problem's own (``goal_angles``) branch. The
   seeds run side by side in ``workers`` processes. ``guess=`` (a neighbouring problem's
   solution) replaces the seeds by a warm start, and the seeds are the fallback if it fails.
2. **Coarse solve with continuation.** From a direct seed, solve_bvp at ``coarse_tol`` in
   variables scaled by the seed's sizes. From a default guess (quintic joint interpolation, or
   the rigid tip on the path; no deflection, zero costates), solve_bvp at ``coarse_tol``,
   after a probe at 10 coarse_tol on a third of the nodes, so that a seed going nowhere fails
   cheaply. If that fails, homotopy in the weights: solve with the large weights capped at
   100 w_tau, then walk them geometrically to their targets, each step warm-started from the
   last, halving the step on failure.
3. **Limits.** With a torque or speed limit, steps 1-2 solve the problem without them, and a
   continuation walks the limits down from the unconstrained peaks, then sharpens them (the
   saturation's smoothing to zero, the speed barrier's weight down); see
   :func:`_limit_continuation`.
4. **Refinement.** From the coarse solution, solve again at ``tol`` in variables scaled by each
   component's size (:func:`pinflex.pmp.rate_scale`), which holds every component to the same
   relative accuracy, on meshes predicted from the previous solve's residuals (:func:`_refine`),
   so that solve_bvp does not have to find them by repeated halving. Solves from a close
   guess (a direct seed, a coarser solve) evaluate the Jacobian at every 4th node only and
   interpolate between (an inexact Newton method: the residuals that decide convergence are
   the true ones).

A solve that does not converge returns a :class:`Solution` with ``converged = False`` and the
diagnostics (solve_bvp's message, the largest residual and where, the continuation step reached),
and warns with :class:`pinflex.ConvergenceWarning`.
"""

from __future__ import annotations

import multiprocessing
import time
import warnings
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace

import numpy as np

from .collocation import DirectSolution, solve_direct
from .errors import ConvergenceWarning, InputError
from .pmp import BVPResult, default_workers, rate_scale, solve_canonical
from .problems import PointToPoint, Weights
from .solution import Solution

__all__ = ["solve"]

Progress = Callable[[str], None]


def solve(problem: PointToPoint, tol: float = 1e-6, branches: bool = True,
          coarse_tol: float = 1e-2, max_nodes: int = 50000, coarse_max_nodes: int = 1000,
          workers: int | None = None, progress: Progress | None = None,
          guess: Solution | DirectSolution | None = None, fallback: bool = True,
          seed: str | None = None) -> Solution:
    """Solve ``problem`` by Pontryagin's principle; see the module docstring for the strategy.

    ``guess``, a solution of a neighbouring problem (other weights, say) on the same arm, or a
    :class:`~pinflex.collocation.DirectSolution` of this one, warm-starts the coarse stage
    instead of the default guesses: its states, costates (for a direct solution, estimated
    from its multipliers) and multipliers at the same fraction of the duration. If that coarse
    solve fails, the default guesses are tried as usual (the diagnostics say so).

    ``seed``: how a cold start is seeded, by default the problem's ``default_seed``, "direct":
    direct solutions on 100 intervals at IPOPT tol 1e-6 from each branch's guess (from the
    problem's own guess only where the problem's ``direct_seed_branches`` is False, as for the
    constrained path problem, whose direct solves are dear), the warm start from the cheapest;
    Pontryagin's coarse solves from the branch guesses if none converges. ``"branches"``: those
    coarse solves straight away.

    ``fallback``: when the default guesses fail (no branch converges, or the continuation to
    the limits fails or stops short), solve the problem by direct collocation
    (:func:`pinflex.solve_direct`, limits as hard bounds) and start again from that solution.

    ``coarse_max_nodes`` bounds the coarse stage's mesh: a coarse solve that needs more is
    diverging, and giving up early is what keeps a failed branch or continuation step cheap.
    ``workers`` processes share the evaluations on large meshes (default: the CPUs available,
    at most 4; pass 1 inside a pool of your own).
    """
    if not isinstance(problem, PointToPoint):
        raise InputError(f"solve() takes a pinflex problem, got {type(problem).__name__}")
    if not (0.0 < tol < 1.0 and 0.0 < coarse_tol < 1.0):
        raise InputError(f"tolerances must lie in (0, 1), got tol={tol!r}, coarse_tol={coarse_tol!r}")
    if workers is None:
        workers = default_workers()
    if not (isinstance(workers, int) and workers >= 1):
        raise InputError(f"workers must be a positive integer, got {workers!r}")
    seed = problem.default_seed if seed is None else seed
    if seed not in ("branches", "direct"):
        raise InputError(f"seed must be 'branches' or 'direct', got {seed!r}")
    say = progress or (lambda message: None)
    start = time.perf_counter()
    limited = problem.torque_limit is not None or problem.speed_limit is not None
    base = problem.without_limits() if limited else problem
    trials, best, candidates = [], None, []
    nj = problem.arm.n_joints
    if isinstance(guess, DirectSolution) and limited:
        # a direct solution already holds the limits: start at them, not from the free problem
        rescued, info = _start_at_limits(problem, guess, coarse_tol, coarse_max_nodes, say)
        trials.append({"seed_branch": "direct warm start",
                       "branch": problem.branch_label(rescued[1].y[:nj, -1]),
                       "converged": rescued[1].success, **info})
        if rescued[1].success:
            return _finish(rescued[0], rescued[1], tol, coarse_tol, max_nodes, workers, say,
                           {"branches": trials, "tol": tol, "coarse_tol": coarse_tol}, start)
    elif guess is not None or seed == "direct":
        label = "warm start"
        if guess is None:
            guess, seeds = _direct_seed(base, branches and problem.direct_seed_branches,
                                        workers, say)
            trials.extend(seeds)
            label = f"direct collocation ({base.branch_label(guess.x[-1, :nj])})"
        usable = not isinstance(guess, DirectSolution) or guess.converged
        warm = _warm_start(base, guess, coarse_tol, coarse_max_nodes) if usable else None
        if warm is None:
            trials.append(_trial(label, base, False, None, None, guess.summary()))
        else:
            cost = _cost(base, warm) if warm.success else None
            trials.append(_trial(label, base, warm.success, cost, warm.y[:nj, -1],
                                 warm.describe()))
            say(f"{label}: " + (f"J = {cost:.6g}" if warm.success
                                else "failed; trying the default guesses"))
            if warm.success:
                best = (base, warm, cost)
    if best is None:
        # the seeds only when there is no warm start, or it failed
        candidates = base.branch_problems() if branches else [base]
        say(f"coarse solves (tol {coarse_tol:g}) from the guesses on branch"
            f"{'es' if len(candidates) > 1 else ''} "
            + ", ".join(candidate.branch_label() for candidate in candidates))
    coarse_results = _coarse_solves(candidates, coarse_tol, coarse_max_nodes, workers, say)
    for candidate, (result, steps) in zip(candidates, coarse_results):
        seed = candidate.branch_label()
        cost = _cost(candidate, result) if result.success else None
        final = result.y[:nj, -1]
        label = candidate.branch_label(final)
        trials.append(_trial(seed, candidate, result.success, cost, final, result.describe(),
                             steps))
        say(f"guess on branch {seed}: " + (f"J = {cost:.6g}, ends on branch {label} at "
                                            f"{np.round(final, 3).tolist()}"
                                            if result.success else "failed"))
        if result.success and (best is None or cost < best[2]):
            best = (candidate, result, cost)
    diagnostics = {"branches": trials, "tol": tol, "coarse_tol": coarse_tol}
    reason, failed = "", None
    if best is None:
        reason, failed = "no branch converged at the coarse tolerance", _failed_result(trials)
    else:
        candidate, coarse, _ = best
    if best is not None and limited:
        target = candidate.with_torque_limit(problem.torque_limit).with_speed_limit(
            problem.speed_limit)
        candidate, coarse, steps = _limit_continuation(target, coarse, coarse_tol,
                                                       coarse_max_nodes, say)
        diagnostics["limit_continuation"] = steps
        short = _limits_short_of(candidate, target) if coarse.success else ""
        if not coarse.success:
            reason, failed = "the continuation to the limits did not converge", coarse
        elif short:
            # the walk stopped before the limits asked for: a solution of a looser problem
            # must not pass for one of this one
            reason, failed = f"the continuation stopped short of the limits: {short}", coarse
    if reason and fallback:
        say(f"{reason}: falling back on direct collocation")
        rescued, info = _direct_rescue(problem, base, coarse_tol, coarse_max_nodes, say)
        diagnostics["direct_fallback"] = {"reason": reason, **info}
        if rescued is not None:
            candidate, coarse = rescued
            reason = ""
    if reason:
        diagnostics["seconds"] = time.perf_counter() - start
        return _failure(candidate if best is not None else base, failed, diagnostics, reason)
    return _finish(candidate, coarse, tol, coarse_tol, max_nodes, workers, say, diagnostics,
                   start)


def _finish(candidate: PointToPoint, coarse: BVPResult, tol: float, coarse_tol: float,
            max_nodes: int, workers: int, say: Progress, diagnostics: dict,
            start: float) -> Solution:
    """Refine a coarse solution to ``tol`` and wrap it (or the failure) in a Solution."""
    say(f"best: branch {candidate.branch_label(coarse.y[:candidate.arm.n_joints, -1])}; "
        f"refining to tol {tol:g}")
    fine, stages = _refine(candidate, coarse, tol, coarse_tol, max_nodes, workers, say)
    diagnostics["refinement"] = _stage(fine)
    diagnostics["refinement_stages"] = stages
    diagnostics["seconds"] = time.perf_counter() - start
    say(f"done in {diagnostics['seconds']:.1f} s: {fine.describe()}")
    if not fine.success:
        return _failure(candidate, fine, diagnostics, "the refinement to tol did not converge")
    return _solution(candidate, fine, True, diagnostics)


def _direct_rescue(problem: PointToPoint, base: PointToPoint, tol: float, max_nodes: int,
                   say: Progress) -> tuple[tuple[PointToPoint, BVPResult] | None, dict]:
    """Direct collocation of ``problem`` (its limits as bounds) on 100 intervals, then the
    coarse Pontryagin solve from it: ((problem solved, coarse result) or None, diagnostics)."""
    direct = _direct_solution(problem, 100, 1e-8)
    say(f"  {direct.summary()}")
    info = {"direct": direct.summary()}
    if not direct.converged:
        return None, info
    if base is problem:
        result = _warm_start(problem, direct, tol, max_nodes)
        info["result"] = result.describe()
        return ((problem, result) if result.success else None), info
    rescued, more = _start_at_limits(problem, direct, tol, max_nodes, say)
    info.update(more)
    return (rescued if rescued[1].success else None), info


#: The direct seeds' intervals: on 50 the constrained path problem's seed lands in dearer
#: optima (case 6: J = 0.01303 instead of 0.008017).
SEED_INTERVALS = 100
#: A seed that IPOPT has not solved in this many iterations is given up (the paper's cases take
#: a few tens at most).
SEED_ITERATIONS = 300


def _direct_seed(problem: PointToPoint, branches: bool, workers: int, say: Progress
                 ) -> tuple[DirectSolution, list[dict]]:
    """The cheapest direct solution (:data:`SEED_INTERVALS` intervals, IPOPT tol 1e-6, at most
    :data:`SEED_ITERATIONS` iterations) from the problem's guess and, with ``branches``, from
    each other branch's (side by side in ``workers`` processes); (that solution, one trial
    record per seed). With none converged, the first is returned (and solve falls back on the
    branch seeds' Pontryagin solves)."""
    candidates = problem.branch_problems() if branches else [problem]
    seeds = _in_processes(_direct_solution, [(c, SEED_INTERVALS, 1e-6, SEED_ITERATIONS)
                                             for c in candidates], workers)
    nj, trials = problem.arm.n_joints, []
    for candidate, seed in zip(candidates, seeds):
        final = seed.x[-1, :nj]
        trials.append(_trial(f"direct from {candidate.branch_label()}", problem, seed.converged,
                             seed.cost if seed.converged else None, final, seed.summary()))
        say(f"seed from branch {candidate.branch_label()}: {seed.summary()}, ends on "
            f"{problem.branch_label(final)}")
    converged = [seed for seed in seeds if seed.converged]
    return (min(converged, key=lambda seed: seed.cost) if converged else seeds[0]), trials


def _trial(seed_branch: str, problem: PointToPoint, converged: bool, cost: float | None,
           final: np.ndarray | None, result: str, continuation: list[dict] | None = None
           ) -> dict:
    """One seed's record in ``diagnostics["branches"]``: where it started, the branch of its
    final joint angles ``final`` (none when it was not solved), its outcome."""
    record = {"seed_branch": seed_branch,
              "branch": "" if final is None else problem.branch_label(final),
              "converged": converged, "cost": cost}
    if final is not None:
        record["final_joint_angles"] = final.tolist()
    record.update(continuation=continuation or [], result=result)
    return record


def _in_processes(function: Callable, arguments: list[tuple], workers: int) -> list:
    """[function(*a) for a in arguments], shared among ``workers`` processes forked from this
    one when there are several calls (serially where fork is unavailable)."""
    if workers <= 1 or len(arguments) <= 1 or "fork" not in multiprocessing.get_all_start_methods():
        return [function(*a) for a in arguments]
    context = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(min(workers, len(arguments)), context) as pool:
        futures = [pool.submit(function, *a) for a in arguments]
        return [future.result() for future in futures]


def _direct_solution(problem: PointToPoint, intervals: int, tol: float,
                     max_iterations: int = 3000) -> DirectSolution:
    """solve_direct, its ConvergenceWarning kept back: the caller reports the outcome."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        return solve_direct(problem, intervals, tol=tol, max_iterations=max_iterations)


def _start_at_limits(problem: PointToPoint, direct: DirectSolution, tol: float, max_nodes: int,
                     say: Progress) -> tuple[tuple[PointToPoint, BVPResult], dict]:
    """The limited problem from a direct solution that holds its limits: the sharpening walk
    of :func:`_limit_continuation` alone, from the smoothed saturation and the barrier's first
    weight at the limits themselves."""
    guess = _resampled(problem, direct)
    mu0 = 0.01 * abs(direct.cost) / problem.duration / problem.arm.n_joints
    candidate, result, steps = _limit_continuation(problem, guess, tol, max_nodes, say,
                                                   barrier=mu0, at_limits=True)
    short = _limits_short_of(candidate, problem) if result.success else ""
    info = {"limit_continuation": steps}
    if short:
        result = replace(result, success=False,
                         message=f"the continuation stopped short of the limits: {short}")
    info["result"] = result.describe()
    return (candidate, result), info


# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Guess:
    """A guess for solve_bvp: mesh t (m,), y (2 n_x, m) states and costates, parameters."""

    t: np.ndarray
    y: np.ndarray
    parameters: np.ndarray


def _warm_start(problem: PointToPoint, guess: Solution | DirectSolution, tol: float,
                max_nodes: int) -> BVPResult:
    """The coarse solve from a neighbouring problem's solution (:func:`_resampled`), or from a
    direct solution of this one: that is close already, so it is solved at once in variables
    scaled by its sizes (:func:`pinflex.pmp.rate_scale`), without the probe."""
    start = _resampled(problem, guess)
    if isinstance(guess, DirectSolution):
        return _solve_from_close(problem, start.t, start.y, start.parameters, tol, max_nodes,
                                 rate_scale(problem, start.t, start.y))
    return _probed_solve(problem, start.t, start.y, start.parameters, tol, max_nodes)


def _resampled(problem: PointToPoint, guess: Solution | DirectSolution) -> _Guess:
    """A solution's states, costates and multipliers on 201 instants at the same fractions of
    the duration."""
    if not isinstance(guess, Solution | DirectSolution):
        raise InputError("guess must be a pinflex.Solution or DirectSolution, got "
                         f"{type(guess).__name__}")
    if guess.x.shape[1] != problem.n_state or guess.parameters.size != problem.n_parameters:
        raise InputError(f"guess has {guess.x.shape[1]} states and {guess.parameters.size} "
                         f"multipliers; this problem needs {problem.n_state} and "
                         f"{problem.n_parameters}")
    fraction = guess.t / guess.t[-1]
    t = np.linspace(0.0, problem.duration, 201)
    y = np.array([np.interp(t / problem.duration, fraction, column)
                  for column in np.hstack([guess.x, guess.costate]).T])
    return _Guess(t, y, guess.parameters.copy())


def _coarse_solves(candidates: list[PointToPoint], tol: float, max_nodes: int, workers: int,
                   say: Progress) -> list[tuple[BVPResult, list[dict]]]:
    """:func:`_coarse_solve` for each candidate, shared among ``workers`` processes (each then
    reports only when it is done)."""
    shared = workers > 1 and len(candidates) > 1
    return _in_processes(_coarse_solve, [(candidate, tol, max_nodes, None if shared else say)
                                         for candidate in candidates], workers)


def _coarse_solve(problem: PointToPoint, tol: float, max_nodes: int,
                  say: Progress | None) -> tuple[BVPResult, list[dict]]:
    say = say or (lambda message: None)
    t, y, p = problem.initial_guess()
    direct = _probed_solve(problem, t, y, p, tol, max_nodes)
    steps = [{"weights": vars(problem.weights).copy(), "converged": direct.success}]
    if direct.success:
        return direct, steps
    target = problem.weights
    cap = 100.0 * target.w_tau
    easy = replace(target, **{name: min(value, cap) for name, value in vars(target).items()
                              if name != "w_tau"})
    if easy == target:
        return direct, steps
    say(f"  continuation from {_weights_text(easy)}")
    current = solve_canonical(problem.with_weights(easy), t, y, p, tol=tol, max_nodes=max_nodes)
    steps.append({"weights": vars(easy).copy(), "converged": current.success})
    if not current.success:
        return current, steps
    s, step = 0.0, 0.25
    while s < 1.0:
        trial = min(1.0, s + step)
        weights = _between(easy, target, trial)
        step_problem = problem.with_weights(weights)
        attempt = solve_canonical(step_problem, current.t, current.y, current.parameters,
                                  tol=tol, max_nodes=max_nodes,
                                  scale=rate_scale(step_problem, current.t, current.y))
        steps.append({"weights": vars(weights).copy(), "converged": attempt.success,
                      "homotopy": trial})
        if attempt.success:
            current, s, step = attempt, trial, min(1.0, 1.5 * step)
            say(f"  continuation {100 * s:.0f} %: {_weights_text(weights)}")
        else:
            step /= 2.0
            if step < 1.0 / 64.0:
                attempt.message += f" (continuation stopped at homotopy {s:.3f})"
                return attempt, steps
    return current, steps


def _probed_solve(problem: PointToPoint, t: np.ndarray, y: np.ndarray, p: np.ndarray,
                  tol: float, max_nodes: int) -> BVPResult:
    """solve_bvp at ``tol`` from a guess, after a probe at 10 tol on at most a third of the
    nodes: a guess that is going nowhere (the wrong branch, say) fails the probe cheaply
    instead of refining to max_nodes first, and one that is not starts the real solve close."""
    probe = solve_canonical(problem, t, y, p, tol=min(10.0 * tol, 0.5),
                            max_nodes=max(max_nodes // 3, 2 * t.size))
    if not probe.success:
        return probe
    return solve_canonical(problem, probe.t, probe.y, probe.parameters, tol=tol,
                           max_nodes=max_nodes)


_WIDTHS = (0.1, 0.03, 0.01, 0.003, 0.001, 0.0)      # torque saturation width / limit
_BARRIERS = (1.0, 0.3, 0.1, 0.03, 0.01, 0.003)      # speed barrier weight / its first value


def _limit_continuation(problem: PointToPoint, start: BVPResult | _Guess, tol: float,
                        max_nodes: int, say: Progress, barrier: float | None = None,
                        at_limits: bool = False
                        ) -> tuple[PointToPoint, BVPResult, list[dict]]:
    """From the unconstrained solution to the problem's limits, in two walks, each step
    warm-started and retried half-way on failure:

    1. the limits themselves, from just beyond the unconstrained peaks (torque, speed) down to
       their targets, geometrically, with a smoothed torque saturation 0.1 of the limit wide
       and the speed barrier at its first weight, 1 % of the mean cost rate per joint;
    2. the sharpening: the saturation's width down to 0 (the true saturation), the barrier's
       weight down to 0.3 % of its first value (the penalty beyond the speed limit stays at
       1e6 times the barrier's first weight).

    If the last steps fail, the last converged one stands (its torques and speeds are still
    within the limits) and the diagnostics say so.

    ``at_limits``: ``start`` (a guess from a direct solution, say) already holds the limits;
    only the sharpening walks, from the barrier weight ``barrier``."""
    torque_target, speed_target = problem.torque_limit, problem.speed_limit
    if at_limits:
        torque_start, speed_start, mu0 = torque_target, speed_target, barrier
    else:
        free = problem.without_limits()
        torque_peak, speed_peak = _peaks(free, start)
        torque_start = None if torque_target is None else np.maximum(torque_target,
                                                                     1.1 * torque_peak)
        speed_start = None if speed_target is None else np.maximum(speed_target,
                                                                   1.1 * speed_peak)
        mu0 = 0.01 * abs(_cost(free, start)) / problem.duration / problem.arm.n_joints

    def walk(a: np.ndarray | None, b: np.ndarray | None, s: float) -> np.ndarray | None:
        return None if a is None else np.exp((1.0 - s) * np.log(a) + s * np.log(b))

    def level(values: tuple[float, ...], k: float) -> float:
        low, high = int(np.floor(k)), int(np.ceil(k))
        a, b = values[low], values[high]
        if a > 0 and b > 0:
            return float(np.exp(np.log(a) + (k - low) * (np.log(b) - np.log(a))))
        return a + (k - low) * (b - a)

    def problem_at(s: float, k: float) -> PointToPoint:
        torque, speed = walk(torque_start, torque_target, s), walk(speed_start, speed_target, s)
        candidate = problem.with_torque_limit(
            torque, smoothing=0.0 if torque is None else level(_WIDTHS, k) * float(np.max(torque)))
        return candidate if speed is None else candidate.with_speed_limit(
            speed, barrier=mu0 * level(_BARRIERS, k), penalty=1e6 * mu0)

    path = [(0.0, 0.0), (1.0, 0.0)] + [(1.0, float(k)) for k in range(1, len(_WIDTHS))]
    if at_limits:
        path = path[1:]
    current, current_problem, steps, done, reached, attempt = start, None, [], 0, None, start
    while done < len(path):
        trial = problem_at(*path[done])
        attempt = solve_canonical(trial, current.t, current.y, current.parameters, tol=tol,
                                  max_nodes=max_nodes, scale=rate_scale(trial, current.t, current.y))
        steps.append({"walk": path[done][0], "sharpening": path[done][1],
                      "torque_limit": None if trial.torque_limit is None
                      else trial.torque_limit.tolist(), "torque_smoothing": trial.torque_smoothing,
                      "speed_limit": None if trial.speed_limit is None
                      else trial.speed_limit.tolist(), "speed_barrier": trial.speed_barrier,
                      "converged": attempt.success})
        if attempt.success:
            current, current_problem, reached = attempt, trial, path[done]
            done += 1
            say(f"  limits: walk {path[done - 1][0]:.2f}, sharpening {path[done - 1][1]:.2f} "
                "converged")
            continue
        if len(steps) > 40 or (reached is None and (done > 0 or at_limits)):
            break
        (s0, k0), (s1, k1) = reached or (0.0, 0.0), path[done]
        if abs(s1 - s0) < 1e-3 and abs(k1 - k0) < 1e-2:
            break
        path.insert(done, (0.5 * (s0 + s1), 0.5 * (k0 + k1)))
    if current_problem is None:
        return problem_at(*path[0]), attempt, steps
    return current_problem, current, steps


def _refine(problem: PointToPoint, coarse: BVPResult, tol: float, coarse_tol: float,
            max_nodes: int, workers: int, say: Progress) -> tuple[BVPResult, list[dict]]:
    """From the coarse solution to ``tol`` in variables scaled by each component's size.

    solve_bvp left to itself refines a mesh by halving the intervals that fail, one Newton
    solve per round: from 1e-2 to 1e-6 that is five rounds on ever larger meshes. Instead, the
    mesh that meets a tolerance is predicted from the last solve's residuals, which fall as
    h^3 (:func:`predicted_mesh`): first for an intermediate 0.1 coarse_tol, whose residuals
    are in the asymptotic regime, then for ``tol``; each solve then usually needs a single
    round. Both start from a close guess, so their Newton iterations make do with the
    Jacobian at every :data:`CLOSE_GUESS_JACOBIAN_STRIDE`-th node (see
    :class:`pinflex.pmp.CanonicalSystem`); one that fails so is repeated with the full one.
    """
    scale = rate_scale(problem, coarse.t, coarse.y)
    current, stages = coarse, []
    middle = 0.1 * coarse_tol
    if tol < middle:
        current = _refined_solve(problem, coarse, middle, max_nodes, scale, workers)
        stages.append(_stage(current))
        say(f"  refinement at tol {middle:g}: {current.describe()}")
        if not current.success:
            current = coarse
    fine = _refined_solve(problem, current, tol, max_nodes, scale, workers)
    stages.append(_stage(fine))
    return fine, stages


#: From a close guess (a direct solution, a coarser solve), solve_bvp's Newton iterations
#: evaluate the Jacobian at every 4th node only.
CLOSE_GUESS_JACOBIAN_STRIDE = 4


def _refined_solve(problem: PointToPoint, start: BVPResult, tol: float, max_nodes: int,
                   scale: np.ndarray, workers: int) -> BVPResult:
    """solve_bvp at ``tol`` from ``start`` on the mesh predicted from its residuals (on its
    own mesh where the prediction exceeds max_nodes)."""
    t = predicted_mesh(start.t, start.residuals, tol)
    t = t if t.size <= max_nodes else start.t
    return _solve_from_close(problem, t, start.interpolant(t), start.parameters, tol, max_nodes,
                             scale, workers)


def _solve_from_close(problem: PointToPoint, t: np.ndarray, y: np.ndarray, p: np.ndarray,
                      tol: float, max_nodes: int, scale: np.ndarray, workers: int = 1
                      ) -> BVPResult:
    """solve_bvp from a close guess with the strided Jacobian
    (:data:`CLOSE_GUESS_JACOBIAN_STRIDE`), and with the full one if that fails."""
    for stride in (CLOSE_GUESS_JACOBIAN_STRIDE, None):
        result = solve_canonical(problem, t, y, p, tol=tol, max_nodes=max_nodes, scale=scale,
                                 workers=workers, jacobian_stride=stride)
        if result.success:
            break
    return result


def predicted_mesh(t: np.ndarray, residuals: np.ndarray, tol: float, order: float = 3.0,
                   safety: float = 0.5) -> np.ndarray:
    """A mesh on which solve_bvp's residuals should fall below ``tol``: each interval of t
    (m,) with relative residual r_i (m - 1,) split evenly into ceil((r_i / (safety tol))^(1/
    order)) parts, the residual of its collocation falling as h^order."""
    parts = np.maximum(1, np.ceil((residuals / (safety * tol)) ** (1.0 / order))).astype(int)
    pieces = [np.linspace(a, b, k + 1)[:-1] for a, b, k in zip(t[:-1], t[1:], parts)]
    return np.concatenate([*pieces, t[-1:]])


def _limits_short_of(reached: PointToPoint, target: PointToPoint) -> str:
    """'' when ``reached`` holds ``target``'s torque and speed limits, else what it holds."""
    gaps = []
    for name in ("torque_limit", "speed_limit"):
        wanted, held = getattr(target, name), getattr(reached, name)
        if wanted is not None and (held is None or np.any(held > wanted * (1.0 + 1e-9))):
            gaps.append(f"{name} {np.round(held, 4).tolist()} instead of "
                        f"{np.round(wanted, 4).tolist()}")
    return "; ".join(gaps)


def _peaks(problem: PointToPoint, result: BVPResult) -> tuple[np.ndarray, np.ndarray]:
    """Peak |tau_i| and |dtheta_i| along a BVP solution."""
    nx, nj, nq = problem.n_state, problem.arm.n_joints, problem.arm.nq
    x, costate = result.y[:nx].T, result.y[nx:].T
    u, *_ = problem.canonical(x, costate, result.t)
    _, tau = problem.arm.acceleration_control_batch(x, u)
    return np.max(np.abs(tau), axis=0), np.max(np.abs(x[:, nq:nq + nj]), axis=0)


def _between(a: Weights, b: Weights, s: float) -> Weights:
    """Weights a^(1-s) b^s (geometric), or linear where one of the two is zero."""
    def mix(x: float, y: float) -> float:
        if x > 0.0 and y > 0.0:
            return float(np.exp((1.0 - s) * np.log(x) + s * np.log(y)))
        return (1.0 - s) * x + s * y

    return replace(a, **{name: mix(value, getattr(b, name)) for name, value in vars(a).items()})


def _weights_text(weights: Weights) -> str:
    return ", ".join(f"{name}={value:.4g}" for name, value in vars(weights).items())


def _cost(problem: PointToPoint, result: BVPResult) -> float:
    t = np.linspace(0.0, problem.duration, 1201)
    y = result.interpolant(t)
    nx = problem.n_state
    _, _, _, running = problem.canonical(y[:nx].T, y[nx:].T, t)
    return float(np.trapezoid(running, t))


def _stage(result: BVPResult) -> dict:
    counts = result.counts
    return {"success": result.success, "message": result.message, "niter": result.niter,
            "n_nodes": result.n_nodes, "max_residual": result.max_residual,
            "max_residual_time": result.max_residual_time, "bc_residual": result.bc_residual,
            "seconds": result.seconds, "rhs_calls": counts.rhs, "rhs_nodes": counts.rhs_nodes,
            "jacobian_calls": counts.jacobian, "jacobian_nodes": counts.jacobian_nodes,
            "seconds_rhs": counts.seconds_rhs, "seconds_jacobian": counts.seconds_jacobian,
            "summary": result.describe()}


def _sample_times(problem: PointToPoint, mesh: np.ndarray) -> np.ndarray:
    """The mesh joined with a uniform grid, without the near-duplicates that the union of two
    grids holds (they would wreck Simpson's weights)."""
    times = np.union1d(mesh, np.linspace(0.0, problem.duration, 601))
    keep = np.concatenate([[True], np.diff(times) > 1e-9 * problem.duration])
    keep[-1] = True
    times = times[keep]
    if times.size > 2 and times[-1] - times[-2] <= 1e-9 * problem.duration:
        times = np.delete(times, -2)
    return times


def _solution(problem: PointToPoint, result: BVPResult, converged: bool,
              diagnostics: dict) -> Solution:
    t = _sample_times(problem, result.t)
    y = result.interpolant(t)
    nx = problem.n_state
    return Solution(problem, t, y[:nx].T.copy(), y[nx:].T.copy(), result.parameters,
                    converged=converged, branch=problem.branch_label(y[:problem.arm.n_joints, -1]),
                    diagnostics=diagnostics)


def _failed_result(trials: list[dict]) -> str:
    return "; ".join(f"branch {trial['branch']}: {trial['result']}" for trial in trials)


def _failure(problem: PointToPoint, result: BVPResult | str, diagnostics: dict,
             reason: str) -> Solution:
    detail = result if isinstance(result, str) else result.describe()
    diagnostics["failure"] = f"{reason}: {detail}"
    warnings.warn(f"pinflex.solve did not converge: {reason}: {detail}", ConvergenceWarning,
                  stacklevel=3)
    if isinstance(result, str):
        t, y, p = problem.initial_guess()
        nx = problem.n_state
        return Solution(problem, t, y[:nx].T.copy(), y[nx:].T.copy(), p, converged=False,
                        branch=problem.branch_label(), diagnostics=diagnostics)
    return _solution(problem, result, False, diagnostics)
