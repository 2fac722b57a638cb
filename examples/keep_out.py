"""A running-cost term of a user's own: keep the elastic tip out of a disc.

    python examples/keep_out.py

The term is l = (max(0, r - |p_e - c|) / r)^2: zero outside the disc of centre c and radius r,
rising smoothly inside it. Like every term it gives its value and its gradients over a batch of
points (pinflex.CostTerm: calc and calc_diff, from the batch's shared arm quantities, here the
elastic tip and its Jacobian). Added to the paper's case 4 by name and weight, it is solved by
Pontryagin's principle (pinflex.solve) and by direct collocation (pinflex.solve_direct), and the
two J agree.
"""

from __future__ import annotations

import numpy as np

import pinflex


class KeepOut(pinflex.CostTerm):
    """(max(0, r - |p_e - c|) / r)^2 for the elastic tip p_e, centre c (2,) m, radius r m."""

    def __init__(self, centre: tuple[float, float], radius: float) -> None:
        self.centre, self.radius = np.asarray(centre, dtype=float), float(radius)

    def _depth(self, points: pinflex.Evaluation) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        offset = points.elastic_tip[0] - self.centre                   # (m, 2)
        distance = np.linalg.norm(offset, axis=1)
        depth = np.maximum(self.radius - distance, 0.0) / self.radius  # (m,), 0 outside
        return offset, distance, depth

    def calc(self, points: pinflex.Evaluation) -> np.ndarray:
        return self._depth(points)[2] ** 2

    def calc_diff(self, points: pinflex.Evaluation) -> pinflex.TermDerivatives:
        offset, distance, depth = self._depth(points)
        # d depth / d p_e = -(p_e - c) / (r |p_e - c|) inside the disc
        slope = -2.0 * depth[:, None] * offset / (self.radius * np.maximum(distance, 1e-12))[:, None]
        state = np.zeros_like(points.x)
        state[:, :points.arm.nq] = np.einsum("ki,kij->kj", slope, points.elastic_tip[1])
        return pinflex.TermDerivatives(depth**2, state)


def keep_out_problem(arm: pinflex.FlexibleArm | None = None, weight: float = 100.0) -> pinflex.Problem:
    """The paper's case 4 with the elastic tip kept out of a disc on its way."""
    return pinflex.paper_case(4, arm).with_cost("keep_out", weight, KeepOut((1.367, 0.052), 0.02))


def main() -> None:
    problem = keep_out_problem()
    pontryagin = pinflex.solve(problem)
    direct = pinflex.solve_direct(problem, 200)
    print(f"Pontryagin: {pontryagin.summary()}")
    print(f"direct:     {direct.summary()}")
    print(f"J {pontryagin.cost:.6g} and {direct.cost:.6g}: relative difference "
          f"{abs(direct.cost - pontryagin.cost) / pontryagin.cost:.1e}; keep-out share of J "
          f"{pontryagin.cost_terms['keep_out']:.3g}")


if __name__ == "__main__":
    main()
