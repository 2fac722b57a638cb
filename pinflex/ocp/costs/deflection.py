r"""The tip deflection squared (m^2): of the whole deflection, or of its part beyond the static
sag under gravity.

.. math::  l = (\delta - \delta_s(\theta))^2 \ (\text{'dynamic', the default}),\qquad
           l = \delta^2 \ (\text{'total'}),\qquad \delta = \textstyle\sum_j \phi_j,\quad
           \delta_s(\theta) = \textstyle\sum_j \phi_{s,j}(\theta),

phi_s(theta) the static deflection at the pose (:mod:`pinflex.ocp.statics`). Without gravity
in the plane of motion delta_s = 0 and the two are one (the paper's arm). Under in-plane gravity
'dynamic' measures the vibration the motion causes and is zero at rest, so a rest-to-rest
motion is not charged for the sag of its own ends and poses; 'total' is the elastic tip's whole
offset from the rigid tip, sag included, which also draws the motion toward poses that sag less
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
    """l = (delta - delta_s(theta))^2 (``measure`` 'dynamic', default) or delta^2 ('total'),
    with delta = sum_j phi_j the elastic tip's offset from the rigid one at right angles to the
    last link (mode shapes are 1 at the tip; docs/model.md, section 1) and delta_s its static
    value at the pose. Gradients: dl/dphi_j = 2 e, dl/dtheta = -2 e d delta_s / d theta,
    e = delta - delta_s."""

    def __init__(self, measure: str = "dynamic") -> None:
        if measure not in DEFLECTION_MEASURES:
            raise InputError(f"the deflection measure must be one of {list(DEFLECTION_MEASURES)}, "
                             f"got {measure!r}")
        self.measure = measure

    def _excess(self, points: Evaluation) -> np.ndarray:
        delta = points.phi.sum(axis=1)
        return delta if self.measure == "total" else delta - points.rest.delta

    def calc(self, points: Evaluation) -> np.ndarray:
        return self._excess(points) ** 2

    def calc_diff(self, points: Evaluation) -> TermDerivatives:
        excess = self._excess(points)
        arm = points.arm
        state = np.zeros_like(points.x)
        state[:, arm.n_joints:arm.nq] = 2.0 * excess[:, None]
        if self.measure == "dynamic":
            state[:, :arm.n_joints] = -2.0 * excess[:, None] * points.rest.delta_slope
        return TermDerivatives(excess**2, state)

    def __repr__(self) -> str:
        return f"TipDeflection(measure={self.measure!r})"
