"""The result of an optimal-control solve: trajectories, cost, measures, diagnostics, files.

A :class:`Solution` is sampled on the solver's final mesh joined with a uniform grid of 601
instants, so peaks in the thin boundary layers at the ends and plots both come out right.
Everything derived (tau, u, delta, tips, H, cost) is recomputed from the state and costate by
the problem itself, so a loaded solution is the same object as the one that was saved.
"""

from __future__ import annotations

import hashlib
import json
import os
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.integrate import cumulative_simpson, simpson

from ..errors import InputError, PinflexError
from ..io.atomic import atomic_path, write_json
from ..io.serialisation import problem_from_dict, problem_to_dict
from ..methods.pontryagin import Pontryagin, Relaxation
from ..ocp.problem import Problem
from .direct_solution import DirectSolution
from .measures import TrajectoryMeasures

__all__ = ["Solution", "json_value", "load_solution"]

#: 2: the problem as given, with the relaxation solved beside it (1: the relaxed problem).
FORMAT_VERSION = 2


@dataclass
class Solution(TrajectoryMeasures):
    """An optimal (or failed) trajectory of a :class:`pinflex.Problem` by Pontryagin's principle.

    Arrays (n_t samples, N joints, M modes, n = N + M): t (n_t,) s; x (n_t, 2n) states
    [theta, phi, dtheta, dphi]; ``state`` (n_t, n_state) the problem's own, x or, where the
    joint jerk is the control (``problem.jerk``), [x, u], whose ``jerk`` (n_t, N) rad/s^3 is
    then the control; costate (n_t, n_state); u (n_t, N) joint accelerations, rad/s^2;
    tau (n_t, N) N m; delta (n_t,) tip deflection, m; rigid_tip, elastic_tip (n_t, 2) m;
    hamiltonian (n_t,). Scalars: cost J, cost_terms (J split by term), converged.
    ``diagnostics`` holds the solver's account: stages, continuation steps, branches tried.
    ``relaxation``: what Pontryagin's principle solved in place of the problem's own weights and
    limits (:class:`pinflex.methods.pontryagin.Relaxation`: the limits' smooth treatment at the
    end of the continuation, say), as :func:`pinflex.solve` sets it; None: the problem's own.
    ``controls`` (n_t, N): the control (joint accelerations, or jerks) of a direct-collocation
    solution
    (:meth:`from_direct`; the limits hard bounds, the costates estimated from the NLP's
    multipliers), from which tau and the cost are computed; None (Pontryagin's): u* from the
    costates. ``method`` says which.
    """

    problem: Problem
    t: np.ndarray
    x: np.ndarray
    costate: np.ndarray
    parameters: np.ndarray
    converged: bool
    branch: str = ""
    diagnostics: dict = field(default_factory=dict)
    relaxation: Relaxation | None = None
    controls: np.ndarray | None = None

    def __post_init__(self) -> None:
        problem = self.problem
        canonical = Pontryagin(problem, self.relaxation)
        arm = problem.arm
        nj = arm.n_joints
        #: the problem's own state (n_t, n_state): x, or [x, u] where the jerk is the control
        self.state = self.x
        self.x = self.state[:, :arm.nx]
        along = canonical.along(self.state, self.costate, self.t, self.controls)
        self.u, self.tau, self.hamiltonian = along.u, along.tau, along.hamiltonian
        #: the joint jerk (n_t, N) rad/s^3 where it is the control, else None
        self.jerk = None if problem.jerk is None else along.control
        #: each flexible link's tip deflection (n_t, F); delta the last link's (n_t,)
        self.deflections = self.x[:, nj:arm.nq] @ arm.deflection_matrix.T
        self.delta = self.deflections[:, arm.tip_deflection_row]
        data = canonical.data
        self.elastic_tip = arm.elastic_tip_batch(self.x[:, :arm.nq], data)[0]
        still = np.zeros_like(self.theta)
        self.rigid_tip = arm.rigid_tip_motion_batch(self.theta, still, still, data)["position"]
        self.cost = float(simpson(along.running, x=self.t))
        self.cost_terms = {name: float(simpson(values, x=self.t))
                           for name, values in along.terms.items()}

    @classmethod
    def from_direct(cls, direct: DirectSolution, diagnostics: dict | None = None) -> Solution:
        """A converged direct-collocation solution as a Solution of its problem (on its
        collocation points, the limits hard bounds, no relaxation), ``method`` "direct"."""
        problem = direct.problem
        control = direct.u if problem.jerk is None else direct.jerk
        return cls(problem, direct.t, direct.state, direct.costate, direct.parameters,
                   converged=direct.converged, branch=problem.branch_label(direct.theta[-1]),
                   diagnostics={} if diagnostics is None else diagnostics,
                   relaxation=Relaxation.of(problem).free(), controls=control)

    @property
    def method(self) -> str:
        """"pontryagin" (the canonical system solved) or "direct" (direct collocation)."""
        return "pontryagin" if self.controls is None else "direct"

    # ------------------------------------------------------------------ measures
    @property
    def path_length(self) -> float:
        """Length of the rigid tip's path sigma(theta(t)) (m)."""
        return float(np.sum(np.linalg.norm(np.diff(self.rigid_tip, axis=0), axis=1)))

    @property
    def elastic_path_length(self) -> float:
        """Length of the elastic tip's path (m)."""
        return float(np.sum(np.linalg.norm(np.diff(self.elastic_tip, axis=0), axis=1)))

    def deflection_peaks(self) -> tuple[float, float]:
        """Times (s) of the largest |delta| in the first and in the second half of the motion."""
        half = self.t <= 0.5 * self.t[-1]
        first = self.t[half][np.argmax(np.abs(self.delta[half]))]
        second = self.t[~half][np.argmax(np.abs(self.delta[~half]))]
        return float(first), float(second)

    @property
    def hamiltonian_variation(self) -> float:
        """max |H - median H| relative to max(|median H|, J / T): H is constant on an optimum of
        an autonomous problem, so this measures how well the necessary conditions hold. For a
        problem that depends on time, dH/dt = dH/dt|explicit along an optimum, and the
        variation is that of H - int_0^t dH/dt|explicit dt instead."""
        conserved = self.hamiltonian
        if self.problem.time_varying:
            partial = Pontryagin(self.problem, self.relaxation).hamiltonian_time_partial(
                self.x, self.costate, self.t)
            conserved = conserved - cumulative_simpson(partial, x=self.t, initial=0.0)
        centre = float(np.median(conserved))
        scale = max(abs(centre), abs(self.cost) / self.t[-1], 1e-300)
        return float(np.max(np.abs(conserved - centre)) / scale)

    def metrics(self) -> dict:
        """The measures as plain numbers (for tables and JSON)."""
        first, second = self.deflection_peaks()
        violations = self.limit_violations()
        return {
            "converged": self.converged, "method": self.method, "branch": self.branch,
            "cost": self.cost,
            "cost_terms": self.cost_terms,
            "max_deflection_mm": 1e3 * self.max_deflection,
            "deflection_peak_times_s": [first, second],
            "max_speed_rad_s": self.max_speed.tolist(),
            "max_torque_Nm": self.max_torque.tolist(),
            "end_torque_jump_Nm": self.end_torque_jumps.tolist(),
            "torque_violation_Nm": violations["torque"].tolist(),
            "speed_violation_rad_s": violations["speed"].tolist(),
            "joint_violation_rad": violations["joints"].tolist(),
            "joint_violation_time_s": [None if np.isnan(t) else float(t)
                                       for t in self.joint_range_excess()[1]],
            "path_length_m": self.path_length,
            "elastic_path_length_m": self.elastic_path_length,
            "hamiltonian_variation": self.hamiltonian_variation,
            # wrapped into (-pi, pi] where the URDF's joint is continuous (the state is not)
            "initial_joint_angles_rad": self.problem.arm.wrap_angles(self.theta[0]).tolist(),
            "final_joint_angles_rad": self.problem.arm.wrap_angles(self.theta[-1]).tolist(),
            **self._path_metrics(),
        }

    def _path_metrics(self) -> dict:
        """For a problem that follows a path: the elastic tip's tracking error and the rigid
        tip's deviation from the desired path, their maxima in mm."""
        if self.problem.desired_tip is None:
            return {}
        desired = self.problem.desired_tip(self.t)
        error = np.linalg.norm(self.elastic_tip - desired, axis=1)
        deviation = np.linalg.norm(self.rigid_tip - desired, axis=1)
        return {"max_tracking_error_mm": 1e3 * float(error.max()),
                "max_path_deviation_mm": 1e3 * float(deviation.max())}

    def summary(self) -> str:
        m = self.metrics()
        verdict = "converged" if self.converged else "NOT CONVERGED"
        if self.method == "direct":
            verdict += " (by direct collocation)"
        terms = ", ".join(f"{k} {v:.4g}" for k, v in self.cost_terms.items())
        return (f"{verdict}, branch {self.branch}: J = {self.cost:.6g} ({terms}); "
                f"max |delta| {m['max_deflection_mm']:.3f} mm at "
                f"{m['deflection_peak_times_s'][0]:.3f} / {m['deflection_peak_times_s'][1]:.3f} s; "
                f"max |dtheta| {np.round(self.max_speed, 3).tolist()} rad/s; max |tau| "
                f"{np.round(self.max_torque, 4).tolist()} N m; H variation "
                f"{self.hamiltonian_variation:.1e}")

    def __repr__(self) -> str:
        return f"Solution({self.summary()})"

    # ------------------------------------------------------------------ files
    def save(self, path: str | Path) -> Path:
        """Write ``path`` (.npz: the arrays) and ``path`` with .json (problem, measures,
        diagnostics, and the arrays' SHA-256 as ``arrays_sha256``). :func:`load_solution` reads
        both back. Each file is written whole or not at all (:mod:`pinflex.io.atomic`), the
        JSON last: a JSON whose digest is not the npz's marks a pair that a kill left half
        replaced. An :class:`OSError` (a full disk, a read-only folder) propagates."""
        path = npz_path(path)
        # everything that can fail for other reasons than the disk, before the first write
        meta = {"format": FORMAT_VERSION, "problem": problem_to_dict(self.problem),
                "relaxation": None if self.relaxation is None else self.relaxation.to_dict(),
                "converged": self.converged, "method": self.method, "branch": self.branch,
                "metrics": self.metrics(),
                "diagnostics": self.diagnostics}
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(path) as partial:
            np.savez_compressed(partial, t=self.t, x=self.state, costate=self.costate,
                                parameters=self.parameters, u=self.u, tau=self.tau,
                                delta=self.delta, hamiltonian=self.hamiltonian,
                                **({} if self.controls is None else {"controls": self.controls}))
            meta["arrays_sha256"] = file_digest(partial)
        write_json(path.with_suffix(".json"), meta, default=json_value)
        return path


def npz_path(path: str | Path) -> Path:
    """A solution's array file: ``path`` with .npz in place of .npz or .json, else after its
    name (so that "run-0.05" is "run-0.05.npz", not "run-0.npz")."""
    if not isinstance(path, str | os.PathLike) or isinstance(path, bytes):
        raise InputError(f"a solution's path must be a str or Path, got {type(path).__name__}")
    path = Path(path)
    if path.name in ("", ".", ".."):
        raise InputError(f"a solution's path must name a file, got {str(path)!r}")
    if path.suffix in (".npz", ".json"):
        return path.with_suffix(".npz")
    return path.with_name(path.name + ".npz")


def file_digest(path: str | Path) -> str:
    """The SHA-256 of a file's bytes, as hex: what ties a saved solution's JSON to its npz."""
    with open(path, "rb") as stream:
        return hashlib.file_digest(stream, "sha256").hexdigest()


def load_solution(path: str | Path) -> Solution:
    """Read a solution written by :meth:`Solution.save` (the problem is rebuilt from the JSON).

    A file that is missing, truncated or not what :meth:`Solution.save` writes (arrays of
    inconsistent shapes, times that do not increase, non-finite values in a converged solution)
    is an :class:`~pinflex.errors.InputError` naming the file and the defect; so is a pair whose
    JSON holds another npz's digest (a save that a kill left half done)."""
    path = npz_path(path)
    meta_path = path.with_suffix(".json")
    if not path.is_file() or not meta_path.is_file():
        raise InputError(f"no saved solution at {path} (needs {path.name} and {meta_path.name})")
    meta = _read_meta(meta_path)
    digest = meta.get("arrays_sha256")
    if digest is not None and digest != file_digest(path):
        raise InputError(f"{path} is not the array file that {meta_path.name} was saved with (its "
                         "SHA-256 differs): the pair is half replaced or edited")
    arrays = _read_arrays(path)
    try:
        problem = problem_from_dict(meta["problem"])
        relaxation = meta.get("relaxation")
        relaxation = None if relaxation is None else Relaxation.from_dict(relaxation)
    except PinflexError as exc:
        raise InputError(f"{meta_path} is not a pinflex solution: its problem cannot be "
                         f"rebuilt: {exc}") from None
    except (AttributeError, KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{meta_path} is not a pinflex solution: its problem or relaxation is "
                         f"incomplete or malformed ({type(exc).__name__}: {exc})") from None
    _check_arrays(arrays, problem, meta["converged"], path)
    branch, diagnostics = meta.get("branch", ""), meta.get("diagnostics", {})
    if not (isinstance(branch, str) and isinstance(diagnostics, dict)):
        raise InputError(f"{meta_path} is not a pinflex solution: 'branch' must be a string "
                         "and 'diagnostics' a mapping")
    return Solution(problem, arrays["t"], arrays["x"], arrays["costate"], arrays["parameters"],
                    converged=meta["converged"], branch=branch, diagnostics=diagnostics,
                    relaxation=relaxation, controls=arrays.get("controls"))


#: The arrays a solution file must hold (the others are recomputed on loading), and those it
#: may hold (a direct solution's joint accelerations).
_SAVED_ARRAYS = ("t", "x", "costate", "parameters")
_OPTIONAL_ARRAYS = ("controls",)


def _read_meta(meta_path: Path) -> dict:
    """The JSON beside a solution's arrays: a mapping of a known format, with a problem and a
    converged flag."""
    try:
        meta = json.loads(meta_path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise InputError(f"{meta_path} is not a pinflex solution: not readable JSON "
                         f"({exc})") from None
    if not isinstance(meta, dict):
        raise InputError(f"{meta_path} is not a pinflex solution: its JSON is a "
                         f"{type(meta).__name__}, not an object")
    if meta.get("format") not in (1, FORMAT_VERSION):
        raise InputError(f"{meta_path} is not a pinflex solution: unknown format "
                         f"{meta.get('format')!r}")
    missing = [key for key in ("problem", "converged") if key not in meta]
    if missing:
        raise InputError(f"{meta_path} is not a pinflex solution: missing "
                         f"{', '.join(missing)}")
    if not isinstance(meta["converged"], bool):
        raise InputError(f"{meta_path} is not a pinflex solution: 'converged' must be true or "
                         f"false, got {meta['converged']!r}")
    return meta


def _read_arrays(path: Path) -> dict[str, np.ndarray]:
    """The saved arrays of a .npz, read at once (a truncated archive fails here, named)."""
    if not zipfile.is_zipfile(path):
        raise InputError(f"{path} is not a solution archive (.npz): not a zip file (truncated, "
                         "or another kind of file)")
    try:
        with zipfile.ZipFile(path) as archive:
            damaged = archive.testzip()       # numpy reads a member without checking its CRC
        if damaged is not None:
            raise zipfile.BadZipFile(f"its member {damaged} fails its CRC check")
        with np.load(path, allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in _SAVED_ARRAYS + _OPTIONAL_ARRAYS
                      if name in archive.files}
    except (OSError, EOFError, ValueError, zipfile.BadZipFile, zlib.error) as exc:
        # zipfile, zlib and numpy each fail on a damaged archive in their own way
        raise InputError(f"{path} is not a readable solution archive (.npz): "
                         f"{type(exc).__name__}: {exc}") from None
    missing = [name for name in _SAVED_ARRAYS if name not in arrays]
    if missing:
        raise InputError(f"{path}: the archive lacks the arrays {', '.join(missing)}")
    for name, array in arrays.items():
        if array.dtype.kind not in "iuf":
            raise InputError(f"{path}: array {name} holds {array.dtype}, not numbers")
    return {name: array.astype(float) for name, array in arrays.items()}


def _check_arrays(arrays: dict[str, np.ndarray], problem: Problem, converged: bool,
                  path: Path) -> None:
    """Shapes t (n_t,), x and costate (n_t, 2n), parameters (n_p,) of ``problem``; t finite and
    strictly increasing; a converged solution finite throughout, from t = 0 to the duration."""
    t = arrays["t"]
    if t.ndim != 1 or t.size < 2:
        raise InputError(f"{path}: t must be a 1-D array of at least 2 times, got shape {t.shape}")
    expected = {"x": (t.size, problem.n_state), "costate": (t.size, problem.n_state),
                "parameters": (problem.n_parameters,), "controls": (t.size, problem.n_control)}
    for name, shape in expected.items():
        if name in arrays and arrays[name].shape != shape:
            raise InputError(f"{path}: {name} has shape {arrays[name].shape}, but the problem and "
                             f"t give {shape}")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0.0):
        raise InputError(f"{path}: t is not finite and strictly increasing (it runs from "
                         f"{t[0]:g} to {t[-1]:g} s)")
    if not converged:
        return
    for name in _SAVED_ARRAYS:
        if not np.all(np.isfinite(arrays[name])):
            raise InputError(f"{path}: {name} has non-finite values, which a converged solution "
                             "cannot have")
    span = 1e-9 * problem.duration
    if abs(t[0]) > span or abs(t[-1] - problem.duration) > span:
        raise InputError(f"{path}: t runs from {t[0]:g} to {t[-1]:g} s, but a converged solution "
                         f"spans the problem's [0, {problem.duration:g}] s")


def json_value(value: object) -> object:
    """``json.dumps``'s ``default``: numpy arrays and scalars as plain lists and numbers,
    anything else as its text."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return str(value)
