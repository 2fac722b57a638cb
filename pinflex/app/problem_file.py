"""Problems described in TOML files, as ``pinflex solve PROBLEM.toml`` reads them.

A point-to-point problem (the paper's case 4, ``examples/case4.toml``)::

    kind = "point_to_point"          # optional: the default kind
    duration = 3.0                   # s
    start = { tip = [1.4, 0.0] }     # m, base frame; or { joints = [0.0, 0.0, 0.0] } in rad
    goal = { tip = [1.27, 0.1] }
    # goal_angles = [-0.52, 0.21, 0.75]   # optional: the goal's inverse kinematics to start from
    # torque_limit = 0.06            # optional, N m: one number or one per joint, enforced exactly
    # speed_limit = 0.5              # optional, rad/s: one number or one per joint
    # joint_limits = "urdf"          # optional: "urdf" (the default: the URDF's position range,
                                     # a hard stop), "none", or { lower = -1.5, upper = 1.5 } (rad:
                                     # numbers or one per joint) in its place
    # deflection_measure = "dynamic" # optional: what w_phi weighs under in-plane gravity,
                                     # "dynamic" (delta less its static value) or "total" (delta)
    # jerk_weight = 1e-2             # optional: the joint jerk as the control, weighted so in the
                                     # cost: the torque continuous, the holding torque at the ends
                                     # (pinflex.ocp.JointJerk; no torque limit with Pontryagin)

    [arm]
    model = "paper_arm"              # a bundled arm, or urdf = "my_arm.urdf" (relative to this file)
    n_modes = 2                      # optional: the URDF's by default
    # damping_ratio = 0.0            # optional: the URDF's by default
    # gravity = [0.0, 0.0, -9.81]    # optional, m/s^2 in the base frame: the URDF's by default
    # geometric_stiffening = false   # optional: the centrifugal stiffening (the URDF's by default)

    [weights]                        # running cost w_phi delta^2 + w_tau |tau|^2 + w_v |dtheta|^2
    w_phi = 50.0
    w_tau = 1.0
    w_v = 50.0

A path problem (the paper's case 8, ``examples/case8.toml``; ``examples/case8_elastic.toml``
in the elastic formulation): the tip follows a desired path sigma_d(t) rest to rest, its start
and end the path's own::

    kind = "path"
    duration = 3.0                   # s (for samples: the last sample time, or leave it out)
    formulation = "constrained"      # optional: "constrained" (the paper's, PathConstrained: the
                                     # rigid tip held on the path) or "elastic" (PathTracking: the
                                     # elastic tip tracked in the cost, no constraint)
    # goal_angles = [...]            # optional: the end's inverse kinematics to start from, rad
    # torque_limit = 0.06            # optional, elastic only: N m, a number or one per joint
    # speed_limit = 0.5              # optional, elastic only: rad/s, a number or one per joint
    # joint_limits = "urdf"          # optional, as for point to point
    # constraint_rate = 0.0          # optional, constrained only: Baumgarte rate omega_c, 1/s
    # regularisation = 1e-12         # optional, constrained only: epsilon, relative
    # deflection_measure = "dynamic" # optional: as for point to point
    # jerk_weight = 1e-2             # optional: as for point to point (constrained: solved by
                                     # direct collocation only, pinflex solve --direct)

    [path]                           # exactly one of:
    paper = true                     # the paper's arc (pinflex.paper.cases.paper_path), with
    start_angle = 0.05               #   optional start_angle, rad along it: by default 0.05
                                     #   (PAPER_START_NUDGE) when constrained, 0 when elastic
    # centre = [1.3, 0.0]            # an arc: centre (m), radius (m), start_angle and
    # radius = 0.1                   #   end_angle (rad, polar angles about the centre,
    # start_angle = 0.0              #   counter-clockwise when end_angle > start_angle)
    # end_angle = 1.86
    # centre = [1.3, 0.0]            # an arc through points: centre, start = [x, y] (sets the
    # start = [1.4, 0.0]             #   radius) and end = [x, y] (its polar angle ends the arc),
    # end = [1.27, 0.1]              #   optional clockwise = false
    # samples = "path.csv"           # samples: a CSV file (relative to this one) with a header
                                     #   line t,x,y and rows of s, m, m from t = 0 (SampledPath)
                                     # a spatial arm (the UR5, the Panda): points [x, y, z], an
                                     #   arc's normal = [nx, ny, nz] (needed with radius and
                                     #   angles, optional through points), samples t,x,y,z

    [arm]                            # as for point to point
    model = "paper_arm"

    [weights]                        # running cost w_phi delta^2 + w_tau |tau|^2 + w_e |e|^2
    w_phi = 1.0                      # (e: the elastic tip's error from the path)
    w_tau = 14.0
    w_e = 40.0

Every key is checked: an unknown key, a missing one or a value of the wrong type is a
:class:`pinflex.InputError` whose message names the file and the key (``'weights.w_phi'``) and,
for an unknown key, the allowed ones; malformed TOML gives tomllib's line and column, a bad
samples file its own name and line.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..errors import InputError, PinflexError, SingularPoseError
from ..model.arm import FlexibleArm, bundled_model
from ..ocp import (
    Joints,
    PathConstrained,
    PathTracking,
    PathWeights,
    PointToPoint,
    Tip,
    Weights,
)
from ..ocp.constraints.limits import URDF_RANGE
from ..ocp.costs.deflection import DEFLECTION_MEASURES
from ..ocp.paths import CircularArc, SampledPath, TipPath
from ..paper.cases import PAPER_START_NUDGE, paper_path

__all__ = ["FORMULATIONS", "KINDS", "parse_problem", "read_problem"]

_TOML_TYPES = {str: "a string", bool: "a boolean", int: "an integer", float: "a float",
               list: "an array", dict: "a table"}


def read_problem(path: str | Path) -> PointToPoint:
    """The problem described by the TOML file ``path`` (see the module docstring for the keys):
    a :class:`pinflex.PointToPoint`, or for ``kind = "path"`` a :class:`pinflex.PathConstrained`
    or :class:`pinflex.PathTracking` (both are PointToPoint problems too).

    Relative paths in the file (``arm.urdf``, ``path.samples``) are taken from the file's folder. Raises
    :class:`pinflex.InputError` for a missing or malformed file, and any :class:`PinflexError`
    of building the problem (an unreachable goal, a bad URDF) with the file's name in front.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"problem file not found: {path}" if not path.exists()
                         else f"problem file is not a file: {path}")
    try:
        with path.open("rb") as stream:
            document = tomllib.load(stream)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: malformed TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: malformed TOML: not UTF-8 text ({exc.reason} at byte "
                         f"{exc.start})") from None
    except OSError as exc:
        raise InputError(f"cannot read the problem file {path}: {exc.strerror}") from None
    return parse_problem(document, path.parent, source=str(path))


def parse_problem(document: dict, folder: str | Path = ".", source: str = "<problem>") -> PointToPoint:
    """The problem described by a parsed TOML document (a dict), relative paths taken from
    ``folder``; ``source`` names the document in error messages."""
    reader = _Reader(source, Path(folder))
    kind = document.get("kind", "point_to_point")
    if not isinstance(kind, str):
        raise InputError(reader.wrong_type("kind", kind, "a string"))
    if kind not in KINDS:
        raise InputError(f"{source}: unknown kind '{kind}' (supported: {', '.join(KINDS)})")
    try:
        problem = KINDS[kind](reader, document)
        if "jerk_weight" in document:
            problem = problem.with_jerk(reader.number(document, "jerk_weight"))
        return problem
    except PinflexError as exc:
        if str(exc).startswith(f"{source}:"):
            raise
        raise type(exc)(f"{source}: {exc}") from None


# ---------------------------------------------------------------------------------------------
# Reading values
# ---------------------------------------------------------------------------------------------


class _Reader:
    """Checks of keys and values, with messages that name the file and the key."""

    def __init__(self, source: str, folder: Path) -> None:
        self.source = source
        self.folder = folder

    def wrong_type(self, key: str, value: object, expected: str) -> str:
        kind = next((name for cls, name in _TOML_TYPES.items() if type(value) is cls),
                    type(value).__name__)
        return f"{self.source}: '{key}' must be {expected}, got {value!r} ({kind})"

    def keys(self, table: dict, allowed: tuple[str, ...], where: str = "",
             required: tuple[str, ...] = (), hints: dict[str, str] | None = None) -> None:
        """Refuse keys of ``table`` outside ``allowed`` and missing ``required`` ones;
        ``hints`` adds a word to the message for some unknown keys."""
        unknown = [key for key in table if key not in allowed]
        if unknown:
            place = f" in [{where}]" if where else ""
            names = ", ".join(f"'{key}'" for key in unknown)
            hint = next((hints[key] for key in unknown if hints and key in hints), "")
            raise InputError(f"{self.source}: unknown key{'s' if len(unknown) > 1 else ''} "
                             f"{names}{place} (allowed: {', '.join(allowed)})"
                             + (f"; {hint}" if hint else ""))
        for key in required:
            if key not in table:
                raise InputError(f"{self.source}: missing key '{_join(where, key)}'")

    def table(self, document: dict, key: str, where: str = "") -> dict:
        value = document[key]
        if not isinstance(value, dict):
            raise InputError(self.wrong_type(_join(where, key), value, "a table"))
        return value

    def number(self, table: dict, key: str, where: str = "", unit: str = "") -> float:
        value = table[key]
        if not _is_number(value):
            raise InputError(self.wrong_type(_join(where, key), value, "a number" + unit))
        return float(value)

    def numbers(self, table: dict, key: str, where: str = "", size: int | None = None,
                what: str = "") -> list[float]:
        value = table[key]
        if not (isinstance(value, list) and all(_is_number(v) for v in value)
                and (size is None or len(value) == size)):
            count = f"{size} numbers" if size is not None else "numbers"
            raise InputError(self.wrong_type(_join(where, key), value,
                                             f"an array of {count}{what}"))
        return [float(v) for v in value]

    def integer(self, table: dict, key: str, where: str = "") -> int:
        value = table[key]
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(self.wrong_type(_join(where, key), value, "an integer"))
        return value

    def string(self, table: dict, key: str, where: str = "") -> str:
        value = table[key]
        if not isinstance(value, str):
            raise InputError(self.wrong_type(_join(where, key), value, "a string"))
        return value

    def boolean(self, table: dict, key: str, where: str = "") -> bool:
        value = table[key]
        if not isinstance(value, bool):
            raise InputError(self.wrong_type(_join(where, key), value, "a boolean (true or false)"))
        return value

    def file(self, table: dict, key: str, where: str = "") -> Path:
        """A file named by a string, relative to the problem file's folder."""
        path = Path(self.string(table, key, where)).expanduser()
        return path if path.is_absolute() else self.folder / path

    def limit(self, table: dict, key: str, n_joints: int, unit: str,
              where: str = "") -> float | list[float] | None:
        """A limit: absent, one number for every joint, or an array of one per joint."""
        if key not in table:
            return None
        value = table[key]
        if isinstance(value, list):
            return self.numbers(table, key, where, size=n_joints,
                                what=f" (one per joint, {unit})")
        if not _is_number(value):
            raise InputError(self.wrong_type(_join(where, key), value, f"a number ({unit}) or an array of "
                                                         f"{n_joints} (one per joint)"))
        return float(value)

    def joint_limits(self, document: dict, n_joints: int) -> str | tuple | None:
        """``joint_limits``: absent or "urdf" (the URDF's range), "none", or a table of lower
        and upper (rad, a number or one per joint each); as the problems take it."""
        if "joint_limits" not in document:
            return URDF_RANGE
        value = document["joint_limits"]
        if isinstance(value, str) and value in (URDF_RANGE, "none"):
            return None if value == "none" else URDF_RANGE
        if not isinstance(value, dict):
            raise InputError(self.wrong_type("joint_limits", value, '"urdf", "none" or a table '
                                             "{ lower = .., upper = .. } (rad)"))
        self.keys(value, ("lower", "upper"), "joint_limits", required=("lower", "upper"))
        return tuple(self.limit(value, key, n_joints, "rad", where="joint_limits")
                     for key in ("lower", "upper"))


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


# ---------------------------------------------------------------------------------------------
# The parts of a problem
# ---------------------------------------------------------------------------------------------

_ARM_KEYS = ("urdf", "model", "n_modes", "damping_ratio", "gravity", "geometric_stiffening")
_END_KEYS = ("tip", "joints")
_WEIGHT_KEYS = ("w_phi", "w_tau", "w_v")


def _arm(reader: _Reader, document: dict) -> FlexibleArm:
    arm = reader.table(document, "arm")
    reader.keys(arm, _ARM_KEYS, "arm")
    if ("urdf" in arm) == ("model" in arm):
        raise InputError(f"{reader.source}: [arm] needs exactly one of 'urdf' (a file, relative "
                         "to this one) or 'model' (a bundled arm, e.g. 'paper_arm')")
    if "urdf" in arm:
        path = reader.file(arm, "urdf", "arm")
    else:
        path = bundled_model(reader.string(arm, "model", "arm"))
    n_modes = reader.integer(arm, "n_modes", "arm") if "n_modes" in arm else None
    damping = reader.number(arm, "damping_ratio", "arm") if "damping_ratio" in arm else None
    gravity = (tuple(reader.numbers(arm, "gravity", "arm", size=3, what=" (m/s^2)"))
               if "gravity" in arm else None)
    stiffening = (reader.boolean(arm, "geometric_stiffening", "arm")
                  if "geometric_stiffening" in arm else None)
    return FlexibleArm.from_urdf(path, n_modes=n_modes, damping_ratio=damping, gravity=gravity,
                                 geometric_stiffening=stiffening)


def _point_text(size: int) -> str:
    return "[x, y]" if size == 2 else "[x, y, z]"


def _end(reader: _Reader, document: dict, key: str, arm: FlexibleArm) -> Tip | Joints:
    end = reader.table(document, key)
    reader.keys(end, _END_KEYS, key)
    n_joints, size = arm.n_joints, arm.task_dimension
    if len(end) != 1:
        raise InputError(f"{reader.source}: '{key}' needs exactly one of 'tip' = "
                         f"{_point_text(size)} (m) or 'joints' = [{n_joints} angles] (rad)")
    if "tip" in end:
        return Tip(*reader.numbers(end, "tip", key, size=size, what=f" {_point_text(size)} (m)"))
    return Joints(*reader.numbers(end, "joints", key, size=n_joints, what=" (rad, one per joint)"))


def _goal_angles(reader: _Reader, document: dict, n_joints: int) -> list[float] | None:
    return (reader.numbers(document, "goal_angles", size=n_joints, what=" (rad, one per joint)")
            if "goal_angles" in document else None)


def _deflection_measure(reader: _Reader, document: dict) -> dict:
    """``deflection_measure`` (:class:`pinflex.ocp.costs.TipDeflection`), where the file gives
    one, as the problem's keyword."""
    if "deflection_measure" not in document:
        return {}
    measure = reader.string(document, "deflection_measure")
    if measure not in DEFLECTION_MEASURES:
        raise InputError(f"{reader.source}: 'deflection_measure' must be one of "
                         f"{list(DEFLECTION_MEASURES)} (delta less its static value under "
                         f"gravity, or delta), got {measure!r}")
    return {"deflection_measure": measure}


def _point_to_point(reader: _Reader, document: dict) -> PointToPoint:
    reader.keys(document, _POINT_TO_POINT_KEYS,
                required=("arm", "start", "goal", "duration", "weights"),
                hints={"path": "a path problem needs kind = \"path\""})
    arm = _arm(reader, document)
    start = _end(reader, document, "start", arm)
    goal = _end(reader, document, "goal", arm)
    duration = reader.number(document, "duration", unit=" (s)")
    table = reader.table(document, "weights")
    reader.keys(table, _WEIGHT_KEYS, "weights", required=_WEIGHT_KEYS)
    weights = Weights(*(reader.number(table, name, "weights") for name in _WEIGHT_KEYS))
    return PointToPoint(arm, start, goal, duration, weights,
                        goal_angles=_goal_angles(reader, document, arm.n_joints),
                        torque_limit=reader.limit(document, "torque_limit", arm.n_joints, "N m"),
                        speed_limit=reader.limit(document, "speed_limit", arm.n_joints, "rad/s"),
                        joint_limits=reader.joint_limits(document, arm.n_joints),
                        **_deflection_measure(reader, document))


_POINT_TO_POINT_KEYS = ("kind", "arm", "start", "goal", "duration", "weights", "goal_angles",
                        "torque_limit", "speed_limit", "joint_limits", "deflection_measure",
                        "jerk_weight")


# ---------------------------------------------------------------------------------------------
# The path problem
# ---------------------------------------------------------------------------------------------

#: The path problem's formulations (``formulation = ...``), each with what it is.
FORMULATIONS = {
    "constrained": "the paper's: the rigid tip held on the path (PathConstrained)",
    "elastic": "the elastic tip tracked in the cost, no constraint (PathTracking)",
}
_PATH_KEYS = ("kind", "arm", "path", "duration", "formulation", "weights", "goal_angles",
              "torque_limit", "speed_limit", "joint_limits", "constraint_rate", "regularisation",
              "deflection_measure", "jerk_weight")
_PATH_WEIGHT_KEYS = ("w_phi", "w_tau", "w_e")
#: Keys that belong to one formulation only: the formulation, and why.
_ONE_FORMULATION = {
    "torque_limit": ("elastic", "the constrained formulation (the rigid tip held on the path) "
                                "takes no torque or speed limits"),
    "speed_limit": ("elastic", "the constrained formulation (the rigid tip held on the path) "
                               "takes no torque or speed limits"),
    "constraint_rate": ("constrained", "it stabilises the rigid tip's path constraint, which "
                                       "the elastic formulation does not have"),
    "regularisation": ("constrained", "it regularises the rigid tip's path constraint, which "
                                      "the elastic formulation does not have"),
}

# The forms of [path]: (name, keys it needs, optional keys, keys that only it has)
_PATH_FORMS = (
    ("an arc", ("centre", "radius", "start_angle", "end_angle"), ("normal",),
     ("radius", "end_angle")),
    ("an arc through points", ("centre", "start", "end"), ("clockwise", "normal"),
     ("start", "end", "clockwise")),
    ("the paper's path", ("paper",), ("start_angle",), ("paper",)),
    ("samples", ("samples",), (), ("samples",)),
)
_PATH_TABLE_KEYS = tuple(dict.fromkeys(key for _, needed, optional, _ in _PATH_FORMS
                                       for key in (*needed, *optional)))
_PATH_CHOICE = ("[path] needs exactly one of: an arc (centre, radius, start_angle, end_angle), "
                "an arc through points (centre, start, end, optional clockwise), the paper's "
                "(paper = true, optional start_angle) or samples (samples = \"path.csv\")")


def _path_problem(reader: _Reader, document: dict) -> PathTracking:
    reader.keys(document, _PATH_KEYS, required=("arm", "path", "weights"),
                hints={"start": "a path problem starts and ends where its [path] does",
                       "goal": "a path problem starts and ends where its [path] does"})
    formulation = (reader.string(document, "formulation") if "formulation" in document
                   else "constrained")
    if formulation not in FORMULATIONS:
        choices = " or ".join(f"'{name}' ({what})" for name, what in FORMULATIONS.items())
        raise InputError(f"{reader.source}: 'formulation' must be {choices}, got {formulation!r}")
    for key, (owner, why) in _ONE_FORMULATION.items():
        if key in document and owner != formulation:
            raise InputError(f"{reader.source}: '{key}' is for formulation = \"{owner}\" only: "
                             f"{why}")
    table = reader.table(document, "weights")
    reader.keys(table, _PATH_WEIGHT_KEYS, "weights", required=_PATH_WEIGHT_KEYS)
    weights = PathWeights(*(reader.number(table, name, "weights") for name in _PATH_WEIGHT_KEYS))
    arm = _arm(reader, document)
    path = _path(reader, document, formulation, arm.task_dimension)
    goal_angles = _goal_angles(reader, document, arm.n_joints)
    joint_limits = reader.joint_limits(document, arm.n_joints)
    measure = _deflection_measure(reader, document)
    if formulation == "elastic":
        return PathTracking(arm, path, weights, goal_angles=goal_angles,
                            torque_limit=reader.limit(document, "torque_limit", arm.n_joints, "N m"),
                            speed_limit=reader.limit(document, "speed_limit", arm.n_joints, "rad/s"),
                            joint_limits=joint_limits, **measure)
    options = {key: reader.number(document, key) for key in ("constraint_rate", "regularisation")
               if key in document}
    options.update(measure)
    try:
        return PathConstrained(arm, path, weights, goal_angles=goal_angles,
                               joint_limits=joint_limits, **options)
    except SingularPoseError as exc:
        raise InputError(f"{reader.source}: {exc}; in this file: [path] start_angle = "
                         f"{PAPER_START_NUDGE:g} (as pinflex.paper_case starts the paper's arc), or "
                         "formulation = \"elastic\"") from None


def _path(reader: _Reader, document: dict, formulation: str, size: int = 2) -> TipPath:
    """The desired tip path of [path] (and the top-level duration), its points of ``size``
    (the arm's task dimension) coordinates."""
    table = reader.table(document, "path")
    reader.keys(table, _PATH_TABLE_KEYS, "path")
    forms = [form for form in _PATH_FORMS if any(key in table for key in form[3])]
    if len(forms) != 1:
        if len(forms) > 1:
            mixed = " and ".join(f"{name} ({', '.join(k for k in only if k in table)})"
                                 for name, _, _, only in forms)
            raise InputError(f"{reader.source}: [path] mixes {mixed}: {_PATH_CHOICE}")
        raise InputError(f"{reader.source}: {_PATH_CHOICE}")
    name, needed, optional, _ = forms[0]
    for key in table:
        if key not in needed + optional:
            raise InputError(f"{reader.source}: 'path.{key}' does not belong to {name} (which "
                             f"takes {', '.join(needed + optional)})")
    reader.keys(table, needed + optional, "path", required=needed)
    if name == "samples":
        return _sampled_path(reader, document, reader.file(table, "samples", "path"), size)
    if "duration" not in document:
        raise InputError(f"{reader.source}: missing key 'duration'")
    duration = reader.number(document, "duration", unit=" (s)")
    try:
        if name == "the paper's path":
            if not reader.boolean(table, "paper", "path"):
                raise InputError(f"{reader.source}: 'path.paper' = false describes no path: "
                                 "set it true for the paper's arc, or describe another one")
            default = PAPER_START_NUDGE if formulation == "constrained" else 0.0
            start = (reader.number(table, "start_angle", "path", " (rad)")
                     if "start_angle" in table else default)
            return paper_path(duration, start_angle=start)
        point = {key: reader.numbers(table, key, "path", size=size,
                                     what=f" {_point_text(size)} (m)")
                 for key in ("centre", "start", "end") if key in table}
        normal = (reader.numbers(table, "normal", "path", size=3, what=" [nx, ny, nz]")
                  if "normal" in table else None)
        if name == "an arc":
            return CircularArc(point["centre"], reader.number(table, "radius", "path", " (m)"),
                               reader.number(table, "start_angle", "path", " (rad)"),
                               reader.number(table, "end_angle", "path", " (rad)"), duration,
                               normal=normal)
        clockwise = reader.boolean(table, "clockwise", "path") if "clockwise" in table else False
        return CircularArc.through(point["centre"], point["start"], point["end"], duration,
                                   clockwise=clockwise, normal=normal)
    except InputError as exc:
        if str(exc).startswith(f"{reader.source}:"):
            raise
        raise InputError(f"{reader.source}: [path]: {exc}") from None


def _sampled_path(reader: _Reader, document: dict, csv: Path, size: int = 2) -> SampledPath:
    """The samples of a CSV file (header t,x,y; rows s, m, m; with a z column for a spatial
    arm, ``size`` 3) and the duration they fix."""
    columns = ["t", "x", "y", "z"][:size + 1]
    header_text, units = ",".join(columns), ", ".join(["s"] + ["m"] * size)
    count = "three" if size == 2 else "four"
    where = f"{reader.source}: path samples {csv}"
    if not csv.is_file():
        raise InputError(f"{where}: {'not found' if not csv.exists() else 'not a file'}")
    try:
        text = csv.read_text(encoding="utf-8-sig")    # with or without the BOM that Excel writes
    except UnicodeDecodeError as exc:
        raise InputError(f"{where}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except OSError as exc:
        raise InputError(f"{where}: cannot read it: {exc.strerror}") from None
    rows = [(number, line.strip()) for number, line in enumerate(text.splitlines(), 1)
            if line.strip() and not line.lstrip().startswith("#")]
    if not rows:
        raise InputError(f"{where}: empty (expected a header line {header_text} and rows of "
                         "numbers)")
    number, header = rows[0]
    if [field.strip().lower() for field in header.split(",")] != columns:
        raise InputError(f"{where}, line {number}: the header must name the columns "
                         f"{header_text} ({units}), got {header!r}")
    values = []
    for number, line in rows[1:]:
        try:
            row = [float(field) for field in line.split(",")]
        except ValueError:
            row = []
        if len(row) != size + 1 or not all(math.isfinite(v) for v in row):
            raise InputError(f"{where}, line {number}: expected {count} numbers "
                             f"{', '.join(columns)} ({units}), got {line!r}")
        values.append(row)
    samples = np.array(values).reshape(-1, size + 1)
    try:
        path = SampledPath(samples[:, 0], samples[:, 1:])
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None
    if "duration" in document:
        duration = reader.number(document, "duration", unit=" (s)")
        if not math.isclose(duration, path.duration, rel_tol=1e-9, abs_tol=1e-12):
            raise InputError(f"{reader.source}: 'duration' = {duration:g} s differs from the last "
                             f"sample time {path.duration:g} s of {csv}: leave it out, or make "
                             "them equal")
    return path


#: The problem kinds a file can describe (``kind = ...``), each with its reader.
KINDS: dict[str, Callable[[_Reader, dict], PointToPoint]] = {"point_to_point": _point_to_point,
                                                             "path": _path_problem}
