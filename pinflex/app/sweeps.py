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
  sets), ``sweep.jsonl`` (one JSON record per finished point, appended as its chain returns,
  flushed) and ``points/point-<index>.npz/.json`` (each solution, :meth:`Solution.save`, written
  by the worker as soon as the point is solved: the workers must see ``out``, as on one machine
  or a shared file system). On resume, a point with a record in ``sweep.jsonl``, or a saved
  solution from a chain that was interrupted before it returned, is not solved again, and a
  chain resumed part-way warm-starts from its last saved solution.
- **Names.** ``pinflex.sweep`` is the function, this module ``pinflex.sweeps``:
  ``from pinflex.sweeps import pareto_front, load_sweep``.
- **Failures.** A point that does not converge or raises is recorded with ``status`` "failed"
  and its ``reason``; the sweep goes on, and the chain's next point warm-starts from the last
  converged one.
"""

from __future__ import annotations

import copy
import itertools
import json
import math
import multiprocessing
import os
import time
import traceback
import warnings
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.integrate import simpson

from ..errors import ConvergenceWarning, InputError, PinflexError
from ..io.serialisation import problem_to_dict
from ..methods.pontryagin import default_workers
from ..ocp.problem import Problem
from ..results.solution import Solution, json_value, load_solution

__all__ = ["DEFAULT_OBJECTIVES", "OBJECTIVES", "SweepResult", "load_sweep", "pareto_front", "sweep"]

Progress = Callable[[str], None]

#: The measures of a point that can be objectives (all minimised), with their units.
OBJECTIVES = {
    "peak_deflection_mm": "max |delta|, mm",
    "torque_energy": "int |tau|^2 dt, N^2 m^2 s",
    "peak_speed_rad_s": "max_i max |dtheta_i|, rad/s",
    "peak_torque_Nm": "max_i max |tau_i|, N m",
    "cost": "J",
    "torque_violation_Nm": "max_i excess of |tau_i| over the arm's limit, N m",
    "speed_violation_rad_s": "max_i excess of |dtheta_i| over the arm's limit, rad/s",
}
DEFAULT_OBJECTIVES = ("peak_deflection_mm", "torque_energy", "peak_speed_rad_s")
FORMAT_VERSION = 1
MANIFEST, RECORDS, POINTS = "sweep.json", "sweep.jsonl", "points"
POLL = 1.0  # s between looks at the saved solutions, for the progress


# ---------------------------------------------------------------------------------------------
# the result
# ---------------------------------------------------------------------------------------------


@dataclass
class SweepResult:
    """The outcome of :func:`sweep`.

    ``records``: one dict per weight set, in the order given (grid: last axis fastest), with
    ``index``, ``weights`` (dict), ``status`` ("converged" or "failed"), ``reason`` (None or
    why it failed), ``metrics`` (the :data:`OBJECTIVES` measures, plus ``converged``,
    ``violates_limits``, ``branch``; empty for a point that raised), ``seconds``, ``chain``,
    ``warm_start`` (whether it started from a neighbour's solution), ``solution`` (the saved
    file's path relative to ``out``, or None) and ``resumed`` (taken from an earlier run).
    ``pareto``: the indices of the converged points that no other converged point beats in
    every one of ``objectives`` (minimised).
    """

    records: list[dict]
    objectives: tuple[str, ...]
    pareto: list[int]
    out: Path | None = None
    seconds: float = 0.0
    problem_kind: str = "point_to_point"
    extra: dict = field(default_factory=dict)

    @property
    def failed(self) -> list[dict]:
        """The records of the points that did not converge or raised."""
        return [r for r in self.records if r["status"] != "converged"]

    @property
    def converged(self) -> bool:
        """Whether every point converged."""
        return not self.failed

    def values(self, name: str) -> np.ndarray:
        """One measure over the points (n,), NaN where it is missing (a point that raised)."""
        return np.array([r["metrics"].get(name, np.nan) if r["metrics"] else np.nan
                         for r in self.records], dtype=float)

    def table(self) -> str:
        """A plain-text table: weights, status, the measures; Pareto points marked *."""
        names = list(self.records[0]["weights"]) if self.records else []
        columns = ["cost", "peak_deflection_mm", "torque_energy", "peak_speed_rad_s",
                   "peak_torque_Nm", "torque_violation_Nm", "speed_violation_rad_s"]
        head = [" #", *[f"{n:>9s}" for n in names], "status   ", *[f"{c[:12]:>12s}" for c in columns]]
        lines = [" ".join(head)]
        pareto = set(self.pareto)
        for r in self.records:
            mark = "*" if r["index"] in pareto else " "
            row = [f"{r['index']:2d}{mark}", *[f"{r['weights'][n]:9.4g}" for n in names],
                   f"{r['status']:9s}"]
            row += [f"{r['metrics'].get(c, float('nan')):12.5g}" for c in columns]
            lines.append(" ".join(row))
        return "\n".join(lines)

    def plot(self, x: str | None = None, y: str | None = None, colour: str | None = None):
        """The trade-off of objective ``y`` against ``x`` (default: the first two objectives),
        coloured by ``colour`` (default: the third objective, if any), the Pareto set ringed
        and failed points marked x at their measures where they have any. A
        :class:`matplotlib.figure.Figure` (object API, no pyplot)."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        x = x or self.objectives[0]
        y = y or (self.objectives[1] if len(self.objectives) > 1 else "cost")
        if colour is None and len(self.objectives) > 2:
            colour = self.objectives[2]
        for name in (x, y, colour):
            if name is not None and name not in OBJECTIVES:
                raise InputError(f"sweep plot: unknown measure {name!r}; expected one of "
                                 f"{sorted(OBJECTIVES)}")
        figure = Figure(figsize=(6.4, 4.8), layout="constrained")
        FigureCanvasAgg(figure)
        ax = figure.add_subplot()
        ok = np.array([r["status"] == "converged" for r in self.records], dtype=bool)
        xs, ys = self.values(x), self.values(y)
        if ok.any():
            c = self.values(colour)[ok] if colour else None
            points = ax.scatter(xs[ok], ys[ok], c=c, cmap="viridis", s=30, zorder=2, gid="point")
            if colour:
                figure.colorbar(points, ax=ax, label=OBJECTIVES[colour])
        front = list(self.pareto)
        if ok.any():
            # the front of these two measures alone, as a line (the rings are all objectives')
            pair = np.where(ok[:, None], np.column_stack([xs, ys]), np.nan)
            order = sorted(np.flatnonzero(pareto_front(pair)), key=lambda i: xs[i])
            ax.step(xs[order], ys[order], where="post", color="0.4", linewidth=0.8, zorder=1,
                    label="front of these two", gid="pareto line")
        if front:
            ax.scatter(xs[front], ys[front], s=110, facecolors="none", edgecolors="crimson",
                       linewidths=1.4, zorder=3, label="Pareto set (" + ", ".join(
                           OBJECTIVES[name].split(",")[0] for name in self.objectives) + ")",
                       gid="pareto")
        bad = ~ok & np.isfinite(xs) & np.isfinite(ys)
        if bad.any():
            ax.scatter(xs[bad], ys[bad], marker="x", color="k", zorder=3, label="failed",
                       gid="failed")
        for r in self.records:
            i = r["index"]
            if np.isfinite(xs[i]) and np.isfinite(ys[i]):
                ax.annotate(str(i), (xs[i], ys[i]), textcoords="offset points", xytext=(4, 4),
                            fontsize=7, color="0.3")
        ax.set_xlabel(OBJECTIVES[x])
        ax.set_ylabel(OBJECTIVES[y])
        n_failed = len(self.failed)
        ax.set_title(f"weight sweep: {len(self.records)} points, {len(self.pareto)} Pareto, "
                     f"{n_failed} failed", fontsize=10)
        if ok.any() or bad.any():
            ax.legend(fontsize=8)
        ax.grid(True, linewidth=0.3)
        return figure

    def save_plot(self, path: str | Path, **kwargs) -> Path:
        """:meth:`plot` written to ``path`` (PNG)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        self.plot(**kwargs).savefig(path, dpi=120)
        return path

    def to_dict(self) -> dict:
        return {"objectives": list(self.objectives), "pareto": self.pareto,
                "seconds": self.seconds, "records": self.records}


def pareto_front(values: np.ndarray) -> np.ndarray:
    """Which rows of ``values`` (n, k) are non-dominated, all k objectives minimised: row i is
    dominated if some row is <= in every objective and < in one. Rows with a NaN are never in
    the front (and dominate nothing). Returns a boolean mask (n,); equal rows are all kept."""
    values = np.asarray(values, dtype=float)
    if values.ndim != 2:
        raise InputError(f"pareto_front takes an (n, k) array, got shape {values.shape}")
    finite = np.all(np.isfinite(values), axis=1)
    front = finite.copy()
    for i in np.flatnonzero(finite):
        others = values[finite]
        dominated = np.any(np.all(others <= values[i], axis=1) & np.any(others < values[i], axis=1))
        front[i] = not dominated
    return front


# ---------------------------------------------------------------------------------------------
# the sweep
# ---------------------------------------------------------------------------------------------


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
        Where to write ``sweep.json``, ``sweep.jsonl`` and ``points/`` (see the module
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
    if not isinstance(problem, Problem):
        raise InputError(f"sweep() takes a pinflex problem, got {type(problem).__name__}")
    if not (isinstance(tol, int | float) and 0.0 < tol < 1.0):
        raise InputError(f"tol must lie in (0, 1), got {tol!r}")
    objectives = tuple(objectives)
    unknown = [name for name in objectives if name not in OBJECTIVES]
    if unknown or not objectives:
        raise InputError(f"unknown objectives {unknown}; expected some of {sorted(OBJECTIVES)}")
    if not (isinstance(chain_length, int) and chain_length >= 1):
        raise InputError(f"chain_length must be a positive integer, got {chain_length!r}")
    points, chains = weight_points(problem, weights, chain_length)
    # the manifest that a resume checks against: only a problem with a file description
    description = problem_to_dict(problem) if out is not None else {"kind": problem.kind}
    start = time.perf_counter()
    say = progress or (lambda message: None)
    out_path = None if out is None else Path(out)
    done: dict[int, dict] = {}
    if out_path is not None:
        done = _prepare(out_path, description, points, tol, resume)
    n = len(points)
    records: dict[int, dict] = dict(done)
    failed = sum(r["status"] != "converged" for r in records.values())
    if done:
        say(f"resuming: {len(done)}/{n} points done before ({failed} failed)")
    todo = [[i for i in chain if i not in done] for chain in chains]
    tasks = []
    for chain, remaining in zip(chains, todo):
        if not remaining:
            continue
        # the last finished point before the first one to do warm-starts the chain's rest
        before = chain[:chain.index(remaining[0])]
        guess = next((i for i in reversed(before) if records[i]["status"] == "converged"
                      and records[i].get("solution")), None)
        tasks.append((remaining, guess))
    own = executor is None and tasks
    shipped = problem
    if own:
        workers = max(1, min(max_workers or default_workers(), len(tasks)))
        executor, shipped = _own_pool(workers, problem)
    try:
        futures: dict[Future, list[int]] = {}
        for remaining, guess in tasks:
            chain_points = [(i, points[i]) for i in remaining]
            future = executor.submit(_solve_chain, shipped, chain_points, tol, branches,
                                     None if out_path is None else str(out_path), guess,
                                     chains_of(chains, remaining[0]))
            futures[future] = remaining
        pending, reported = set(futures), len(records)
        while pending:
            finished, pending = wait(pending, timeout=POLL, return_when=FIRST_COMPLETED)
            for future in finished:
                try:
                    chain_records = future.result()
                except Exception as exc:  # the task itself died (a worker lost, say)
                    reason = f"the task failed: {type(exc).__name__}: {exc}"
                    chain_records = [_record(i, points[i], "failed", reason, {}, 0.0, -1, False,
                                             None) for i in futures[future]]
                for record in chain_records:
                    records[record["index"]] = record
                    failed += record["status"] != "converged"
                    if out_path is not None:
                        _append(out_path / RECORDS, record)
            # between chains' returns, the solutions the workers have saved tell the progress
            count = len(records) + (0 if out_path is None else _saved_since(out_path, records, pending,
                                                                           futures))
            if finished or count != reported:
                say(f"{count}/{n} done, {failed} failed, {time.perf_counter() - start:.1f} s "
                    "elapsed")
                reported = count
    except BaseException:
        # interrupted (Ctrl-C) or broken: do not wait for the running chains; what they saved
        # is recovered on resume
        if own:
            executor.shutdown(wait=False, cancel_futures=True)
        raise
    if own:
        executor.shutdown(wait=True)
    ordered = [records[i] for i in range(n)]
    result = SweepResult(ordered, objectives, _pareto(ordered, objectives), out_path,
                         time.perf_counter() - start, description.get("kind", "point_to_point"))
    if out_path is not None:
        (out_path / "pareto.json").write_text(json.dumps(
            {"objectives": list(objectives), "pareto": result.pareto}, indent=2))
    return result


def _saved_since(out: Path, records: dict[int, dict], pending: set[Future],
                 futures: dict[Future, list[int]]) -> int:
    """How many points of the chains still running have saved their solutions."""
    running = {i for future in pending for i in futures[future]} - records.keys()
    return sum(_point_path(out, i).with_suffix(".json").is_file() for i in running)


def chains_of(chains: list[list[int]], index: int) -> int:
    """The number of the chain holding point ``index``."""
    return next(k for k, chain in enumerate(chains) if index in chain)


def load_sweep(out: str | Path, objectives: Sequence[str] = DEFAULT_OBJECTIVES) -> SweepResult:
    """The points finished so far in the sweep folder ``out`` (its ``sweep.jsonl``), as a
    :class:`SweepResult` in index order (unfinished points left out)."""
    out = Path(out)
    if not (out / MANIFEST).is_file():
        raise InputError(f"{out} holds no pinflex sweep ({MANIFEST} is missing)")
    records = sorted(_read_records(out / RECORDS).values(), key=lambda r: r["index"])
    objectives = tuple(objectives)
    by_position = [dict(r, index=k) for k, r in enumerate(records)]
    front = [records[k]["index"] for k in _pareto(by_position, objectives)]
    return SweepResult(records, objectives, front, out)


# ---------------------------------------------------------------------------------------------
# weight sets and chains
# ---------------------------------------------------------------------------------------------


def weight_points(problem: Problem, weights: Sequence | Mapping[str, Sequence[float]],
                  chain_length: int = 5) -> tuple[list[dict], list[list[int]]]:
    """The weight sets as dicts and their chains (lists of indices, neighbours in order)."""
    kind = problem.weights_type
    names = list(kind.__dataclass_fields__) if kind is not None else list(problem.costs.weights)
    base = dict(vars(problem.weights) if kind is not None else problem.weights)
    kind_name = kind.__name__ if kind is not None else "the problem"
    if isinstance(weights, Mapping):
        if not weights:
            raise InputError("the weight grid is empty")
        axes = {}
        for name, values in weights.items():
            if name not in names:
                raise InputError(f"{kind_name} has no weight {name!r}; its weights are "
                                 f"{', '.join(names)}")
            try:
                values = list(np.atleast_1d(np.asarray(values, dtype=float)).ravel())
            except (TypeError, ValueError):
                raise InputError(f"the values of {name} must be numbers, got {values!r}") from None
            if not values:
                raise InputError(f"no values given for {name}")
            axes[name] = [float(v) for v in values]
        points = [dict(base, **dict(zip(axes, combination)))
                  for combination in itertools.product(*axes.values())]
        row = len(list(axes.values())[-1])
        chains = [list(range(k, k + row)) for k in range(0, len(points), row)]
    elif isinstance(weights, Sequence) and not isinstance(weights, str):
        if not weights:
            raise InputError("the list of weight sets is empty")
        points = []
        for w in weights:
            if kind is None and isinstance(w, Mapping):
                points.append(dict(base, **w))
                continue
            if kind is None or not isinstance(w, kind):
                expected = "{term: weight} dicts" if kind is None else f"pinflex.{kind.__name__}"
                raise InputError(f"this {type(problem).__name__} problem takes {expected} "
                                 f"weights, got {w!r}")
            points.append(dict(vars(w)))
        chains = _list_chains(points, chain_length)
    else:
        raise InputError("weights must be a list of weight sets or a dict of weight name "
                         f"to values, got {type(weights).__name__}")
    points = [{name: float(value) if isinstance(value, int | float) else value
               for name, value in point.items()} for point in points]
    for point in points:  # checks each value (InputError naming the weight)
        _with_weights(problem, point)
    keys = [tuple(p.values()) for p in points]
    if len(set(keys)) != len(keys):
        raise InputError("the same weight set is given more than once")
    return points, chains


def _list_chains(points: list[dict], chain_length: int) -> list[list[int]]:
    """A greedy nearest-neighbour tour of the points in log-weight space (log(w + 1e-12)), from
    the first, cut into chains of at most ``chain_length``."""
    z = np.log(np.array([list(p.values()) for p in points]) + 1e-12)
    left = list(range(1, len(points)))
    tour = [0]
    while left:
        d = np.linalg.norm(z[left] - z[tour[-1]], axis=1)
        tour.append(left.pop(int(np.argmin(d))))
    n_chains = math.ceil(len(tour) / chain_length)
    size = math.ceil(len(tour) / n_chains)
    return [tour[k:k + size] for k in range(0, len(tour), size)]


# ---------------------------------------------------------------------------------------------
# the task (runs in a worker)
# ---------------------------------------------------------------------------------------------

_ADOPTED: Problem | None = None


def _adopt(problem: Problem) -> None:
    """A forked worker's problem, inherited rather than pickled."""
    global _ADOPTED
    _ADOPTED = problem


def _own_pool(workers: int, problem: Problem) -> tuple[Executor, Problem | None]:
    """This machine's process pool: forked workers that hold the problem (then each task
    names none), or spawned ones that receive it with each task."""
    if "fork" in multiprocessing.get_all_start_methods():
        return ProcessPoolExecutor(workers, multiprocessing.get_context("fork"),
                                   initializer=_adopt, initargs=(problem,)), None
    return ProcessPoolExecutor(workers), problem


def _point_path(out: str | Path, index: int) -> Path:
    return Path(out) / POINTS / f"point-{index:04d}"


def _solve_chain(problem: Problem | None, chain: list[tuple[int, dict]], tol: float,
                 branches: bool, out: str | None, guess_index: int | None,
                 chain_number: int) -> list[dict]:
    """Solve a chain's points in order, each warm-started from the previous converged one;
    save each solution under ``out`` as soon as it is solved. Returns the records. ``problem``
    None: the one the worker adopted."""
    # a copy of its own: an arm's default buffers must not be shared between threads
    problem = copy.deepcopy(_ADOPTED if problem is None else problem)
    guess: Solution | None = None
    if guess_index is not None and out is not None:
        try:
            guess = load_solution(_point_path(out, guess_index))
        except (PinflexError, KeyError, ValueError, OSError):
            guess = None
    records = []
    for index, weights in chain:
        start = time.perf_counter()
        warm = guess is not None
        saved = None
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ConvergenceWarning)  # recorded below
                solution = _solve_point(_with_weights(problem, weights), tol, branches, guess)
            metrics = point_metrics(solution)
            if out is not None:
                path = solution.save(_point_path(out, index))
                saved = str(path.relative_to(out).with_suffix(""))
            if solution.converged:
                status, reason, guess = "converged", None, solution
            else:
                status = "failed"
                reason = " ".join(str(solution.diagnostics.get("failure", "not converged")).split())
        except Exception as exc:  # recorded; the chain goes on
            status, metrics = "failed", {}
            reason = f"{type(exc).__name__}: {exc}"
            if not isinstance(exc, PinflexError):
                reason += " | " + " ".join(traceback.format_exc(limit=-2).split())
        records.append(_record(index, weights, status, reason, metrics,
                               time.perf_counter() - start, chain_number, warm, saved))
    return records


def _with_weights(problem: Problem, weights: dict) -> Problem:
    """``problem`` with the weights of a point: by the names of its weight set, or of its
    terms."""
    kind = problem.weights_type
    return problem.with_weights(kind(**weights) if kind is not None else weights)


def _solve_point(problem: Problem, tol: float, branches: bool,
                 guess: Solution | None) -> Solution:
    """One point: :func:`pinflex.solve` with one worker (the tests replace it to inject
    failures)."""
    from ..solvers import solve

    return solve(problem, tol=tol, branches=branches, workers=1, guess=guess)


def point_metrics(solution: Solution) -> dict:
    """The measures of :data:`OBJECTIVES` of one solution, plus converged, branch and
    violates_limits (any limit exceeded), as plain numbers."""
    violations = solution.limit_violations()
    torque_energy = float(simpson(np.sum(solution.tau**2, axis=1), x=solution.t))
    metrics = {
        "converged": bool(solution.converged), "branch": solution.branch,
        "cost": float(solution.cost),
        "peak_deflection_mm": 1e3 * solution.max_deflection,
        "torque_energy": torque_energy,
        "peak_speed_rad_s": float(np.max(solution.max_speed)),
        "peak_torque_Nm": float(np.max(solution.max_torque)),
        "torque_violation_Nm": float(np.max(violations["torque"])),
        "speed_violation_rad_s": float(np.max(violations["speed"])),
    }
    metrics["violates_limits"] = bool(metrics["torque_violation_Nm"] > 0
                                      or metrics["speed_violation_rad_s"] > 0)
    if "max_tracking_error_mm" in (full := solution.metrics()):
        metrics["max_tracking_error_mm"] = full["max_tracking_error_mm"]
    return metrics


def _record(index: int, weights: dict, status: str, reason: str | None, metrics: dict,
            seconds: float, chain: int, warm: bool, solution: str | None) -> dict:
    return {"index": index, "weights": dict(weights), "status": status, "reason": reason,
            "metrics": metrics, "seconds": seconds, "chain": chain, "warm_start": warm,
            "solution": solution, "resumed": False}


# ---------------------------------------------------------------------------------------------
# files
# ---------------------------------------------------------------------------------------------


def _prepare(out: Path, description: dict, points: list[dict], tol: float,
             resume: bool) -> dict[int, dict]:
    """Create ``out``, check or write its manifest, and return the points already finished
    (from the records, and from solutions saved by a chain that never returned)."""
    try:
        (out / POINTS).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create the folder {out}: {exc.strerror or exc}") from None
    manifest = {"format": FORMAT_VERSION, "problem": description, "tol": tol, "weights": points}
    manifest_path, records_path = out / MANIFEST, out / RECORDS
    done: dict[int, dict] = {}
    if resume and manifest_path.is_file():
        try:
            old = json.loads(manifest_path.read_text())
        except ValueError as exc:
            raise InputError(f"{manifest_path} is unreadable ({exc}); pass resume=False "
                             "to start afresh") from None
        if _canonical(old.get("problem")) != _canonical(description) or old.get("tol") != tol:
            raise InputError(f"{out} holds a sweep of another problem or tolerance; pass "
                             "resume=False (--restart) to replace it, or another folder")
        position = {_key(p): i for i, p in enumerate(points)}
        previous = _read_records(records_path)
        # rewritten whole: a line torn by the interruption goes, appends start on a fresh line
        records_path.write_text("".join(json.dumps(r, default=json_value) + "\n"
                                        for r in previous.values()))
        for record in previous.values():
            i = position.get(_key(record["weights"]))
            if i is not None:
                done[i] = dict(record, index=i, resumed=True)
        for i, weights in enumerate(points):
            if i in done:
                continue
            recovered = _recover(out, i, weights)
            if recovered is not None:
                done[i] = recovered
                _append(records_path, recovered)
        # the grid may have changed: the manifest follows the current one, the records stay
        manifest_path.write_text(json.dumps(manifest, indent=1, default=json_value))
        return done
    manifest_path.write_text(json.dumps(manifest, indent=1, default=json_value))
    records_path.write_text("")
    for stale in (out / POINTS).glob("point-*"):
        stale.unlink()
    return done


def _recover(out: Path, index: int, weights: dict) -> dict | None:
    """The record of a point whose solution was saved but whose chain never returned."""
    path = _point_path(out, index)
    if not (path.with_suffix(".json").is_file() and path.with_suffix(".npz").is_file()):
        return None
    try:
        meta = json.loads(path.with_suffix(".json").read_text())
        if _key(meta["problem"]["weights"]) != _key(weights):
            return None
        solution = load_solution(path)
    except (PinflexError, KeyError, ValueError, OSError):
        return None
    status = "converged" if solution.converged else "failed"
    reason = None if solution.converged else " ".join(
        str(solution.diagnostics.get("failure", "not converged")).split())
    record = _record(index, weights, status, reason, point_metrics(solution),
                     float(solution.diagnostics.get("seconds", 0.0)), -1, False,
                     str(path.relative_to(out)))
    record["resumed"] = True
    return record


def _read_records(path: Path) -> dict[tuple, dict]:
    """The records of ``sweep.jsonl`` by weight set (the last one wins); a torn last line (an
    interrupted write) is skipped."""
    records: dict[tuple, dict] = {}
    if not path.is_file():
        return records
    for line in path.read_text().splitlines():
        if not line.strip():
            continue
        try:
            record = json.loads(line)
            records[_key(record["weights"])] = record
        except (ValueError, KeyError, TypeError):
            continue
    return records


def _append(path: Path, record: dict) -> None:
    with path.open("a") as stream:
        stream.write(json.dumps(record, default=json_value) + "\n")
        stream.flush()
        os.fsync(stream.fileno())


def _key(weights: dict) -> tuple:
    return tuple(sorted((name, float(value)) for name, value in weights.items()))


def _canonical(description: object) -> str:
    """A problem description without its weights, as comparable text."""
    if not isinstance(description, dict):
        return ""
    return json.dumps({k: v for k, v in description.items() if k != "weights"}, sort_keys=True,
                      default=json_value)


def _pareto(records: list[dict], objectives: tuple[str, ...]) -> list[int]:
    """The Pareto set of the converged records, as their ``index``."""
    values = np.array([[r["metrics"].get(name, np.nan) if r["status"] == "converged" else np.nan
                        for name in objectives] for r in records], dtype=float).reshape(
        len(records), len(objectives))
    mask = pareto_front(values) if records else np.zeros(0, dtype=bool)
    return [records[k]["index"] for k in np.flatnonzero(mask)]
