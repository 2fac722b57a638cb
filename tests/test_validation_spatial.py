"""The 3-D validation: the UR5's forearm under a prescribed joint motion, pinflex's modes against
Exudyn's geometrically exact 3-D beam (issue 15).

The pieces against independent computations: the motion's derivatives by finite differences,
the clamp's trajectory against the extended chain's own tip joint, the tip body against
Pinocchio's kinetic energy of the subtree, the tip's deflections and twist read back from the
pose pinflex's tip joints make, the static rest against the cantilever's closed form (pinflex's
and Exudyn's); then the whole replay within 1 % of the peak (slow).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import robot_arm

import pinflex
from pinflex.errors import InputError
from pinflex.model.chain import tip_load
from pinflex.validation.spatial_replay import (
    CosineMotion,
    clamp_placement,
    clamp_trajectory,
    replay_spatial,
    static_rest,
    tip_body,
    twist_row,
)
from pinflex.validation.spatial_study import UR5_END, UR5_MOTION, agreement, ur5_arm

WRISTS = np.array([0.3, -0.7, 1.1])       # the held wrist angles of the off-axis tests (rad)


@pytest.fixture(scope="module")
def ur5() -> pinflex.FlexibleArm:
    robot_arm("ur5_flexible_forearm")      # skips without example-robot-data
    return ur5_arm(2)


@pytest.fixture(scope="module")
def spatial_exudyn():
    pytest.importorskip("exudyn")
    from pinflex.validation import spatial_exudyn
    return spatial_exudyn


def _theta(wrists: np.ndarray = WRISTS) -> np.ndarray:
    return np.concatenate([[0.2, -0.9, 1.3], wrists])


def test_the_cosine_motion_is_its_own_derivatives_and_holds_after_the_end():
    motion = CosineMotion(np.array([0.1, -0.2]), np.array([0.6, 0.3]), 0.5)
    t, h = np.linspace(0.01, 0.49, 7), 1e-6
    _, dtheta, ddtheta = motion(t)
    ahead, behind = motion(t + h), motion(t - h)
    np.testing.assert_allclose((ahead[0] - behind[0]) / (2 * h), dtheta, atol=1e-8)
    np.testing.assert_allclose((ahead[1] - behind[1]) / (2 * h), ddtheta, atol=1e-6)
    before, after = motion(np.array([-0.1, 0.0])), motion(np.array([0.5, 0.7]))
    np.testing.assert_array_equal(before[0], [[0.1, -0.2]] * 2)
    np.testing.assert_allclose(after[0], [[0.7, 0.1]] * 2, atol=1e-15)
    np.testing.assert_array_equal(after[1][1], 0.0)
    np.testing.assert_array_equal(after[2][1], 0.0)
    with pytest.raises(InputError, match="duration"):
        CosineMotion(np.zeros(2), np.zeros(2), 0.0)


def test_the_clamp_trajectory_ends_at_the_chain_s_tip_joint(ur5):
    # the extended chain's first tip joint sits L along the clamp's beam axis, in its axes
    theta = UR5_MOTION(np.linspace(0.0, 0.6, 5))[0] + np.array([0, 0, 0, *WRISTS])
    clamp = clamp_trajectory(ur5, theta)
    link, model = ur5.flexible_links[0], ur5.model
    data = model.createData()
    for k, q in enumerate(theta):
        pin.forwardKinematics(model, data, ur5._rigid_configuration(q))
        tip = data.oMi[link.deflection_joint]
        np.testing.assert_allclose(clamp.rotation[k], tip.rotation, atol=1e-14)
        np.testing.assert_allclose(clamp.position[k] + link.beam.length * clamp.rotation[k][:, 0],
                                   tip.translation, atol=1e-14)
        # the clamp rides the forearm's joint frame (what the wrists hang on): its pose there
        # is constant, whatever the joints
        relative = data.oMi[link.pin_joint].actInv(pin.SE3(clamp.rotation[k], clamp.position[k]))
        assert relative.isApprox(clamp_placement(ur5), 1e-14)


def test_the_tip_body_is_the_stretched_tip_load_with_the_wrists_at_zero(ur5):
    body = tip_body(ur5, np.zeros(6))
    load = tip_load(ur5.model, ur5.flexible_links[0].deflection_joint)
    assert body.mass == pytest.approx(load.mass, rel=1e-14)
    np.testing.assert_allclose(body.inertia, load.inertia_matrix, atol=1e-14)


def test_the_tip_body_carries_the_subtree_s_kinetic_energy(ur5):
    # Pinocchio's kinetic energy of the chain when only the tip joints move (everything before
    # the tip still): the subtree's, 1/2 nu^T M nu for the tip frame's twist nu
    link, model = ur5.flexible_links[0], ur5.model
    theta = _theta()
    body = tip_body(ur5, theta)
    q, rng = ur5._rigid_configuration(theta), np.random.default_rng(15)
    data = model.createData()
    tips = [j for j in range(model.njoints) if model.names[j].startswith(f"{link.name}__tip")]
    for _ in range(3):
        v = np.zeros(model.nv)
        v[[model.joints[j].idx_v for j in tips]] = rng.normal(size=len(tips))
        kinetic = pin.computeKineticEnergy(model, data, q, v)
        nu = data.v[tips[-1]].vector                   # the tip frame: all tip joints at 0
        assert kinetic == pytest.approx(0.5 * nu @ body.spatial_inertia() @ nu, rel=1e-12)
    # and its weight acts at the subtree's centre of mass
    pin.forwardKinematics(model, data, q)
    com_world = data.oMi[link.deflection_joint].act(body.center)
    masses = [model.inertias[j].mass for j in model.subtrees[link.deflection_joint]]
    centres = [data.oMi[j].act(model.inertias[j].lever) for j in model.subtrees[link.deflection_joint]]
    np.testing.assert_allclose(com_world, np.average(centres, axis=0, weights=masses), atol=1e-14)


def test_the_tip_response_reads_back_the_tip_joints(ur5, spatial_exudyn):
    # the pose pinflex's tip joints give (deflections, slopes, twist) read as Exudyn's tip node
    link, model = ur5.flexible_links[0], ur5.model
    theta = _theta()
    clamp = clamp_trajectory(ur5, theta[None])
    values = {"deflection": 2e-3, "deflection_2": -1e-3, "slope": 0.01, "slope_2": -0.02,
              "twist": 0.03}
    q = ur5._rigid_configuration(theta)
    for kind, value in values.items():
        q[model.joints[model.getJointId(f"{link.name}__tip_{kind}")].idx_q] = value
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    tip = data.oMi[model.getJointId(f"{link.name}__tip_twist")]
    deflection, twist = spatial_exudyn.tip_response(clamp, tip.translation[None],
                                                    tip.rotation[None])
    np.testing.assert_allclose(deflection[0], [2e-3, -1e-3], atol=1e-15)
    assert twist[0] == pytest.approx(0.03, abs=1e-15)


def test_euler_parameters_are_the_rotations_and_continuous(spatial_exudyn):
    turns = [pin.exp3(np.array([0.0, 0.0, a])) for a in np.linspace(0.0, 2.5 * np.pi, 40)]
    e = spatial_exudyn.euler_parameters(np.array(turns))
    assert np.all(np.einsum("ki,ki->k", e[1:], e[:-1]) > 0.0)
    for matrix, (w, x, y, z) in zip(turns, e):
        np.testing.assert_allclose(pin.Quaternion(w, x, y, z).toRotationMatrix(), matrix,
                                   atol=1e-14)


def _cantilever(arm: pinflex.FlexibleArm, theta: np.ndarray) -> tuple[np.ndarray, float]:
    """The linear cantilever's tip deflections (e1, e2) and twist at rest: the tip body's weight
    F and its moment c x F about the tip, the line's weight q, in the clamp axes (x the beam):
    w_1 = F_1 L^3/3EI + M_3 L^2/2EI + q_1 L^4/8EI, w_2 = F_2 L^3/3EI - M_2 L^2/2EI + q_2 L^4/8EI,
    twist M_1 L / GJ (the line's weight is on the axis)."""
    beam, body = arm.flexible_links[0].beam, tip_body(arm, theta)
    gravity = clamp_trajectory(arm, theta[None]).rotation[0].T @ arm.gravity
    force, moment = body.mass * gravity, body.mass * np.cross(body.center, gravity)
    length, line = beam.length, beam.bending_y.mass_per_length * gravity
    out = []
    for i, ei, turn in ((1, beam.bending_y.flexural_rigidity, moment[2]),
                        (2, beam.bending_z.flexural_rigidity, -moment[1])):
        out.append((force[i] * length ** 3 / 3 + turn * length ** 2 / 2
                    + line[i] * length ** 4 / 8) / ei)
    return np.array(out), moment[0] * length / beam.torsion.torsional_rigidity


def test_the_static_rest_is_the_cantilever_s(ur5, spatial_exudyn):
    theta = _theta()
    expected, twist = _cantilever(ur5, theta)         # (0.150, -0.009) mm, -0.20 mrad
    phi = static_rest(ur5, theta)
    size = np.linalg.norm(expected)
    # pinflex: its modes' static compliance (2 per plane: 1e-5) and the tilt of the lever c as
    # the tip turns (slope ~1e-3 rad over c/L ~ 0.1: 1e-4 of the deflection's size, in e1 or e2)
    np.testing.assert_allclose(ur5.deflection_matrix @ phi, expected, rtol=0, atol=3e-4 * size)
    # the twist turns the lever c about the axis, which changes c x F by twist * O(1): 3e-4
    assert twist_row(ur5) @ phi == pytest.approx(twist, rel=5e-4)
    # Exudyn: 32 linear elements (their error ~(L/n)^2: 2e-4 here), its shear compliance
    # 3EI/(GA L^2) = 3e-5 and the stiffening of the forearm's 26 N tension (P L^2/EI = 9e-4,
    # times ~0.3): 5e-4 in all
    held = CosineMotion(theta, np.zeros(6), 1.0)
    run = spatial_exudyn.run_exudyn_spatial(ur5, held, 2e-4, 32, 1e-4)
    np.testing.assert_allclose(run.deflection[0], expected, rtol=0, atol=1e-3 * size)
    # its twist is pinflex's (the lever's turn in both): linear elements are exact under a
    # constant torque, the rest is second order (slope * c / L ~ 1e-4)
    assert run.twist[0] == pytest.approx(twist_row(ur5) @ phi, rel=1e-4)


def test_a_planar_arm_and_a_damped_one_are_refused(paper_arm, spatial_exudyn):
    with pytest.raises(InputError, match="flexible link"):
        clamp_trajectory(paper_arm, np.zeros((1, paper_arm.n_joints)))
    damped = robot_arm("ur5_flexible_forearm")         # the file's damping_ratio, 0.01
    with pytest.raises(InputError, match="damping_ratio"):
        spatial_exudyn.run_exudyn_spatial(damped, UR5_MOTION, 1e-3, 4, 1e-4)


@pytest.mark.slow
def test_the_ur5_replay_agrees_with_exudyn_within_one_percent_of_the_peak(ur5, spatial_exudyn):
    # 64 elements at 5e-5 s: 0.1 % of the peak from Exudyn's converged beam (the study's
    # Richardson extrapolation); coarser runs err by up to 0.6 %, too near the 1 % asserted
    exudyn = spatial_exudyn.run_exudyn_spatial(ur5, UR5_MOTION, UR5_END, 64, 5e-5)
    found = agreement(replay_spatial(ur5, UR5_MOTION, exudyn.t), exudyn)
    assert found.worst < 0.01, found
    # and the modes matter: one per plane misses the wrists' rocking (8 %)
    assert agreement(replay_spatial(ur5_arm(1), UR5_MOTION, exudyn.t), exudyn).worst > 0.01
