"""Free and driven motion: energy conservation, damping, and the simulate() API."""

from __future__ import annotations

import numpy as np
import pytest

import pinflex
from pinflex import InputError


def _deflected_spinning_start(arm: pinflex.FlexibleArm) -> tuple[np.ndarray, np.ndarray]:
    q0 = np.zeros(arm.nq)
    q0[: arm.n_joints] = np.linspace(0.3, -0.4, arm.n_joints)
    q0[arm.n_joints] = 0.02                                   # 2 cm tip deflection in mode 1
    dq0 = np.zeros(arm.nq)
    dq0[: arm.n_joints] = np.linspace(0.8, -0.5, arm.n_joints)
    dq0[arm.n_joints + arm.n_modes - 1] = 0.05                # the highest mode moving too
    return q0, dq0


def test_paper_arm_free_motion_conserves_energy_over_3_s():
    arm = pinflex.load_paper_arm(damping_ratio=0.0)
    q0, dq0 = _deflected_spinning_start(arm)
    motion = pinflex.simulate(arm, q0, dq0, 3.0, rtol=1e-11, atol=1e-13)
    energy = motion.total_energy
    drift = np.max(np.abs(energy - energy[0])) / energy[0]
    assert drift < 1e-8
    # a real exchange took place: the beam's energy swung by far more than the drift
    assert np.ptp(motion.potential) > 1e-2 * energy[0]


@pytest.mark.parametrize("name, duration, gravity, stiffening", [
    ("two_link_vertical", 0.5, None, False),
    ("four_link", 2.0, None, False),
    ("deluca_two_link", 1.0, (0.0, -9.81, 0.0), False),
    ("three_link_two_flexible", 0.5, (2.0, -9.81, 0.0), False),
    ("deluca_two_link", 1.0, (0.0, -9.81, 0.0), True),
    ("paper_arm", 1.0, (0.0, -9.81, 0.0), True),
])
def test_other_bundled_arms_conserve_energy(name, duration, gravity, stiffening):
    """Free motion under in-plane gravity, several flexible links and geometric stiffening
    conserves the model's energy. Relative to the largest kinetic energy: a vertical arm's
    potential has an arbitrary zero (Pinocchio's), so the total itself is no scale."""
    arm = pinflex.FlexibleArm.from_urdf(pinflex.bundled_model(name), damping_ratio=0.0,
                                        gravity=gravity, geometric_stiffening=stiffening)
    q0, dq0 = _deflected_spinning_start(arm)
    motion = pinflex.simulate(arm, q0, dq0, duration, rtol=1e-11, atol=1e-13)
    energy = motion.total_energy
    assert np.max(np.abs(energy - energy[0])) / motion.kinetic.max() < 1e-8
    if name == "two_link_vertical" or gravity is not None:
        assert np.ptp(motion.potential) > 0.1 * motion.kinetic.max()   # gravity did work


def test_modal_damping_makes_energy_decay_monotonically():
    arm = pinflex.load_paper_arm(damping_ratio=0.05)
    q0, dq0 = _deflected_spinning_start(arm)
    motion = pinflex.simulate(arm, q0, dq0, 2.0, n_samples=401, rtol=1e-11, atol=1e-13)
    energy = motion.total_energy
    assert np.all(np.diff(energy) < 0.0)
    # dE/dt = -dphi^T D dphi: the energy lost equals the work of the damping forces
    dphi = motion.dq[:, arm.n_joints:]
    power = np.einsum("ti,ij,tj->t", dphi, arm.beam.damping, dphi)
    dissipated = np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(motion.t))
    assert energy[0] - energy[-1] == pytest.approx(dissipated, rel=1e-3)


def test_work_of_the_torques_equals_the_energy_gained():
    arm = pinflex.load_paper_arm()
    law = lambda t, q, dq: 0.05 * np.array([np.sin(3 * t), -np.cos(2 * t), 0.5])  # noqa: E731
    motion = pinflex.simulate(arm, np.zeros(arm.nq), np.zeros(arm.nq), 1.0, torque=law,
                              n_samples=2001, rtol=1e-11, atol=1e-13)
    power = np.sum(motion.tau * motion.dq[:, : arm.n_joints], axis=1)
    work = np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(motion.t))
    gained = motion.total_energy[-1] - motion.total_energy[0]
    assert gained == pytest.approx(work, rel=1e-5)


def test_simulation_histories_are_consistent():
    arm = pinflex.load_paper_arm()
    q0, dq0 = _deflected_spinning_start(arm)
    motion = pinflex.simulate(arm, q0, dq0, 0.2, n_samples=11)
    assert motion.t.shape == (11,) and motion.x.shape == (11, 2 * arm.nq)
    np.testing.assert_allclose(motion.q[0], q0)
    np.testing.assert_allclose(motion.delta, motion.q[:, 3:].sum(axis=1))
    np.testing.assert_allclose(motion.elastic_tip[5], arm.elastic_tip(motion.q[5]))
    np.testing.assert_allclose(motion.rigid_tip[5], arm.rigid_tip(motion.q[5, :3]))


def test_bad_simulation_inputs_are_refused(paper_arm):
    with pytest.raises(InputError, match="duration"):
        pinflex.simulate(paper_arm, np.zeros(5), np.zeros(5), -1.0)
    with pytest.raises(InputError, match=r"q0 must have shape \(5,\)"):
        pinflex.simulate(paper_arm, np.zeros(4), np.zeros(5), 1.0)
    with pytest.raises(InputError, match="torque law returned shape"):
        pinflex.simulate(paper_arm, np.zeros(5), np.zeros(5), 1.0,
                         torque=lambda t, q, dq: np.zeros(2))
