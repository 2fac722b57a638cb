"""The outcome of a sweep: :class:`SweepResult` (its records, Pareto set, table and trade-off
plot), and :func:`load_sweep`, the one a sweep's folder holds so far."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...errors import InputError
from ...io.atomic import atomic_path
from .files import MANIFEST, RECORDS, _read_records
from .pareto import _pareto, pareto_front
from .records import DEFAULT_OBJECTIVES, OBJECTIVES


@dataclass
class SweepResult:
    """The outcome of :func:`sweep`.

    ``records``: one dict per weight set, in the order given (grid: last axis fastest), with
    ``index``, ``weights`` (dict), ``status`` ("converged" or "failed"), ``converged`` (bool,
    the same), ``reason`` (None or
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

        x, y, colour = self._measures(x, y, colour)
        figure = Figure(figsize=(6.4, 4.8), layout="constrained")
        FigureCanvasAgg(figure)
        ax = figure.add_subplot()
        ok = np.array([r["status"] == "converged" for r in self.records], dtype=bool)
        xs, ys = self.values(x), self.values(y)
        if ok.any():
            self._draw_converged(figure, ax, ok, xs, ys, colour)
        bad = self._draw_marks(ax, ok, xs, ys)
        ax.set_xlabel(OBJECTIVES[x])
        ax.set_ylabel(OBJECTIVES[y])
        n_failed = len(self.failed)
        ax.set_title(f"weight sweep: {len(self.records)} points, {len(self.pareto)} Pareto, "
                     f"{n_failed} failed", fontsize=10)
        if ok.any() or bad.any():
            ax.legend(fontsize=8)
        ax.grid(True, linewidth=0.3)
        return figure

    def _measures(self, x: str | None, y: str | None,
                  colour: str | None) -> tuple[str, str, str | None]:
        """The measures of :meth:`plot`, its defaults filled in, each checked."""
        x = x or self.objectives[0]
        y = y or (self.objectives[1] if len(self.objectives) > 1 else "cost")
        if colour is None and len(self.objectives) > 2:
            colour = self.objectives[2]
        for name in (x, y, colour):
            if name is not None and name not in OBJECTIVES:
                raise InputError(f"sweep plot: unknown measure {name!r}; expected one of "
                                 f"{sorted(OBJECTIVES)}")
        return x, y, colour

    def _draw_converged(self, figure, ax, ok: np.ndarray, xs: np.ndarray, ys: np.ndarray,
                        colour: str | None) -> None:
        """The converged points (``ok``), coloured by ``colour``, and the front of the two
        measures drawn as a line."""
        c = self.values(colour)[ok] if colour else None
        points = ax.scatter(xs[ok], ys[ok], c=c, cmap="viridis", s=30, zorder=2, gid="point")
        if colour:
            figure.colorbar(points, ax=ax, label=OBJECTIVES[colour])
        # the front of these two measures alone, as a line (the rings are all objectives')
        pair = np.where(ok[:, None], np.column_stack([xs, ys]), np.nan)
        order = sorted(np.flatnonzero(pareto_front(pair)), key=lambda i: xs[i])
        ax.step(xs[order], ys[order], where="post", color="0.4", linewidth=0.8, zorder=1,
                label="front of these two", gid="pareto line")

    def _draw_marks(self, ax, ok: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """The Pareto set ringed, the failed points marked x where they have measures, and
        each point with measures numbered. Returns the mask of the failed points drawn."""
        front = list(self.pareto)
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
        return bad

    def save_plot(self, path: str | Path, **kwargs) -> Path:
        """:meth:`plot` written to ``path`` (PNG), whole or not at all."""
        path = Path(path)
        figure = self.plot(**kwargs)
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(path) as partial:
            figure.savefig(partial, dpi=120)
        return path

    def to_dict(self) -> dict:
        return {"objectives": list(self.objectives), "pareto": self.pareto,
                "seconds": self.seconds, "records": self.records}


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
