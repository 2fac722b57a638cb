"""Box limits on the joint torques and speeds, |tau_i| <= tau_max,i and |dtheta_i| <= v_max,i.

What each method does with them is its own: direct collocation makes them bounds; Pontryagin's
principle saturates the minimiser of H at the torque limit (smoothly while ``smoothing`` > 0)
and keeps the speeds inside by a logarithmic barrier of weight ``barrier`` with a penalty
``penalty`` beyond (docs/model.md, section 7); those two are the Pontryagin treatment's
parameters, which :func:`pinflex.solve` walks to their limits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import InputError

__all__ = ["SpeedLimit", "TorqueLimit", "limit_vector"]


def limit_vector(value: float | np.ndarray, n_joints: int, name: str) -> np.ndarray:
    """A limit per joint (N,) from a number or a vector, all positive."""
    try:
        limit = np.broadcast_to(np.asarray(value, dtype=float), (n_joints,)).copy()
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a positive number or {n_joints} of them, got "
                         f"{value!r}") from None
    if not np.all(np.isfinite(limit) & (limit > 0)):
        raise InputError(f"{name} must be positive, got {value!r}")
    return limit


def _non_negative(value: float, name: str, low: float = 0.0) -> float:
    if not (isinstance(value, int | float) and np.isfinite(value) and value >= low):
        raise InputError(f"{name} must be a number >= {low:g}, got {value!r}")
    return float(value)


@dataclass(frozen=True, eq=False)
class TorqueLimit:
    """|tau_i| <= limit_i (N,) N m; ``smoothing`` (N m) >= 0 the width of Pontryagin's smooth
    saturation (0: the true one)."""

    limit: np.ndarray
    smoothing: float = 0.0

    def __post_init__(self) -> None:
        _non_negative(self.smoothing, "torque_smoothing")


@dataclass(frozen=True, eq=False)
class SpeedLimit:
    """|dtheta_i| < limit_i (N,) rad/s; ``barrier`` (> 0) the weight mu of Pontryagin's log
    barrier, ``penalty`` (>= 0) the weight of the quadratic penalty beyond the limit."""

    limit: np.ndarray
    barrier: float = 1e-3
    penalty: float = 1e3

    def __post_init__(self) -> None:
        _non_negative(self.barrier, "speed_barrier", 1e-300)
        _non_negative(self.penalty, "speed_penalty")
