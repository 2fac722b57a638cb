"""Time ``pinflex reproduce`` end to end: the seconds per case and in all.

    python scripts/time_reproduce.py [--out DIR] [--target 180] [-- reproduce options...]

Runs the command line in a fresh process (``python -m pinflex reproduce``, so imports and
start-up count), into a temporary folder unless --out is given, then prints each case's time
from its results.json (solve, then files: solution, figures, animation) and the wall-clock total
against the target. Options after ``--`` go to ``pinflex reproduce`` (e.g. ``-- --cases 1-4``,
or ``-- --cases 5-8 --formulation elastic``).
Exit status: that of the run, or 3 if it took longer than the target.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None, help="folder to reproduce into "
                        "(default: a temporary one, removed afterwards)")
    parser.add_argument("--target", type=float, default=180.0,
                        help="seconds the whole run should take at most (default 180)")
    parser.add_argument("extra", nargs=argparse.REMAINDER,
                        help="options for pinflex reproduce, after --")
    args = parser.parse_args()
    extra = args.extra[1:] if args.extra[:1] == ["--"] else args.extra
    with tempfile.TemporaryDirectory(prefix="pinflex-reproduce-") as scratch:
        out = args.out or Path(scratch) / "results"
        command = [sys.executable, "-m", "pinflex", "reproduce", "--out", str(out), *extra]
        print(f"{' '.join(command)}  ({os.cpu_count()} CPUs, {platform.processor() or platform.machine()})",
              flush=True)
        begin = time.perf_counter()
        run = subprocess.run(command, stdout=subprocess.PIPE, text=True)
        wall = time.perf_counter() - begin
        sys.stdout.write(run.stdout)
        results_path = out / "results.json"
        if not results_path.is_file():
            print(f"no {results_path}: pinflex reproduce exited with status {run.returncode}")
            return run.returncode or 1
        results = json.loads(results_path.read_text())
    settings = results["settings"]
    modes = settings["n_modes"]
    print(f"\n{modes} mode{'s' if modes != 1 else ''}, tol {settings['tol']:g}, path cases "
          f"{settings.get('formulation', 'constrained')}")
    print(f"{'case':>4s}  {'status':14s} {'solve s':>8s} {'files s':>8s} {'total s':>8s}")
    for entry in results["cases"]:
        if "seconds_solve" in entry:
            solve, total = entry["seconds_solve"], entry["seconds"]
            print(f"{entry['case']:4d}  {entry['status']:14s} {solve:8.1f} {total - solve:8.1f} "
                  f"{total:8.1f}")
        else:
            print(f"{entry['case']:4d}  {entry['status']:14s} {'':8s} {'':8s} "
                  f"{entry.get('seconds', 0.0):8.1f}")
    cases = sum(entry.get("seconds", 0.0) for entry in results["cases"])
    print(f"cases {cases:.1f} s, overlays and tables {results['seconds'] - cases:.1f} s, "
          f"reproduce() {results['seconds']:.1f} s, end to end {wall:.1f} s "
          f"(target {args.target:g} s: {'met' if wall <= args.target else 'MISSED'})")
    if run.returncode:
        return run.returncode
    return 0 if wall <= args.target else 3


if __name__ == "__main__":
    sys.exit(main())
