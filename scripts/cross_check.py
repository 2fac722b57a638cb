"""Direct collocation against Pontryagin's solver on the paper's cases (prints a table).

    python scripts/cross_check.py [--cases 1 2 3 4] [--intervals 100 200] [--formulation elastic]

For each case: J of the Pontryagin solution (solve_bvp tol 1e-6), J of the direct solution on
each mesh (Hermite-Simpson, IPOPT), their relative difference, the largest difference of the
joint angles (rad) and of the tip deflection (mm) at the collocation points, and the direct
solve's IPOPT iterations and seconds. The issue's speed figure is the direct solve of case 4
on 100 intervals.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import pinflex


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, nargs="+", default=[1, 2, 3, 4])
    parser.add_argument("--intervals", type=int, nargs="+", default=[100, 200])
    parser.add_argument("--formulation", default="constrained",
                        choices=pinflex.paper.cases.FORMULATIONS)
    args = parser.parse_args()
    print("| case | J Pontryagin | intervals | J direct | rel. diff | max dtheta rad "
          "| max ddelta mm | iterations | direct s | Pontryagin s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for k in args.cases:
        problem = pinflex.paper_case(k, formulation=args.formulation)
        start = time.perf_counter()
        indirect = pinflex.solve(problem)
        indirect_seconds = time.perf_counter() - start
        for intervals in args.intervals:
            direct = pinflex.solve_direct(problem, intervals)
            x = np.array([np.interp(direct.t, indirect.t, column) for column in indirect.x.T]).T
            nj, nq = problem.arm.n_joints, problem.arm.nq
            dtheta = np.max(np.abs(x[:, :nj] - direct.x[:, :nj]))
            ddelta = np.max(np.abs(x[:, nj:nq].sum(axis=1) - direct.delta)) * 1e3
            print(f"| {k} | {indirect.cost:.6g} | {intervals} | {direct.cost:.6g} | "
                  f"{(direct.cost - indirect.cost) / indirect.cost:+.2e} | {dtheta:.2e} | "
                  f"{ddelta:.3f} | {direct.diagnostics['iterations']} | "
                  f"{direct.diagnostics['seconds']:.2f} | {indirect_seconds:.1f} |", flush=True)


if __name__ == "__main__":
    main()
