"""Problems described in TOML files, as ``pinflex solve PROBLEM.toml`` reads them.

A point-to-point problem (the paper's case 4, ``examples/case4.toml``)::

    kind = "point_to_point"          # optional: the only kind so far (a future "path" adds [path])
    duration = 3.0                   # s
    start = { tip = [1.4, 0.0] }     # m, base frame; or { joints = [0.0, 0.0, 0.0] } in rad
    goal = { tip = [1.27, 0.1] }
    # goal_angles = [-0.52, 0.21, 0.75]   # optional: the goal's inverse kinematics to start from
    # torque_limit = 0.06            # optional, N m: one number or one per joint, enforced exactly
    # speed_limit = 0.5              # optional, rad/s: one number or one per joint

    [arm]
    model = "paper_arm"              # a bundled arm, or urdf = "my_arm.urdf" (relative to this file)
    n_modes = 2                      # optional: the URDF's by default
    # damping_ratio = 0.0            # optional: the URDF's by default
    # gravity = [0.0, 0.0, -9.81]    # optional, m/s^2 in the base frame: the URDF's by default

    [weights]                        # running cost w_phi delta^2 + w_tau |tau|^2 + w_v |dtheta|^2
    w_phi = 50.0
    w_tau = 1.0
    w_v = 50.0

Every key is checked: an unknown key, a missing one or a value of the wrong type is a
:class:`pinflex.InputError` whose message names the file and the key (``'weights.w_phi'``) and,
for an unknown key, the allowed ones; malformed TOML gives tomllib's line and column.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable
from pathlib import Path

from .arm import FlexibleArm, bundled_model
from .errors import InputError, PinflexError
from .problems import Joints, PointToPoint, Tip, Weights

__all__ = ["KINDS", "parse_problem", "read_problem"]

_TOML_TYPES = {str: "a string", bool: "a boolean", int: "an integer", float: "a float",
               list: "an array", dict: "a table"}


def read_problem(path: str | Path) -> PointToPoint:
    """The problem described by the TOML file ``path`` (see the module docstring for the keys).

    Relative paths in the file (``arm.urdf``) are taken from the file's folder. Raises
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
    if kind in _PLANNED:
        raise InputError(f"{source}: kind '{kind}' ({_PLANNED[kind]}) is not supported yet "
                         f"(supported: {', '.join(KINDS)})")
    if kind not in KINDS:
        raise InputError(f"{source}: unknown kind '{kind}' (supported: {', '.join(KINDS)})")
    try:
        return KINDS[kind](reader, document)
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
             required: tuple[str, ...] = ()) -> None:
        """Refuse keys of ``table`` outside ``allowed`` and missing ``required`` ones."""
        unknown = [key for key in table if key not in allowed]
        if unknown:
            place = f" in [{where}]" if where else ""
            names = ", ".join(f"'{key}'" for key in unknown)
            raise InputError(f"{self.source}: unknown key{'s' if len(unknown) > 1 else ''} "
                             f"{names}{place} (allowed: {', '.join(allowed)})")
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

    def limit(self, table: dict, key: str, n_joints: int, unit: str) -> float | list[float] | None:
        """A limit: absent, one number for every joint, or an array of one per joint."""
        if key not in table:
            return None
        value = table[key]
        if isinstance(value, list):
            return self.numbers(table, key, size=n_joints, what=f" (one per joint, {unit})")
        if not _is_number(value):
            raise InputError(self.wrong_type(key, value, f"a number ({unit}) or an array of "
                                                         f"{n_joints} (one per joint)"))
        return float(value)


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


# ---------------------------------------------------------------------------------------------
# The parts of a problem
# ---------------------------------------------------------------------------------------------

_ARM_KEYS = ("urdf", "model", "n_modes", "damping_ratio", "gravity")
_END_KEYS = ("tip", "joints")
_WEIGHT_KEYS = ("w_phi", "w_tau", "w_v")


def _arm(reader: _Reader, document: dict) -> FlexibleArm:
    arm = reader.table(document, "arm")
    reader.keys(arm, _ARM_KEYS, "arm")
    if ("urdf" in arm) == ("model" in arm):
        raise InputError(f"{reader.source}: [arm] needs exactly one of 'urdf' (a file, relative "
                         "to this one) or 'model' (a bundled arm, e.g. 'paper_arm')")
    if "urdf" in arm:
        path = Path(reader.string(arm, "urdf", "arm")).expanduser()
        path = path if path.is_absolute() else reader.folder / path
    else:
        path = bundled_model(reader.string(arm, "model", "arm"))
    n_modes = reader.integer(arm, "n_modes", "arm") if "n_modes" in arm else None
    damping = reader.number(arm, "damping_ratio", "arm") if "damping_ratio" in arm else None
    gravity = (tuple(reader.numbers(arm, "gravity", "arm", size=3, what=" (m/s^2)"))
               if "gravity" in arm else None)
    return FlexibleArm.from_urdf(path, n_modes=n_modes, damping_ratio=damping, gravity=gravity)


def _end(reader: _Reader, document: dict, key: str, n_joints: int) -> Tip | Joints:
    end = reader.table(document, key)
    reader.keys(end, _END_KEYS, key)
    if len(end) != 1:
        raise InputError(f"{reader.source}: '{key}' needs exactly one of 'tip' = [x, y] (m) or "
                         f"'joints' = [{n_joints} angles] (rad)")
    if "tip" in end:
        return Tip(*reader.numbers(end, "tip", key, size=2, what=" [x, y] (m)"))
    return Joints(*reader.numbers(end, "joints", key, size=n_joints, what=" (rad, one per joint)"))


def _point_to_point(reader: _Reader, document: dict) -> PointToPoint:
    reader.keys(document, _POINT_TO_POINT_KEYS,
                required=("arm", "start", "goal", "duration", "weights"))
    arm = _arm(reader, document)
    start = _end(reader, document, "start", arm.n_joints)
    goal = _end(reader, document, "goal", arm.n_joints)
    duration = reader.number(document, "duration", unit=" (s)")
    table = reader.table(document, "weights")
    reader.keys(table, _WEIGHT_KEYS, "weights", required=_WEIGHT_KEYS)
    weights = Weights(*(reader.number(table, name, "weights") for name in _WEIGHT_KEYS))
    goal_angles = (reader.numbers(document, "goal_angles", size=arm.n_joints,
                                  what=" (rad, one per joint)")
                   if "goal_angles" in document else None)
    return PointToPoint(arm, start, goal, duration, weights, goal_angles=goal_angles,
                        torque_limit=reader.limit(document, "torque_limit", arm.n_joints, "N m"),
                        speed_limit=reader.limit(document, "speed_limit", arm.n_joints, "rad/s"))


_POINT_TO_POINT_KEYS = ("kind", "arm", "start", "goal", "duration", "weights", "goal_angles",
                        "torque_limit", "speed_limit")

#: The problem kinds a file can describe (``kind = ...``), each with its reader.
KINDS: dict[str, Callable[[_Reader, dict], PointToPoint]] = {"point_to_point": _point_to_point}
# kinds announced but not readable yet
_PLANNED = {"path": "the path problem, with a [path] table"}
