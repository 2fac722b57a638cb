"""Time both methods on the first spatial solves, the UR5 and the Panda (prints figures).

    python scripts/benchmark_spatial.py [--robot ur5 panda] [--workers 1]

For each robot's point-to-point motion (tests/test_spatial_solve.py's ``SPATIAL_CASES``, whose
docstring gives the choices: tips in space, 1.5 s, gravity on, one mode per bending direction)
it times ``pinflex.solve_direct(problem, mesh)`` and ``pinflex.solve(problem)`` from the default
guess (its own direct seed included), and prints each one's J, status and seconds, their
relative difference in J, and the commit and the machine they ran on.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from test_spatial_solve import SPATIAL_CASES, spatial_case  # noqa: E402

import pinflex  # noqa: E402


def commit() -> str:
    """The checkout's commit (with '+' when its tracked files differ from it)."""
    def git(*arguments: str) -> str:
        return subprocess.run(["git", "-C", str(ROOT), *arguments], capture_output=True,
                              text=True).stdout.strip()
    return (git("rev-parse", "--short", "HEAD") or "unknown") + ("+" if git("status", "--porcelain",
                                                                       "--untracked-files=no")
                                                               else "")


def machine() -> str:
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (f"{platform.node()}, {os.cpu_count()} CPUs ({platform.processor() or platform.machine()}),"
            f" load {load:.2f}, Python {platform.python_version()}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", nargs="+", choices=sorted(SPATIAL_CASES),
                        default=sorted(SPATIAL_CASES))
    parser.add_argument("--workers", type=int, default=None, help="pinflex.solve's workers")
    args = parser.parse_args()
    print(f"pinflex {pinflex.__version__ if hasattr(pinflex, '__version__') else ''} at commit "
          f"{commit()} on {machine()}", flush=True)
    for robot in args.robot:
        problem, mesh = spatial_case(robot), SPATIAL_CASES[robot].mesh
        print(f"{robot}: {problem.describe()}", flush=True)
        begin = time.perf_counter()
        direct = pinflex.solve_direct(problem, mesh=mesh)
        direct_seconds = time.perf_counter() - begin
        print(f"  direct ({mesh} intervals): {direct_seconds:.1f} s, J = {direct.cost:.6g}, "
              f"converged {direct.converged} ({direct.diagnostics.get('status')}, "
              f"{direct.diagnostics.get('iterations')} IPOPT iterations)", flush=True)
        begin = time.perf_counter()
        solution = pinflex.solve(problem, workers=args.workers)
        seconds = time.perf_counter() - begin
        print(f"  pontryagin: {seconds:.1f} s, J = {solution.cost:.6g}, converged "
              f"{solution.converged} ({solution.method}), "
              f"{solution.diagnostics.get('refinement', {}).get('n_nodes', '?')} nodes, "
              f"H variation {solution.hamiltonian_variation:.2g}", flush=True)
        print(f"  J(direct) / J(pontryagin) - 1 = {direct.cost / solution.cost - 1.0:+.3%}",
              flush=True)


if __name__ == "__main__":
    main()
