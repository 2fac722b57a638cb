"""Time a 25-point weight sweep around the paper's case 4 on 1 and on 2 worker processes.

    python scripts/benchmark_sweep.py [--modes 1] [--tol 1e-3] [--points 5] [--single-branch]

The grid is w_phi, w_v in 50 x (1/4, 1/2, 1, 2, 4) (``--points`` values each), w_tau = 1; chains
along w_v (5 chains of 5), each chain's points warm-started from the previous one. Prints each
run's wall time, its solves' summed time, the failures, and the ratio 1 worker / 2 workers.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import pinflex


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--modes", type=int, default=1)
    parser.add_argument("--tol", type=float, default=1e-3)
    parser.add_argument("--points", type=int, default=5, help="values per weight (default 5: 25)")
    parser.add_argument("--single-branch", action="store_true")
    args = parser.parse_args()
    problem = pinflex.paper_case(4, pinflex.load_paper_arm(n_modes=args.modes))
    scale = np.geomspace(0.25, 4.0, args.points)
    grid = {"w_phi": (50.0 * scale).tolist(), "w_v": (50.0 * scale).tolist()}
    n = args.points**2
    print(f"case 4, {args.modes} mode(s), tol {args.tol:g}, {n} points, "
          f"{'one branch' if args.single_branch else 'all branches'} at cold starts; "
          f"{os.cpu_count()} CPUs")
    times = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as out, ProcessPoolExecutor(workers) as pool:
            start = time.perf_counter()
            result = pinflex.sweep(problem, grid, out=out, executor=pool, tol=args.tol,
                                   branches=not args.single_branch,
                                   progress=lambda line: print(f"  {line}", file=sys.stderr))
            times[workers] = time.perf_counter() - start
        solves = sum(r["seconds"] for r in result.records)
        warm = [r["seconds"] for r in result.records if r["warm_start"]]
        cold = [r["seconds"] for r in result.records if not r["warm_start"]]
        print(f"{workers} worker(s): {times[workers]:.1f} s wall, {solves:.1f} s of solves "
              f"(cold {np.mean(cold):.2f} s x {len(cold)}, warm {np.mean(warm):.2f} s x "
              f"{len(warm)}), {len(result.failed)} failed, Pareto {len(result.pareto)} points")
    print(f"speed-up 1 -> 2 workers: {times[1] / times[2]:.2f}")


if __name__ == "__main__":
    main()
