"""The result of a direct-collocation solve (:func:`pinflex.solve_direct`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..ocp.problem import Problem
from .measures import NOTICE_TOLERANCE, TrajectoryMeasures

__all__ = ["DirectSolution"]


@dataclass
class DirectSolution(TrajectoryMeasures):
    """A direct-collocation solution. Arrays at the 2K + 1 collocation points: t (P,) s,
    x (P, 2n) the arm's state, u (P, N) rad/s^2, tau (P, N) N m, delta (P,) m, costate
    (P, n_state) estimated from the multipliers, jerk (P, N) rad/s^3 the control
    v = d^3 theta / dt^3 where the problem has one (``problem.jerk``; None without),
    :attr:`state` (P, n_state) the collocated states; parameters: the tip ends'
    transversality multipliers (estimated). cost J (Simpson's rule of the running cost on the
    collocation points, with jerk + weight Simpson(|v|^2)) and cost_terms; converged (IPOPT's
    own verdict); diagnostics: IPOPT's status, iterations, evaluations, seconds, the largest
    constraint violation. Its excess over the limits: :meth:`limit_violations`,
    :meth:`limit_notice`, :meth:`joint_range_excess` (the summary names a joint range left)."""

    problem: Problem
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    tau: np.ndarray
    costate: np.ndarray
    parameters: np.ndarray
    cost: float
    cost_terms: dict
    converged: bool
    diagnostics: dict = field(default_factory=dict)
    jerk: np.ndarray | None = None

    @property
    def state(self) -> np.ndarray:
        """The problem's states (P, n_state): [x, u] with the joint jerk as the control, else
        x."""
        return self.x if self.jerk is None else np.hstack([self.x, self.u])

    @property
    def deflections(self) -> np.ndarray:
        """Each flexible link's tip deflection (P, F), m."""
        arm = self.problem.arm
        return self.x[:, arm.n_joints:arm.nq] @ arm.deflection_matrix.T

    @property
    def delta(self) -> np.ndarray:
        """The last flexible link's tip deflection (P,), m."""
        return self.deflections[:, self.problem.arm.tip_deflection_row]

    def summary(self) -> str:
        d = self.diagnostics
        verdict = "converged" if self.converged else "NOT converged"
        return (f"direct collocation {verdict} ({d.get('status')}): J = {self.cost:.6g}, "
                f"{d.get('iterations')} IPOPT iterations, {d.get('seconds', 0.0):.2f} s, "
                f"{d.get('intervals')} intervals, largest constraint violation "
                f"{d.get('constraint_violation', float('nan')):.2e}{self._range_text()}")

    def _range_text(self) -> str:
        """'; beyond the joint range on joint j by .. rad at .. s, ...', or '' within it (to
        :data:`~.measures.NOTICE_TOLERANCE`)."""
        excess, times = self.joint_range_excess()
        over = [f"joint {j + 1} by {excess[j]:.3g} rad at {times[j]:.3g} s"
                for j in np.flatnonzero(excess > NOTICE_TOLERANCE)]
        return f"; beyond the joint range on {', '.join(over)}" if over else ""

    def __repr__(self) -> str:
        return f"<pinflex.DirectSolution: {self.summary()}>"
