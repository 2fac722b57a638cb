"""Several flexible links: the chain that rides each deformed tip, the tip loads of the modes,
and the bundled multi-link models (De Luca and Siciliano's two-link arm, a 3-link arm with links
2 and 3 flexible)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_state, urdf_rigid_model
from lxml import etree

import pinflex
from pinflex import ModelError


@pytest.fixture(scope="module")
def deluca() -> pinflex.FlexibleArm:
    return pinflex.FlexibleArm.from_urdf(pinflex.bundled_model("deluca_two_link"))


@pytest.fixture(scope="module")
def three_link() -> pinflex.FlexibleArm:
    return pinflex.FlexibleArm.from_urdf(pinflex.bundled_model("three_link_two_flexible"))


def test_de_luca_siciliano_frequencies(deluca):
    """The clamped-loaded frequencies of the literature, 0.48 and 1.80 Hz (link 1) and 2.18 and
    15.91 Hz (link 2), to 0.5 %."""
    hertz = deluca.natural_frequencies() / (2.0 * np.pi)
    np.testing.assert_allclose(hertz, [0.48, 1.80, 2.18, 15.91], rtol=5e-3)
    assert [link.name for link in deluca.flexible_links] == ["link1", "link2"]
    assert [link.modes for link in deluca.flexible_links] == [slice(0, 2), slice(2, 4)]


def test_the_tip_load_is_everything_beyond_in_the_stretched_pose(deluca, three_link):
    # De Luca's link 1 carries the elbow hub (1 kg, 0.1 kg m^2), link 2 (0.1 kg, its bar inertia
    # about its joint m (L^2 + t^2) / 12 + m (L/2)^2) and the payload (0.1 kg, 5e-4 kg m^2, at
    # 0.5 m); link 2 carries the payload alone.
    bar = 0.1 * (0.5**2 + 0.005**2) / 12.0 + 0.1 * 0.25**2
    link1, link2 = (link.beam for link in deluca.flexible_links)
    assert link1.tip_mass == pytest.approx(1.2, rel=1e-12)
    assert link1.tip_inertia == pytest.approx(0.1 + bar + 5e-4 + 0.1 * 0.5**2, rel=1e-12)
    assert (link2.tip_mass, link2.tip_inertia) == pytest.approx((0.1, 5e-4), rel=1e-12)
    # the 3-link arm's link 2 carries hub 3, link 3 and the payload
    params = pinflex.ArmParameters.from_toml(pinflex.MODELS_DIR / "three_link_two_flexible.toml")
    hub, last = params.links[2].hub_mass, params.links[2]
    load = three_link.flexible_links[0].beam
    assert load.tip_mass == pytest.approx(hub + last.mass + params.payload_mass, rel=1e-12)


def test_the_next_joint_rides_the_deformed_tip(deluca, rng):
    """Joint 2 sits at (L, w_1(L)) in link 1's frame and is turned by w_1'(L) about z."""
    theta = rng.uniform(-1.0, 1.0, 2)
    phi = rng.normal(0.0, 0.02, 4)
    q = np.concatenate([theta, phi])
    data = deluca.model.createData()
    pin.forwardKinematics(deluca.model, data, deluca.coordinate_map @ q)
    link1 = deluca.flexible_links[0]
    w, slope = phi[link1.modes].sum(), link1.beam.tip_slopes @ phi[link1.modes]
    frame1 = data.oMi[link1.pin_joint]
    joint2 = data.oMi[deluca.pin_joints[1]]
    np.testing.assert_allclose(frame1.actInv(joint2).translation, [0.5, w, 0.0], atol=1e-15)
    angle = np.arctan2(joint2.rotation[1, 0], joint2.rotation[0, 0])
    assert angle == pytest.approx(theta.sum() + slope, abs=1e-14)
    np.testing.assert_allclose(deluca.deflections(q), [w, phi[link1.modes.stop:].sum()],
                               atol=1e-17)


@pytest.mark.parametrize("name", ["deluca_two_link", "three_link_two_flexible"])
def test_the_rigid_limit_is_pinocchios_rnea_of_the_urdf(name, rng):
    """All modes at rest and undeformed: the joint rows of ID are the URDF's own RNEA, under
    in-plane gravity too."""
    arm = pinflex.FlexibleArm.from_urdf(pinflex.bundled_model(name), gravity=(1.0, -9.81, 0.0))
    model, configuration = urdf_rigid_model(arm)
    nj = arm.n_joints
    for _ in range(3):
        q, dq = random_state(arm, rng)
        q[nj:], dq[nj:] = 0.0, 0.0
        ddq = np.concatenate([rng.normal(size=nj), np.zeros(arm.n_modes)])
        # a continuous joint has two coordinates in Pinocchio's own model but one rate
        expected = pin.rnea(model, model.createData(), configuration(q[:nj]), dq[:nj], ddq[:nj])
        np.testing.assert_allclose(arm.inverse_dynamics(q, dq, ddq)[:nj], expected, rtol=1e-12,
                                   atol=1e-12)


def test_a_load_between_a_links_root_and_tip_is_refused(tmp_path: Path):
    root = etree.parse(str(pinflex.bundled_model("deluca_two_link"))).getroot()
    mount = next(j for j in root.findall("joint") if j.get("name") == "hub2_mount")
    mount.find("parent").set("link", "link1")
    mount.find("origin").set("xyz", "0.2 0 0")
    path = tmp_path / "arm.urdf"
    etree.ElementTree(root).write(str(path))
    with pytest.raises(ModelError, match=r"'hub2_mount'.*'link1'"):
        pinflex.FlexibleArm.from_urdf(path)


def test_the_arm_api_of_one_flexible_link_refuses_several(deluca):
    with pytest.raises(ModelError, match=r"has 2 flexible links \(link1, link2\): use "
                                         r"arm.flexible_links"):
        deluca.beam  # noqa: B018


def test_per_link_overrides(deluca):
    arm = pinflex.FlexibleArm.from_urdf(deluca.source, n_modes=[1, 3], damping_ratio=[0.0, 0.02])
    assert [link.beam.n_modes for link in arm.flexible_links] == [1, 3]
    assert [link.beam.damping_ratio for link in arm.flexible_links] == [0.0, 0.02]
    assert arm.nq == 2 + 4
    with pytest.raises(pinflex.InputError, match=r"n_modes must be one value or 2 of them"):
        pinflex.FlexibleArm.from_urdf(deluca.source, n_modes=[1, 2, 3])


def test_a_solution_of_several_links_saves_and_loads(deluca, tmp_path):
    problem = pinflex.PointToPoint(deluca, pinflex.Joints(0.0, 0.0), pinflex.Joints(0.6, 0.3),
                                   2.0, pinflex.Weights(1e4, 1.0, 1.0))
    direct = pinflex.solve_direct(problem)
    assert direct.converged
    assert direct.deflections.shape == (len(direct.x), 2)
    np.testing.assert_array_equal(direct.delta, direct.deflections[:, 1])
    solution = pinflex.Solution.from_direct(direct)
    loaded = pinflex.load_solution(solution.save(tmp_path / "deluca.npz"))
    assert [link.beam.n_modes for link in loaded.problem.arm.flexible_links] == [2, 2]
    np.testing.assert_array_equal(loaded.deflections, solution.deflections)
    assert loaded.max_deflection == pytest.approx(np.abs(solution.deflections).max(), rel=1e-15)


def test_a_solution_keeps_its_arms_stiffening(tmp_path):
    arm = pinflex.load_paper_arm(n_modes=1, geometric_stiffening=True)
    problem = pinflex.PointToPoint(arm, pinflex.Joints(0.0, 0.3, 0.2),
                                   pinflex.Joints(0.3, 0.2, 0.1), 1.0, pinflex.Weights(1.0, 1.0, 1.0))
    solution = pinflex.Solution.from_direct(pinflex.solve_direct(problem))
    loaded = pinflex.load_solution(solution.save(tmp_path / "stiff.npz"))
    assert loaded.problem.arm.beam.geometric_stiffening
    np.testing.assert_allclose(loaded.tau, solution.tau, rtol=1e-12, atol=1e-15)


def test_a_rigid_last_link_carries_the_tip_on_the_deformed_chain(middle_flexible_arm, rng):
    """Link 2 flexible, link 3 rigid with its tip from <pinflex><tip>: joint 3 at (L_2, w) in
    link 2's frame, link 3 turned by w'(L_2), the tip at (L_3, 0) of link 3."""
    arm = middle_flexible_arm
    theta, phi = rng.uniform(-1.0, 1.0, 3), rng.normal(0.0, 0.02, 2)
    link = arm.flexible_links[0]
    w, slope = phi.sum(), link.beam.tip_slopes @ phi

    def turn(angle: float) -> np.ndarray:
        return np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])

    joint3 = turn(theta[0]) @ [0.3, 0.0] + turn(theta[:2].sum()) @ [0.5, w]
    tip = joint3 + turn(theta.sum() + slope) @ [0.3, 0.0]
    np.testing.assert_allclose(arm.elastic_tip(np.concatenate([theta, phi])), tip, atol=1e-15)
    np.testing.assert_allclose(arm.rigid_tip(theta), turn(theta[0]) @ [0.3, 0.0]
                               + turn(theta[:2].sum()) @ [0.5, 0.0]
                               + turn(theta.sum()) @ [0.3, 0.0], atol=1e-15)


def test_a_rigid_last_link_needs_its_tip(tmp_path: Path, middle_flexible_arm):
    root = etree.parse(str(middle_flexible_arm.source)).getroot()
    extension = root.find("pinflex")
    extension.remove(extension.find("tip"))
    path = tmp_path / "arm.urdf"
    etree.ElementTree(root).write(str(path))
    with pytest.raises(ModelError, match=r"the last link of the chain \(after joint 'joint3'\) is "
                                         r"rigid, so <pinflex> must give its tip"):
        pinflex.FlexibleArm.from_urdf(path)
    etree.SubElement(extension, "tip", link="link2", xyz="0.5 0 0")
    etree.ElementTree(root).write(str(path))
    with pytest.raises(ModelError, match=r"<tip> is on link 'link2', not on the last link"):
        pinflex.FlexibleArm.from_urdf(path)
