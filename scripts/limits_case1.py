"""The paper's case 1 with both of its limits as hard limits (prints the figures of docs/results.md).

    python scripts/limits_case1.py [--modes 2] [--tol 1e-6]
"""

from __future__ import annotations

import argparse
import time

import pinflex


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--modes", type=int, default=2)
    parser.add_argument("--tol", type=float, default=1e-6)
    args = parser.parse_args()
    arm = pinflex.load_paper_arm(n_modes=args.modes)
    problem = pinflex.PointToPoint(arm, pinflex.Tip(1.4, 0.0), pinflex.Tip(1.27, 0.1), 3.0,
                                   pinflex.paper.cases.PAPER_WEIGHTS[1], torque_limit=0.06,
                                   speed_limit=0.5)
    start = time.perf_counter()
    solution = pinflex.solve(problem, tol=args.tol, branches=False,
                             progress=lambda m: print(f"{m} [{time.perf_counter() - start:.0f} s]",
                                                      flush=True))
    m = solution.metrics()
    print(f"{time.perf_counter() - start:.1f} s: {solution.summary()}")
    print(f"final joint angles {[round(a, 3) for a in m['final_joint_angles_rad']]} rad; "
          f"torque violation {m['torque_violation_Nm']} N m; speed violation "
          f"{m['speed_violation_rad_s']} rad/s")


if __name__ == "__main__":
    main()
