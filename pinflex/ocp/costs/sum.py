r"""The running cost as a named, weighted sum of terms, :math:`\Omega = \sum_i w_i l_i`."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ...errors import InputError
from ...model.checks import non_negative
from ..evaluation import Evaluation
from .base import CostTerm

__all__ = ["CostSum", "WeightedTerm"]


@dataclass(frozen=True)
class WeightedTerm:
    """A term of the running cost under its ``name`` with its ``weight`` (>= 0)."""

    name: str
    weight: float
    term: CostTerm

    def __post_init__(self) -> None:
        if not (isinstance(self.name, str) and self.name):
            raise InputError(f"a cost term's name must be a non-empty string, got {self.name!r}")
        object.__setattr__(self, "weight", non_negative(
            self.weight, f"the weight of cost term {self.name!r}", finite="finite "))


@dataclass(frozen=True)
class CostSum:
    """Named, weighted terms, in order (the order of J's split in a solution)."""

    items: tuple[WeightedTerm, ...]

    def __post_init__(self) -> None:
        names = [item.name for item in self.items]
        if len(set(names)) != len(names):
            raise InputError(f"cost term names must be unique, got {names}")
        for item in self.items:
            if not isinstance(item.term, CostTerm):
                raise InputError(f"cost term {item.name!r} must be a pinflex.ocp.CostTerm, got "
                                 f"{type(item.term).__name__}")

    @property
    def weights(self) -> dict[str, float]:
        """{name: weight}."""
        return {item.name: item.weight for item in self.items}

    def term(self, name: str) -> CostTerm:
        for item in self.items:
            if item.name == name:
                return item.term
        raise InputError(f"no cost term {name!r}: the terms are {list(self.weights)}")

    def with_weights(self, weights: Mapping[str, float]) -> CostSum:
        """The same terms with the weights of ``weights`` (by name) replaced."""
        unknown = set(weights) - set(self.weights)
        if unknown:
            raise InputError(f"no cost term {sorted(unknown)}: the terms are {list(self.weights)}")
        # each term checks its weight (a finite number >= 0) as it is built
        return CostSum(tuple(WeightedTerm(item.name, weights.get(item.name, item.weight),
                                          item.term) for item in self.items))

    def with_term(self, name: str, weight: float, term: CostTerm) -> CostSum:
        """These terms and one more."""
        return CostSum((*self.items, WeightedTerm(name, weight, term)))

    @property
    def time_varying(self) -> bool:
        return any(item.term.time_varying for item in self.items)

    @property
    def torque_weight(self) -> float:
        """The sum of the weights of the |tau|^2 terms: Omega = torque_weight |tau|^2 + terms
        free of tau, when :attr:`torque_separable`."""
        return sum(item.weight for item in self.items if item.term.torque_quadratic)

    @property
    def torque_separable(self) -> bool:
        """Every term that depends on tau is |tau|^2."""
        return all(item.term.torque_quadratic or not item.term.depends_on_torque
                   for item in self.items)

    def calc(self, points: Evaluation) -> dict[str, np.ndarray]:
        """w_i l_i at the points, by name, (m,) each."""
        return {item.name: item.weight * item.term.calc(points) for item in self.items}

    def calc_diff(self, points: Evaluation
                  ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:
        """(w_i l_i by name, dOmega/dx (m, 2n) and dOmega/dtau (m, N), both at fixed tau)."""
        values = {}
        state = np.zeros_like(points.x)
        torque = np.zeros((len(points.x), points.arm.n_joints))
        for item in self.items:
            d = item.term.calc_diff(points)
            values[item.name] = item.weight * d.value
            state += item.weight * d.state
            if d.torque is not None:
                torque += item.weight * d.torque
        return values, state, torque

    def time_partial(self, points: Evaluation) -> np.ndarray:
        """dOmega/dt at fixed x and tau, (m,)."""
        partial = np.zeros(len(points.x))
        for item in self.items:
            if item.term.time_varying:
                partial = partial + item.weight * item.term.time_partial(points)
        return partial
