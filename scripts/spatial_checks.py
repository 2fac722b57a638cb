"""The spatial model's checks with their figures (issue 15), printed: the robots' rigid limit
against Pinocchio's model of their URDFs, the planar arms through SpatialBeam, a spatial beam's
frequencies against the closed forms, and free fall under gravity. The tests
(tests/test_spatial_arm.py) assert the same quantities; this prints how far inside they are.

    python scripts/spatial_checks.py
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "scripts"))

from benchmark_spatial import commit, machine  # noqa: E402
from conftest import random_state, urdf_rigid_model  # noqa: E402
from test_spatial_arm import (  # noqa: E402
    EI_1,
    EI_2,
    INERTIA,
    as_version_2,
    bending_roots,
    one_spatial_link,
    torsion_roots,
)

import pinflex  # noqa: E402

ROBOTS = ("ur5_flexible_forearm", "panda_flexible_tool")
PLANAR = ("paper_arm", "deluca_two_link", "three_link_two_flexible", "two_link_vertical")


def rigid_limit(rng: np.random.Generator) -> None:
    for name in ROBOTS:
        arm = pinflex.FlexibleArm.from_urdf(pinflex.bundled_model(name))
        model, conf = urdf_rigid_model(arm)
        data, nj, worst_b, worst_h = model.createData(), arm.n_joints, 0.0, 0.0
        for _ in range(10):
            q, dq = random_state(arm, rng)
            q[nj:], dq[nj:] = 0.0, 0.0
            crba = pin.crba(model, data, conf(q[:nj]))
            crba = np.triu(crba) + np.triu(crba, 1).T
            rnea = pin.rnea(model, data, conf(q[:nj]), dq[:nj], np.zeros(nj))
            worst_b = max(worst_b, np.abs(arm.mass_matrix(q)[:nj, :nj] - crba).max()
                          / np.abs(crba).max())
            worst_h = max(worst_h, np.abs(arm.nonlinear_effects(q, dq)[:nj] - rnea).max()
                          / np.abs(rnea).max())
        print(f"{name}: rigid limit against the URDF's CRBA {worst_b:.1e}, RNEA {worst_h:.1e} "
              "(largest difference / largest entry, 10 states)")


def planar_through_spatial(rng: np.random.Generator, folder: Path) -> None:
    for name in PLANAR:
        planar = pinflex.FlexibleArm.from_urdf(pinflex.bundled_model(name))
        spatial = pinflex.FlexibleArm.from_urdf(as_version_2(pinflex.bundled_model(name),
                                                             folder / f"{name}.urdf"))
        worst = 0.0
        for _ in range(10):
            q, dq = random_state(planar, rng)
            x, u = np.concatenate([q, dq]), rng.normal(size=planar.n_joints)
            pairs = [(spatial.mass_matrix(q), planar.mass_matrix(q)),
                     (spatial.nonlinear_effects(q, dq), planar.nonlinear_effects(q, dq))]
            ours = spatial.acceleration_control_derivatives(x, u)
            theirs = planar.acceleration_control_derivatives(x, u)
            pairs += [(ours.ddphi_dx, theirs.ddphi_dx), (ours.tau_dx, theirs.tau_dx)]
            worst = max(worst, *(np.abs(a - b).max() / max(1.0, np.abs(b).max())
                                 for a, b in pairs))
        print(f"{name} as version 2 (SpatialBeam): B, h, dR1/dx, dR2/dx within {worst:.1e} of "
              "the planar arm's (relative)")


def frequencies(folder: Path) -> None:
    arm = pinflex.FlexibleArm.from_urdf(one_spatial_link(folder / "link.urdf"))
    expected = np.concatenate([bending_roots(EI_1, INERTIA[2], 3),
                               bending_roots(EI_2, INERTIA[1], 3), torsion_roots(2)])
    print("one spatial link, bending e1, e2, torsion (Hz):",
          np.round(arm.natural_frequencies() / (2 * np.pi), 4).tolist(),
          f"- closed forms within {np.abs(arm.natural_frequencies() / expected - 1).max():.1e}")


def free_fall() -> None:
    for name in ROBOTS:
        arm = pinflex.FlexibleArm.from_urdf(pinflex.bundled_model(name), damping_ratio=0.0,
                                            n_modes=1)
        q0, dq0 = np.zeros(arm.nq), np.zeros(arm.nq)
        lower, upper = arm.lower_position_limit, arm.upper_position_limit
        q0[:arm.n_joints] = np.where(np.isfinite(lower) & np.isfinite(upper)
                                     & (upper - lower < 10), 0.5 * (lower + upper), 0.3)
        q0[arm.n_joints:], dq0[:arm.n_joints] = 2e-3, 0.5
        motion = pinflex.simulate(arm, q0, dq0, 0.2, rtol=1e-11, atol=1e-13)
        energy = motion.total_energy
        print(f"{name}: free fall under gravity for 0.2 s, energy drift "
              f"{np.abs(energy - energy[0]).max() / motion.kinetic.max():.1e} of the largest "
              f"kinetic energy (the potential swung by {np.ptp(motion.potential):.2f} J)")


def main() -> None:
    print(f"commit {commit()} on {machine()}")
    rng = np.random.default_rng(1)
    folder = Path(tempfile.mkdtemp())
    rigid_limit(rng)
    planar_through_spatial(rng, folder)
    frequencies(folder)
    free_fall()


if __name__ == "__main__":
    main()
