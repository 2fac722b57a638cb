"""The J of record: every paper case (1-4; 5-8 in both formulations), the hard-limit case 1
and a small weight sweep, solved with the defaults, printed and written as JSON, so that a
change can be compared with the code before it to 1e-8.

    python scripts/j_of_record.py [--out j.json] [--compare before.json] [--quick]

``--compare`` prints the relative difference in J and whether the branch is the same, case by
case, and exits 1 when any J differs by more than 1e-8 relative or a branch changed.
``--quick`` leaves out the limit case and the sweep (the slowest pieces).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import pinflex


def _cases(quick: bool) -> list[tuple[str, object]]:
    cases = [(f"case {k}", pinflex.paper_case(k)) for k in (1, 2, 3, 4)]
    for k in (5, 6, 7, 8):
        for formulation in ("constrained", "elastic"):
            cases.append((f"case {k} {formulation}", pinflex.paper_case(k, formulation=formulation)))
    if not quick:
        arm = pinflex.load_paper_arm()
        weights = pinflex.paper_case(1).weights
        cases.append(("case 1 limits", pinflex.PointToPoint(
            arm, pinflex.Tip(1.4, 0.0), pinflex.Tip(1.27, 0.1), 3.0, weights, torque_limit=0.06,
            speed_limit=0.5)))
    return cases


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None)
    parser.add_argument("--compare", type=Path, default=None)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    record = {}
    for name, problem in _cases(args.quick):
        start = time.perf_counter()
        options = {"branches": False} if name.endswith("limits") else {}
        solution = pinflex.solve(problem, **options)
        record[name] = {"cost": solution.cost, "branch": solution.branch,
                        "converged": solution.converged, "seconds": time.perf_counter() - start}
        print(f"{name}: J = {solution.cost:.12g}, branch {solution.branch}, converged "
              f"{solution.converged}, {record[name]['seconds']:.1f} s", flush=True)
    if not args.quick:
        problem = pinflex.paper_case(4, pinflex.load_paper_arm(n_modes=1))
        grid = {"w_phi": [25.0, 50.0, 100.0], "w_v": [25.0, 100.0]}
        with tempfile.TemporaryDirectory() as out:
            result = pinflex.sweep(problem, grid, out=out, tol=1e-3, max_workers=1)
        for r in result.records:
            name = f"sweep w_phi={r['weights']['w_phi']:g} w_v={r['weights']['w_v']:g}"
            metrics = r["metrics"]
            record[name] = {"cost": metrics["cost"], "branch": metrics["branch"],
                            "converged": r["status"] == "converged", "seconds": r["seconds"]}
            print(f"{name}: J = {metrics['cost']:.12g}, branch {metrics['branch']}, "
                  f"{r['status']}")
    if args.out:
        args.out.write_text(json.dumps(record, indent=2))
    if args.compare:
        return _compare(json.loads(args.compare.read_text()), record)
    return 0


def _compare(before: dict, after: dict) -> int:
    worst, bad = 0.0, []
    for name, old in before.items():
        new = after.get(name)
        if new is None:
            continue
        change = abs(new["cost"] - old["cost"]) / abs(old["cost"])
        worst = max(worst, change)
        same = new["branch"] == old["branch"] and new["converged"] == old["converged"]
        print(f"{name}: J {old['cost']:.10g} -> {new['cost']:.10g} (relative {change:.1e}), "
              f"branch {old['branch']} -> {new['branch']}")
        if change > 1e-8 or not same:
            bad.append(name)
    print(f"largest relative change {worst:.1e}; {len(bad)} case(s) differ: {bad}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
