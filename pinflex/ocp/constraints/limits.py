"""Box limits on the joints: torques |tau_i| <= tau_max,i, speeds |dtheta_i| <= v_max,i and
angles lower_i <= theta_i <= upper_i.

What each method does with them is its own: direct collocation makes them bounds; Pontryagin's
principle saturates the minimiser of H at the torque limit (smoothly while ``smoothing`` > 0)
and keeps the speeds and angles inside by logarithmic barriers of weight ``barrier`` with a
penalty ``penalty`` beyond (docs/model.md, section 7); those two are the Pontryagin treatment's
parameters, which :func:`pinflex.solve` walks to their limits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import InputError
from ...model.checks import non_negative, real_array

__all__ = ["JointLimit", "SpeedLimit", "TorqueLimit", "limit_vector"]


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
    """lower_i <= theta_i <= upper_i, (N,) rad each, lower < upper; ``barrier`` and ``penalty``
    as for :class:`SpeedLimit`."""

    lower: np.ndarray
    upper: np.ndarray
    barrier: float = 1e-3
    penalty: float = 1e3

    def __post_init__(self) -> None:
        non_negative(self.barrier, "joint_barrier", 1e-300)
        non_negative(self.penalty, "joint_penalty")
        _frozen(self, lower=self.lower, upper=self.upper)

    @classmethod
    def between(cls, lower: object, upper: object, n_joints: int, barrier: float = 1e-3,
                penalty: float = 1e3) -> JointLimit:
        """The limits from numbers or vectors, checked: finite, lower < upper."""
        low = _per_joint(lower, n_joints, "the lower joint limit", "a number (rad)")
        high = _per_joint(upper, n_joints, "the upper joint limit", "a number (rad)")
        if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and np.all(low < high)):
            raise InputError(f"joint limits must be finite with lower < upper, got lower "
                             f"{low.tolist()} and upper {high.tolist()}")
        return cls(low, high, barrier, penalty)

    @property
    def centre(self) -> np.ndarray:
        return 0.5 * (self.lower + self.upper)

    @property
    def half_range(self) -> np.ndarray:
        return 0.5 * (self.upper - self.lower)

    def around(self, half_range: np.ndarray, barrier: float, penalty: float) -> JointLimit:
        """Limits of ``half_range`` (N,) about the same centre, with that treatment."""
        centre = self.centre
        return JointLimit(centre - half_range, centre + half_range, barrier, penalty)
