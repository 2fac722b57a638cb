"""Time and size of pinflex.export_html for a 3 s motion of the bundled paper arm.

    python scripts/benchmark_html.py [--duration 3] [--fps 30] [--segments 24] [--samples 301]
                                     [--magnification 10] [--out replay.html]

The motion is a simulation (301 samples over 3 s) under a torque law that swings every joint
and shakes the beam. Printed: the first export (it imports meshcat and reads its viewer bundle),
the best of five further exports, and the file's size. Targets (a 2-core machine): one export of
a 3 s motion <= 2 s, the file <= 5 MB.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

import pinflex

TARGET_SECONDS, TARGET_MB = 2.0, 5.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=3.0, help="motion length, s")
    parser.add_argument("--fps", type=float, default=30.0)
    parser.add_argument("--segments", type=int, default=24)
    parser.add_argument("--samples", type=int, default=301, help="samples of the simulation")
    parser.add_argument("--magnification", type=float, default=10.0)
    parser.add_argument("--out", type=Path, default=None, help="keep the page here")
    args = parser.parse_args()

    arm = pinflex.load_paper_arm()
    q0 = np.array([0.3, -0.5, 0.4, 2e-3, -3e-4])       # rad, rad, rad, m, m

    def torque(t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        return np.array([0.05 * np.sin(2.0 * np.pi * t / args.duration), -0.02, 0.02])

    motion = pinflex.simulate(arm, q0, np.zeros(arm.nq), args.duration, torque=torque,
                              n_samples=args.samples, rtol=1e-8, atol=1e-10)
    with tempfile.TemporaryDirectory() as folder:
        out = args.out or Path(folder) / "replay.html"
        options = {"magnification": args.magnification, "fps": args.fps,
                   "segments": args.segments}
        start = time.perf_counter()
        pinflex.export_html(motion, out, **options)
        first = time.perf_counter() - start
        times = []
        for _ in range(5):
            start = time.perf_counter()
            pinflex.export_html(motion, out, **options)
            times.append(time.perf_counter() - start)
        size_mb = out.stat().st_size / 1e6
        print(f"paper arm, {args.duration:g} s motion ({args.samples} samples), {args.fps:g} fps, "
              f"{args.segments} beam segments, deflection x{args.magnification:g}")
        for name, value, target, unit in (("first export", first, TARGET_SECONDS, "s"),
                                          ("export (best of 5)", min(times), TARGET_SECONDS, "s"),
                                          ("file size", size_mb, TARGET_MB, "MB")):
            verdict = "" if value <= target else "  MISSED"
            print(f"  {name:20s} {value:8.3f} {unit:2s}  target <= {target:g} {unit}{verdict}")
        if args.out:
            print(f"  written to {out}")


if __name__ == "__main__":
    main()
