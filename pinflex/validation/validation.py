"""Validation: a solution's joint motion replayed on Exudyn's beam, beside pinflex's deflection.

:func:`validate` prescribes the solution's joint motion theta(t) to the clamp of an independent,
geometrically exact model of the flexible link (:mod:`pinflex.validation.exudyn_replay`), over
the motion [t0, T] and a window after it with the joints held at theta(T). The reference is
refined: the element count doubles (8, 16, 32, 64) until the whole deflection history moves by
less than ``tolerance`` times its peak, then the step is halved until it too moves it by less.
Each model of pinflex is a :class:`Column` beside that reference:

- ``solution``: the solution's own delta on [t0, T] (interpolated by cubic Hermite from delta
  and its rate), and after T the same model with the joints held (exact, from x(T));
- ``pinflex, M modes``: the joint motion replayed on the same arm with M modes (``modes=``);
- ``pinflex with stiffening, M modes``: the same replay with geometric stiffening
  (``stiffened=``; docs/model.md, section 3.2), ``Column.geometric_stiffening`` true.

Per column: the peak |delta| on [t0, T], the largest |delta - delta_ref| on [t0, T] relative to the
reference's peak, and the residual vibration after T, half the peak-to-peak of delta in the
window. What is compared is delta, the tip's offset at right angles to the undeformed link in
frame N (y of the tip in frame N).
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from ..errors import InputError
from ..model.checks import count, fraction, positive
from .exudyn_replay import ExudynRun, import_exudyn, run_exudyn
from .motion import JointMotion
from .pinflex_replay import arm_with_modes, held_deflection, replay_deflection

__all__ = ["ELEMENTS", "Column", "Validation", "validate"]

#: The element counts tried, in order, and the default relative change that stops the refinement.
ELEMENTS, TOLERANCE, STEP, HALVINGS = (8, 16, 32, 64), 1e-3, 1e-3, 4


@dataclass(frozen=True)
class Column:
    """One model's tip deflection beside the reference: delta (m,) m at the reference's times;
    peak, difference (m) and relative (fraction of the reference's peak) on [t0, T]; residual
    (m) after T."""

    name: str
    n_modes: int | None
    geometric_stiffening: bool
    delta: np.ndarray
    peak: float
    difference: float
    relative: float
    residual: float

    def numbers(self) -> dict:
        return {"model": self.name, "n_modes": self.n_modes,
                "geometric_stiffening": self.geometric_stiffening,
                "peak_mm": 1e3 * self.peak, "max_difference_mm": 1e3 * self.difference,
                "max_difference_percent_of_peak": 100.0 * self.relative,
                "residual_mm": 1e3 * self.residual}


@dataclass
class Validation:
    """What :func:`validate` found. ``status``: "ok", "not converged" (the reference did not
    settle within the element counts or steps given: its numbers are the finest run's) or
    "failed" (Exudyn's solver failed: ``message``; the columns compare the last run that
    succeeded at the finest element count, and there are none if it failed there).
    ``reference``: the run used; ``refinement``: one record per run (elements, step s, change
    relative to the peak, wall s)."""

    status: str
    message: str
    duration: float
    window: float
    reference: ExudynRun | None
    refinement: list[dict] = field(default_factory=list)
    columns: list[Column] = field(default_factory=list)
    label: str = ""
    wall: float = 0.0

    @property
    def t(self) -> np.ndarray:
        return self.reference.t if self.reference is not None else np.empty(0)

    def _reference_numbers(self) -> dict:
        if self.reference is None or not self.reference.ok:
            return {}
        t, delta = self.reference.t, self.reference.delta
        motion = t <= self.duration + 1e-9
        return {"model": "Exudyn ANCF cable 2D (geometrically exact)",
                "elements": self.reference.elements, "step_s": self.reference.step,
                "peak_mm": 1e3 * float(np.max(np.abs(delta[motion]))),
                "residual_mm": 1e3 * _residual(t, delta, self.duration),
                "last_change_percent_of_peak": _percent(self.refinement[-1].get("change")),
                "wall_s": self.reference.wall}

    def to_json(self) -> dict:
        """The numbers, as plain JSON values (mm, percent, s)."""
        return {"label": self.label, "status": self.status, "message": self.message,
                "duration_s": self.duration, "window_s": self.window,
                "compared": "delta, the tip's offset at right angles to the undeformed link "
                            "(y of the tip in the flexible link's joint frame N)",
                "reference": self._reference_numbers(), "refinement": self.refinement,
                "models": [c.numbers() for c in self.columns], "wall_s": self.wall}

    def table(self) -> str:
        """A short table of the numbers, one line per model."""
        ref = self._reference_numbers()
        lines = [f"{self.label}: {self.status}" + (f" ({self.message})" if self.message else "")]
        if not ref:
            return lines[0]
        exudyn = f"Exudyn, {ref['elements']} elements, h {ref['step_s']:g} s"
        if ref["last_change_percent_of_peak"] is not None:
            lines[0] += (f"; the reference's last refinement moved it by "
                         f"{ref['last_change_percent_of_peak']:.3f} % of its peak")
        lines += [f"  {'model':34s} {'peak mm':>9s} {'max diff % of peak':>19s} "
                  f"{'residual mm':>12s}",
                  f"  {exudyn:34s} {ref['peak_mm']:9.4f} {'':>19s} {ref['residual_mm']:12.5f}"]
        for c in self.columns:
            lines.append(f"  {c.name:34s} {1e3 * c.peak:9.4f} {100 * c.relative:19.3f} "
                         f"{1e3 * c.residual:12.5f}")
        return "\n".join(lines)

    def figure(self):
        """The tip deflections over time, and their differences from the reference."""
        from .figure import validation_figure

        return validation_figure(self)

    def save(self, stem) -> list:
        """``stem``.json (:meth:`to_json`) and ``stem``.png (:meth:`figure`), each atomically."""
        from .figure import save_validation

        return save_validation(self, stem)


def _percent(fraction: float | None) -> float | None:
    return None if fraction is None else 100.0 * fraction


def _residual(t: np.ndarray, delta: np.ndarray, end: float) -> float:
    """Half the peak-to-peak of delta after ``end``, m (0 without samples there)."""
    after = delta[t > end + 1e-9]
    return 0.5 * float(np.ptp(after)) if after.size else 0.0


def validate(solution, modes: Iterable[int] = (), elements: Sequence[int] = ELEMENTS,
             step: float = STEP, tolerance: float = TOLERANCE, window: float | None = None,
             label: str = "", stiffened: Iterable[int] = ()) -> Validation:
    """Replay ``solution``'s joint motion on Exudyn's beam and compare (module docstring).

    ``modes``: more columns, the motion replayed on the same arm with so many modes;
    ``stiffened``: the same with geometric stiffening;
    ``elements``: the element counts tried, increasing; ``step`` (s) the first time step;
    ``tolerance``: the largest change of the deflection, relative to its peak, that ends a
    refinement; ``window`` (s): the time after T with the joints held (default: two periods of
    the first mode, at least 2 s). Raises :class:`InputError` without Exudyn or on bad options.
    """
    import_exudyn()
    begin = time.perf_counter()
    if not all(hasattr(solution, name) for name in ("problem", "t", "x", "u", "delta")):
        raise InputError(f"validate needs a pinflex Solution, got {type(solution).__name__}")
    arm = solution.problem.arm
    links = arm.flexible_links
    if len(links) != 1 or links[0].joint != arm.n_joints - 1 or not arm.is_planar:
        raise InputError(f"validate replays planar arms whose only flexible link is the last "
                         f"one; {arm!r} is not one (its Exudyn model is not built yet)")
    modes = [count(m, "modes") for m in ([modes] if isinstance(modes, int) else modes)]
    stiffened = [count(m, "stiffened") for m in ([stiffened] if isinstance(stiffened, int)
                                                  else stiffened)]
    elements = [count(n, "elements", minimum=2) for n in elements]
    if not elements or sorted(set(elements)) != list(elements):
        raise InputError(f"elements must be increasing element counts, got {elements!r}")
    step, tolerance = positive(step, "step", "s"), fraction(tolerance, "tolerance")
    omega = float(arm.natural_frequencies()[0])
    window = max(2.0, 4.0 * np.pi / omega) if window is None else positive(window, "window", "s")
    motion = JointMotion(solution.t, solution.theta, solution.dtheta, solution.u)
    duration = motion.end
    result = Validation("ok", "", duration, window, None, label=label)
    reference = _refined(arm, motion, duration + window, elements, step, tolerance, result)
    result.reference = reference
    if reference is not None and reference.ok:
        result.columns = [_solution_column(solution, reference, duration)]
        result.columns += [_replay_column(arm, m, motion, reference, duration) for m in modes]
        result.columns += [_replay_column(arm, m, motion, reference, duration, stiffening=True)
                           for m in stiffened]
    result.wall = time.perf_counter() - begin
    return result


def _refined(arm, motion: JointMotion, end: float, elements: Sequence[int], step: float,
             tolerance: float, result: Validation) -> ExudynRun | None:
    """The reference refined in elements, then in step (module docstring); each run recorded in
    ``result.refinement``, a failure or no convergence in ``result.status`` and ``.message``."""
    previous = None
    for n in elements:
        run = _recorded(arm, motion, end, n, step, previous, result)
        if not run.ok:
            return run
        settled = previous is not None and result.refinement[-1]["change"] < tolerance
        previous = run
        if settled:
            break
    else:
        if len(elements) > 1:
            result.status = "not converged"
            result.message = (f"the deflection still changed by {result.refinement[-1]['change']:.2g}"
                              f" of its peak from {elements[-2]} to {elements[-1]} elements")
    for _ in range(HALVINGS):
        step /= 2.0
        run = _recorded(arm, motion, end, previous.elements, step, previous, result)
        if not run.ok:
            return previous
        change, previous = result.refinement[-1]["change"], run
        if change < tolerance:
            return run
    result.status = "not converged"
    result.message = f"halving the step to {step:g} s still changed the deflection by {change:.2g}"
    return previous


def _recorded(arm, motion: JointMotion, end: float, n: int, step: float,
              previous: ExudynRun | None, result: Validation) -> ExudynRun:
    run = run_exudyn(arm, motion, end, n, step)
    record = {"elements": n, "step_s": step, "wall_s": run.wall, "status": run.status}
    if not run.ok:
        result.status, result.message = "failed", run.message
    elif previous is not None:
        # at the coarser run's instants, which the finer one's hold (the step halved or kept)
        on_run = np.interp(previous.t, run.t, run.delta)
        record["change"] = float(np.max(np.abs(on_run - previous.delta))
                                 / np.max(np.abs(run.delta)))
    result.refinement.append(record)
    return run


def _column(name: str, n_modes: int | None, delta: np.ndarray, reference: ExudynRun,
            duration: float, stiffening: bool = False) -> Column:
    motion = reference.t <= duration + 1e-9
    ref_peak = float(np.max(np.abs(reference.delta[motion])))
    difference = float(np.max(np.abs(delta[motion] - reference.delta[motion])))
    return Column(name, n_modes, stiffening, delta, float(np.max(np.abs(delta[motion]))),
                  difference,
                  difference / ref_peak, _residual(reference.t, delta, duration))


def _solution_column(solution, reference: ExudynRun, duration: float) -> Column:
    """The solution's delta on [t0, T] and its held model's after T, at the reference's times."""
    arm = solution.problem.arm
    t, keep = solution.t, np.concatenate(([True], np.diff(solution.t) > 0.0))
    rate = solution.x[:, arm.nq + arm.n_joints:].sum(axis=1)
    spline = CubicHermiteSpline(t[keep], solution.delta[keep], rate[keep])
    times = reference.t
    after = times > duration + 1e-9
    delta = np.empty_like(times)
    delta[~after] = spline(np.clip(times[~after], t[0], t[-1]))
    delta[after] = held_deflection(arm, solution.x[-1], times[after] - duration)
    return _column(f"pinflex solution, {arm.n_modes} modes", arm.n_modes, delta, reference,
                   duration, arm.beam.geometric_stiffening)


def _replay_column(arm, n_modes: int, motion: JointMotion, reference: ExudynRun,
                   duration: float, stiffening: bool = False) -> Column:
    other = arm_with_modes(arm, n_modes, stiffening)
    delta = replay_deflection(other, motion, reference.t)
    name = f"pinflex {'with stiffening' if stiffening else 'replay'}, {n_modes} modes"
    return _column(name, n_modes, delta, reference, duration, stiffening)
