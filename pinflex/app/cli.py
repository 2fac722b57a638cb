"""The ``pinflex`` command line.

    pinflex reproduce [--out DIR] [--cases 1,2,...] [--tol T] [--modes M] [--no-html]
                      [--formulation {constrained,elastic}] [--validate]
                                         the paper's cases: solutions, figures, animations, tables
    pinflex solve PROBLEM.toml [--out DIR] [--tol T] [--time-limit S] [--no-html]
                               [--no-joint-limits]
                                         a problem described in a TOML file (pinflex.app.problem_file)
    pinflex sweep (PROBLEM.toml | --case K) --grid w_phi=1,10,100 [--grid ...] [--points FILE.toml]
                  [--out DIR] [--tol T] [--workers N] [--restart] [--objectives a,b,c]
                                         solve a problem over a grid of weights: measures, Pareto set
    pinflex animate SOLUTION [-o OUT.html] [--magnification X] [--fps F]
                                         a saved solution as an HTML animation
    pinflex validate SOLUTION [--out DIR] [--modes M,..] [--stiffened M,..] [--elements 8,16,..] [--step S]
                     [--window S] [--tolerance X]
                                         its joint motion replayed on Exudyn's exact beam
    pinflex model [URDF] [--modes M]     the arm's joints, masses, beam data and frequencies
    pinflex urdf PARAMS.toml [-o OUT]    write an arm's URDF from a parameter table

User errors print one line on stderr and exit with status 2; a solve that does not converge
exits with status 1 after writing its files, with the reason on stderr. Progress goes to stderr,
results to stdout.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NoReturn

import numpy as np
import pinocchio as pin

from ..errors import ConvergenceWarning, InputError, MethodUnavailableError, PinflexError
from ..model.arm import FlexibleArm, bundled_model
from ..model.beam import EulerBernoulliBeam
from ..model.description import ArmParameters, write_urdf
from ..model.spatial_beam import SpatialBeam
from ..ocp.constraints import joint_range_of
from ..paper.cases import CASES, FORMULATIONS
from ..results.solution import Solution, load_solution, npz_path
from ..solvers import solve
from ..solvers.direct import solve_direct
from ..solvers.strategy import TIME_LIMIT
from ..viz.visualisation import export_html
from .interruption import INTERRUPTED, interruptible, said
from .outputs import kept_elsewhere, writable_file, writable_folder
from .problem_file import read_problem

PROBLEM_FILE_HELP = """\
problem file (TOML; examples/case4.toml is the paper's case 4):
  kind = "point_to_point"        optional, the default
  duration = 3.0                 s
  start = {tip = [1.4, 0.0]}     m, or {joints = [0.0, 0.0, 0.0]} rad
  goal = {tip = [1.27, 0.1]}
  goal_angles = [...]            optional: the goal's inverse kinematics to start from, rad
  torque_limit = 0.06            optional, N m: a number or one per joint (exact)
  speed_limit = 0.5              optional, rad/s: a number or one per joint
  joint_limits = "urdf"          optional: the URDF's position range (the default, a hard
                                 stop), "none", or {lower = -1.5, upper = 1.5} rad instead
  [arm]
  model = "paper_arm"            a bundled arm, or urdf = "arm.urdf" (relative to the file)
  n_modes = 2                    optional; damping_ratio, gravity = [x, y, z] optional too
  [weights]
  w_phi = 50.0                   running cost w_phi delta^2 + w_tau |tau|^2 + w_v |dtheta|^2
  w_tau = 1.0
  w_v = 50.0

path problem file (examples/case8.toml is the paper's case 8, case8_elastic.toml the same
elastic): the tip follows [path] rest to rest, from its start to its end
  kind = "path"
  duration = 3.0                 s (samples: their last time, or leave it out)
  formulation = "constrained"    optional: the paper's, the rigid tip held on the path; or
                                 "elastic": the elastic tip tracked in the cost, no constraint
  goal_angles = [...]            optional, as above
  torque_limit, speed_limit      optional, elastic only, as above
  joint_limits                   optional, as above
  constraint_rate = 0.0          optional, constrained only: Baumgarte rate, 1/s
  regularisation = 1e-12         optional, constrained only: relative epsilon
  [path]                         exactly one of:
  paper = true                     the paper's arc; optional start_angle (rad along it;
                                   default 0.05 constrained, since (1.4, 0) is singular, else 0)
  centre = [1.3, 0.0]              an arc: centre, radius (m), start_angle, end_angle (rad)
  centre, start = [x, y], end      an arc through points; optional clockwise = false
  samples = "path.csv"             a CSV file (relative to the file): header t,x,y; s, m, m
  [arm]                          as above
  [weights]
  w_phi = 1.0                    running cost w_phi delta^2 + w_tau |tau|^2 + w_e |e|^2,
  w_tau = 14.0                   e the elastic tip's error from the path
  w_e = 40.0
"""
DEFAULT_MAGNIFICATION = 10.0
DEFAULT_OUT = "pinflex-results"
#: The paper's cases (pinflex.paper.cases).
PAPER_CASES = CASES


def _describe(arm: FlexibleArm) -> str:
    model = arm.model
    flexible = ", ".join(f"'{link.name}'" for link in arm.flexible_links)
    plural = "s" if len(arm.flexible_links) > 1 else ""
    lines = [f"arm '{model.name}' from {arm.source}",
             f"  {arm.n_joints} revolute joints, flexible link{plural} {flexible}, "
             f"{arm.n_modes} modes: q = [theta_1..{arm.n_joints}, phi_1..{arm.n_modes}]",
             f"  gravity (base frame): {np.array2string(arm.gravity, precision=4)} m/s^2",
             "",
             f"  {'joint':10s} {'link':>10s} {'mass kg':>9s} {'com x m':>9s} {'Izz@com':>10s}"
             f" {'|tau| max':>10s} {'|dtheta| max':>12s} {'theta range':>17s}"]
    links = {}
    lower, upper = joint_range_of(arm)
    for frame in model.frames:
        if frame.type == pin.FrameType.BODY:
            links.setdefault(frame.parentJoint, frame.name)
    for i, j in enumerate(arm.pin_joints):
        inertia = model.inertias[j]
        lines.append(
            f"  {model.names[j]:10s} {links[j]:>10s} {inertia.mass:9.5f} {inertia.lever[0]:9.5f} "
            f"{inertia.inertia[2, 2]:10.6f} {arm.effort_limit[i]:10.4g} "
            f"{arm.velocity_limit[i]:12.4g} {_range_text(lower[i], upper[i]):>17s}")
    lines.append("  (rigid bodies as Pinocchio merged them: bar and hub; what a flexible link "
                 "carries rides its deformed tip; kg, m, kg m^2, N m, rad/s, rad: the URDF's "
                 "position range, kept by default)")
    for link in arm.flexible_links:
        lines += _describe_beam(link.name, link.beam)
    theta0 = np.zeros(arm.n_joints)
    lines += ["", f"  stretched tip sigma(0) = {np.array2string(arm.rigid_tip(theta0), precision=4)}"
              f" m, total rigid mass {sum(i.mass for i in model.inertias[1:]):.5f} kg"]
    return "\n".join(lines)


def _describe_beam(name: str, beam) -> list[str]:
    """The lines of one flexible link: its beam and its clamped-loaded modes (a spatial beam's
    by family: each bending plane's, then torsion's)."""
    if isinstance(beam, SpatialBeam):
        return _describe_spatial_beam(name, beam)
    lines = ["", f"  flexible link '{name}' (Euler-Bernoulli beam, clamped, loaded at the tip):",
             f"    L = {beam.length:g} m, EI = {beam.flexural_rigidity:.6g} N m^2, "
             f"rho*A = {beam.mass_per_length:.6g} kg/m, beam mass = {beam.mass:.6g} kg",
             f"    tip load m = {beam.tip_mass:g} kg (mu = {beam.mass_ratio:.4f}), "
             f"J = {beam.tip_inertia:g} kg m^2, damping ratio = {beam.damping_ratio:g}",
             ""]
    return lines + _bending_table(beam)


def _bending_table(beam: EulerBernoulliBeam, first: int = 1) -> list[str]:
    """The mode table of one bending family, its modes numbered from ``first``."""
    lines = [f"  {'mode':>6s} {'beta L':>10s} {'omega rad/s':>12s} {'f Hz':>9s} {'a_j kg':>9s} "
             f"{'b_j kg m':>9s} {'Mphi_jj kg':>11s}"]
    for j in range(beam.n_modes):
        omega = beam.natural_frequencies[j]
        lines.append(f"  {first + j:6d} {beam.eigenvalues[j]:10.6f} {omega:12.4f} "
                     f"{omega / (2 * np.pi):9.4f} {beam.a[j]:9.5f} {beam.b[j]:9.5f} "
                     f"{beam.modal_mass[j, j]:11.5f}")
    return lines


def _describe_spatial_beam(name: str, beam: SpatialBeam) -> list[str]:
    """A spatial link's lines: the beam, then each family's modes, labelled, numbered as the
    link's modal coordinates [phi_y, phi_z, theta] (omega rad/s, f = omega / 2 pi Hz)."""
    y = beam.bending_y
    lines = ["", f"  flexible link '{name}' (spatial Euler-Bernoulli beam, clamped, loaded at "
                 "the tip; its clamp frame: x the beam, y = e1, z = e2):",
             f"    L = {beam.length:g} m, rho*A = {y.mass_per_length:.6g} kg/m, beam mass = "
             f"{y.mass:.6g} kg, tip load m = {y.tip_mass:g} kg (mu = {y.mass_ratio:.4f}), "
             f"damping ratio = {beam.damping_ratio:g}"]
    first = 1
    for label, family, about in (("bending along y (e1)", y, "z"),
                                 ("bending along z (e2)", beam.bending_z, "y")):
        if family is None:
            lines += ["", f"  {label}: rigid (no modes)"]
            continue
        lines += ["", f"  {label}: EI = {family.flexural_rigidity:.6g} N m^2, tip J about "
                      f"{about} = {family.tip_inertia:g} kg m^2"]
        lines += _bending_table(family, first)
        first += family.n_modes
    shaft = beam.torsion
    if shaft is None:
        return [*lines, "", "  torsion about x: rigid (no modes)"]
    lines += ["", f"  torsion about x: GJ = {shaft.torsional_rigidity:.6g} N m^2, rho*I_p = "
                  f"{shaft.polar_inertia_per_length:.6g} kg m, tip J about x = "
                  f"{shaft.tip_inertia:g} kg m^2",
              f"  {'mode':>6s} {'lambda':>10s} {'omega rad/s':>12s} {'f Hz':>9s} "
              f"{'c_k kg m^2':>11s} {'Mtheta_kk':>11s}"]
    for k in range(shaft.n_modes):
        omega = shaft.natural_frequencies[k]
        lines.append(f"  {first + k:6d} {shaft.eigenvalues[k]:10.6f} {omega:12.4f} "
                     f"{omega / (2 * np.pi):9.4f} {shaft.line_c[k]:11.4e} "
                     f"{shaft.modal_mass[k, k]:11.4e}")
    return lines


def _range_text(lower: float, upper: float) -> str:
    """'lower..upper' (rad), 'none' without a range; one side only: '-inf..1.000'."""
    if not (np.isfinite(lower) or np.isfinite(upper)):
        return "none"
    return f"{lower:.3f}..{upper:.3f}"


def _cmd_model(args: argparse.Namespace) -> int:
    path = Path(args.urdf) if args.urdf else bundled_model("paper_arm")
    arm = FlexibleArm.from_urdf(path, n_modes=args.modes)
    print(_describe(arm))
    return 0


def _cmd_urdf(args: argparse.Namespace) -> int:
    params = ArmParameters.from_toml(args.params)
    out = writable_file(Path(args.output) if args.output else Path(args.params).with_suffix(".urdf"))
    write_urdf(params, out)
    print(f"wrote {out} ({len(params.links)} links, flexible '{params.link_names[-1]}')")
    return 0


def _progress(quiet: bool) -> Callable[[str], None] | None:
    """Progress lines on stderr (flushed at once: a run can take minutes), or none."""
    if quiet:
        return None

    def say(line: str) -> None:
        print(line, file=sys.stderr, flush=True)

    return say


def _folder(path: Path) -> Path:
    """An output folder, created and checked writable before the work (:class:`InputError`)."""
    return writable_folder(path)


def _check(args: argparse.Namespace) -> None:
    """Options checked before a solve that may take minutes, not after it."""
    if not 0.0 < args.tol < 1.0:
        raise InputError(f"--tol must lie in (0, 1), got {args.tol:g}")
    if not (np.isfinite(args.magnification) and args.magnification > 0.0):
        raise InputError(f"--magnification must be a positive number, got {args.magnification:g}")


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from ..paper.reproduction import reproduce  # matplotlib is imported only by the verbs that draw

    _check(args)
    _folder(Path(args.out))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)  # said below, once per case
        results = reproduce(args.out, cases=args.cases, tol=args.tol, html=not args.no_html,
                            progress=_progress(args.quiet), n_modes=args.modes,
                            magnification=args.magnification, formulation=args.formulation,
                            validate=args.validate)
    for entry in results["cases"]:
        k, status = entry["case"], entry["status"]
        if "metrics" in entry:
            m = entry["metrics"]
            tracking = (f", max tracking error {m['max_tracking_error_mm']:.2f} mm"
                        if "max_tracking_error_mm" in m else "")
            print(f"case {k}: {status}, J = {m['cost']:.6g}, max |delta| "
                  f"{m['max_deflection_mm']:.3f} mm{tracking}, branch {m['branch']} "
                  f"({entry['seconds']:.1f} s)")
        else:
            print(f"case {k}: {status} ({' '.join(entry['reason'].split())})")
    failed = _validation_summary(results.get("validation") or {})
    out = Path(args.out)
    print(f"wrote {out / 'results.md'} and {out / 'results.json'} ({results['seconds']:.1f} s)")
    for entry in results["cases"]:
        if entry["case"] in results["not_converged"]:
            print(f"pinflex reproduce: case {entry['case']} did not converge: "
                  f"{' '.join(entry['reason'].split())}", file=sys.stderr)
    for k in failed:
        found = results["validation"][k]
        print(f"pinflex reproduce: the validation of case {k}: {found['status']}: "
              f"{found['message']}", file=sys.stderr)
    return 0 if results["converged"] and not failed else 1


def _validation_summary(found: dict) -> list[int]:
    """One line per validated case and model on stdout; the cases whose validation is not ok."""
    for k, v in found.items():
        ref = v["reference"]
        for model in v["models"]:
            print(f"case {k} on Exudyn ({ref['elements']} elements, step {ref['step_s']:g} s): "
                  f"peak {ref['peak_mm']:.4f} mm, {model['model']} {model['peak_mm']:.4f} mm, "
                  f"largest difference {model['max_difference_percent_of_peak']:.3f} % of the "
                  f"peak, residual {ref['residual_mm']:.4f} / {model['residual_mm']:.4f} mm")
    return [k for k, v in found.items() if v["status"] != "ok"]


def _cmd_solve(args: argparse.Namespace) -> int:
    _check(args)
    if not (np.isfinite(args.time_limit) and args.time_limit > 0.0):
        raise InputError(f"--time-limit must be a positive number of seconds, got "
                         f"{args.time_limit:g}")
    path = Path(args.problem)
    problem = read_problem(path)
    if args.no_joint_limits:
        problem = problem.with_joint_limits(None)
    print(f"{path}: {problem.describe()}")
    if args.check:
        return 0
    out = _folder(Path(args.out) if args.out else path.parent / path.stem)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)  # said below
        guess = None
        if args.direct:
            direct = solve_direct(problem, 100)
            print(direct.summary())
            if notice := direct.limit_notice():
                print(f"note: the direct solution {notice}")
            guess = direct if direct.converged else None
        try:
            solution = solve(problem, tol=args.tol, branches=not args.single_branch,
                             progress=_progress(args.quiet), guess=guess,
                             time_limit=args.time_limit)
        except MethodUnavailableError as exc:
            if not args.direct:
                raise InputError(f"{exc} (pinflex solve --direct)") from None
            # the direct solution is the result: Pontryagin's principle cannot take the problem
            solution = Solution.from_direct(direct, {"pontryagin_failure": {
                "kind": "unavailable", "reason": str(exc)}})
    try:
        written = _solve_files(solution, out, path.stem, args)
    except (OSError, PinflexError) as exc:  # the place failed after the check: keep the work
        raise kept_elsewhere(solution, path.stem, out, exc) from None
    print(solution.summary())
    print(f"wrote {len(written)} files to {out}: " + ", ".join(p.name for p in written))
    notice = solution.limit_notice()
    if notice:
        print(f"note: the motion {notice}")
    if notice := solution.end_torque_notice():
        print(f"note: the torque {notice}")
    if solution.method == "direct":
        failed = solution.diagnostics["pontryagin_failure"]
        why = ("Pontryagin's principle cannot take this problem" if failed["kind"] == "unavailable"
               else "Pontryagin's solve did not converge")
        print(f"pinflex solve: solved by direct collocation (100 intervals); {why}: "
              f"{' '.join(failed['reason'].split())}", file=sys.stderr)
    if not solution.converged:
        reason = solution.diagnostics.get("failure", "solve reported no reason")
        print(f"pinflex solve: not converged (the files say so): {' '.join(reason.split())}",
              file=sys.stderr)
        return 1
    return 0


def _solve_files(solution, out: Path, stem: str, args: argparse.Namespace) -> list[Path]:
    """What 'pinflex solve' writes in ``out``: the solution, its figures, its animation."""
    from ..viz.plots import save_figures

    npz = solution.save(out / stem)
    written = [npz, npz.with_suffix(".json"), *save_figures(solution, out)]
    if not args.no_html:
        written.append(export_html(solution, out / f"{stem}.html",
                                   magnification=args.magnification, light=args.light))
    return written


def _grid_option(text: str) -> tuple[str, list[float]]:
    """'w_phi=1,10,100': a weight's name and its values."""
    name, sep, values = text.partition("=")
    try:
        numbers = [float(v) for v in values.split(",") if v.strip()]
    except ValueError:
        numbers = []
    if not sep or not name.strip() or not numbers:
        raise argparse.ArgumentTypeError(f"not a weight and its values: {text!r} (e.g. "
                                         "w_phi=1,10,100)")
    return name.strip(), numbers


def _sweep_weights(args: argparse.Namespace, problem) -> dict | list:
    """The weight sets of 'pinflex sweep': --grid options, or a TOML file holding a [grid]
    table (weight = [values]) or [[points]] (one table of weights each)."""
    import tomllib

    if args.points and args.grid:
        raise InputError("give either --grid or --points, not both")
    if args.grid:
        grid: dict[str, list[float]] = {}
        for name, values in args.grid:
            if name in grid:
                raise InputError(f"--grid {name} given twice")
            grid[name] = values
        return grid
    if not args.points:
        raise InputError("no weights to sweep: give --grid w_phi=1,10,100 (repeatable) or "
                         "--points FILE.toml")
    path = Path(args.points)
    try:
        table = tomllib.loads(path.read_text())
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML: {exc}") from None
    if ("grid" in table) == ("points" in table):
        raise InputError(f"{path}: needs exactly one of a [grid] table or [[points]] tables")
    if "grid" in table:
        grid = table["grid"]
        if not isinstance(grid, dict) or not all(isinstance(v, list) for v in grid.values()):
            raise InputError(f"{path}: [grid] maps each weight to a list of values")
        return grid
    kind = problem.weights_type
    points = table["points"]
    if not isinstance(points, list) or not all(isinstance(p, dict) for p in points):
        raise InputError(f"{path}: [[points]] must be tables of weights")
    base = vars(problem.weights)
    try:
        return [kind(**dict(base, **point)) for point in points]
    except TypeError as exc:
        raise InputError(f"{path}: a point names an unknown weight ({exc}); {kind.__name__} has "
                         f"{', '.join(base)}") from None


def _cmd_sweep(args: argparse.Namespace) -> int:
    from ..model.arm import load_paper_arm
    from ..paper.cases import paper_case
    from .sweeps import DEFAULT_OBJECTIVES, OBJECTIVES, sweep, weight_points

    if not 0.0 < args.tol < 1.0:
        raise InputError(f"--tol must lie in (0, 1), got {args.tol:g}")
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be a positive integer, got {args.workers}")
    objectives = tuple(o.strip() for o in args.objectives.split(",")) if args.objectives \
        else DEFAULT_OBJECTIVES
    for name in (*objectives, args.x, args.y):
        if name is not None and name not in OBJECTIVES:
            raise InputError(f"unknown measure {name!r}: expected one of {', '.join(OBJECTIVES)}")
    if (args.problem is None) == (args.case is None):
        raise InputError("give a problem file or --case K (not both)")
    if args.problem is not None:
        if args.modes is not None:
            raise InputError("--modes goes with --case (a problem file sets its arm's n_modes)")
        problem = read_problem(args.problem)
        default_out = Path(args.problem).parent / f"{Path(args.problem).stem}-sweep"
    else:
        if args.case not in PAPER_CASES:
            raise InputError(f"the paper has cases 1 to 8, got {args.case}")
        if args.modes is not None and args.modes < 1:
            raise InputError(f"--modes must be a positive integer, got {args.modes}")
        arm = load_paper_arm() if args.modes is None else load_paper_arm(n_modes=args.modes)
        problem = paper_case(args.case, arm)
        default_out = Path(f"case{args.case}-sweep")
    weights = _sweep_weights(args, problem)
    weight_points(problem, weights)  # checked before anything is printed or solved
    out = _folder(Path(args.out) if args.out else default_out)
    print(f"{problem.describe()}")
    result = sweep(problem, weights, out=out, tol=args.tol, resume=not args.restart,
                   progress=_progress(args.quiet), objectives=objectives,
                   branches=not args.single_branch, max_workers=args.workers)
    plot = result.save_plot(out / "tradeoff.png", x=args.x, y=args.y)
    print(result.table())
    print(f"Pareto set ({', '.join(objectives)}): points "
          f"{', '.join(str(i) for i in result.pareto) or 'none'}")
    print(f"wrote {out / 'sweep.jsonl'}, {out / 'points'}/ and {plot} ({result.seconds:.1f} s)")
    for record in result.failed:
        print(f"pinflex sweep: point {record['index']} ({_weights_line(record['weights'])}) "
              f"failed: {' '.join(str(record['reason']).split())}", file=sys.stderr)
    return 0 if result.converged else 1


def _weights_line(weights: dict) -> str:
    return ", ".join(f"{name}={value:g}" for name, value in weights.items())


def _cmd_animate(args: argparse.Namespace) -> int:
    path = Path(args.solution)
    try:
        solution = load_solution(path)
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, PinflexError):
            raise
        raise InputError(f"{path} is not a pinflex solution (or of another version): "
                         f"{type(exc).__name__}: {exc}") from None
    out = writable_file(Path(args.output) if args.output else path.with_suffix(".html"))
    page = export_html(solution, out, magnification=args.magnification, fps=args.fps,
                       light=args.light)
    verdict = "" if solution.converged else "; the solution did NOT converge"
    print(f"wrote {page} ({solution.t[-1] - solution.t[0]:g} s at {args.fps:g} fps, deflection "
          f"magnified {args.magnification:g} times{verdict})")
    return 0


def _loaded(path: Path):
    """A saved solution, or an :class:`InputError` saying the file is not one."""
    try:
        return load_solution(path)
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, PinflexError):
            raise
        raise InputError(f"{path} is not a pinflex solution (or of another version): "
                         f"{type(exc).__name__}: {exc}") from None


def _cmd_validate(args: argparse.Namespace) -> int:
    from ..validation import validate
    from ..validation.exudyn_replay import import_exudyn

    import_exudyn()    # before reading anything: the one-line install hint
    for name in ("step", "tolerance", "window"):
        value = getattr(args, name)
        if value is not None and not (np.isfinite(value) and value > 0.0):
            raise InputError(f"--{name} must be a positive number, got {value:g}")
    path = Path(args.solution)
    solution = _loaded(path)
    stem = Path(npz_path(path)).stem
    out = _folder(Path(args.out) if args.out else path.parent)
    validation = validate(solution, modes=args.modes, elements=args.elements, step=args.step,
                          tolerance=args.tolerance, window=args.window, label=stem,
                          stiffened=args.stiffened)
    out.mkdir(parents=True, exist_ok=True)   # checked writable above, which leaves no folder
    written = validation.save(out / f"{stem}_validation")
    print(validation.table())
    print(f"wrote {', '.join(str(p) for p in written)} ({validation.wall:.1f} s)")
    if validation.status != "ok":
        print(f"pinflex validate: {validation.status}: {validation.message}", file=sys.stderr)
        return 1
    return 0


def _number_list(text: str) -> list[int]:
    """'2,6': positive whole numbers."""
    try:
        numbers = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        numbers = []
    if not numbers or min(numbers) < 1:
        raise argparse.ArgumentTypeError(f"not a list of positive whole numbers: {text!r} "
                                         "(e.g. 6 or 4,6)")
    return numbers


def _case_list(text: str) -> tuple[int, ...]:
    """'1,2,4' or '1-4,6': the paper's case numbers, in order."""
    cases: list[int] = []
    for part in text.split(","):
        part = part.strip()
        try:
            if "-" in part:
                first, last = (int(v) for v in part.split("-"))
                numbers = list(range(first, last + 1))
            else:
                numbers = [int(part)]
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a list of case numbers: {text!r} (e.g. 1,2,4 "
                                             "or 1-4)") from None
        for k in numbers:
            if k not in PAPER_CASES:
                raise argparse.ArgumentTypeError(f"the paper has cases 1 to 8, got {k}")
            if k not in cases:
                cases.append(k)
    if not cases:
        raise argparse.ArgumentTypeError("no case given")
    return tuple(cases)


class _Parser(argparse.ArgumentParser):
    """argparse's parser, whose errors are one line (its own print the usage first) and exit
    with status 2; the subcommands' parsers are of this class too."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())} (see {self.prog} -h)\n")


def _reproduce_verb(sub: argparse._SubParsersAction) -> None:
    """``pinflex reproduce``."""
    parser = sub.add_parser(
        "reproduce", help="solve the paper's cases and compare them with its figures",
        description="Solve the paper's cases (1-4 point to point, 5-8 the path problem) into one "
                    "folder: each case's solution (case<k>.npz/.json), its figures "
                    "(figures/*.png, and the cases of each example overlaid), an HTML animation "
                    "per case, results.json with each case's measures and results.md with them "
                    "beside the paper's. A case whose problem cannot be built is recorded as not "
                    "available. Progress on stderr; exit status 1 if a case did not converge.")
    parser.add_argument("--out", default=DEFAULT_OUT, metavar="DIR",
                        help=f"folder to write (created; default ./{DEFAULT_OUT})")
    parser.add_argument("--cases", type=_case_list, default=PAPER_CASES, metavar="LIST",
                        help="the cases to solve, e.g. 1,2,4 or 1-4 (default: all, 1-8)")
    parser.add_argument("--tol", type=float, default=1e-6,
                        help="solve_bvp tolerance of the final solve (default 1e-6)")
    parser.add_argument("--modes", type=int, default=None, metavar="M",
                        help="assumed modes of the paper arm's beam (default: the bundled arm's 2)")
    parser.add_argument("--formulation", choices=FORMULATIONS, default="constrained",
                        help="of the path cases 5-8: 'constrained', the paper's (the rigid tip held "
                             "on the path, from 0.05 rad along the arc: its start is singular), or "
                             "'elastic' (the elastic tip tracked in the cost, no constraint); "
                             "default constrained")
    parser.add_argument("--no-html", action="store_true", help="write no HTML animations")
    parser.add_argument("--validate", action="store_true",
                        help="replay cases 2, 4 and 8 on Exudyn's geometrically exact beam after "
                             "solving (pip install 'pinflex[validate]'; see 'pinflex validate')")
    parser.add_argument("--magnification", type=float, default=DEFAULT_MAGNIFICATION, metavar="X",
                        help=f"deflection magnification in the animations (default "
                             f"{DEFAULT_MAGNIFICATION:g})")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    parser.set_defaults(run=_cmd_reproduce)


def _solve_verb(sub: argparse._SubParsersAction) -> None:
    """``pinflex solve``."""
    parser = sub.add_parser(
        "solve", help="solve a problem described in a TOML file",
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=PROBLEM_FILE_HELP,
        description="Solve the optimal-control problem described in PROBLEM.toml and write the\n"
                    "solution (.npz/.json), its figures (.png) and an HTML animation. Exit status\n"
                    "1 if the solve did not converge (the files are written all the same and say\n"
                    "so), 2 for an error in the file.")
    parser.add_argument("problem", metavar="PROBLEM.toml", help="the problem file")
    parser.add_argument("--out", metavar="DIR",
                        help="folder to write (default: beside the file, named after it)")
    parser.add_argument("--tol", type=float, default=1e-6,
                        help="solve_bvp tolerance of the final solve (default 1e-6)")
    parser.add_argument("--no-html", action="store_true", help="write no HTML animation")
    _light_option(parser)
    parser.add_argument("--magnification", type=float, default=DEFAULT_MAGNIFICATION, metavar="X",
                        help=f"deflection magnification in the animation (default "
                             f"{DEFAULT_MAGNIFICATION:g})")
    parser.add_argument("--single-branch", action="store_true",
                        help="solve from the goal's own inverse kinematics only (goal_angles, or the "
                             "one nearest the start) instead of one guess per elbow branch: faster, "
                             "but it may miss the cheapest optimum")
    parser.add_argument("--direct", action="store_true",
                        help="start Pontryagin's solver from the direct solution (Hermite-Simpson "
                             "on 100 intervals, IPOPT) of the problem's own guess, instead of the "
                             "cheapest of one per elbow branch (the default)")
    parser.add_argument("--time-limit", type=float, default=TIME_LIMIT, metavar="S",
                        help=f"stop the solve after S seconds and report it as not converged "
                             f"(default {TIME_LIMIT:g})")
    parser.add_argument("--no-joint-limits", action="store_true",
                        help="do not keep the joint angles within the URDF's position range (or "
                             "the file's joint_limits); a motion beyond it is still reported")
    parser.add_argument("--check", action="store_true",
                        help="read and check the file, print the problem it describes, and stop")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    parser.set_defaults(run=_cmd_solve)


def _sweep_verb(sub: argparse._SubParsersAction) -> None:
    """``pinflex sweep``."""
    parser = sub.add_parser(
        "sweep", help="solve a problem over a grid or a list of weight sets",
        description="Solve a problem (a TOML file, or the paper's --case K) for each weight set "
                    "of a grid (--grid, repeatable: the product of the values) or of a list "
                    "(--points FILE.toml: a [grid] table of weight = [values], or [[points]] "
                    "tables), in parallel, neighbouring weights warm-starting each other. "
                    "Writes DIR/sweep.jsonl (one line per finished point), DIR/points/ (each "
                    "solution) and DIR/tradeoff.png; prints each point's measures and the Pareto "
                    "set. Rerun the same command to resume an interrupted sweep. Exit status 1 "
                    "if a point failed (the others are kept), 2 for an error in the input.")
    parser.add_argument("problem", nargs="?", metavar="PROBLEM.toml",
                        help="the problem file (see 'pinflex solve -h'); or --case")
    parser.add_argument("--case", type=int, metavar="K", help="the paper's case K (1-8) instead")
    parser.add_argument("--modes", type=int, default=None, metavar="M",
                        help="with --case: assumed modes of the paper arm (default 2)")
    parser.add_argument("--grid", type=_grid_option, action="append", default=[], metavar="W=V,V,..",
                        help="a weight and its values, e.g. --grid w_phi=1,10,100 (repeatable; the "
                             "weights not given keep the problem's)")
    parser.add_argument("--points", metavar="FILE.toml", help="the weight sets from a TOML file")
    parser.add_argument("--out", metavar="DIR", help="folder to write (default: beside the file, "
                                                      "<name>-sweep, or ./case<K>-sweep)")
    parser.add_argument("--tol", type=float, default=1e-6,
                        help="solve_bvp tolerance of each final solve (default 1e-6)")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="processes (default: the CPUs, at most 4)")
    parser.add_argument("--objectives", metavar="A,B,..",
                        help="the measures of the Pareto set, minimised (default "
                             "peak_deflection_mm,torque_energy,peak_speed_rad_s)")
    parser.add_argument("--x", metavar="MEASURE", help="the plot's x axis (default the first objective)")
    parser.add_argument("--y", metavar="MEASURE", help="the plot's y axis (default the second)")
    parser.add_argument("--restart", action="store_true",
                        help="start afresh instead of resuming the sweep found in DIR")
    parser.add_argument("--single-branch", action="store_true",
                        help="cold starts from the goal's own inverse kinematics only (faster)")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    parser.set_defaults(run=_cmd_sweep)


def _animate_verb(sub: argparse._SubParsersAction) -> None:
    """``pinflex animate``."""
    parser = sub.add_parser(
        "animate", help="write a saved solution as an HTML animation",
        description="Write a solution saved by pinflex (SOLUTION.npz with its .json, as "
                    "'pinflex solve' and 'pinflex reproduce' write them) as a self-contained "
                    "HTML page animating the arm (meshcat's viewer, no server needed).")
    parser.add_argument("solution", metavar="SOLUTION[.npz|.json]", help="the saved solution")
    parser.add_argument("-o", "--output", metavar="OUT.html",
                        help="page to write (default: beside the solution, .html)")
    parser.add_argument("--magnification", type=float, default=DEFAULT_MAGNIFICATION, metavar="X",
                        help=f"factor on the beam's deflection in the drawing (default "
                             f"{DEFAULT_MAGNIFICATION:g})")
    parser.add_argument("--fps", type=float, default=30.0,
                        help="keyframes per second of motion time (default 30)")
    _light_option(parser)
    parser.set_defaults(run=_cmd_animate)


def _light_option(parser: argparse.ArgumentParser) -> None:
    """--light: a spatial arm's page with its collision meshes (about 1.1 MB instead of 3.5
    and 6.1 MB for the UR5 and the Panda)."""
    parser.add_argument("--light", action="store_true",
                        help="draw a spatial arm with its URDF's collision meshes, a page of "
                             "about 1.1 MB instead of 3.5 to 6 MB (no effect on a planar arm)")


def _validate_verb(sub: argparse._SubParsersAction) -> None:
    """``pinflex validate``."""
    from ..validation.validation import ELEMENTS, STEP, TOLERANCE

    parser = sub.add_parser(
        "validate", help="replay a saved solution's joint motion on Exudyn's exact beam",
        description="Replay the joint motion of a saved solution on an independent, geometrically "
                    "exact model of the flexible link (Exudyn's ANCF cable; pip install "
                    "'pinflex[validate]'), the joints held after the end for a window, and compare "
                    "the tip deflection (the tip's offset at right angles to the undeformed link): "
                    "the peak, the largest difference relative to the peak, the residual vibration "
                    "after the end. Writes <name>_validation.json and .png. Exit status 1 if "
                    "Exudyn's solver failed or did not converge, 2 for an error in the input.")
    parser.add_argument("solution", metavar="SOLUTION[.npz|.json]", help="the saved solution")
    parser.add_argument("--out", metavar="DIR", help="folder to write (default: the solution's)")
    parser.add_argument("--modes", type=_number_list, default=[], metavar="M,..",
                        help="also replay the motion on the same arm with M assumed modes")
    parser.add_argument("--stiffened", type=_number_list, default=[], metavar="M,..",
                        help="also replay it with M modes and geometric stiffening")
    parser.add_argument("--elements", type=_number_list, default=list(ELEMENTS), metavar="N,..",
                        help=f"the element counts to refine through (default "
                             f"{','.join(map(str, ELEMENTS))})")
    parser.add_argument("--step", type=float, default=STEP, metavar="S",
                        help=f"Exudyn's first time step, halved until converged (default {STEP:g})")
    parser.add_argument("--tolerance", type=float, default=TOLERANCE, metavar="X",
                        help=f"the change relative to the peak that ends a refinement (default "
                             f"{TOLERANCE:g})")
    parser.add_argument("--window", type=float, default=None, metavar="S",
                        help="seconds after the end with the joints held (default: two periods "
                             "of the first mode, at least 2)")
    parser.set_defaults(run=_cmd_validate)


def _model_verb(sub: argparse._SubParsersAction) -> None:
    """``pinflex model``."""
    parser = sub.add_parser("model", help="print an arm's joints, masses, beam data and frequencies",
                            description="Print an arm's joints, masses, beam data and natural "
                                        "frequencies (the bundled paper arm by default).")
    parser.add_argument("urdf", nargs="?", help="URDF with a <pinflex> element (default: the "
                                                "bundled paper arm)")
    parser.add_argument("--modes", type=int, default=None,
                        help="number of assumed modes (default: the file's)")
    parser.set_defaults(run=_cmd_model)


def _urdf_verb(sub: argparse._SubParsersAction) -> None:
    """``pinflex urdf``."""
    parser = sub.add_parser("urdf", help="write an arm's URDF from a TOML parameter table",
                            description="Write an arm's URDF (with its <pinflex> element) from a "
                                        "TOML parameter table; see models/*.toml.")
    parser.add_argument("params", help="parameter table (.toml)")
    parser.add_argument("-o", "--output", help="URDF to write (default: beside the table)")
    parser.set_defaults(run=_cmd_urdf)


#: The verbs, each adding its subcommand and options, in the order --help lists them.
VERBS = (_reproduce_verb, _solve_verb, _sweep_verb, _animate_verb, _validate_verb, _model_verb,
         _urdf_verb)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="pinflex",
        description="Dynamics and optimal trajectories of flexible redundant planar arms.")
    parser.add_argument("--version", action="version",
                        version=f"pinflex {__import__('pinflex').__version__} (pinocchio "
                                f"{pin.__version__})")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for verb in VERBS:
        verb(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    interrupted = f"pinflex {args.command}: interrupted"
    try:
        with interruptible(interrupted):
            status = args.run(args)
            sys.stdout.flush()  # a reader gone shows here, where it is handled, not at the exit
            return status
    except PinflexError as exc:
        message = " ".join(str(exc).split())  # one line, whatever the exception holds
        print(f"pinflex {args.command}: error: {message}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # the reader of stdout has gone (pinflex model | head -3): nothing more to say to it,
        # and nothing to say about it; stdout on /dev/null, so that the exit's flush is quiet
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as exc:  # a place that failed after the checks (a disk full meanwhile)
        where = f" {exc.filename}" if exc.filename else ""
        print(f"pinflex {args.command}: error: cannot use{where}: {exc.strerror or exc}",
              file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        said(interrupted)
        return INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
