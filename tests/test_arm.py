"""The coupled arm: mass matrix, bias vector, Lagrange's equations, R1/R2 and their derivatives."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import central_difference, random_state, urdf_rigid_model

import pinflex


def _crba(arm: pinflex.FlexibleArm, theta: np.ndarray) -> np.ndarray:
    """CRBA of the URDF's own Pinocchio model (all modes removed: the rigid limit)."""
    model, configuration = urdf_rigid_model(arm)
    rigid = pin.crba(model, model.createData(), configuration(theta))
    return np.triu(rigid) + np.triu(rigid, 1).T


def test_joint_block_at_rest_shape_is_pinocchios_crba(any_arm, rng):
    for _ in range(5):
        q, _ = random_state(any_arm, rng)
        q[any_arm.n_joints:] = 0.0
        joint_block = any_arm.mass_matrix(q)[: any_arm.n_joints, : any_arm.n_joints]
        expected = _crba(any_arm, q[: any_arm.n_joints])
        np.testing.assert_allclose(joint_block, expected, rtol=0,
                                   atol=1e-15 * max(1.0, np.abs(expected).max()))


def test_paper_arm_crba_includes_hubs_and_payload(paper_arm):
    """At theta = 0 the first joint sees every mass about the base axis (MODEL.md section 3)."""
    lengths, bar_mass = (0.3, 0.3, 0.8), (0.12195, 0.12195, 0.1084)
    thickness, hub, hub_inertia, payload = (0.015, 0.015, 0.0025), 0.2, 0.02, 0.25
    inertia, start = 3 * hub_inertia, 0.0
    for length, mass, t in zip(lengths, bar_mass, thickness):
        inertia += mass * (length**2 + t**2) / 12.0 + mass * (start + length / 2.0) ** 2
        start += length
    inertia += hub * (0.3**2 + 0.6**2) + payload * 1.4**2
    assert paper_arm.mass_matrix(np.zeros(5))[0, 0] == pytest.approx(inertia, rel=1e-12)


def test_one_link_mass_matrix_in_closed_form(one_link_arm):
    """One flexible link on its hub: B = [[J_hub + m (L^2 + t^2)/12 + m L^2/4 + m_p L^2 + ...,
    b^T], [b, Mphi]]; at phi = 0 the hub frame does not translate, so only b couples."""
    arm, beam = one_link_arm, one_link_arm.beam
    length, mass, t = beam.length, beam.mass, 0.0025
    mass_matrix = arm.mass_matrix(np.zeros(arm.nq))
    rigid = 0.02 + mass * (length**2 + t**2) / 12 + mass * length**2 / 4 + beam.tip_mass * length**2
    assert mass_matrix[0, 0] == pytest.approx(rigid, rel=1e-12)
    np.testing.assert_allclose(mass_matrix[0, 1:], beam.b, rtol=1e-12)
    np.testing.assert_allclose(mass_matrix[1:, 1:], beam.modal_mass, rtol=0, atol=0)
    # deflected: the rotary inertia grows by phi^T Mphi phi
    phi = np.array([0.01, -0.002, 0.0005])
    deflected = arm.mass_matrix(np.concatenate([[0.3], phi]))
    assert deflected[0, 0] == pytest.approx(rigid + phi @ beam.modal_mass @ phi, rel=1e-12)


def test_mass_matrix_is_symmetric_positive_definite(any_arm, rng):
    for _ in range(20):
        q, _ = random_state(any_arm, rng, deflection=0.05)
        mass = any_arm.mass_matrix(q)
        np.testing.assert_array_equal(mass, mass.T)
        assert np.linalg.eigvalsh(mass).min() > 0.0


def test_mass_matrix_is_the_hessian_of_the_kinetic_energy(any_arm, rng):
    q, dq = random_state(any_arm, rng)

    # T is quadratic in dq, so central differences are exact up to round-off at any step.
    def momentum(v):
        return central_difference(lambda w: np.array([any_arm.energy(q, w)[0]]), v, 1e-2)[0]

    hessian = central_difference(momentum, dq, 1e-2)
    np.testing.assert_allclose(hessian, any_arm.mass_matrix(q), atol=1e-11)


def test_bias_vector_satisfies_lagranges_equations(any_arm, rng):
    """h = d/dt(dT/d dq)|_{ddq=0} - dT/dq + dV/dq + D dq, all from the energy by differences."""
    q, dq = random_state(any_arm, rng)
    n = any_arm.nq
    arm = any_arm

    def momentum_at(qq):
        return central_difference(lambda w: np.array([arm.energy(qq, w)[0]]), dq, 1e-6)[0]

    momentum_rate = central_difference(lambda s: momentum_at(q + s[0] * dq), np.zeros(1),
                                       1e-5)[:, 0]
    kinetic_q = central_difference(lambda z: np.array([arm.energy(z, dq)[0]]), q, 1e-6)[0]
    potential_q = central_difference(lambda z: np.array([arm.energy(z, dq)[1]]), q, 1e-7)[0]
    damping = np.zeros(n)
    for link in arm.flexible_links:
        damping[arm.n_joints:][link.modes] = link.beam.damping @ dq[arm.n_joints:][link.modes]
    lagrange = momentum_rate - kinetic_q + potential_q + damping
    h = arm.nonlinear_effects(q, dq)
    np.testing.assert_allclose(lagrange, h, atol=2e-6 * np.abs(h).max())


def test_inverse_and_forward_dynamics_are_inverse(any_arm, rng):
    q, dq = random_state(any_arm, rng)
    ddq = rng.normal(size=any_arm.nq)
    forces = any_arm.inverse_dynamics(q, dq, ddq)
    np.testing.assert_allclose(
        forces, any_arm.mass_matrix(q) @ ddq + any_arm.nonlinear_effects(q, dq), atol=1e-10)
    tau = rng.normal(size=any_arm.n_joints)
    ddq = any_arm.forward_dynamics(q, dq, tau)
    # the residual of the solve is rounding relative to the forces in play (a stiff mode's
    # K phi reaches 1e4 N on the robots)
    scale = max(1.0, np.abs(any_arm.nonlinear_effects(q, dq)).max())
    np.testing.assert_allclose(any_arm.inverse_dynamics(q, dq, ddq),
                               np.concatenate([tau, np.zeros(any_arm.n_modes)]),
                               atol=1e-12 * scale)


def test_acceleration_control_is_the_papers_r1_r2(any_arm, rng):
    """R1 = -Bpp^-1 (Btp^T u + h_phi), R2 = Btt u + Btp R1 + h_theta (paper Eq. 17, 19)."""
    q, dq = random_state(any_arm, rng)
    u = rng.normal(size=any_arm.n_joints)
    nj = any_arm.n_joints
    mass, h = any_arm.mass_matrix(q), any_arm.nonlinear_effects(q, dq)
    r1 = -np.linalg.solve(mass[nj:, nj:], mass[:nj, nj:].T @ u + h[nj:])
    r2 = mass[:nj, :nj] @ u + mass[:nj, nj:] @ r1 + h[:nj]
    ddphi, tau = any_arm.acceleration_control(np.concatenate([q, dq]), u)
    np.testing.assert_allclose(ddphi, r1, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(tau, r2, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("damping_ratio", [0.0, 0.03])
def test_acceleration_control_derivatives_match_finite_differences(any_arm, rng, damping_ratio):
    arm = pinflex.FlexibleArm.from_urdf(
        any_arm.source, damping_ratio=damping_ratio, gravity=tuple(any_arm.gravity),
        geometric_stiffening=[link.beam.geometric_stiffening for link in any_arm.flexible_links])
    worst = 0.0
    for _ in range(3):
        q, dq = random_state(arm, rng)
        x, u = np.concatenate([q, dq]), rng.normal(size=arm.n_joints)
        d = arm.acceleration_control_derivatives(x, u)
        values = arm.acceleration_control(x, u)
        np.testing.assert_allclose(d.ddphi, values[0], rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(d.tau, values[1], rtol=1e-13, atol=1e-13)
        # R1 and R2 reach 1e4 (the stiffness terms), so steps are chosen against round-off:
        # central differences of 1e-5 in x, Richardson-extrapolated (their h^2 error shows on
        # the arms with several flexible links), and of 1e-2 in u, where both are affine.
        def difference(step, x=x, u=u):
            return central_difference(lambda z: np.concatenate(arm.acceleration_control(z, u)),
                                      x, step)

        numeric_x = (4.0 * difference(0.5e-5) - difference(1e-5)) / 3.0
        numeric_u = central_difference(lambda w, x=x: np.concatenate(arm.acceleration_control(x, w)),
                                       u, 1e-2)
        analytic_x = np.vstack([d.ddphi_dx, d.tau_dx])
        analytic_u = np.vstack([d.ddphi_du, d.tau_du])
        for analytic, numeric in ((analytic_x, numeric_x), (analytic_u, numeric_u)):
            error = np.abs(analytic - numeric).max() / np.abs(numeric).max()
            worst = max(worst, error)
    assert worst < 1e-9


def test_torque_per_joint_acceleration_is_the_schur_complement(any_arm, rng):
    """d tau / d u = Btt - Btp Bpp^-1 Btp^T: symmetric positive definite."""
    q, dq = random_state(any_arm, rng)
    nj = any_arm.n_joints
    mass = any_arm.mass_matrix(q)
    schur = mass[:nj, :nj] - mass[:nj, nj:] @ np.linalg.solve(mass[nj:, nj:], mass[nj:, :nj])
    d = any_arm.acceleration_control_derivatives(np.concatenate([q, dq]),
                                                 rng.normal(size=nj))
    np.testing.assert_allclose(d.tau_du, schur, rtol=1e-10, atol=1e-13)
    assert np.linalg.eigvalsh(d.tau_du).min() > 0.0


def test_batch_equals_single_states(any_arm, rng):
    states = np.array([np.concatenate(random_state(any_arm, rng)) for _ in range(25)])
    controls = rng.normal(size=(25, any_arm.n_joints))
    ddphi, tau = any_arm.acceleration_control_batch(states, controls)
    assert ddphi.shape == (25, any_arm.n_modes) and tau.shape == (25, any_arm.n_joints)
    for k in range(25):
        single = any_arm.acceleration_control(states[k], controls[k])
        np.testing.assert_allclose(ddphi[k], single[0], rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(tau[k], single[1], rtol=1e-13, atol=1e-14)


def test_state_derivative_stacks_velocities_controls_and_r1(paper_arm, rng):
    q, dq = random_state(paper_arm, rng)
    x, u = np.concatenate([q, dq]), rng.normal(size=3)
    f = paper_arm.state_derivative(x, u)
    np.testing.assert_array_equal(f[:5], dq)
    np.testing.assert_array_equal(f[5:8], u)
    np.testing.assert_allclose(f[8:], paper_arm.acceleration_control(x, u)[0], rtol=1e-15)


def test_vertical_arm_hangs_under_gravity(rng):
    """Static equilibrium of the vertical 2-link arm, horizontal: the beam sags by the gravity
    load and the joint torques hold the weights (statics by hand)."""
    arm = pinflex.FlexibleArm.from_urdf(pinflex.bundled_model("two_link_vertical"))
    beam = arm.beam
    g = 9.81
    # Modal statics under the distributed weight: K phi = -g a.
    phi = -np.linalg.solve(beam.stiffness, g * beam.a)    # a: line mass and payload
    q = np.concatenate([np.zeros(2), phi])
    h = arm.nonlinear_effects(q, np.zeros(arm.nq))
    np.testing.assert_allclose(h[2:], 0.0, atol=1e-12)
    # The joint-2 torque holds the beam's, payload's and hub's weight about joint 2, the tip
    # moment arm shortened by nothing (deflection is along y, gravity along -y).
    model, configuration = urdf_rigid_model(arm)
    rigid = pin.computeGeneralizedGravity(model, model.createData(), configuration(np.zeros(2)))
    np.testing.assert_allclose(h[:2], rigid, rtol=1e-12)
    # Exact beam sag under its weight plus the payload is q L^4/8EI + P L^3/3EI; two or three
    # modes capture it to a fraction of a percent.
    load, length, ei = beam.mass_per_length * g, beam.length, beam.flexural_rigidity
    exact = -(load * length**4 / (8 * ei) + beam.tip_mass * g * length**3 / (3 * ei))
    assert phi.sum() == pytest.approx(exact, rel=5e-3)


def test_tip_kinematics(any_arm, rng):
    nj = any_arm.n_joints
    theta = rng.uniform(-1.0, 1.0, nj)
    np.testing.assert_allclose(any_arm.tip_jacobian(theta),
                               central_difference(any_arm.rigid_tip, theta, 1e-7), atol=1e-8)
    if any_arm.flexible_links[-1].joint != nj - 1:
        return          # a rigid last link: its tip rides the deformation before it (test_chain)
    q = np.concatenate([theta, np.zeros(any_arm.n_modes)])
    last = any_arm.flexible_links[-1].modes
    q[any_arm.n_joints:][last] = rng.normal(0.0, 0.01, last.stop - last.start)
    offset = any_arm.elastic_tip(q) - any_arm.rigid_tip(theta)
    # the last link's deflections are along its clamp frame's y (and z) axes, at right angles
    # to the beam: R_c (0, delta_1, delta_2)
    link = any_arm.flexible_links[-1]
    data = any_arm.model.createData()
    pin.forwardKinematics(any_arm.model, data, any_arm.coordinate_map @ np.concatenate(
        [theta, np.zeros(any_arm.n_modes)]))
    clamp = data.oMi[link.pin_joint].rotation @ link.clamp_rotation
    rows = link.beam.deflection_rows @ q[nj:][last]
    lateral = clamp[:, 1:1 + len(rows)] @ rows
    np.testing.assert_allclose(offset, lateral[:any_arm.task_dimension], atol=1e-15)


def test_elastic_tip_batch_and_its_jacobian(any_arm, rng):
    q = np.array([random_state(any_arm, rng)[0] for _ in range(4)])
    position, jacobian = any_arm.elastic_tip_batch(q)
    for k in range(len(q)):
        np.testing.assert_allclose(position[k], any_arm.elastic_tip(q[k]), atol=1e-15)
        np.testing.assert_allclose(jacobian[k], central_difference(any_arm.elastic_tip, q[k], 1e-7),
                                   atol=1e-8)


def test_rigid_tip_motion_and_its_derivatives(any_arm, rng):
    """Velocity and classical acceleration of the rigid tip against differences of sigma(theta)
    along a path theta(t) = theta + t dtheta + t^2/2 ddtheta; their derivatives against
    differences of the batch itself."""
    nj = any_arm.n_joints
    theta, dtheta, ddtheta = (rng.normal(0.0, 0.8, nj) for _ in range(3))

    def sigma(t: float) -> np.ndarray:
        return any_arm.rigid_tip(theta + t * dtheta + 0.5 * t**2 * ddtheta)

    h = 1e-4
    motion = any_arm.rigid_tip_motion_batch(theta[None], dtheta[None], ddtheta[None],
                                            derivatives=True)
    np.testing.assert_allclose(motion["position"][0], sigma(0.0), atol=1e-15)
    np.testing.assert_allclose(motion["jacobian"][0], any_arm.tip_jacobian(theta), atol=1e-15)
    np.testing.assert_allclose(motion["velocity"][0], (sigma(h) - sigma(-h)) / (2 * h), atol=1e-8)
    np.testing.assert_allclose(motion["acceleration"][0],
                               (sigma(h) - 2 * sigma(0.0) + sigma(-h)) / h**2, atol=1e-6)

    def field(name: str, which: int):
        def evaluate(z: np.ndarray) -> np.ndarray:
            args = [theta, dtheta, ddtheta]
            args[which] = z
            return any_arm.rigid_tip_motion_batch(*(a[None] for a in args))[name][0]
        return evaluate

    for name, which in (("velocity_dtheta", 0), ("acceleration_dtheta", 0),
                        ("acceleration_ddtheta", 1)):
        quantity = name.split("_")[0]
        z = (theta, dtheta)[which]
        np.testing.assert_allclose(motion[name][0], central_difference(field(quantity, which), z),
                                   atol=1e-7, err_msg=name)


def test_paper_arm_stretched_pose_is_singular(paper_arm):
    np.testing.assert_allclose(paper_arm.rigid_tip(np.zeros(3)), [1.4, 0.0], atol=1e-15)
    singular_values = np.linalg.svd(paper_arm.tip_jacobian(np.zeros(3)), compute_uv=False)
    assert singular_values[0] > 1.0 and singular_values[1] < 1e-12


def test_data_buffers_are_independent(paper_arm, rng):
    q, dq = random_state(paper_arm, rng)
    data = paper_arm.create_data()
    expected = paper_arm.nonlinear_effects(q, dq)
    other_q, other_dq = random_state(paper_arm, rng)
    paper_arm.nonlinear_effects(other_q, other_dq, data)
    np.testing.assert_array_equal(paper_arm.nonlinear_effects(q, dq, data), expected)


@pytest.mark.parametrize("name", ["paper_arm", "deluca_two_link", "three_link_two_flexible"])
def test_geometric_stiffening_keeps_the_equations_lagranges(name, rng):
    """With the axial shortening in the energy, B is still its Hessian, h still follows from
    Lagrange's equations, and the derivatives of R1, R2 still match finite differences."""
    arm = pinflex.FlexibleArm.from_urdf(pinflex.bundled_model(name), gravity=(1.0, -9.81, 0.0),
                                        geometric_stiffening=True)
    assert all(link.beam.geometric_stiffening for link in arm.flexible_links)
    test_mass_matrix_is_the_hessian_of_the_kinetic_energy(arm, rng)
    test_bias_vector_satisfies_lagranges_equations(arm, rng)
    test_acceleration_control_derivatives_match_finite_differences(arm, rng, 0.02)
    q, dq = random_state(arm, rng)
    plain = pinflex.FlexibleArm.from_urdf(pinflex.bundled_model(name), gravity=(1.0, -9.81, 0.0))
    assert np.abs(arm.nonlinear_effects(q, dq) - plain.nonlinear_effects(q, dq)).max() > 1e-6
