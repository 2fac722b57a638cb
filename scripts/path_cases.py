"""Solve the paper's example 2 (cases 5-8) in both formulations and print the measures beside
the paper's figures.

    python scripts/path_cases.py [--tol 1e-6] [--cases 5,6,7,8] [--out results/]

The constrained formulation (the paper's) holds the rigid tip on the path; the elastic one
tracks the elastic tip in the cost. Writes each solution (npz + json) and ``path_cases.json``
to --out when given.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import pinflex

PAPER = {  # docs/model.md, section 9
    5: "max tracking error 12.7 mm; max torque 0.088 N m; max deflection -12.46 mm",
    6: "deflection between -2.7 and 4.1 mm, mean abs 1.44 mm",
    7: "the least torque",
    8: "J = 1.29; torques within 0.06 N m; error within 16 mm",
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tol", type=float, default=1e-6)
    parser.add_argument("--cases", default="5,6,7,8")
    parser.add_argument("--formulations", default="constrained,elastic")
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    results = {}
    for k in (int(c) for c in args.cases.split(",")):
        for formulation in args.formulations.split(","):
            problem = pinflex.paper_case(k, formulation=formulation)
            start = time.perf_counter()
            solution = pinflex.solve(problem, tol=args.tol)
            seconds = time.perf_counter() - start
            m = solution.metrics()
            mean_deflection = 1e3 * float(np.mean(np.abs(solution.delta)))
            results[f"{k}-{formulation}"] = {**m, "weights": vars(problem.weights),
                                             "seconds": seconds,
                                             "mean_abs_deflection_mm": mean_deflection}
            share = {name: value / solution.cost for name, value in solution.cost_terms.items()}
            print(f"case {k} {formulation}  w = {vars(problem.weights)}  ({seconds:.1f} s)")
            print(f"  {solution.summary()}")
            print("  J shares: " + ", ".join(f"{n} {100 * v:.2g} %" for n, v in share.items()))
            print(f"  max tracking error {m['max_tracking_error_mm']:.3f} mm, rigid tip off the "
                  f"path by {m['max_path_deviation_mm']:.3g} mm, deflection "
                  f"{1e3 * solution.delta.min():.2f} .. {1e3 * solution.delta.max():.2f} mm "
                  f"(mean abs {mean_deflection:.2f}), torque violation "
                  f"{np.round(m['torque_violation_Nm'], 4).tolist()} N m")
            print(f"  paper: {PAPER[k]}")
            if args.out:
                solution.save(args.out / f"case{k}_{formulation}")
    if args.out:
        (args.out / "path_cases.json").write_text(json.dumps(results, indent=2, default=str))


if __name__ == "__main__":
    main()
