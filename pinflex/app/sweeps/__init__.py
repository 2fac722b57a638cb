"""Weight sweeps: one problem solved for many weight sets, its trade-offs and Pareto set.

:func:`sweep` solves ``problem.with_weights(w)`` for each weight set ``w`` of a list or of a
grid, on any :class:`concurrent.futures.Executor` (a process pool on this machine by default;
``dask.distributed``'s ``client.get_executor()`` for a cluster), and returns a
:class:`SweepResult`: per weight set the measures (peak deflection, torque energy, peak speed
and torque, J, limit violations, converged), the non-dominated (Pareto) set over chosen
objectives, a table and a trade-off plot.

Design:

- **Chains and warm starts.** Neighbouring weight sets have neighbouring optima. The points are
  split into *chains* of neighbours: the rows of a grid along its last axis, or for a list, a
  nearest-neighbour tour in log-weight space cut into pieces of at most ``chain_length``. One
  task solves one chain in order, each point warm-started from the previous converged one
  (``solve(..., guess=previous)``); the first point of a chain starts from the default guesses.
  Chains run in parallel; each solve uses ``workers=1`` so that pools do not nest.
- **What travels.** A task receives the problem itself (it holds no evaluation buffers, so it
  pickles; on this machine's own pool the workers are forked with it, so even a problem with a
  user's callable path travels) and the chain's weights as dicts, and returns plain records. A
  solution saved under ``out`` names its arm by the URDF's path, so a cluster's workers need that
  file at the same path.
- **Files** (when ``out`` is given): ``sweep.json`` (the problem, the tolerance, the weight
  sets), ``sweep.jsonl`` (one JSON record per finished point, appended by the worker as the
  point finishes, one write and on the disk before the next point starts) and
  ``points/point-<index>.npz/.json`` (each solution, :meth:`Solution.save`, written atomically by
  the worker as soon as the point is solved: the workers must see ``out``, as on one machine or
  a shared file system), and ``sweep.lock`` (:mod:`.lock`: one sweep at a time in a folder, a
  second one refused with an :class:`InputError` naming the holder's pid). On resume, a point
  with a record in ``sweep.jsonl``, or a saved solution from a chain that was interrupted before
  it returned, is not solved again, unless its files are damaged (truncated, garbled, one of the
  pair missing or not the other's: then it is solved again, and warm-starts nothing); a chain
  resumed part-way warm-starts from its last saved solution.
- **Interruptions.** Ctrl-C stops this machine's pool at once (its workers are killed: IPOPT in
  a worker does not see the signal), and a killed sweep's workers die with it
  (:mod:`pinflex.methods.pool`); what was finished is kept.
- **Names.** ``pinflex.sweep`` is the function, this package ``pinflex.app.sweeps``:
  ``from pinflex.app.sweeps import pareto_front, load_sweep``.
- **Failures.** A point that does not converge or raises is recorded with ``status`` "failed"
  and its ``reason``; the sweep goes on, and the chain's next point warm-starts from the last
  converged one. A solution that cannot be written (a full disk) fails its point with the
  system's reason, and its record names the file it lacks, so that a resume solves it again.

The package, one concept a module (none imports the package itself):

- :mod:`.grid`: the weight sets and their chains (:func:`weight_points`);
- :mod:`.records`: the measures of one point (:data:`OBJECTIVES`, :func:`point_metrics`) and its
  record;
- :mod:`.files`: the manifest, ``sweep.jsonl``, the saved solutions, resume and recovery;
- :mod:`.lock`: one sweep at a time in a folder;
- :mod:`.execution`: one chain solved in a worker, and this machine's pool;
- :mod:`.pareto`: the Pareto set (:func:`pareto_front`);
- :mod:`.result`: :class:`SweepResult` and :func:`load_sweep`;
- here: :func:`sweep`, which composes them.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from contextlib import contextmanager
from pathlib import Path

from ...errors import InputError
from ...io.atomic import write_json
from ...io.serialisation import problem_to_dict
from ...methods.pontryagin import default_workers
from ...methods.pool import stop_pool
from ...model.checks import callable_or_none, count, fraction
from ...ocp.problem import Problem
from .execution import _own_pool, _solve_chain
from .execution import _solve_point as _solve_point
from .files import FORMAT_VERSION as FORMAT_VERSION
from .files import MANIFEST as MANIFEST
from .files import POINTS as POINTS
from .files import RECORDS, _append, _prepare, _read_records, _saved_since
from .grid import _key, chains_of, weight_points
from .lock import folder_lock
from .pareto import _pareto, pareto_front
from .records import DEFAULT_OBJECTIVES, OBJECTIVES, _record
from .records import point_metrics as point_metrics
from .result import SweepResult, load_sweep

__all__ = ["DEFAULT_OBJECTIVES", "OBJECTIVES", "SweepResult", "load_sweep", "pareto_front", "sweep"]

Progress = Callable[[str], None]

POLL = 1.0  # s between looks at the saved solutions, for the progress

#: A chain to solve: its points (index, weights), the point whose saved solution warm-starts it
#: (or None) and its number.
Task = tuple[list[tuple[int, dict]], int | None, int]


def sweep(problem: Problem, weights: Sequence | Mapping[str, Sequence[float]],
          out: str | Path | None = None, executor: Executor | None = None, tol: float = 1e-6,
          resume: bool = True, progress: Progress | None = None,
          objectives: Sequence[str] = DEFAULT_OBJECTIVES, branches: bool = True,
          chain_length: int = 5, max_workers: int | None = None) -> SweepResult:
    """Solve ``problem`` for each weight set and gather the measures and the Pareto set.

    Parameters
    ----------
    problem : Problem (point to point or a path problem)
        Its weights are replaced by each weight set in turn; everything else is kept.
    weights : list of Weights / PathWeights, or dict
        A list of weight sets of the problem's kind, or a grid: a dict of weight name to the
        list of its values (the names missing keep the problem's value), e.g.
        ``{"w_phi": [1, 10, 100], "w_v": [1, 10]}``; points in ``itertools.product`` order
        (the last name fastest), chains along the last name.
    out : folder, optional
        Where to write ``sweep.json``, ``sweep.jsonl`` and ``points/`` (see the package
        docstring); without it nothing is written and nothing can resume.
    executor : concurrent.futures.Executor, optional
        Runs the chains; default a process pool of ``max_workers`` (default the CPUs available,
        at most 4, and no more than there are chains), shut down at the end. A given executor
        is left running. Each task solves with ``workers=1``.
    tol : solve_bvp tolerance of each final solve.
    resume : bool
        With ``out``, skip the points already finished there (same problem and tolerance,
        else :class:`InputError`); ``False`` starts afresh (the files are replaced).
    progress : callable(str), optional
        Called with "k/n done, m failed, t s elapsed" as chains finish.
    objectives : the measures of the Pareto set (keys of :data:`OBJECTIVES`), all minimised.
    branches : passed to :func:`pinflex.solve` (one guess per elbow branch at a cold start).
    chain_length : a list's chains' longest (a grid's chains are its rows).
    """
    objectives = _checked(problem, tol, objectives, chain_length, out, executor, progress,
                          max_workers)
    points, chains = weight_points(problem, weights, chain_length)
    # the manifest that a resume checks against: only a problem with a file description
    description = problem_to_dict(problem) if out is not None else {"kind": problem.kind}
    start = time.perf_counter()
    say = progress or (lambda message: None)
    out_path = None if out is None else Path(out)
    with contextlib.nullcontext() if out_path is None else folder_lock(out_path):
        records = _done_before(out_path, description, points, tol, resume, say)
        tasks = _tasks(points, chains, records)
        with _executing(executor, len(tasks), max_workers, problem) as (running, shipped):
            futures = _submit(running, shipped, tasks, tol, branches, out_path)
            _gather(futures, records, points, out_path, say, start)
        return _finish(records, len(points), objectives, out_path, start, description)


def _checked(problem: Problem, tol: float, objectives: Sequence[str], chain_length: int,
             out: object, executor: object, progress: object, max_workers: object
             ) -> tuple[str, ...]:
    """The arguments of :func:`sweep` checked (:class:`InputError` naming the one at fault);
    the objectives as a tuple."""
    if not isinstance(problem, Problem):
        raise InputError(f"sweep() takes a pinflex problem, got {type(problem).__name__}")
    fraction(tol, "tol")
    objectives = (objectives,) if isinstance(objectives, str) else tuple(objectives)
    unknown = [name for name in objectives if name not in OBJECTIVES]
    if unknown or not objectives:
        raise InputError(f"unknown objectives {unknown}; expected some of {sorted(OBJECTIVES)}")
    count(chain_length, "chain_length")
    if out is not None and (not isinstance(out, str | os.PathLike) or not str(out)):
        raise InputError(f"out must be a folder's path or None, got {out!r}")
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise InputError("executor must be a concurrent.futures.Executor (something with "
                         f"submit), got {type(executor).__name__}")
    callable_or_none(progress, "progress", "(message: str) -> None")
    if max_workers is not None:
        count(max_workers, "max_workers")
    return objectives


def _failures(records: dict[int, dict]) -> int:
    return sum(r["status"] != "converged" for r in records.values())


def _done_before(out: Path | None, description: dict, points: list[dict], tol: float,
                 resume: bool, say: Progress) -> dict[int, dict]:
    """The records of the points finished in ``out`` before (none without it), said."""
    if out is None:
        return {}
    done = _prepare(out, description, points, tol, resume)
    if done:
        say(f"resuming: {len(done)}/{len(points)} points done before ({_failures(done)} failed)")
    return done


def _tasks(points: list[dict], chains: list[list[int]], done: dict[int, dict]) -> list[Task]:
    """The chains' points still to solve, each chain's warm start and number."""
    tasks = []
    for chain in chains:
        remaining = [i for i in chain if i not in done]
        if not remaining:
            continue
        # the last finished point before the first one to do warm-starts the chain's rest
        before = chain[:chain.index(remaining[0])]
        guess = next((i for i in reversed(before) if done[i]["status"] == "converged"
                      and done[i].get("solution")), None)
        tasks.append(([(i, points[i]) for i in remaining], guess, chains_of(chains, remaining[0])))
    return tasks


@contextmanager
def _executing(executor: Executor | None, n_tasks: int, max_workers: int | None,
               problem: Problem) -> Iterator[tuple[Executor | None, Problem | None]]:
    """The executor that runs the tasks and the problem each task receives. A given one (or
    none, with nothing to do) is left as it is; else this machine's pool, shut down at the end,
    or stopped at once if interrupted (Ctrl-C) or broken: its workers are killed (IPOPT in a
    worker does not see Ctrl-C), and what they saved is recovered on resume."""
    if executor is not None or not n_tasks:
        yield executor, problem
        return
    workers = max(1, min(max_workers or default_workers(), n_tasks))
    pool, shipped = _own_pool(workers, problem)
    try:
        yield pool, shipped
    except BaseException:
        stop_pool(pool)
        raise
    pool.shutdown(wait=True)


def _submit(executor: Executor | None, problem: Problem | None, tasks: list[Task], tol: float,
            branches: bool, out: Path | None) -> dict[Future, list[int]]:
    """Each task submitted: its future and the indices of its points."""
    futures: dict[Future, list[int]] = {}
    for chain, guess, number in tasks:
        future = executor.submit(_solve_chain, problem, chain, tol, branches,
                                 None if out is None else str(out), guess, number)
        futures[future] = [i for i, _ in chain]
    return futures


def _gather(futures: dict[Future, list[int]], records: dict[int, dict], points: list[dict],
            out: Path | None, say: Progress, start: float) -> None:
    """Wait for the chains, taking the records of each as it returns into ``records`` (the
    workers have appended them to ``sweep.jsonl`` point by point), and say the progress when it
    changes."""
    pending, reported = set(futures), len(records)
    while pending:
        finished, pending = wait(pending, timeout=POLL, return_when=FIRST_COMPLETED)
        for future in finished:
            for record in _returned(future, futures[future], points, out):
                records[record["index"]] = record
        # between chains' returns, the solutions the workers have saved tell the progress
        count = len(records) + (0 if out is None else _saved_since(out, records, pending, futures))
        if finished or count != reported:
            say(f"{count}/{len(points)} done, {_failures(records)} failed, "
                f"{time.perf_counter() - start:.1f} s elapsed")
            reported = count


def _returned(future: Future, indices: list[int], points: list[dict],
              out: Path | None) -> list[dict]:
    """The records of a finished task; if the task itself died (a worker lost, say), those
    of its points that it recorded in ``sweep.jsonl`` before, and each other one failed (and
    so recorded)."""
    try:
        return future.result()
    except Exception as exc:
        reason = f"the task failed: {type(exc).__name__}: {exc}"
    written = {} if out is None else _read_records(out / RECORDS)
    records = []
    for i in indices:
        record = written.get(_key(points[i]))
        if record is None:
            record = _record(i, points[i], "failed", reason, {}, 0.0, -1, False, None)
            if out is not None:
                with contextlib.suppress(OSError):  # a full disk: solved again on resume
                    _append(out / RECORDS, record)
        records.append(dict(record, index=i))
    return records


def _finish(records: dict[int, dict], n: int, objectives: tuple[str, ...], out: Path | None,
            start: float, description: dict) -> SweepResult:
    """The result, its records in index order, and its Pareto set written to
    ``pareto.json`` under ``out``."""
    ordered = [records[i] for i in range(n)]
    result = SweepResult(ordered, objectives, _pareto(ordered, objectives), out,
                         time.perf_counter() - start, description.get("kind", "point_to_point"))
    if out is not None:
        write_json(out / "pareto.json", {"objectives": list(objectives), "pareto": result.pareto})
    return result
