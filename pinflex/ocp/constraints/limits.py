"""Box limits on the joints: torques |tau_i| <= tau_max,i, speeds |dtheta_i| <= v_max,i and
angles lower_i <= theta_i <= upper_i.

What each method does with them is its own: direct collocation makes them bounds; Pontryagin's
principle saturates the minimiser of H at the torque limit (smoothly while ``smoothing`` > 0)
and keeps the speeds and angles inside by logarithmic barriers of weight ``barrier`` with a
penalty ``penalty`` beyond (docs/model.md, section 7); those two are the Pontryagin treatment's
parameters, which :func:`pinflex.solve` walks to their limits.

The URDF's position range (``<limit lower upper>``, :func:`joint_range_of`) is a hard stop, and
problems keep it by default (:func:`urdf_joint_limit`): a :class:`JointLimit` that Pontryagin's
treatment engages only when a motion solved without it reaches the range (``engage =
"when_reached"``), since an inactive constraint leaves the optimum as it is and a barrier would
only perturb it; direct collocation bounds it always.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import InputError, ModelError
from ...model.checks import non_negative, real_array

__all__ = ["ENGAGE", "REACH_MARGIN", "URDF_RANGE", "JointLimit", "JointLimits", "SpeedLimit",
           "TorqueLimit", "bounds_array", "bounds_list", "joint_limit", "joint_range_of",
           "limit_vector", "urdf_joint_limit"]

#: ``joint_limits=URDF_RANGE`` (the problems' default): the URDF's position range, a hard stop.
URDF_RANGE = "urdf"
#: What a problem's ``joint_limits`` takes: :data:`URDF_RANGE`, None (no joint limits) or
#: (lower, upper).
JointLimits = str | tuple[object, object] | None

#: When Pontryagin's treatment brings a joint limit in: "always" (the walk from the free
#: optimum's peaks, as for the speed limit) or "when_reached" (only when a motion solved
#: without it comes within :data:`REACH_MARGIN` of the range).
ENGAGE = ("always", "when_reached")
#: A motion reaches a joint range when an angle comes within this fraction of the half range
#: of a bound (for +-2 pi: 6.3 mrad), so that a coarse solution just inside, whose refinement
#: might step out, engages it too.
REACH_MARGIN = 1e-3
#: A URDF bound of this size or more (rad) is none: Pinocchio gives a continuous joint +-1e10.
_UNBOUNDED = 1e10


def joint_range_of(arm: object) -> tuple[np.ndarray, np.ndarray]:
    """The URDF's position range of each joint (``<limit lower upper>``, as Pinocchio read it:
    ``arm.lower_position_limit`` and ``upper_position_limit``): (lower, upper), (N,) rad
    each, -inf and +inf where the joint has none (a continuous joint, given +-1e10; a revolute
    one whose ``<limit>`` leaves both out, which urdfdom reads as lower = upper = 0).

    A bound of 1e10 rad or more is none; lower > upper is a :class:`~pinflex.errors.ModelError`
    naming the joint (a range of zero width, or bounded on one side only, is what the URDF says:
    :func:`urdf_joint_limit` refuses them as a problem's limit)."""
    lower = np.array(arm.lower_position_limit, dtype=float)
    upper = np.array(arm.upper_position_limit, dtype=float)
    absent = (lower == 0.0) & (upper == 0.0)
    lower = np.where(absent | (lower <= -_UNBOUNDED), -np.inf, lower)
    upper = np.where(absent | (upper >= _UNBOUNDED), np.inf, upper)
    for j in range(arm.n_joints):
        _check_urdf_range(arm, j, lower[j], upper[j], kept=False)
    return lower, upper


def _range_problem(lower: float, upper: float, kept: bool) -> str:
    """What is wrong with one joint's range [lower, upper] (rad), or ''; ``kept``: as a
    problem's limit, which must also leave the joint room and bound both sides or neither."""
    if np.isnan(lower) or np.isnan(upper):
        return "not a number"
    if lower > upper:
        return "lower exceeds upper"
    if not kept:
        return ""
    if np.isinf(lower) != np.isinf(upper):
        return ("bounded on one side only; pinflex keeps a range bounded on both sides or on "
                "neither")
    if lower == upper:
        return "a range of zero width locks the joint (make it a fixed joint)"
    return ""


def _check_urdf_range(arm: object, j: int, lower: float, upper: float, kept: bool) -> None:
    """A :class:`~pinflex.errors.ModelError` naming joint j where its URDF range is wrong."""
    problem = _range_problem(lower, upper, kept)
    if problem:
        hint = " (give the problem joint_limits=None, or a range of your own)" if kept else ""
        raise ModelError(f"{arm.source}: joint '{arm.joint_names[j]}' <limit>: lower = "
                         f"{lower:g}, upper = {upper:g} rad: {problem}{hint}")


def urdf_joint_limit(arm: object) -> JointLimit | None:
    """The URDF's position range as a problem's joint limit (engaged when reached), or None
    where no joint has one; a range bounded on one side only is a
    :class:`~pinflex.errors.ModelError` (pass the problem ``joint_limits=None`` or your own)."""
    lower, upper = joint_range_of(arm)
    for j in range(arm.n_joints):
        _check_urdf_range(arm, j, lower[j], upper[j], kept=True)
    if not np.any(np.isfinite(lower)):
        return None
    return JointLimit(lower, upper, engage="when_reached")


def limit_vector(value: float | np.ndarray, n_joints: int, name: str) -> np.ndarray:
    """A limit per joint (N,) from a number or a vector, all positive."""
    limit = _per_joint(value, n_joints, name, "a positive number")
    if not np.all(np.isfinite(limit) & (limit > 0)):
        raise InputError(f"{name} must be positive, got {value!r}")
    return limit


def _frozen(owner: object, **arrays: object) -> None:
    """Set ``owner``'s fields to read-only float copies of ``arrays`` (the parts are shared by
    a problem's variations, so nothing may change them in place)."""
    for name, value in arrays.items():
        array = np.array(value, dtype=float)
        array.flags.writeable = False
        object.__setattr__(owner, name, array)


def _per_joint(value: object, n_joints: int, name: str, expected: str) -> np.ndarray:
    """``value``, a number or one per joint, as a float array (N,)."""
    try:
        return np.broadcast_to(real_array(value, name), (n_joints,)).copy()
    except (InputError, ValueError):
        raise InputError(f"{name} must be {expected} or {n_joints} of them (one per joint), "
                         f"got {value!r}") from None


@dataclass(frozen=True, eq=False)
class TorqueLimit:
    """|tau_i| <= limit_i (N,) N m; ``smoothing`` (N m) >= 0 the width of Pontryagin's smooth
    saturation (0: the true one)."""

    limit: np.ndarray
    smoothing: float = 0.0

    def __post_init__(self) -> None:
        non_negative(self.smoothing, "torque_smoothing")
        _frozen(self, limit=self.limit)


@dataclass(frozen=True, eq=False)
class SpeedLimit:
    """|dtheta_i| < limit_i (N,) rad/s; ``barrier`` (> 0) the weight mu of Pontryagin's log
    barrier, ``penalty`` (>= 0) the weight of the quadratic penalty beyond the limit."""

    limit: np.ndarray
    barrier: float = 1e-3
    penalty: float = 1e3

    def __post_init__(self) -> None:
        non_negative(self.barrier, "speed_barrier", 1e-300)
        non_negative(self.penalty, "speed_penalty")
        _frozen(self, limit=self.limit)


@dataclass(frozen=True, eq=False)
class JointLimit:
    """lower_i <= theta_i <= upper_i, (N,) rad each, lower < upper, both -inf and +inf on a
    joint without limits; ``barrier`` and ``penalty`` as for :class:`SpeedLimit`; ``engage``
    one of :data:`ENGAGE`, when Pontryagin's treatment brings the limit in."""

    lower: np.ndarray
    upper: np.ndarray
    barrier: float = 1e-3
    penalty: float = 1e3
    engage: str = "always"

    def __post_init__(self) -> None:
        non_negative(self.barrier, "joint_barrier", 1e-300)
        non_negative(self.penalty, "joint_penalty")
        if self.engage not in ENGAGE:
            raise InputError(f"engage must be one of {ENGAGE}, got {self.engage!r}")
        _frozen(self, lower=self.lower, upper=self.upper)

    @classmethod
    def between(cls, lower: object, upper: object, n_joints: int, barrier: float = 1e-3,
                penalty: float = 1e3, engage: str = "always") -> JointLimit:
        """The limits from numbers or vectors (-inf and +inf on a joint without limits),
        checked: lower < upper on each joint, bounded on both sides or neither; an
        :class:`~pinflex.errors.InputError` names the joint."""
        low = _per_joint(lower, n_joints, "the lower joint limit", "a number (rad)")
        high = _per_joint(upper, n_joints, "the upper joint limit", "a number (rad)")
        for j in range(n_joints):
            if np.isnan(low[j]) or np.isnan(high[j]) or not low[j] < high[j]:
                problem = "need lower < upper"
            elif np.isinf(low[j]) != np.isinf(high[j]):
                problem = "need both bounds finite, or -inf and +inf (no limit)"
            else:
                continue
            raise InputError(f"the joint limits of joint {j + 1} (theta_{j + 1}) {problem}, "
                             f"got lower {low[j]:g} and upper {high[j]:g} rad")
        return cls(low, high, barrier, penalty, engage)

    @property
    def bounded(self) -> np.ndarray:
        """(N,) bool: the joints that have limits."""
        return np.isfinite(self.lower)

    @property
    def centre(self) -> np.ndarray:
        """(N,) rad, 0 on a joint without limits."""
        bounded, centre = self.bounded, np.zeros(self.lower.shape)
        centre[bounded] = 0.5 * (self.lower[bounded] + self.upper[bounded])
        return centre

    @property
    def half_range(self) -> np.ndarray:
        """(N,) rad, inf on a joint without limits (its barrier is then 0)."""
        return 0.5 * (self.upper - self.lower)

    def around(self, half_range: np.ndarray, barrier: float, penalty: float) -> JointLimit:
        """Limits of ``half_range`` (N,) about the same centre, with that treatment."""
        centre = self.centre
        return JointLimit(centre - half_range, centre + half_range, barrier, penalty, self.engage)

    def reached_by(self, theta: np.ndarray) -> bool:
        """Some angle of ``theta`` (m, N) rad comes within :data:`REACH_MARGIN` of the half
        range of a bound (or beyond it)."""
        inner = self.half_range * (1.0 - REACH_MARGIN)
        bounded = self.bounded
        distance = np.abs(np.asarray(theta)[..., bounded] - self.centre[bounded])
        return bool(np.any(distance >= inner[bounded]))


def joint_limit(arm: object, joint_limits: JointLimits, barrier: float = 1e-3,
                penalty: float = 1e3) -> JointLimit | None:
    """The joint limit a problem's ``joint_limits`` stands for: the URDF's range for "urdf"
    (None where the URDF gives none), none for None, else (lower, upper)."""
    if isinstance(joint_limits, str) and joint_limits == URDF_RANGE:
        return urdf_joint_limit(arm)
    if joint_limits is None:
        return None
    if not (isinstance(joint_limits, tuple | list) and len(joint_limits) == 2):
        raise InputError(f"joint_limits must be \"{URDF_RANGE}\" (the URDF's range), None (no "
                         f"joint limits) or (lower, upper), got {joint_limits!r}")
    return JointLimit.between(*joint_limits, arm.n_joints, barrier, penalty)


def bounds_list(bounds: np.ndarray) -> list[float | None]:
    """Bounds (N,) as plain data, None for an infinite one (JSON has no infinity)."""
    return [float(b) if np.isfinite(b) else None for b in bounds]


def bounds_array(bounds: list[float | None], absent: float) -> np.ndarray:
    """:func:`bounds_list`'s list back, None as ``absent`` (-inf or +inf)."""
    return np.array([absent if b is None else b for b in bounds], dtype=float)
