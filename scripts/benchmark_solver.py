"""Time the Pontryagin solve of the paper's case 4 from the default guess (prints figures).

    python scripts/benchmark_solver.py [--tol 1e-6] [--branches] [--profile]

Target (issue 3): <= 5 s on a 2-core machine at tol 1e-6, aiming for 1 s.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import time

import pinflex


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tol", type=float, default=1e-6)
    parser.add_argument("--case", type=int, default=4)
    parser.add_argument("--branches", action="store_true",
                        help="try every inverse-kinematics branch (the default of solve)")
    parser.add_argument("--profile", action="store_true", help="print where the time goes")
    args = parser.parse_args()

    problem = pinflex.paper_case(args.case)
    profiler = cProfile.Profile() if args.profile else None
    start = time.perf_counter()
    if profiler:
        profiler.enable()
    solution = pinflex.solve(problem, tol=args.tol, branches=args.branches)
    if profiler:
        profiler.disable()
    seconds = time.perf_counter() - start

    print(f"case {args.case}, tol {args.tol:g}, branches {'all' if args.branches else 'one'}: "
          f"{seconds:.2f} s, {solution.summary()}")
    for trial in solution.diagnostics["branches"]:
        print(f"  coarse: guess {trial['seed_branch']} -> {trial['branch']}: {trial['result']}")
    fine = solution.diagnostics["refinement"]
    print(f"  refinement: {fine['summary']}")
    print(f"  refinement: {fine['niter']} solve_bvp iterations (mesh refinements), "
          f"{fine['n_nodes']} nodes, RHS {fine['rhs_calls']} calls / {fine['rhs_nodes']} node "
          f"evaluations ({fine['seconds_rhs']:.2f} s), Jacobian {fine['jacobian_calls']} calls / "
          f"{fine['jacobian_nodes']} node evaluations ({fine['seconds_jacobian']:.2f} s)")
    if profiler:
        out = io.StringIO()
        pstats.Stats(profiler, stream=out).sort_stats("tottime").print_stats(15)
        print(out.getvalue())


if __name__ == "__main__":
    main()
