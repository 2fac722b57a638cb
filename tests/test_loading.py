"""Loading an arm from a URDF: every bad file is a ModelError naming the problem, every bad
argument of the dynamics an InputError giving the expected shape.

The bad URDFs are the bundled paper arm with one edit, made on its lxml tree in ``tmp_path``.
"""

from __future__ import annotations

import copy
import math
import re
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from pinflex import (
    ArmParameters,
    FlexibleArm,
    InputError,
    ModelError,
    PinflexError,
    bundled_model,
    write_urdf,
)

PAPER = bundled_model("paper_arm")
PAPER_LINKS = "base_link, hub1, hub2, hub3, link1, link2, link3, payload"


# ---------------------------------------------------------------------------------------------
# Helpers: edit the bundled paper arm
# ---------------------------------------------------------------------------------------------


def paper_root() -> etree._Element:
    return etree.parse(str(PAPER)).getroot()


def joint(root: etree._Element, name: str) -> etree._Element:
    element = root.find(f"joint[@name='{name}']")
    assert element is not None, name
    return element


def link(root: etree._Element, name: str) -> etree._Element:
    element = root.find(f"link[@name='{name}']")
    assert element is not None, name
    return element


def flexible(root: etree._Element) -> etree._Element:
    return root.find("pinflex/flexible_link")


def section(root: etree._Element) -> etree._Element:
    return root.find("pinflex/flexible_link/section")


def save(root: etree._Element, path: Path) -> Path:
    path.write_bytes(etree.tostring(root, xml_declaration=True, encoding="utf-8"))
    return path


def edited(tmp_path: Path, edit: Callable[[etree._Element], object],
           name: str = "arm.urdf") -> Path:
    """The paper arm with ``edit`` applied to its ``<robot>`` element, written to tmp_path."""
    root = paper_root()
    edit(root)
    return save(root, tmp_path / name)


def expect_model_error(path: Path, pattern: str, **kwargs: object) -> str:
    """from_urdf(path) raises a ModelError matching ``pattern`` and naming the file."""
    with pytest.raises(ModelError, match=pattern) as info:
        FlexibleArm.from_urdf(path, **kwargs)
    message = str(info.value)
    assert str(path) in message
    return message


def random_state(arm: FlexibleArm, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    q = rng.uniform(-1.0, 1.0, arm.nq)
    q[arm.n_joints:] *= 0.05
    return q, rng.uniform(-0.5, 0.5, arm.nq)


def set_section_from_rigidity(root: etree._Element) -> None:
    """Replace the width/thickness section by the same beam's EI and rho*A."""
    element = section(root)
    values = {k: float(element.get(k)) for k in ("youngs_modulus", "density", "width",
                                                   "thickness")}
    for key in values:
        del element.attrib[key]
    e, rho, w, t = (values[k] for k in ("youngs_modulus", "density", "width", "thickness"))
    element.set("flexural_rigidity", repr(e * w * t**3 / 12.0))
    element.set("mass_per_length", repr(rho * w * t))


def tilt_origin_keep_axis(element: etree._Element, angle: float = 0.3) -> None:
    """Roll the joint's origin about x and turn its axis back so that it stays the base z."""
    element.find("origin").set("rpy", f"{angle!r} 0 0")
    element.find("axis").set("xyz", f"0 {math.sin(angle)!r} {math.cos(angle)!r}")


# ---------------------------------------------------------------------------------------------
# The file itself
# ---------------------------------------------------------------------------------------------


def test_missing_file(tmp_path: Path) -> None:
    expect_model_error(tmp_path / "absent.urdf", "URDF file not found")


def test_malformed_xml(tmp_path: Path) -> None:
    path = tmp_path / "broken.urdf"
    path.write_text(PAPER.read_text().replace("</robot>", ""))
    expect_model_error(path, "malformed XML in")


def test_root_element_not_robot(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: setattr(root, "tag", "sdf"))
    expect_model_error(path, r"the root element is <sdf>, not <robot>")


def test_undecodable_bytes_are_a_model_error(tmp_path: Path) -> None:
    path = tmp_path / "latin.urdf"
    path.write_bytes(PAPER.read_bytes().replace(b'name="paper_arm"', b'name="paper\xff_arm"'))
    expect_model_error(path, r"malformed XML in .*latin\.urdf.*Invalid bytes")


def test_complex_arguments_are_input_errors(arm: FlexibleArm) -> None:
    with pytest.raises(InputError, match="q must be real"):
        arm.mass_matrix(np.zeros(5, dtype=complex))


# ---------------------------------------------------------------------------------------------
# The <pinflex> element
# ---------------------------------------------------------------------------------------------


def test_no_pinflex_element(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: root.remove(root.find("pinflex")))
    expect_model_error(path, "has no <pinflex> element")


def test_no_flexible_link_element(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: root.find("pinflex").remove(flexible(root)))
    expect_model_error(path, "<pinflex> has no <flexible_link> element")


def test_flexible_link_that_does_not_exist_lists_the_links(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: flexible(root).set("link", "forearm"))
    expect_model_error(path, re.escape(f"flexible link 'forearm' is not a link of the URDF "
                                       f"(links: {PAPER_LINKS})"))


def test_flexible_link_attribute_missing(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: flexible(root).attrib.pop("length"))
    expect_model_error(path, "<flexible_link link='link3'> lacks the attribute 'length'")


def test_negative_youngs_modulus(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: section(root).set("youngs_modulus", "-7.1e10"))
    expect_model_error(path, r"<section> youngs_modulus must be positive, got -71000000000\.0")


def test_zero_modes(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: flexible(root).set("modes", "0"))
    with pytest.raises(ModelError,
                       match=r"<flexible_link link='link3'>: modes must be an integer >= 1, got 0"):
        FlexibleArm.from_urdf(path)


@pytest.mark.parametrize(("key", "value"), [("modes", "0"), ("damping_ratio", "-0.1")])
def test_beam_checked_attributes_name_the_file(tmp_path: Path, key: str, value: str) -> None:
    path = edited(tmp_path, lambda root: flexible(root).set(key, value))
    expect_model_error(path, rf"<flexible_link link='link3'>.*{key}")


@pytest.mark.parametrize(("element", "key", "value", "problem"), [
    ("flexible_link", "length", "abc", "is not a number"),
    ("flexible_link", "length", "inf", "is not finite"),
    ("flexible_link", "modes", "two", "is not an integer"),
    ("section", "thickness", "thin", "is not a number"),
])
def test_bad_attribute_value(tmp_path: Path, element: str, key: str, value: str,
                             problem: str) -> None:
    target = {"flexible_link": flexible, "section": section}[element]
    path = edited(tmp_path, lambda root: target(root).set(key, value))
    expect_model_error(path, re.escape(f"attribute '{key}' = '{value}' {problem}"))


def test_rigidity_section_needs_both_attributes(tmp_path: Path) -> None:
    def edit(root: etree._Element) -> None:
        set_section_from_rigidity(root)
        del section(root).attrib["mass_per_length"]

    expect_model_error(edited(tmp_path, edit),
                       "<section> lacks the attribute 'mass_per_length'")


def test_non_finite_file_gravity_names_the_file(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: root.find("pinflex/gravity").set("xyz", "0 0 nan"))
    message = expect_model_error(path, "gravity")
    assert "None" not in message


def test_file_gravity_of_wrong_size(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: root.find("pinflex/gravity").set("xyz", "0 -9.81"))
    expect_model_error(path, r"<gravity>: attribute 'xyz' = '0 -9.81' is not 3 numbers")


# ---------------------------------------------------------------------------------------------
# The flexible link's inertial and the payload
# ---------------------------------------------------------------------------------------------


def test_beam_mass_inconsistent_with_rho_a_l(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: link(root, "link3").find("inertial/mass")
                  .set("value", "0.5"))
    expect_model_error(path, r"flexible link 'link3' has mass 0\.5 kg in its <inertial>, but its "
                             r"beam data give rho\*A\*L = 0\.1084 kg")


def test_beam_centre_of_mass_off_the_axis(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: link(root, "link3").find("inertial/origin")
                  .set("xyz", "0.4 0.01 0"))
    expect_model_error(path, r"flexible link 'link3' has its centre of mass at .*expected "
                             r"\(0\.4, 0, z\)")


def test_non_numeric_beam_mass_names_file_and_link(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: link(root, "link3").find("inertial/mass")
                  .set("value", "heavy"))
    expect_model_error(path, r"link3.*attribute 'value' = 'heavy' is not a number")


def test_payload_mounted_off_the_tip(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: joint(root, "payload_mount").find("origin")
                  .set("xyz", "0.7 0 0"))
    expect_model_error(path, r"payload 'payload' is mounted at .*0\.7.*, but the beam's tip is "
                             r"at \(0\.8, 0, z\) of 'link3'")


@pytest.mark.parametrize(("element", "xyz"), [("payload_mount", "0.7 0 0"),
                                              ("link3", "0.4 0.01 0")])
def test_positions_in_messages_are_plain_numbers(tmp_path: Path, element: str,
                                                 xyz: str) -> None:
    def edit(root: etree._Element) -> None:
        if element == "link3":
            link(root, "link3").find("inertial/origin").set("xyz", xyz)
        else:
            joint(root, element).find("origin").set("xyz", xyz)

    message = expect_model_error(edited(tmp_path, edit), r" at \(")
    assert "np.float64" not in message


def test_payload_with_rotary_inertia_loads_the_modes(tmp_path: Path) -> None:
    def edit(root: etree._Element) -> None:
        inertia = link(root, "payload").find("inertial/inertia")
        for key, value in (("ixx", "5e-5"), ("iyy", "5e-5"), ("izz", "1e-4")):
            inertia.set(key, value)

    arm = FlexibleArm.from_urdf(edited(tmp_path, edit))
    assert arm.beam.tip_inertia == pytest.approx(1e-4, rel=1e-12)
    assert arm.natural_frequencies()[0] < FlexibleArm.from_urdf(PAPER).natural_frequencies()[0]


def test_payload_off_its_link_origin(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: link(root, "payload").find("inertial/origin")
                  .set("xyz", "0.01 0 0"))
    expect_model_error(path, r"payload link 'payload' must have its centre of mass at its link "
                             r"origin")


def test_payload_link_that_does_not_exist(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: flexible(root).find("payload").set("link", "weight"))
    expect_model_error(path, r"payload link 'weight' is not a link of the URDF")


def test_payload_not_hanging_from_the_flexible_link(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: joint(root, "payload_mount").find("parent")
                  .set("link", "link2"))
    expect_model_error(path, r"payload link 'payload' must hang on one fixed joint from the "
                             r"flexible link 'link3'")


def test_non_numeric_payload_inertia(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: link(root, "payload").find("inertial/inertia")
                  .set("izz", "abc"))
    expect_model_error(path, r"payload.*'abc'")


def test_payload_mount_without_parent(tmp_path: Path) -> None:
    def edit(root: etree._Element) -> None:
        mount = joint(root, "payload_mount")
        mount.remove(mount.find("parent"))

    expect_model_error(edited(tmp_path, edit), "payload")


# ---------------------------------------------------------------------------------------------
# The chain: revolute joints about parallel axes, serial, flexible link last
# ---------------------------------------------------------------------------------------------


def test_prismatic_joint(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: joint(root, "joint2").set("type", "prismatic"))
    expect_model_error(path, r"joint 'joint2' is prismatic; pinflex supports revolute joints only")


def test_planar_joint(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: joint(root, "joint2").set("type", "planar"))
    expect_model_error(path, r"joint 'joint2' is of kind JointModelPlanar; pinflex supports "
                             r"revolute joints only")


def test_axis_not_parallel_to_z(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: joint(root, "joint2").find("axis").set("xyz", "0 1 0"))
    expect_model_error(path, r"joint 'joint2' turns about \[0\.0, 1\.0, 0\.0\] in the base frame"
                             r".*parallel to the base z axis")


def test_origin_rpy_tilts_a_later_axis(tmp_path: Path) -> None:
    # joint2's own axis is turned back onto z, but joint3's is carried out of the plane.
    path = edited(tmp_path, lambda root: tilt_origin_keep_axis(joint(root, "joint2")))
    message = expect_model_error(path, r"joint 'joint3' turns about .* in the base frame")
    assert "joint 'joint2'" not in message


def test_flexible_link_frame_tilted_out_of_the_plane(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: tilt_origin_keep_axis(joint(root, "joint3")))
    expect_model_error(path, r"the frame of flexible link 'link3' is tilted out of the plane")


def test_branching_tree(tmp_path: Path) -> None:
    def edit(root: etree._Element) -> None:
        branch = copy.deepcopy(link(root, "link2"))
        branch.set("name", "side_link")
        side = copy.deepcopy(joint(root, "joint2"))
        side.set("name", "side_joint")
        side.find("child").set("link", "side_link")
        root.append(branch)
        root.append(side)

    expect_model_error(edited(tmp_path, edit), r"joint 'joint1' carries 2 joints \(joint2, "
                                               r"side_joint\): pinflex needs a serial chain, not a "
                                               r"branching tree")


def test_flexible_link_not_last_fails_the_inertial_check_first(tmp_path: Path) -> None:
    # Marking link2 flexible with link3's beam data: the beam mass check fires before the chain.
    path = edited(tmp_path, lambda root: flexible(root).set("link", "link2"))
    expect_model_error(path, r"flexible link 'link2' has mass 0\.12195 kg in its <inertial>, but "
                             r"its beam data give rho\*A\*L = 0\.1084 kg")


def test_flexible_link_not_last_of_the_chain(tmp_path: Path) -> None:
    def edit(root: etree._Element) -> None:
        # link2's own bar as the beam: length, section and inertial agree; no payload.
        element = flexible(root)
        element.set("link", "link2")
        element.set("length", "0.3")
        section(root).set("width", "0.01")
        section(root).set("thickness", "0.015")
        element.remove(element.find("payload"))

    expect_model_error(edited(tmp_path, edit),
                       r"the last link of the chain \(after joint 'joint3'\) is rigid, so "
                       r"<pinflex> must give its tip: <tip link=\.\.\. xyz=\.\.\./>; "
                       r"flexible: link2")


@pytest.mark.parametrize("edit", [
    lambda root: joint(root, "joint2").find("parent").set("link", "link0"),
    lambda root: joint(root, "joint2").set("type", "hinge"),
], ids=["missing-parent-link", "unknown-joint-type"])
def test_pinocchio_failures_are_wrapped(tmp_path: Path, edit: Callable) -> None:
    expect_model_error(edited(tmp_path, edit), r"Pinocchio cannot build a model from ")


def test_single_flexible_link_arm(tmp_path: Path) -> None:
    params = ArmParameters.from_toml(PAPER.with_suffix(".toml"))
    one = ArmParameters(name="one_link", links=params.links[-1:],
                        youngs_modulus=params.youngs_modulus, payload_mass=params.payload_mass,
                        effort_limit=params.effort_limit, velocity_limit=params.velocity_limit)
    arm = FlexibleArm.from_urdf(write_urdf(one, tmp_path / "one.urdf"))
    assert (arm.n_joints, arm.nq) == (1, 3)


# ---------------------------------------------------------------------------------------------
# What loads
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["paper_arm", "two_link_vertical", "four_link"])
def test_bundled_models_load(name: str) -> None:
    arm = FlexibleArm.from_urdf(bundled_model(name))
    assert arm.nq == arm.n_joints + arm.n_modes
    assert arm.nx == 2 * arm.nq
    assert arm.joint_names == [f"joint{i}" for i in range(1, arm.n_joints + 1)]


def test_continuous_joints_behave_as_revolute(tmp_path: Path) -> None:
    def edit(root: etree._Element) -> None:
        for name in ("joint1", "joint2", "joint3"):
            joint(root, name).set("type", "continuous")
        joint(root, "joint2").remove(joint(root, "joint2").find("limit"))

    continuous = FlexibleArm.from_urdf(edited(tmp_path, edit))
    revolute = FlexibleArm.from_urdf(PAPER)
    assert continuous.nq == 3 + 2
    q, dq = random_state(revolute)
    np.testing.assert_allclose(continuous.mass_matrix(q), revolute.mass_matrix(q), rtol=1e-13)
    np.testing.assert_allclose(continuous.nonlinear_effects(q, dq),
                               revolute.nonlinear_effects(q, dq), rtol=1e-12, atol=1e-15)
    # large angles are not wrapped or clipped
    q[1] = 10.0
    np.testing.assert_allclose(continuous.rigid_tip(q[:3]), revolute.rigid_tip(q[:3]),
                               rtol=1e-13)


def test_mode_and_damping_overrides() -> None:
    base = FlexibleArm.from_urdf(PAPER)
    arm = FlexibleArm.from_urdf(PAPER, n_modes=3, damping_ratio=0.05)
    assert (arm.n_modes, arm.nq, arm.nx) == (3, 6, 12)
    assert arm.beam.damping_ratio == 0.05
    omega = arm.natural_frequencies()
    np.testing.assert_allclose(omega[:2], base.natural_frequencies(), rtol=1e-12)
    np.testing.assert_allclose(np.diag(arm.beam.damping),
                               2 * 0.05 * omega * np.diag(arm.beam.modal_mass), rtol=1e-12)
    assert arm.mass_matrix(np.zeros(6)).shape == (6, 6)
    # the file's own values stay in force without overrides
    assert (base.n_modes, base.beam.damping_ratio) == (2, 0.0)


def test_gravity_override() -> None:
    arm = FlexibleArm.from_urdf(PAPER, gravity=(0.0, -9.81, 0.0))
    np.testing.assert_array_equal(arm.gravity, [0.0, -9.81, 0.0])
    # in-plane gravity now loads joint 1 at the stretched pose
    assert abs(arm.nonlinear_effects(np.zeros(5), np.zeros(5))[0]) > 1.0


@pytest.mark.parametrize("kwargs", [{"n_modes": 0}, {"n_modes": 2.5}, {"damping_ratio": -1.0},
                                    {"gravity": (0.0, 0.0)},
                                    {"gravity": (0.0, 0.0, float("nan"))}])
def test_bad_overrides(kwargs: dict) -> None:
    with pytest.raises(InputError, match=next(iter(kwargs))):
        FlexibleArm.from_urdf(PAPER, **kwargs)


@pytest.mark.parametrize("kwargs", [{"damping_ratio": "low"}, {"gravity": "down"}])
def test_non_numeric_overrides(kwargs: dict) -> None:
    with pytest.raises(PinflexError, match=next(iter(kwargs))):
        FlexibleArm.from_urdf(PAPER, **kwargs)


def test_section_as_rigidity_and_mass_per_length(tmp_path: Path) -> None:
    arm = FlexibleArm.from_urdf(edited(tmp_path, set_section_from_rigidity))
    reference = FlexibleArm.from_urdf(PAPER)
    omega = arm.natural_frequencies()
    np.testing.assert_allclose(omega, [6.2695, 91.226], atol=5e-4)
    np.testing.assert_allclose(omega, reference.natural_frequencies(), rtol=1e-12)
    q, _ = random_state(arm, seed=3)
    np.testing.assert_allclose(arm.mass_matrix(q), reference.mass_matrix(q), rtol=1e-12)


# ---------------------------------------------------------------------------------------------
# Arguments of the dynamics
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def arm() -> FlexibleArm:
    return FlexibleArm.from_urdf(PAPER)   # 3 joints, 2 modes: nq = 5, nx = 10


Z = np.zeros


@pytest.mark.parametrize(("call", "message"), [
    (lambda a: a.mass_matrix(Z(4)), r"q must have shape \(5,\) .*got shape \(4,\)"),
    (lambda a: a.mass_matrix(Z((1, 5))), r"q must have shape \(5,\) .*got shape \(1, 5\)"),
    (lambda a: a.nonlinear_effects(Z(5), Z(3)), r"dq must have shape \(5,\) .*got shape \(3,\)"),
    (lambda a: a.rigid_tip(Z(5)), r"theta must have shape \(3,\) .*got shape \(5,\)"),
    (lambda a: a.tip_jacobian(Z(2)), r"theta must have shape \(3,\) .*got shape \(2,\)"),
    (lambda a: a.elastic_tip(Z(3)), r"q must have shape \(5,\) .*got shape \(3,\)"),
    (lambda a: a.energy(Z(5), Z(6)), r"dq must have shape \(5,\) .*got shape \(6,\)"),
    (lambda a: a.forward_dynamics(Z(5), Z(5), Z(5)),
     r"tau must have shape \(3,\) .*got shape \(5,\)"),
    (lambda a: a.acceleration_control(Z(5), Z(3)), r"x must have shape \(10,\) .*got shape \(5,\)"),
    (lambda a: a.acceleration_control(Z(10), Z(2)), r"u must have shape \(3,\) .*got shape \(2,\)"),
    (lambda a: a.acceleration_control_derivatives(Z(10), Z(4)),
     r"u must have shape \(3,\) .*got shape \(4,\)"),
    (lambda a: a.acceleration_control_batch(Z((4, 10)), Z((3, 3))),
     r"x has 4 states but u has 3 rows"),
    (lambda a: a.acceleration_control_batch(Z((4, 9)), Z((4, 3))),
     r"x must have shape \(m, 10\), got shape \(4, 9\)"),
    (lambda a: a.acceleration_control_batch(Z((4, 10)), Z((4, 2))),
     r"u must have shape \(m, 3\), got shape \(4, 2\)"),
    (lambda a: a.acceleration_control_batch(Z(10), Z(3)),
     r"x must have shape \(m, 10\), got shape \(10,\)"),
])
def test_wrong_shapes_are_input_errors(arm: FlexibleArm, call: Callable, message: str) -> None:
    with pytest.raises(InputError, match=message):
        call(arm)


@pytest.mark.parametrize(("call", "message"), [
    (lambda a: a.mass_matrix([0.0, np.nan, 0.0, 0.0, 0.0]), r"q contains non-finite values"),
    (lambda a: a.nonlinear_effects(Z(5), [0.0, 0.0, np.inf, 0.0, 0.0]),
     r"dq contains non-finite values"),
    (lambda a: a.forward_dynamics(Z(5), Z(5), [np.nan, 0.0, 0.0]),
     r"tau contains non-finite values"),
    (lambda a: a.acceleration_control_batch(np.full((2, 10), np.nan), Z((2, 3))),
     r"x contains non-finite values"),
])
def test_non_finite_values_are_input_errors(arm: FlexibleArm, call: Callable,
                                            message: str) -> None:
    with pytest.raises(InputError, match=message):
        call(arm)


@pytest.mark.parametrize("q", ["abc", ["0", "0", "0", "x", "0"], [0.0, [1.0, 2.0], 0.0, 0.0, 0.0]])
def test_non_numeric_arguments_are_input_errors(arm: FlexibleArm, q: object) -> None:
    with pytest.raises(InputError, match=r"\bq\b"):
        arm.mass_matrix(q)


def test_valid_arguments_after_errors_still_work(arm: FlexibleArm) -> None:
    with pytest.raises(InputError):
        arm.mass_matrix(Z(4))
    q, _ = random_state(arm, seed=7)
    mass = arm.mass_matrix(q)
    np.testing.assert_allclose(mass, mass.T, rtol=1e-12)
    assert np.all(np.linalg.eigvalsh(mass) > 0.0)
    ddphi, tau = arm.acceleration_control_batch(np.zeros((0, 10)), np.zeros((0, 3)))
    assert ddphi.shape == (0, 2) and tau.shape == (0, 3)


def test_a_link_named_flexible_twice(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: root.find("pinflex").append(copy.deepcopy(flexible(root))))
    expect_model_error(path, r"<pinflex> names link\(s\) link3 flexible twice")


@pytest.mark.parametrize(("attributes", "pattern"), [
    ({"mass": "-1", "inertia": "0"}, r"<tip_load> mass must be >= 0"),
    ({"mass": "1"}, r"<tip_load> lacks the attribute 'inertia'"),
    ({"mass": "1", "inertia": "nan"}, r"<tip_load>: attribute 'inertia' = 'nan' is not finite"),
])
def test_bad_tip_loads(tmp_path: Path, attributes: dict, pattern: str) -> None:
    path = edited(tmp_path, lambda root: etree.SubElement(flexible(root), "tip_load", attributes))
    expect_model_error(path, pattern)


def test_a_given_tip_load_sets_the_modes(tmp_path: Path) -> None:
    path = edited(tmp_path, lambda root: etree.SubElement(flexible(root), "tip_load",
                                                          {"mass": "0.5", "inertia": "0.01"}))
    beam = FlexibleArm.from_urdf(path).beam
    assert (beam.tip_mass, beam.tip_inertia) == (0.5, 0.01)


def test_geometric_stiffening_attribute(tmp_path: Path) -> None:
    on = edited(tmp_path, lambda root: flexible(root).set("geometric_stiffening", "true"), "on.urdf")
    assert FlexibleArm.from_urdf(on).beam.geometric_stiffening
    assert not FlexibleArm.from_urdf(on, geometric_stiffening=False).beam.geometric_stiffening
    bad = edited(tmp_path, lambda root: flexible(root).set("geometric_stiffening", "yes"))
    expect_model_error(bad, r"geometric_stiffening must be 'true' or 'false', got 'yes'")
    with pytest.raises(InputError, match=r"geometric_stiffening must be True or False"):
        FlexibleArm.from_urdf(PAPER, geometric_stiffening="yes")
