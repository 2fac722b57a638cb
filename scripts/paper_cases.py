"""Solve the paper's example 1 (cases 1-4) and print the measures beside the paper's figures.

    python scripts/paper_cases.py [--tol 1e-6] [--out results/]

Writes each solution (npz + json) and ``cases.json`` to --out when given.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import pinflex

PAPER = {  # docs/model.md, section 9
    1: "max |delta| 1.37 mm; path 33 cm; max |dtheta| 0.82, 1.60, 0.79 rad/s",
    2: "max |delta| 4.31 mm; max |dtheta_2|, |dtheta_3| 0.56, 0.52 rad/s; torques near linear",
    3: "max |delta| 4.91 mm; speeds near constant 0.14, -0.39, 0.34 rad/s",
    4: "max |dtheta| 0.15, 0.40, 0.38 rad/s; max |tau| 0.055, 0.020, 0.046 N m",
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tol", type=float, default=1e-6)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    results = {}
    for k in (1, 2, 3, 4):
        problem = pinflex.paper_case(k)
        start = time.perf_counter()
        solution = pinflex.solve(problem, tol=args.tol)
        seconds = time.perf_counter() - start
        m = solution.metrics()
        results[k] = {**m, "weights": vars(problem.weights), "seconds": seconds}
        share = {name: value / solution.cost for name, value in solution.cost_terms.items()}
        print(f"case {k}  w = {vars(problem.weights)}  ({seconds:.1f} s)")
        print(f"  {solution.summary()}")
        print("  J shares: " + ", ".join(f"{n} {100 * v:.1f} %" for n, v in share.items()))
        print(f"  path {100 * m['path_length_m']:.1f} cm, final theta "
              f"{np.round(m['final_joint_angles_rad'], 3).tolist()}, torque violation "
              f"{np.round(m['torque_violation_Nm'], 4).tolist()} N m, speed violation "
              f"{np.round(m['speed_violation_rad_s'], 3).tolist()} rad/s")
        print(f"  paper: {PAPER[k]}")
        if args.out:
            solution.save(args.out / f"case{k}")
    if args.out:
        (args.out / "cases.json").write_text(json.dumps(results, indent=2, default=str))


if __name__ == "__main__":
    main()
