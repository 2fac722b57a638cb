r"""The tip deflections squared (m^2): of the whole deflection, or of its part beyond the static
sag under gravity, summed over the flexible links.

.. math::  l = \textstyle\sum_f (\delta_f - \delta_{s,f}(\theta))^2 \ (\text{'dynamic', the
           default}),\qquad l = \textstyle\sum_f \delta_f^2 \ (\text{'total'}),\qquad
           \delta = D\phi,\quad \delta_s(\theta) = D\phi_s(\theta),

D the arm's ``deflection_matrix`` (each link's tip deflection the sum of its phi_j) and
phi_s(theta) the static deflection at the pose (:mod:`pinflex.ocp.statics`). Without gravity
in the plane of motion delta_s = 0 and the two are one (the paper's arm, where l = delta^2).
Under in-plane gravity 'dynamic' measures the vibration the motion causes and is zero at rest,
so a rest-to-rest motion is not charged for the sag of its own ends and poses; 'total' is the
whole deflection, sag included, which also draws the motion toward poses that sag less
(docs/model.md, section 5).
"""

from __future__ import annotations

import numpy as np

from ...errors import InputError
from ..evaluation import Evaluation
from .base import CostTerm, TermDerivatives

__all__ = ["DEFLECTION_MEASURES", "TipDeflection"]

#: What the deflection cost may measure: the deflection beyond the static one, or all of it.
DEFLECTION_MEASURES = ("dynamic", "total")


class TipDeflection(CostTerm):
    """l = sum_f (delta_f - delta_s,f(theta))^2 (``measure`` 'dynamic', default) or
    sum_f delta_f^2 ('total'), delta = D phi the flexible links' tip deflections (each at right
    angles to its link; docs/model.md, sections 1 and 3.1) and delta_s their static values at
    the pose. Gradients: dl/dphi = 2 e D, dl/dtheta = -2 e d delta_s / d theta, e = delta -
    delta_s (m, F)."""

    def __init__(self, measure: str = "dynamic") -> None:
        if measure not in DEFLECTION_MEASURES:
            raise InputError(f"the deflection measure must be one of {list(DEFLECTION_MEASURES)}, "
                             f"got {measure!r}")
        self.measure = measure

    def _excess(self, points: Evaluation) -> np.ndarray:
        delta = points.phi @ points.arm.deflection_matrix.T                # (m, F)
        return delta if self.measure == "total" else delta - points.rest.delta

    def calc(self, points: Evaluation) -> np.ndarray:
        return np.sum(self._excess(points) ** 2, axis=1)

    def calc_diff(self, points: Evaluation) -> TermDerivatives:
        excess = self._excess(points)
        arm = points.arm
        state = np.zeros_like(points.x)
        state[:, arm.n_joints:arm.nq] = 2.0 * excess @ arm.deflection_matrix
        if self.measure == "dynamic":
            state[:, :arm.n_joints] = -2.0 * np.einsum("kf,kfj->kj", excess,
                                                       points.rest.delta_slope)
        return TermDerivatives(np.sum(excess**2, axis=1), state)

    def __repr__(self) -> str:
        return f"TipDeflection(measure={self.measure!r})"
