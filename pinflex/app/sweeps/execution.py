"""The task of a sweep, run in a worker: one chain of points solved in order, each warm-started
from the previous converged one; and this machine's own process pool for it."""

from __future__ import annotations

import contextlib
import copy
import multiprocessing
import time
import traceback
import warnings
from concurrent.futures import Executor, ProcessPoolExecutor
from pathlib import Path

from ...errors import ConvergenceWarning, PinflexError
from ...methods.pool import worker_pool
from ...ocp.problem import Problem
from ...results.solution import Solution, load_solution, npz_path
from .files import DAMAGED, RECORDS, _append, _point_path
from .grid import _with_weights
from .records import _failure, _record, point_metrics

_ADOPTED: Problem | None = None


def _adopt(problem: Problem) -> None:
    """A forked worker's problem, inherited rather than pickled."""
    global _ADOPTED
    _ADOPTED = problem


def _own_pool(workers: int, problem: Problem) -> tuple[Executor, Problem | None]:
    """This machine's process pool: forked workers that hold the problem (then each task
    names none), or spawned ones that receive it with each task."""
    if "fork" in multiprocessing.get_all_start_methods():
        return worker_pool(workers, initializer=_adopt, initargs=(problem,)), None
    return ProcessPoolExecutor(workers), problem


def _solve_chain(problem: Problem | None, chain: list[tuple[int, dict]], tol: float,
                 branches: bool, out: str | None, guess_index: int | None,
                 chain_number: int) -> list[dict]:
    """Solve a chain's points in order, each warm-started from the previous converged one;
    under ``out``, save each solution and append its record to ``sweep.jsonl`` as soon as it is
    solved (so that an interruption loses no finished point). Returns the records. ``problem``
    None: the one the worker adopted."""
    # a copy of its own: an arm's default buffers must not be shared between threads
    problem = copy.deepcopy(_ADOPTED if problem is None else problem)
    guess = _saved_guess(out, guess_index)
    records = []
    for index, weights in chain:
        record, solution = _solve_one(problem, index, weights, tol, branches, out, guess)
        record["chain"] = chain_number
        if record["status"] == "converged":
            guess = solution
        if out is not None:
            # a full disk loses only the line: the saved solution is recovered on resume,
            # and a point with neither is solved again
            with contextlib.suppress(OSError):
                _append(Path(out) / RECORDS, record)
        records.append(record)
    return records


def _solve_one(problem: Problem, index: int, weights: dict, tol: float, branches: bool,
               out: str | None, guess: Solution | None) -> tuple[dict, Solution | None]:
    """One point solved (and saved under ``out``): its record and solution (None if the solve
    raised). A solution that cannot be written (a full disk, say) makes a failed point whose
    reason is the system's, and whose record names the file it lacks: a resume solves it
    again."""
    start = time.perf_counter()
    saved, solution = None, None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)  # recorded below
            solution = _solve_point(_with_weights(problem, weights), tol, branches, guess)
        metrics = point_metrics(solution)
        status, reason = (("converged", None) if solution.converged
                          else ("failed", _failure(solution)))
        if out is not None:
            path = _point_path(out, index)
            saved = str(path.relative_to(out))
            try:
                solution.save(path)
            except OSError as exc:
                status, reason = "failed", f"cannot write {path}: {exc.strerror or exc}"
                _discard(path)
    except Exception as exc:  # recorded; the chain goes on
        status, metrics, reason = "failed", {}, _raised(exc)
    record = _record(index, weights, status, reason, metrics, time.perf_counter() - start, -1,
                     guess is not None, saved)
    return record, solution


def _discard(path: Path) -> None:
    """Whatever of a point's pair a failed save left, removed (best effort, the disk may be
    full or gone): the resume then finds no solution and solves the point again."""
    npz = npz_path(path)
    for file in (npz, npz.with_suffix(".json")):
        with contextlib.suppress(OSError):
            file.unlink(missing_ok=True)


def _saved_guess(out: str | None, guess_index: int | None) -> Solution | None:
    """The solution saved under ``out`` for point ``guess_index``, the warm start of a chain
    resumed part-way; None without one, or if it cannot be read."""
    if guess_index is None or out is None:
        return None
    try:
        return load_solution(_point_path(out, guess_index))
    except DAMAGED:
        return None


def _raised(exc: Exception) -> str:
    """The reason of a point whose solve raised ``exc`` (called while it is handled): its type
    and message, and for an error that is not pinflex's the end of its traceback."""
    reason = f"{type(exc).__name__}: {exc}"
    if not isinstance(exc, PinflexError):
        reason += " | " + " ".join(traceback.format_exc(limit=-2).split())
    return reason


def _solve_point(problem: Problem, tol: float, branches: bool,
                 guess: Solution | None) -> Solution:
    """One point: :func:`pinflex.solve` with one worker (the tests replace it to inject
    failures)."""
    from ...solvers import solve

    return solve(problem, tol=tol, branches=branches, workers=1, guess=guess)
