"""Per-state cost of the arm's dynamics on the bundled paper arm (prints microseconds).

    python scripts/benchmark_model.py [--repeat 2000] [--batch 1000]

Targets (issue 2, a 2-core machine): mass_matrix + nonlinear_effects <= 50 us;
R1/R2 with derivatives <= 150 us; batched R1/R2 values <= 10 us per state.
"""

from __future__ import annotations

import argparse
import timeit

import numpy as np

import pinflex


def per_call_us(function, repeat: int) -> float:
    """Best of five runs of ``repeat`` calls, in microseconds per call."""
    return min(timeit.repeat(function, number=repeat, repeat=5)) / repeat * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=2000)
    parser.add_argument("--batch", type=int, default=1000)
    parser.add_argument("--model", default="paper_arm")
    args = parser.parse_args()

    arm = pinflex.FlexibleArm.from_urdf(pinflex.bundled_model(args.model))
    rng = np.random.default_rng(0)
    x = rng.normal(size=arm.nx) * 0.3
    q, dq = x[: arm.nq], x[arm.nq:]
    u = rng.normal(size=arm.n_joints)
    tau = rng.normal(size=arm.n_joints) * 0.05
    xs = rng.normal(size=(args.batch, arm.nx)) * 0.3
    us = rng.normal(size=(args.batch, arm.n_joints))

    rows = [
        ("mass_matrix", per_call_us(lambda: arm.mass_matrix(q), args.repeat), None),
        ("nonlinear_effects", per_call_us(lambda: arm.nonlinear_effects(q, dq), args.repeat), None),
        ("mass_matrix + nonlinear_effects",
         per_call_us(lambda: (arm.mass_matrix(q), arm.nonlinear_effects(q, dq)), args.repeat), 50),
        ("forward_dynamics", per_call_us(lambda: arm.forward_dynamics(q, dq, tau), args.repeat),
         None),
        ("R1/R2 values (acceleration_control)",
         per_call_us(lambda: arm.acceleration_control(x, u), args.repeat), None),
        ("R1/R2 with derivatives",
         per_call_us(lambda: arm.acceleration_control_derivatives(x, u), args.repeat), 150),
        (f"R1/R2 values, batch of {args.batch}, per state",
         per_call_us(lambda: arm.acceleration_control_batch(xs, us), 20) / args.batch, 10),
        (f"R1/R2 with derivatives, batch of {args.batch}, per state",
         per_call_us(lambda: arm.acceleration_control_derivatives_batch(xs, us), 5) / args.batch,
         None),
    ]
    print(f"model {args.model}: {arm.n_joints} joints, {arm.n_modes} modes")
    print(f"{'evaluation':46s} {'us':>9s} {'target':>8s}")
    for name, value, target in rows:
        mark = "" if target is None else f"<= {target}" + ("" if value <= target else "  MISSED")
        print(f"{name:46s} {value:9.2f} {mark:>8s}")


if __name__ == "__main__":
    main()
