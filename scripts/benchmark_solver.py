"""Time pinflex.solve on a paper case from the default guess (prints figures).

    python scripts/benchmark_solver.py [--case 4] [--tol 1e-6] [--repeat 3]
                                       [--seed direct|branches] [--single-branch] [--profile]

With no options it times ``pinflex.solve(pinflex.paper_case(4))`` exactly as a user calls it
(every branch seeded, the problem's default seed, tol 1e-6), three times, and prints the
fastest and the median run with the stages of the last. Targets: case 4 <= 5 s on a 2-core
machine, aiming for 1 s (issue 3); case 8 <= 10 s (issue 4, ``--case 8``; ``--formulation
elastic`` for the elastic-tip one).
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import statistics
import time

import pinflex


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", type=int, default=4)
    parser.add_argument("--formulation", choices=pinflex.paper.cases.FORMULATIONS,
                        default="constrained", help="for the path cases 5-8")
    parser.add_argument("--tol", type=float, default=1e-6)
    parser.add_argument("--repeat", type=int, default=3, help="runs to time (default 3)")
    parser.add_argument("--seed", choices=("direct", "branches"), default=None,
                        help="how the cold start is seeded (default: the problem's)")
    parser.add_argument("--single-branch", action="store_true",
                        help="seed from the problem's own branch only")
    parser.add_argument("--profile", action="store_true", help="print where the time goes")
    args = parser.parse_args()

    problem = pinflex.paper_case(args.case, formulation=args.formulation)
    options = {"tol": args.tol, "branches": not args.single_branch, "seed": args.seed}
    seconds, profiler = [], None
    for run in range(max(1, args.repeat)):
        if args.profile and run == args.repeat - 1:
            profiler = cProfile.Profile()
            profiler.enable()
        start = time.perf_counter()
        solution = pinflex.solve(problem, **options)
        seconds.append(time.perf_counter() - start)
        if profiler:
            profiler.disable()

    seed = args.seed or "direct"
    print(f"case {args.case} ({type(problem).__name__}), tol {args.tol:g}, seed {seed}, "
          f"{'one branch' if args.single_branch else 'all branches'}: "
          f"fastest {min(seconds):.2f} s, median {statistics.median(seconds):.2f} s "
          f"of {len(seconds)} runs ({', '.join(f'{s:.2f}' for s in seconds)})")
    print(f"  {solution.summary()}")
    print("  the last run's stages:")
    for trial in solution.diagnostics["branches"]:
        print(f"    seed {trial['seed_branch']} -> {trial['branch']}: {trial['result']}")
    for stage in solution.diagnostics["refinement_stages"]:
        print(f"    refinement: {stage['n_nodes']} nodes, {stage['niter']} solve_bvp iterations, "
              f"{stage['seconds']:.2f} s: RHS {stage['rhs_calls']} calls / {stage['rhs_nodes']} "
              f"node evaluations ({stage['seconds_rhs']:.2f} s), Jacobian "
              f"{stage['jacobian_calls']} calls / {stage['jacobian_nodes']} node evaluations "
              f"({stage['seconds_jacobian']:.2f} s), max relative residual "
              f"{stage['max_residual']:.2e}")
    if profiler:
        out = io.StringIO()
        pstats.Stats(profiler, stream=out).sort_stats("tottime").print_stats(15)
        print(out.getvalue())


if __name__ == "__main__":
    main()
