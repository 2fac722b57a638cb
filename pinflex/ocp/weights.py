"""The paper's names for the weights of its running costs, and their cost terms.

A problem's running cost is a named, weighted sum of terms (:class:`pinflex.ocp.costs.CostSum`);
these dataclasses are the paper's shorthand for the weights of its two examples, each field
naming the term it weighs (:attr:`Weights.TERMS`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import ClassVar

from ..errors import InputError
from ..model.checks import non_negative

__all__ = ["PathWeights", "Weights", "check_weights"]


class _TermWeights:
    """What both weight sets share: each field names the term it weighs (``TERMS``)."""

    TERMS: ClassVar[dict[str, str]] = {}

    def __post_init__(self) -> None:
        check_weights(self)

    def terms(self) -> dict[str, float]:
        """{term name: weight}."""
        return {self.TERMS[f.name]: float(getattr(self, f.name)) for f in fields(self)}

    @classmethod
    def from_terms(cls, weights: dict[str, float]) -> _TermWeights:
        """The weight set of {term name: weight}."""
        return cls(**{field: weights[term] for field, term in cls.TERMS.items()})


@dataclass(frozen=True)
class Weights(_TermWeights):
    """Weights of the point-to-point running cost (paper Eq. 36): w_phi (1/m^2) on the
    deflection, w_tau (1/(N m)^2) on the torque, w_v (s^2/rad^2) on the joint speed."""

    TERMS: ClassVar[dict[str, str]] = {"w_phi": "deflection", "w_tau": "torque", "w_v": "speed"}

    w_phi: float
    w_tau: float
    w_v: float


@dataclass(frozen=True)
class PathWeights(_TermWeights):
    """Weights of the path problem's running cost (paper Eq. 44, w_x = w_y = w_e):
    w_phi (1/m^2), w_tau (1/(N m)^2), w_e (1/m^2) on the elastic tip's tracking error."""

    TERMS: ClassVar[dict[str, str]] = {"w_phi": "deflection", "w_tau": "torque",
                                       "w_e": "tracking"}

    w_phi: float
    w_tau: float
    w_e: float


def check_weights(weights: object) -> None:
    """Every weight of a weights dataclass finite and >= 0 (stored as a float), and w_tau > 0."""
    for f in fields(weights):
        object.__setattr__(weights, f.name, non_negative(getattr(weights, f.name),
                                                         f"weight {f.name}", finite="finite "))
    if weights.w_tau <= 0.0:
        raise InputError("w_tau must be > 0: it keeps the Hamiltonian strictly convex in the "
                         "control")
