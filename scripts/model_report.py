"""Print the figures behind the model's tests: frequencies, energy drift, derivative errors.

    python scripts/model_report.py
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import pinflex


def central_difference(function, z, step):
    columns = []
    for i in range(z.size):
        dz = np.zeros_like(z)
        dz[i] = step
        columns.append((function(z + dz) - function(z - dz)) / (2.0 * step))
    return np.array(columns).T


def derivative_errors(model: pinflex.FlexibleArm, rng: np.random.Generator) -> tuple[float, float]:
    """Relative errors of the analytic d(R1, R2)/dx and d(R1, R2)/du at one random state."""
    x = np.concatenate([rng.uniform(-1.5, 1.5, model.n_joints), rng.normal(0, 0.02, model.n_modes),
                        rng.normal(0, 1.0, model.n_joints), rng.normal(0, 0.1, model.n_modes)])
    u = rng.normal(size=model.n_joints)
    d = model.acceleration_control_derivatives(x, u)
    # steps against round-off (R1 reaches 1e4); both are affine in u
    nx = central_difference(lambda z: np.concatenate(model.acceleration_control(z, u)), x, 1e-5)
    nu = central_difference(lambda w: np.concatenate(model.acceleration_control(x, w)), u, 1e-2)
    ax, au = np.vstack([d.ddphi_dx, d.tau_dx]), np.vstack([d.ddphi_du, d.tau_du])
    return np.abs(ax - nx).max() / np.abs(nx).max(), np.abs(au - nu).max() / np.abs(nu).max()


def main() -> None:
    arm = pinflex.load_paper_arm()
    omega = arm.natural_frequencies()
    print("paper arm natural frequencies (rad/s):")
    for value, paper in zip(omega, (6.27, 91.23)):
        print(f"  {value:10.4f}   paper {paper:6.2f}   difference {100 * (value / paper - 1):+.3f} %")

    beam = arm.beam
    exact = beam.length**3 / (3 * beam.flexural_rigidity)
    print("static tip compliance sum 1/K_jj against L^3/3EI (truncation error):")
    for n_modes in (1, 2, 4, 8):
        b = pinflex.EulerBernoulliBeam(beam.length, beam.flexural_rigidity, beam.mass_per_length,
                                       beam.tip_mass, n_modes)
        print(f"  M = {n_modes:2d}: {1 - b.static_tip_compliance() / exact:.3e}")

    print("free motion (tau = 0, no damping), max |E - E0| / scale:")
    for name, duration in (("paper_arm", 3.0), ("two_link_vertical", 3.0), ("four_link", 3.0)):
        model = pinflex.FlexibleArm.from_urdf(pinflex.bundled_model(name), damping_ratio=0.0)
        q0 = np.zeros(model.nq)
        q0[: model.n_joints] = np.linspace(0.3, -0.4, model.n_joints)
        q0[model.n_joints] = 0.02
        dq0 = np.zeros(model.nq)
        dq0[: model.n_joints] = np.linspace(0.8, -0.5, model.n_joints)
        motion = pinflex.simulate(model, q0, dq0, duration, rtol=1e-11, atol=1e-13)
        energy = motion.total_energy
        scale = energy[0] if name != "two_link_vertical" else motion.kinetic.max()
        print(f"  {name:18s} over {duration:.0f} s: {np.abs(energy - energy[0]).max() / scale:.2e}"
              f"   (peak |delta| {1e3 * np.abs(motion.delta).max():.1f} mm)")

    print("R1/R2 derivatives against central differences, max |error| / max |entry|:")
    rng = np.random.default_rng(0)
    for name in ("paper_arm", "two_link_vertical", "four_link"):
        model = pinflex.FlexibleArm.from_urdf(pinflex.bundled_model(name))
        errors = np.array([derivative_errors(model, rng) for _ in range(10)]).max(axis=0)
        print(f"  {name:18s} d/dx {errors[0]:.1e}   d/du {errors[1]:.1e}")

    theta = rng.uniform(-1, 1, 3)
    rigid = pin.crba(arm.model, arm.model.createData(), theta)
    rigid = np.triu(rigid) + np.triu(rigid, 1).T
    block = arm.mass_matrix(np.concatenate([theta, np.zeros(2)]))[:3, :3]
    print(f"joint block of B at phi = 0 against pin.crba: max |difference| {np.abs(block - rigid).max():.1e}")


if __name__ == "__main__":
    main()
