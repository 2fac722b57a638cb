"""Continuation: from an easier relaxation of a problem to the problem's own, step by step,
each step a new transcription of the same problem (a
:class:`~pinflex.methods.pontryagin.Relaxation`), warm-started from the last and retried
half-way on failure (Allgower and Georg, *Introduction to Numerical Continuation Methods*,
chapter 1, for the natural-parameter walk).

- :func:`weight_continuation`: large weights capped at 100 w_tau first, then walked
  geometrically to their targets;
- :func:`limit_continuation`: the torque, speed and joint limits from just beyond the
  unconstrained peaks down to their targets, then sharpened (the torque saturation's smoothing
  to zero, the barriers' weight down).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ..methods.pontryagin import BVPResult, Pontryagin, Relaxation, rate_scale, solve_canonical
from ..ocp.problem import Problem
from ..results.direct_solution import DirectSolution
from .bvp import Guess, cost, peaks, resampled

__all__ = ["limit_continuation", "start_at_limits", "weight_continuation"]

Progress = Callable[[str], None]


def weight_continuation(canonical: Pontryagin, t: np.ndarray, y: np.ndarray, p: np.ndarray,
                        tol: float, max_nodes: int, failed: BVPResult, steps: list[dict],
                        say: Progress) -> tuple[BVPResult, list[dict]]:
    """After the solve of ``canonical`` from the guess (t, y, p) ``failed``: from its weights
    capped at 100 w_tau (the torque terms' weight) to its own, each step a relaxation of the
    same problem, (the last result, ``steps`` with one record per step); ``failed`` itself where
    no weight is above the cap."""
    relaxation, costs = canonical.relaxation, canonical.problem.costs
    target = relaxation.weights
    torque_terms = {item.name for item in costs.items if item.term.torque_quadratic}
    cap = 100.0 * sum(target[name] for name in torque_terms)
    easy = {name: value if name in torque_terms else min(value, cap)
            for name, value in target.items()}
    if easy == target:
        return failed, steps
    say(f"  continuation from {_weights_text(easy)}")
    current = solve_canonical(canonical.relaxed(relaxation.with_weights(easy)), t, y, p,
                              tol=tol, max_nodes=max_nodes)
    steps.append({"weights": easy, "converged": current.success})
    if not current.success:
        return current, steps
    s, step = 0.0, 0.25
    while s < 1.0:
        trial = min(1.0, s + step)
        weights = _between(easy, target, trial)
        walked = canonical.relaxed(relaxation.with_weights(weights))
        attempt = solve_canonical(walked, current.t, current.y, current.parameters, tol=tol,
                                  max_nodes=max_nodes,
                                  scale=rate_scale(walked, current.t, current.y))
        steps.append({"weights": weights, "converged": attempt.success, "homotopy": trial})
        if attempt.success:
            current, s, step = attempt, trial, min(1.0, 1.5 * step)
            say(f"  continuation {100 * s:.0f} %: {_weights_text(weights)}")
        else:
            step /= 2.0
            if step < 1.0 / 64.0:
                attempt.message += f" (continuation stopped at homotopy {s:.3f})"
                return attempt, steps
    return current, steps


def _between(a: dict[str, float], b: dict[str, float], s: float) -> dict[str, float]:
    """Weights a^(1-s) b^s (geometric), or linear where one of the two is zero."""
    def mix(x: float, y: float) -> float:
        if x > 0.0 and y > 0.0:
            return float(np.exp((1.0 - s) * np.log(x) + s * np.log(y)))
        return (1.0 - s) * x + s * y

    return {name: mix(value, b[name]) for name, value in a.items()}


def _weights_text(weights: dict[str, float]) -> str:
    return ", ".join(f"{name}={value:.4g}" for name, value in weights.items())


WIDTHS = (0.1, 0.03, 0.01, 0.003, 0.001, 0.0)      # torque saturation width / limit
BARRIERS = (1.0, 0.3, 0.1, 0.03, 0.01, 0.003)      # speed barrier weight / its first value


def limit_continuation(canonical: Pontryagin, target: Relaxation, start: BVPResult | Guess,
                       tol: float, max_nodes: int, say: Progress, barrier: float | None = None,
                       at_limits: bool = False) -> tuple[Pontryagin, BVPResult, list[dict]]:
    """From the solution ``start`` of ``canonical`` (free of limits) to the limits of
    ``target``, in two walks of relaxations of the same problem, each step warm-started and
    retried half-way on failure:

    1. the limits themselves, from just beyond the unconstrained peaks (torque, speed, the joint
       angles' distance from the middle of their limits) down to their targets, geometrically,
       with a smoothed torque saturation 0.1 of the limit wide and the speed and joint barriers
       at their first weight, 1 % of the mean cost rate per joint;
    2. the sharpening: the saturation's width down to 0 (the true saturation), the barrier's
       weight down to 0.3 % of its first value (the penalty beyond the speed limit stays at
       1e6 times the barrier's first weight).

    If the last steps fail, the last converged one stands (its torques and speeds are still
    within the limits) and the diagnostics say so. Returns (the transcription reached, its
    result, a record per step).

    ``at_limits``: ``start`` (a guess from a direct solution, say) already holds the limits;
    only the sharpening walks, from the barrier weight ``barrier``."""
    walk = _Walk.of(canonical, target, start, barrier if at_limits else None)
    step_at = functools.partial(walk.step, canonical, target)
    path = [(0.0, 0.0), (1.0, 0.0)] + [(1.0, float(k)) for k in range(1, len(WIDTHS))]
    if at_limits:
        path = path[1:]
    current, reached_step, steps, done, reached, attempt = start, None, [], 0, None, start
    while done < len(path):
        trial = step_at(*path[done])
        attempt = solve_canonical(trial, current.t, current.y, current.parameters, tol=tol,
                                  max_nodes=max_nodes, scale=rate_scale(trial, current.t, current.y))
        steps.append(_step_record(path[done], trial.relaxation, attempt.success))
        if attempt.success:
            current, reached_step, reached = attempt, trial, path[done]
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
    if reached_step is None:
        return step_at(*path[0]), attempt, steps
    return reached_step, current, steps


@dataclass(frozen=True)
class _Walk:
    """Where the limits' walk starts (torque, speed (N,) and the joint limits' half range (N,),
    each None where absent) and the barriers' first weight mu0."""

    torque: np.ndarray | None
    speed: np.ndarray | None
    joints: np.ndarray | None
    mu0: float

    @classmethod
    def of(cls, canonical: Pontryagin, target: Relaxation, start: BVPResult | Guess,
           barrier: float | None) -> _Walk:
        """From the limits themselves with the barrier weight ``barrier`` (a start that holds
        them already), or else from just beyond ``start``'s peaks with mu0 1 % of its mean cost
        rate per joint."""
        if barrier is not None:
            return cls(target.torque_limit, target.speed_limit, target.joint_range, barrier)
        problem = canonical.problem
        torque_peak, speed_peak = peaks(canonical, start)

        def beyond(limit: np.ndarray | None, peak: np.ndarray) -> np.ndarray | None:
            return None if limit is None else np.maximum(limit, 1.1 * peak)

        joints = None if target.joints is None else np.max(np.abs(
            start.y[:problem.arm.n_joints].T - target.joints.centre), axis=0)
        mu0 = 0.01 * abs(cost(canonical, start)) / problem.duration / problem.arm.n_joints
        return cls(beyond(target.torque_limit, torque_peak),
                   beyond(target.speed_limit, speed_peak),
                   None if joints is None else beyond(target.joint_range, joints), mu0)

    def step(self, canonical: Pontryagin, target: Relaxation, s: float, k: float) -> Pontryagin:
        """The transcription at walk s (0: the start's levels, 1: the targets) and sharpening k
        (an index into :data:`WIDTHS` and :data:`BARRIERS`)."""
        torque = _geometric(self.torque, target.torque_limit, s)
        smoothing = 0.0 if torque is None else _level(WIDTHS, k) * float(np.max(torque))
        return canonical.relaxed(target.with_limits(
            torque, smoothing, _geometric(self.speed, target.speed_limit, s),
            self.mu0 * _level(BARRIERS, k), 1e6 * self.mu0,
            _geometric(self.joints, target.joint_range, s)))


def _geometric(a: np.ndarray | None, b: np.ndarray | None, s: float) -> np.ndarray | None:
    """a^(1-s) b^s, elementwise (b where b is infinite: a joint without limits); None where
    there is no limit."""
    if a is None:
        return None
    finite = np.isfinite(b)
    walked = np.array(b, dtype=float)
    walked[finite] = np.exp((1.0 - s) * np.log(a[finite]) + s * np.log(b[finite]))
    return walked


def _level(values: tuple[float, ...], k: float) -> float:
    """values at the fractional index k, geometrically between positive neighbours."""
    low, high = int(np.floor(k)), int(np.ceil(k))
    a, b = values[low], values[high]
    if a > 0 and b > 0:
        return float(np.exp(np.log(a) + (k - low) * (np.log(b) - np.log(a))))
    return a + (k - low) * (b - a)


def _step_record(position: tuple[float, float], relaxation: Relaxation, converged: bool) -> dict:
    """A limit-continuation step: where on the two walks, the limits and their treatment."""
    torque, speed, joints = relaxation.torque, relaxation.speed, relaxation.joints
    return {"walk": position[0], "sharpening": position[1],
            "joint_range": None if joints is None else joints.half_range.tolist(),
            "torque_limit": None if torque is None else torque.limit.tolist(),
            "torque_smoothing": 0.0 if torque is None else torque.smoothing,
            "speed_limit": None if speed is None else speed.limit.tolist(),
            "speed_barrier": None if speed is None else speed.barrier, "converged": converged}


def start_at_limits(problem: Problem, direct: DirectSolution, tol: float, max_nodes: int,
                    say: Progress) -> tuple[tuple[Pontryagin, BVPResult], dict]:
    """The problem from a direct solution that holds its limits: the sharpening walk of
    :func:`limit_continuation` alone, from the smoothed saturation and the barrier's first
    weight at the limits themselves (a joint limit engaged when reached, where the direct
    solution reaches it)."""
    guess = resampled(problem, direct)
    mu0 = 0.01 * abs(direct.cost) / problem.duration / problem.arm.n_joints
    target = Relaxation.of(problem, reached=direct.theta)
    reached, result, steps = limit_continuation(Pontryagin(problem, target.free()), target, guess,
                                                tol, max_nodes, say, barrier=mu0, at_limits=True)
    short = reached.relaxation.limits_short_of(target) if result.success else ""
    info = {"limit_continuation": steps}
    if short:
        result = replace(result, success=False,
                         message=f"the continuation stopped short of the limits: {short}")
    info["result"] = result.describe()
    return (reached, result), info
