"""The speed targets of issue 16 in one run, on one machine (prints a table of figures).

    python scripts/benchmark_speed.py [--only case4 direct r1r2 ur5 reproduce tests]
                                      [--repeat 3] [--batch 1000]

Rows, each against its target:

- ``case4``: ``pinflex.solve(pinflex.paper_case(4))`` from the default guess (a cold start: no
  warm start, every branch seeded, tol 1e-6), fastest of ``--repeat`` runs in this process
  (the first run pays the imports' and caches' warm-up; the fastest is the figure);
- ``direct``: pinflex's own direct collocation of the same problem on 100 intervals, timed in
  the same run, and case 4's ratio to it (absolute times move with the machine's load; the
  ratio less so);
- ``r1r2``: R1/R2 with their derivatives in a batch of ``--batch`` states of the paper arm,
  per state (the final stage's Jacobian evaluation);
- ``ur5``: ``pinflex.solve`` of the UR5 tip-to-tip case (tests/test_spatial_solve.py);
- ``reproduce``: ``python -m pinflex reproduce`` end to end in a fresh process;
- ``tests``: the test suite's fast group as README runs the suite, ``python -m pytest -m
  "not slow" -n auto --dist loadfile``, wall clock.

The header names the commit and the machine (CPUs, load average at the start).
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import pinflex  # noqa: E402

#: Seconds (us for r1r2) per row: issue 16's targets.
TARGETS = {"case4": 1.0, "r1r2": 2.0, "ur5": 10.0, "reproduce": 30.0, "tests": 60.0}
ROWS = ("case4", "direct", "r1r2", "ur5", "reproduce", "tests")
#: README's test command's workers: every CPU, a test file per worker.
TEST_WORKERS = ("-n", "auto", "--dist", "loadfile")


def git(*arguments: str) -> str:
    return subprocess.run(["git", "-C", str(ROOT), *arguments], capture_output=True,
                          text=True).stdout.strip()


def header() -> str:
    """The commit ('+' when tracked files differ from it) and the machine."""
    commit = (git("rev-parse", "--short", "HEAD") or "unknown") + (
        "+" if git("status", "--porcelain", "--untracked-files=no") else "")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (f"commit {commit} on {platform.node()}, {os.cpu_count()} CPUs "
            f"({platform.processor() or platform.machine()}), load {load:.2f} at the start, "
            f"Python {platform.python_version()}")


def fastest(function, repeat: int) -> tuple[float, object]:
    """The fastest of ``repeat`` calls of ``function`` (s) and the last call's result."""
    seconds, result = [], None
    for _ in range(max(1, repeat)):
        begin = time.perf_counter()
        result = function()
        seconds.append(time.perf_counter() - begin)
    return min(seconds), result


def wall(command: list[str]) -> tuple[float, int]:
    """Seconds of ``command`` run in a fresh process from the checkout, and its exit status."""
    begin = time.perf_counter()
    run = subprocess.run(command, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                         text=True)
    if run.returncode:
        sys.stderr.write(run.stderr[-2000:])
    return time.perf_counter() - begin, run.returncode


def r1r2_us(batch: int) -> float:
    """R1/R2 with derivatives per state (us), batched, on the paper arm."""
    arm = pinflex.load_paper_arm()
    rng = np.random.default_rng(0)
    xs = rng.normal(size=(batch, arm.nx)) * 0.3
    us = rng.normal(size=(batch, arm.n_joints))
    best = min(timeit.repeat(lambda: arm.acceleration_control_derivatives_batch(xs, us),
                             number=5, repeat=5))
    return best / 5 / batch * 1e6


def measure(rows: tuple[str, ...], repeat: int, batch: int) -> dict[str, tuple[float, str]]:
    """Each row's figure and a remark (status, J, nodes)."""
    found: dict[str, tuple[float, str]] = {}
    problem = pinflex.paper_case(4)
    if "case4" in rows:
        seconds, solution = fastest(lambda: pinflex.solve(problem), repeat)
        found["case4"] = (seconds, f"J {solution.cost:.8g}, converged {solution.converged}, "
                                   f"{solution.t.size} nodes")
    if "direct" in rows:
        seconds, direct = fastest(lambda: pinflex.solve_direct(problem, mesh=100), repeat)
        found["direct"] = (seconds, f"J {direct.cost:.8g}, converged {direct.converged}")
    if "r1r2" in rows:
        found["r1r2"] = (r1r2_us(batch), f"batch of {batch}")
    if "ur5" in rows:
        from test_spatial_solve import spatial_case

        seconds, solution = fastest(lambda: pinflex.solve(spatial_case("ur5")), 1)
        found["ur5"] = (seconds, f"J {solution.cost:.6g}, converged {solution.converged}")
    if "reproduce" in rows:
        with tempfile.TemporaryDirectory(prefix="pinflex-speed-") as scratch:
            seconds, status = wall([sys.executable, "-m", "pinflex", "reproduce", "--out",
                                    str(Path(scratch) / "results")])
        found["reproduce"] = (seconds, f"exit status {status}")
    if "tests" in rows:
        seconds, status = wall([sys.executable, "-m", "pytest", "-m", "not slow", "-q",
                                "-p", "no:cacheprovider", *TEST_WORKERS])
        found["tests"] = (seconds, f"exit status {status}")
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", choices=ROWS, default=list(ROWS))
    parser.add_argument("--repeat", type=int, default=3, help="runs of case 4 and direct")
    parser.add_argument("--batch", type=int, default=1000, help="states in the R1/R2 batch")
    args = parser.parse_args()
    print(header(), flush=True)
    found = measure(tuple(args.only), args.repeat, args.batch)
    print(f"{'row':10s} {'figure':>10s} {'target':>9s}  remark")
    for row, (value, remark) in found.items():
        unit = "us" if row == "r1r2" else "s"
        target = TARGETS.get(row)
        mark = "" if target is None else f"<= {target:g}" + ("" if value <= target else " MISSED")
        print(f"{row:10s} {value:8.2f} {unit:2s} {mark:>9s}  {remark}")
    if "case4" in found and "direct" in found:
        print(f"case 4 / direct on 100 intervals: {found['case4'][0] / found['direct'][0]:.1f}")


if __name__ == "__main__":
    main()
