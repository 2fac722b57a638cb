"""Reproduce the paper's cases: every case solved, saved, drawn and compared with the paper.

:func:`reproduce` (and ``pinflex reproduce``) writes into one folder:

- ``case<k>.npz`` / ``case<k>.json``: each case's :class:`~pinflex.Solution` (``Solution.save``);
- ``case<k>.html``: its animation (:func:`pinflex.export_html`, the deflection magnified);
- ``figures/case<k>_<figure>.png``: its figures (:func:`pinflex.viz.plots.save_figures`), and
  ``figures/cases1-4_<figure>.png`` (``cases5-8_...``) overlaying the converged cases of a group;
- ``results.json``: the settings, and per case its status, metrics (``Solution.metrics``, with
  the signed range of the deflection, its mean |delta| and the time of its first peak), the
  paper's figures (docs/model.md, section 9), times and files: the dict :func:`reproduce` returns;
- ``results.md``: a table of pinflex's figures beside the paper's, case by case;
- with ``validate``, ``validation/case<k>_validation.json`` and ``.png`` for the cases of
  :data:`VALIDATED` (:func:`pinflex.validation.validate`: the joint motion replayed on Exudyn's
  geometrically exact beam), their numbers under ``results["validation"]`` and in results.md.

The path cases 5-8 are solved in one ``formulation``: ``"constrained"``, the paper's (the rigid
tip held on the path, :class:`pinflex.PathConstrained`, from 0.05 rad along the arc since its
start is a singular pose), or ``"elastic"`` (:class:`pinflex.PathTracking`, the elastic tip
tracked in the cost). A case whose :func:`pinflex.paper_case` raises a
:class:`pinflex.PinflexError` is recorded as ``"not available"`` with the reason, and the run
goes on; a case is a problem object solved by :func:`pinflex.solve` whatever its kind.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

import numpy as np

from ..errors import InputError, PinflexError
from ..io.atomic import write_json, write_text
from ..model.arm import load_paper_arm
from ..model.checks import fraction, positive
from ..results.solution import json_value
from ..solvers import solve
from ..validation import validate as validate_solution
from ..validation.exudyn_replay import import_exudyn
from ..viz.plots import save_figures
from ..viz.visualisation import export_html
from .cases import CASES, FORMULATIONS, PAPER_START_NUDGE, TRACKING_LIMIT_MM, paper_case
from .notes import end_layer_measures
from .notes import notes as differences

__all__ = ["CASES", "FORMULATIONS", "GROUPS", "PAPER", "PATH_CASES", "VALIDATED", "reproduce"]

#: The cases whose figures are overlaid, in their order.
GROUPS = ((1, 2, 3, 4), (5, 6, 7, 8))
#: The path problem's cases, solved in the formulation :func:`reproduce` is given.
PATH_CASES = GROUPS[1]
#: The paper's bounds (docs/model.md, sections 5 and 6), to read its own figures against:
#: torque and speed in example 1, torque and tracking error in example 2.
PAPER_TORQUE_LIMIT, PAPER_SPEED_LIMIT, PAPER_TRACKING_LIMIT_MM = 0.06, 0.5, TRACKING_LIMIT_MM
_TRACKING_LIMIT_M = 1e-3 * TRACKING_LIMIT_MM   # the bound drawn in the figures, m
#: The cases ``reproduce(validate=True)`` replays on Exudyn's beam (issue 14): one of each kind.
VALIDATED = (2, 4, 8)
#: Their extra columns: the motion replayed with 6 modes, and with geometric stiffening and 2 and
#: 6 modes (what the 2-mode model leaves out: the truncation, the stiffening).
VALIDATION_MODES, VALIDATION_STIFFENED = (6,), (2, 6)
#: A solved case's status by whether it converged.
_STATUS = {True: "converged", False: "not converged"}

#: What the paper reports (docs/model.md, section 9), in the units and under the keys of
#: ``Solution.metrics``; a ``None`` in a per-joint list is a joint the paper gives no figure for,
#: a number in place of a per-joint list is a maximum over the joints. For cases 5-8, the
#: paper's "first deflection overshoot at about 0.12 s" is ``first_deflection_peak_s`` and
#: ``within_limits`` its word that case 8 keeps within 0.06 N m and 16 mm.
PAPER: dict[int, dict] = {
    1: {"max_deflection_mm": 1.37, "path_length_m": 0.33, "max_speed_rad_s": [0.82, 1.60, 0.79],
        "deflection_peak_times_s": [0.09, 2.88]},
    2: {"max_deflection_mm": 4.31, "max_speed_rad_s": [None, 0.56, 0.52],
        "deflection_peak_times_s": [0.09, 2.88], "remark": "torques near linear"},
    3: {"max_deflection_mm": 4.91, "max_speed_rad_s": [0.14, 0.39, 0.34],
        "deflection_peak_times_s": [0.09, 2.88],
        "remark": "joint speeds near constant, 0.14, -0.39, 0.34 rad/s"},
    4: {"max_speed_rad_s": [0.15, 0.40, 0.38], "max_torque_Nm": [0.055, 0.020, 0.046],
        "deflection_peak_times_s": [0.09, 2.88]},
    5: {"max_tracking_error_mm": 12.7, "max_torque_Nm": 0.088, "max_deflection_mm": 12.46,
        "deflection_range_mm": [-12.46, None], "first_deflection_peak_s": 0.12},
    6: {"max_deflection_mm": 4.1, "deflection_range_mm": [-2.7, 4.1],
        "mean_abs_deflection_mm": 1.44, "first_deflection_peak_s": 0.12},
    7: {"first_deflection_peak_s": 0.12},
    8: {"cost": 1.29, "within_limits": True, "first_deflection_peak_s": 0.12,
        "remark": "torques within 0.06 N m, tracking error within 16 mm"},
}

Progress = Callable[[str], None]


def reproduce(out: str | Path = "pinflex-results", cases: Iterable[int] = CASES,
              tol: float = 1e-6, html: bool = True, progress: Progress | None = None,
              n_modes: int | None = None, magnification: float = 10.0,
              workers: int | None = None, formulation: str = "constrained",
              validate: bool = False) -> dict:
    """Solve the paper's ``cases`` into the folder ``out`` (see the module docstring) and return
    what ``results.json`` holds.

    ``tol`` is :func:`pinflex.solve`'s; ``n_modes`` the paper arm's number of assumed modes
    (default: the bundled arm's 2); ``formulation`` that of the path cases 5-8
    (``"constrained"``, the paper's, or ``"elastic"``; see the module docstring); ``html``
    writes an animation per case with the deflection magnified ``magnification`` times;
    ``progress`` receives one line of text per step (the case, the time spent on it, the
    solver's continuation steps). A case that does not converge is recorded with its reason
    (``status`` "not converged"; its files are written all the same), one whose problem cannot
    be built as "not available"; neither stops the run. The returned dict's ``"converged"`` is
    False when any available case failed, ``"not_converged"`` lists them. results.json and
    results.md are rewritten after each case (``"complete"`` False until the end), so that an
    interrupted run keeps the cases it finished. ``validate`` replays the converged cases of
    :data:`VALIDATED` on Exudyn's beam at the end (it needs ``pip install 'pinflex[validate]'``,
    checked first); ``results["validation"]`` holds {case: its numbers and files}.
    """
    selected = _cases(cases)
    if validate:
        import_exudyn()   # before hours of solving
    tol, magnification = _check_settings(formulation, tol, magnification)
    arm = load_paper_arm(n_modes=n_modes)
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create the folder {out}: {exc.strerror or exc}") from None
    say = progress or (lambda line: None)
    begin = time.perf_counter()
    results: dict = {
        "pinflex": _version(),
        "settings": {"cases": list(selected), "tol": tol, "n_modes": arm.n_modes,
                     "formulation": formulation, "html": bool(html),
                     "magnification": magnification, "arm": str(arm.source),
                     "validate": bool(validate)},
        "cases": [], "overlays": {}, "validation": {},
    }
    solutions = {}
    for k in selected:
        entry, solution = _case(k, arm, formulation, out, tol, html, magnification, workers, say)
        results["cases"].append(entry)
        if solution is not None and solution.converged:
            solutions[k] = solution
        _write(out, results, begin, complete=False)  # an interrupted run keeps what it did
    results["overlays"] = _overlays(solutions, out, formulation, say)
    if validate:
        results["validation"] = _validations(solutions, out, say)
    _write(out, results, begin, complete=True)
    say(f"all done in {results['seconds']:.1f} s: {out / 'results.md'}")
    return results


def _check_settings(formulation: object, tol: object, magnification: object
                    ) -> tuple[float, float]:
    """(tol, magnification) of :func:`reproduce`, checked (numpy scalars accepted)."""
    if not (isinstance(formulation, str) and formulation in FORMULATIONS):
        raise InputError(f"formulation must be one of {', '.join(FORMULATIONS)}, got "
                         f"{formulation!r}")
    return fraction(tol, "tol"), positive(magnification, "magnification")


def _overlays(solutions: dict, out: Path, formulation: str, say: Progress) -> dict:
    """The figures of each example's converged cases overlaid: {name: its cases and files}."""
    overlays = {}
    for group in GROUPS:
        members = [k for k in group if k in solutions]
        if len(members) < 2:
            continue
        name = f"cases{group[0]}-{group[-1]}"
        say(f"overlay of cases {', '.join(map(str, members))}: figures/{name}_*.png")
        paths = save_figures([solutions[k] for k in members], out / "figures",
                             labels=[f"case {k}" for k in members], prefix=f"{name}_",
                             tracking_limit=_TRACKING_LIMIT_M,
                             title=_group_title(members, formulation))
        overlays[name] = {"cases": members, "figures": [_relative(p, out) for p in paths]}
    return overlays


def _validations(solutions: dict, out: Path, say: Progress) -> dict:
    """The converged cases of :data:`VALIDATED` replayed on Exudyn: {case: numbers, files}."""
    found = {}
    for k in VALIDATED:
        if k not in solutions:
            continue
        say(f"case {k}: validating on Exudyn's beam (elements and step refined)")
        validation = validate_solution(solutions[k], label=f"case {k}", modes=VALIDATION_MODES,
                                       stiffened=VALIDATION_STIFFENED)
        try:
            (out / "validation").mkdir(exist_ok=True)
            files = validation.save(out / "validation" / f"case{k}_validation")
        except OSError as exc:
            raise InputError(f"cannot write the validation in {out}: "
                             f"{exc.strerror or exc}") from None
        found[k] = dict(validation.to_json(), files=[_relative(p, out) for p in files])
        say(validation.table())
    return found


def _validation_lines(results: dict) -> list[str]:
    """results.md's section on the validation, if any."""
    found = results.get("validation") or {}
    if not found:
        return []
    lines = ["", "## Validation: the joint motion replayed on Exudyn's geometrically exact beam",
             "", "delta, the tip's offset at right angles to the undeformed link; the largest "
             "difference on [0, T] relative to Exudyn's peak; the residual vibration after T "
             "(joints held), half its peak-to-peak.", "",
             "| case | status | Exudyn elements, step s | Exudyn peak mm | pinflex peak mm | "
             "max difference % of peak | residual mm, Exudyn / pinflex |", "|---|---|---|---|---|---|---|"]
    for k, v in found.items():
        ref = v["reference"]
        if not ref:
            lines.append(f"| {k} | {v['status']}: {v['message']} | | | | | |")
            continue
        for model in v["models"]:
            lines.append(f"| {k} | {v['status']} | {ref['elements']}, {ref['step_s']:g} | "
                         f"{ref['peak_mm']:.4f} | {model['peak_mm']:.4f} | "
                         f"{model['max_difference_percent_of_peak']:.3f} | "
                         f"{ref['residual_mm']:.4f} / {model['residual_mm']:.4f} |")
    return lines


def _write(out: Path, results: dict, begin: float, complete: bool) -> None:
    """Bring the summary keys of ``results`` up to date and write results.json and .md."""
    results["not_converged"] = [e["case"] for e in results["cases"]
                                if e["status"] in ("not converged", "error")]
    results["not_available"] = [e["case"] for e in results["cases"] if e["status"] == "not available"]
    results["converged"] = not results["not_converged"]
    results["complete"] = complete
    results["seconds"] = time.perf_counter() - begin
    try:
        write_json(out / "results.json", results, default=json_value)
        write_text(out / "results.md", results_markdown(results))
    except OSError as exc:  # the cases' own files are written already
        raise InputError(f"cannot write the results in {out}: {exc.strerror or exc}") from None


def _cases(cases: Iterable[int]) -> tuple[int, ...]:
    if isinstance(cases, int):
        cases = (cases,)
    try:
        selected = tuple(cases)
    except TypeError:
        raise InputError(f"cases must be case numbers, got {cases!r}") from None
    for k in selected:
        if isinstance(k, bool) or not isinstance(k, int | np.integer) or k not in CASES:
            raise InputError(f"the paper has cases 1 to 8, got {k!r}")
    if not selected:
        raise InputError("no case selected")
    return tuple(dict.fromkeys(int(k) for k in selected))  # in order, once each


def _case(k: int, arm: object, formulation: str, out: Path, tol: float, html: bool,
          magnification: float, workers: int | None, say: Progress) -> tuple[dict, object]:
    """Solve case k and write its files; its entry of results.json and the solution (or None)."""
    entry: dict = {"case": k, "paper": PAPER.get(k, {})}
    if k in PATH_CASES:
        entry["formulation"] = formulation
    start = time.perf_counter()

    def report(line: str) -> None:
        say(f"case {k} [{time.perf_counter() - start:6.1f} s] {line}")

    try:
        problem = paper_case(k, arm=arm, formulation=formulation)
    except PinflexError as exc:
        entry.update(status="not available", reason=str(exc))
        report(f"not available: {exc}")
        return entry, None
    entry["problem"] = problem.describe()
    weights = getattr(problem, "weights", None)
    if weights is not None:
        entry["weights"] = vars(weights).copy()
    report(problem.describe())
    try:
        solution = solve(problem, tol=tol, workers=workers, progress=report)
    except PinflexError as exc:
        entry.update(status="error", reason=str(exc), seconds=time.perf_counter() - start)
        report(f"error: {exc}")
        return entry, None
    entry["seconds_solve"] = time.perf_counter() - start
    entry.update(converged=bool(solution.converged), status=_STATUS[bool(solution.converged)])
    if not solution.converged:
        entry["reason"] = solution.diagnostics.get("failure", "solve reported no reason")
    entry["metrics"] = _metrics(solution)
    errors: list[str] = []
    files = {"solution": _saved(solution, out, f"case{k}", errors)}
    try:
        figures = save_figures(solution, out / "figures", prefix=f"case{k}_",
                               tracking_limit=_TRACKING_LIMIT_M, title=_case_title(entry))
        files["figures"] = [_relative(p, out) for p in figures]
    except PinflexError as exc:
        errors.append(f"figures: {exc}")
    if html:
        try:
            page = export_html(solution, out / f"case{k}.html", magnification=magnification)
            files["html"] = _relative(page, out)
        except PinflexError as exc:
            errors.append(f"animation: {exc}")
    entry["files"] = files
    if errors:
        entry["output_errors"] = errors
        for error in errors:
            report(f"could not write the {error}")
    entry["seconds"] = time.perf_counter() - start
    if notice := solution.limit_notice():
        report(f"note: the motion {notice}")
    verdict = ("converged" if solution.converged else f"NOT CONVERGED ({entry['reason']})")
    report(f"{verdict}; solve {entry['seconds_solve']:.1f} s, files "
           f"{entry['seconds'] - entry['seconds_solve']:.1f} s")
    return entry, solution


def _case_title(entry: dict) -> str:
    """"Case k (formulation): w_phi .., w_tau .., ..", the figures' title; "not converged" is
    the figures' own (pinflex.viz.plots)."""
    formulation = f" ({entry['formulation']})" if "formulation" in entry else ""
    weights = ", ".join(f"{name} {value:g}" for name, value in entry.get("weights", {}).items())
    return f"Case {entry['case']}{formulation}" + (f": {weights}" if weights else "")


def _group_title(members: Sequence[int], formulation: str) -> str:
    kind = f" ({formulation})" if set(members) <= set(PATH_CASES) else ""
    return f"Cases {', '.join(map(str, members))}{kind} overlaid"


def _metrics(solution: object) -> dict:
    """``Solution.metrics()``, with the deflection's signed range [min, max] (mm, the paper
    quotes -12.46 mm and -2.7..4.1 mm for cases 5 and 6), its time-averaged |delta| (mm), the
    time of its first peak (s, the paper's 'first overshoot'), the torques' peak times and
    their maxima between the end layers (:func:`pinflex.paper.notes.end_layer_measures`) and,
    on a path, the tracking error's excess over the paper's 16 mm bound."""
    metrics = solution.metrics()
    if "max_tracking_error_mm" in metrics:
        metrics["tracking_violation_mm"] = max(metrics["max_tracking_error_mm"]
                                               - TRACKING_LIMIT_MM, 0.0)
    t, delta = np.asarray(solution.t), 1e3 * np.asarray(solution.delta)
    metrics["deflection_range_mm"] = [float(delta.min()), float(delta.max())]
    metrics["mean_abs_deflection_mm"] = float(np.trapezoid(np.abs(delta), t) / (t[-1] - t[0]))
    metrics["first_deflection_peak_s"] = first_peak(t, delta)
    metrics.update(end_layer_measures(t, solution.tau))
    return metrics


def first_peak(t: np.ndarray, values: np.ndarray, share: float = 0.1) -> float | None:
    """The time of the first local maximum of |values| that reaches ``share`` of its largest
    (ignoring the ripple of a near-zero start), or None if there is none inside (t_0, t_end)."""
    size = np.abs(np.asarray(values, dtype=float))
    if size.size < 3 or size.max() == 0.0:
        return None
    rising, falling = size[1:-1] >= size[:-2], size[1:-1] > size[2:]
    peaks = np.flatnonzero(rising & falling & (size[1:-1] >= share * size.max())) + 1
    return float(t[peaks[0]]) if peaks.size else None


def _saved(solution: object, out: Path, stem: str, errors: list[str]) -> list[str]:
    """The solution saved as ``out``/``stem`` (.npz and .json); the files, relative to
    ``out``. If they cannot be written there (a full disk), the work is kept in a new temporary
    folder instead, said in ``errors``, and the files are its absolute paths."""
    try:
        npz = solution.save(out / stem)
        return [_relative(p, out) for p in (npz, npz.with_suffix(".json"))]
    except OSError as exc:
        kept = Path(tempfile.mkdtemp(prefix=f"pinflex-{stem}-"))
        npz = solution.save(kept / stem)
        errors.append(f"solution: cannot write {out / stem}.npz ({exc.strerror or exc}); "
                      f"kept in {kept}")
        return [str(npz), str(npz.with_suffix(".json"))]


def _relative(path: Path, folder: Path) -> str:
    try:
        return str(Path(path).relative_to(folder))
    except ValueError:
        return str(path)


def _version() -> str:
    from .. import __version__
    return __version__




# ---------------------------------------------------------------------------------------------
# results.md
# ---------------------------------------------------------------------------------------------


def results_markdown(results: dict) -> str:
    """The Markdown report of a :func:`reproduce` run (its returned dict)."""
    settings = results["settings"]
    lines = ["# pinflex against the paper", "",
             f"pinflex {results['pinflex']}, the bundled paper arm with {settings['n_modes']} "
             f"mode{'s' if settings['n_modes'] != 1 else ''}, solve_bvp tol {settings['tol']:g}; "
             f"{results['seconds']:.0f} s in all. The paper's figures are docs/model.md, section 9; "
             "its bounds are |tau_i| < 0.06 N m and |dtheta_i| < 0.5 rad/s for cases 1-4, "
             "|tau_i| < 0.06 N m and a tracking error (of the elastic tip from the path) < 16 mm "
             "for cases 5-8, and a limit violation is by how much a maximum exceeds its bound "
             "(the paper's from its own maxima).", "",
             "| case | status | J | max \\|delta\\| mm | branch | s |", "|---|---|---|---|---|---|"]
    if any(k in PATH_CASES for k in settings.get("cases") or
           [entry["case"] for entry in results["cases"]]):
        lines[3:3] = ["", _formulation_note(settings.get("formulation", "constrained"))]
    if not results.get("complete", True):
        lines[2:2] = ["**Incomplete: the run was interrupted, or is still going.**", ""]
    for entry in results["cases"]:
        m = entry.get("metrics")
        if m is None:
            lines.append(f"| {entry['case']} | {entry['status']} | | | | |")
            continue
        lines.append(f"| {entry['case']} | {entry['status']} | {m['cost']:.6g} | "
                     f"{m['max_deflection_mm']:.3f} | {m['branch']} | {entry['seconds']:.1f} |")
    notes = [entry for entry in results["cases"] if "reason" in entry]
    if notes:
        lines += [""] + [f"- case {e['case']} {e['status']}: {e['reason']}" for e in notes]
    lines += ["", "## Figures, pinflex beside the paper", "",
              "| case | measure | pinflex | paper |", "|---|---|---|---|"]
    for entry in results["cases"]:
        for i, (measure, ours, theirs) in enumerate(_rows(entry)):
            cells = (str(entry["case"]) if i == 0 else "", measure, ours, theirs)
            lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    explained = differences(results)
    if explained:
        lines += ["", "## Why pinflex's figures differ from the paper's", "",
                  *(f"- {note}" for note in explained),
                  "", "docs/results.md argues each at length."]
    lines += _validation_lines(results)
    lines += ["", "## Files", ""]
    for entry in results["cases"]:
        files = entry.get("files")
        if not files:
            continue
        html = f", animation `{files['html']}`" if "html" in files else ""
        lines.append(f"- case {entry['case']}: solution `{files['solution'][0]}` (+ .json)"
                     f"{html}, figures `figures/case{entry['case']}_*.png`")
    for name, overlay in results["overlays"].items():
        lines.append(f"- cases {', '.join(map(str, overlay['cases']))} overlaid: "
                     f"`figures/{name}_*.png`")
    if settings["html"]:
        lines.append(f"- the animations draw the beam's deflection magnified "
                     f"{settings['magnification']:g} times (the true elastic tip's trace in white)")
    return "\n".join(lines) + "\n"


def _formulation_note(formulation: str) -> str:
    if formulation == "elastic":
        return ("Cases 5-8 in the **elastic** formulation (beyond the paper, `--formulation "
                "elastic`): no kinematic constraint, the elastic tip's error from the path "
                "weighed in the cost (pinflex.PathTracking), from the paper's own start (1.4, 0).")
    return (f"Cases 5-8 in the **constrained** formulation, the paper's (pinflex.PathConstrained): "
            f"the rigid tip held on the path. The paper's start (1.4, 0) is the arm's stretched, "
            f"singular pose, where the tip cannot be held on a path: the arc starts "
            f"{PAPER_START_NUDGE:g} rad ({100 * PAPER_START_NUDGE:g} mm) along instead.")


def _rows(entry: dict) -> list[tuple[str, str, str]]:
    """(measure, pinflex, paper) rows of a case for the comparison table."""
    paper, m = entry["paper"], entry.get("metrics")
    if m is None:
        return [("all", entry["status"], _paper_summary(paper))]
    dash = "–"

    def pair(key: str, fmt: Callable[[object], str],
             as_written: Callable[[object], str] = _as_written) -> tuple[str, str]:
        return (fmt(m[key]) if key in m and m[key] is not None else dash,
                as_written(paper[key]) if key in paper else dash)

    if entry["case"] in PATH_CASES or "max_tracking_error_mm" in m:
        return _path_rows(entry, m, paper, pair)
    rows = [("J", *pair("cost", lambda v: f"{v:.6g}")),
            ("max |delta| mm", *pair("max_deflection_mm", lambda v: f"{v:.3f}")),
            ("deflection peaks s (1st, 2nd half)", *pair("deflection_peak_times_s", _values(3))),
            ("rigid-tip path cm", *pair("path_length_m", lambda v: f"{100 * v:.1f}",
                                        lambda v: f"{100 * v:g}")),
            ("max |dtheta_i| rad/s", *pair("max_speed_rad_s", _values(3))),
            ("max |tau_i| N m", *pair("max_torque_Nm", _values(4, significant=True), _per_joint))]
    if "max_tracking_error_mm" in m or "max_tracking_error_mm" in paper:
        rows.append(("max tracking error mm", *pair("max_tracking_error_mm", lambda v: f"{v:.2f}")))
    rows.append(("limit violations", _violations(m.get("speed_violation_rad_s"),
                                                 m.get("torque_violation_Nm")),
                 _paper_violations(paper)))
    if "remark" in paper:
        rows.append(("the paper's remark", "", paper["remark"]))
    return rows


def _path_rows(entry: dict, m: dict, paper: dict, pair: Callable) -> list[tuple[str, str, str]]:
    """The rows of a path case (5-8): the deflection signed, the tracking error of the elastic
    tip and the rigid tip's deviation from the path, the limits of example 2."""
    formulation = entry.get("formulation")
    rows = [("J", *pair("cost", lambda v: f"{v:.6g}")),
            ("max |delta| mm", *pair("max_deflection_mm", lambda v: f"{v:.3f}")),
            ("delta min, max mm", *pair("deflection_range_mm", _values(2))),
            ("mean |delta| mm", *pair("mean_abs_deflection_mm", lambda v: f"{v:.3f}")),
            ("first deflection peak (overshoot) s", *pair("first_deflection_peak_s", lambda v: f"{v:.3f}")),
            ("max tracking error mm (elastic tip)",
             *pair("max_tracking_error_mm", lambda v: f"{v:.2f}")),
            ("max path deviation mm (rigid tip)",
             pair("max_path_deviation_mm", _deviation)[0],
             "0 (held on the path)" if formulation != "elastic" else "–"),
            ("max |dtheta_i| rad/s", *pair("max_speed_rad_s", _values(3))),
            ("max |tau_i| N m", *pair("max_torque_Nm", _values(4, significant=True), _per_joint)),
            ("limit violations (0.06 N m, 16 mm)",
             _violations(None, m.get("torque_violation_Nm"), m.get("tracking_violation_mm")),
             _paper_path_violations(paper)),
            # example 2 bounds no speed, but the arm's URDF does (0.5 rad/s on the paper arm)
            ("beyond the URDF's speed limit", _violations(m.get("speed_violation_rad_s"), None),
             "– (no speed bound in example 2)")]
    if "remark" in paper:
        rows.append(("the paper's remark", "", paper["remark"]))
    return rows


def _deviation(value: float) -> str:
    """A deviation in mm: small ones (the constrained formulation's) in powers of ten."""
    return f"{value:.2f}" if value >= 0.01 else f"{value:.1e}"


def _values(digits: int, significant: bool = False) -> Callable[[object], str]:
    def fmt(value: object) -> str:
        def one(v: float | None) -> str:
            if v is None:
                return "–"
            return f"{v:.{digits}g}" if significant else f"{v:.{digits}f}"
        if isinstance(value, Sequence):
            return ", ".join(one(v) for v in value)
        return one(value)
    return fmt


def _as_written(value: object) -> str:
    """A figure of the paper as it prints it: a number, or one per joint ('–' where none)."""
    if isinstance(value, Sequence):
        return ", ".join("–" if v is None else f"{v:g}" for v in value)
    return f"{value:g}"


def _per_joint(value: object) -> str:
    """A per-joint figure of the paper, or its maximum over the joints."""
    return _as_written(value) + ("" if isinstance(value, Sequence) else " (max over the joints)")


def _violations(speed: Sequence[float] | None, torque: Sequence[float] | None,
                tracking: float | None = None) -> str:
    parts = []
    if speed is not None and any(v > 0 for v in speed):
        parts.append("speed " + ", ".join(f"{v:.3g}" for v in speed) + " rad/s")
    if torque is not None and any(v > 0 for v in torque):
        parts.append("torque " + ", ".join(f"{v:.3g}" for v in torque) + " N m")
    if tracking is not None and tracking > 0:
        parts.append(f"tracking {tracking:.3g} mm")
    if not parts:
        known = speed is not None or torque is not None or tracking is not None
        return "none" if known else "–"
    return "; ".join(parts)


def _paper_violations(paper: dict) -> str:
    """By how much the paper's own maxima exceed its bounds (where it gives them)."""
    def excess(values: object, limit: float) -> list[float] | None:
        if values is None:
            return None
        values = values if isinstance(values, Sequence) else [values]
        return [max(v - limit, 0.0) if v is not None else 0.0 for v in values]

    speed = excess(paper.get("max_speed_rad_s"), PAPER_SPEED_LIMIT)
    torque = excess(paper.get("max_torque_Nm"), PAPER_TORQUE_LIMIT)
    text = _violations(speed, torque)
    if text == "none" and (speed is None or torque is None):
        known = "speed" if speed is not None else "torque"
        return f"none in {known}"
    return text


def _paper_path_violations(paper: dict) -> str:
    """By how much the paper's own maxima of a path case exceed example 2's bounds (torque
    0.06 N m, tracking error 16 mm), or 'none' where it says its case keeps within them."""
    if paper.get("within_limits"):
        return "none"
    torque = paper.get("max_torque_Nm")
    tracking = paper.get("max_tracking_error_mm")
    if torque is None and tracking is None:
        return "–"
    torque = torque if isinstance(torque, Sequence) or torque is None else [torque]
    text = _violations(None, None if torque is None else
                       [max(v - PAPER_TORQUE_LIMIT, 0.0) for v in torque if v is not None],
                       None if tracking is None else max(tracking - PAPER_TRACKING_LIMIT_MM, 0.0))
    missing = [name for name, value in (("torque", torque), ("tracking", tracking))
               if value is None]
    return f"{text} (the paper gives no {missing[0]})" if missing and text != "–" else text


def _paper_summary(paper: dict) -> str:
    parts = []
    for key, label in (("cost", "J"), ("max_deflection_mm", "max |delta| mm"),
                       ("deflection_range_mm", "delta min, max mm"),
                       ("mean_abs_deflection_mm", "mean |delta| mm"),
                       ("max_tracking_error_mm", "max tracking error mm"),
                       ("max_speed_rad_s", "max |dtheta_i| rad/s"),
                       ("max_torque_Nm", "max |tau_i| N m"),
                       ("deflection_peak_times_s", "deflection peaks s"),
                       ("first_deflection_peak_s", "first deflection peak s")):
        if key in paper:
            text = (_per_joint if key == "max_torque_Nm" else _as_written)(paper[key])
            parts.append(f"{label} {text}")
    if "remark" in paper:
        parts.append(paper["remark"])
    return "; ".join(parts) if parts else "–"
