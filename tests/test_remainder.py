"""The rigid remainder of a version-2 flexible link: the split leaves the rigid dynamics as they
were (CRBA and RNEA to 1e-12), puts the beam's line on the link and the rest where it says."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from lxml import etree

from pinflex import ModelError
from pinflex.model.description import parse_urdf_file, read_pinflex
from pinflex.model.overlay import resolve_overlay
from pinflex.model.remainder import ROOT_SUFFIX, TIP_SUFFIX, split_remainder

MODELS = Path(__file__).resolve().parent.parent / "models"
LENGTH = 0.6
RHO_A = 0.4
RHO_IP = 2e-5


def arm(tip_fraction: float = 0.5, axis: str = "y", inertial: str | None = None,
        polar: bool = True) -> etree._Element:
    """A spatial 3-joint chain whose middle link 'beam' (along ``axis``) is flexible and carries
    the third joint at its tip; the beam link's inertial is turned (rpy) and off the axis."""
    tip = {"x": "0.6 0 0", "y": "0 0.6 0", "z": "0 0 0.6", "-z": "0 0 -0.6"}[axis]
    inertial = inertial or whole_inertial(DIRECTIONS[axis], polar)
    torsion = f'torsional_rigidity="300" polar_inertia_per_length="{RHO_IP}"' if polar else ""
    text = f"""<robot name="r">
      <link name="base"/>
      <link name="l1"><inertial><origin xyz="0 0 0.1"/><mass value="3"/>
        <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial></link>
      <link name="beam">{inertial}</link>
      <link name="l3"><inertial><origin xyz="0.05 0 0.02"/><mass value="1.2"/>
        <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.005"/></inertial></link>
      <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
        <axis xyz="0 0 1"/><limit effort="1" velocity="1" lower="-3" upper="3"/></joint>
      <joint name="j2" type="revolute"><parent link="l1"/><child link="beam"/>
        <origin xyz="0 0.1 0.2" rpy="0 1.5707963267948966 0"/><axis xyz="0 1 0"/>
        <limit effort="1" velocity="1" lower="-3" upper="3"/></joint>
      <joint name="j3" type="revolute"><parent link="beam"/><child link="l3"/>
        <origin xyz="{tip}" rpy="0.1 0 0"/><axis xyz="1 0 0"/>
        <limit effort="1" velocity="1" lower="-3" upper="3"/></joint>
      <pinflex version="2">
        <flexible_link link="beam" length="{LENGTH}" axis="{axis}" modes="2">
          <section flexural_rigidity="500" mass_per_length="{RHO_A}" {torsion}/>
          <rigid_remainder tip_fraction="{tip_fraction!r}"/>
        </flexible_link>
      </pinflex>
    </robot>"""
    return etree.fromstring(text)


DIRECTIONS = {"x": np.array([1.0, 0.0, 0.0]), "y": np.array([0.0, 1.0, 0.0]),
              "z": np.array([0.0, 0.0, 1.0]), "-z": np.array([0.0, 0.0, -1.0])}


def line_inertia(axis: np.ndarray, polar: bool = True) -> pin.Inertia:
    """The beam's line about the link origin: rho A L at (L/2) a (the module's formula)."""
    mass, along = RHO_A * LENGTH, np.outer(axis, axis)
    about_com = mass * LENGTH**2 / 12 * (np.eye(3) - along) + polar * RHO_IP * LENGTH * along
    return pin.Inertia(mass, LENGTH / 2 * axis, about_com)


def whole_inertial(axis: np.ndarray, polar: bool = True) -> str:
    """An <inertial> (turned by an rpy, off the axis) of the line plus a rigid remainder R of
    2.26 kg, two housings: 0.96 kg near the root and 1.3 kg at the tip, each with a physical
    inertia; the link's whole inertial, written as a URDF gives one."""
    turn = pin.rpy.rpyToMatrix(0.4, -0.7, 1.1)
    root_housing = pin.Inertia(0.96, np.array([0.03, -0.02, 0.01]) + 0.05 * LENGTH * axis,
                               turn @ np.diag([0.002, 0.003, 0.004]) @ turn.T)
    tip_housing = pin.Inertia(1.3, LENGTH * axis, turn.T @ np.diag([0.001, 0.0015, 0.002]) @ turn)
    remainder = root_housing + tip_housing
    whole = line_inertia(axis, polar) + remainder
    rpy = np.array([0.3, -0.2, 0.5])
    rotation = pin.rpy.rpyToMatrix(*rpy)
    local = rotation.T @ whole.inertia @ rotation
    values = " ".join(f'{key}="{float(local[i, j])!r}"' for key, (i, j) in (
        ("ixx", (0, 0)), ("ixy", (0, 1)), ("ixz", (0, 2)), ("iyy", (1, 1)), ("iyz", (1, 2)),
        ("izz", (2, 2))))
    return (f'<inertial><origin xyz="{" ".join(repr(float(v)) for v in whole.lever)}" '
            f'rpy="{" ".join(repr(float(v)) for v in rpy)}"/><mass value="{whole.mass!r}"/>'
            f"<inertia {values}/></inertial>")


def split(root: etree._Element) -> etree._Element:
    return split_remainder(root, read_pinflex(root, "arm.urdf").links, "arm.urdf")


def rigid(root: etree._Element) -> pin.Model:
    return pin.buildModelFromXML(etree.tostring(root, encoding="unicode"))


def assert_same_dynamics(a: pin.Model, b: pin.Model, states: int = 5) -> None:
    """CRBA and RNEA of two models of the same joints agree to 1e-12 at random states."""
    rng = np.random.default_rng(3)
    data_a, data_b = a.createData(), b.createData()
    for _ in range(states):
        q = rng.uniform(-2.0, 2.0, a.nq)
        v, acc = rng.normal(size=a.nv), rng.normal(size=a.nv)
        mass_a = pin.crba(a, data_a, q)
        mass_b = pin.crba(b, data_b, q)
        np.testing.assert_allclose(np.triu(mass_b), np.triu(mass_a), rtol=0, atol=1e-12)
        np.testing.assert_allclose(pin.rnea(b, data_b, q, v, acc), pin.rnea(a, data_a, q, v, acc),
                                   rtol=0, atol=1e-12)


def inertial_of(root: etree._Element, name: str) -> pin.Inertia:
    """The link's <inertial> as Pinocchio's Inertia about the link origin."""
    element = root.find(f"link[@name='{name}']/inertial")
    origin = element.find("origin")
    xyz = np.array([float(v) for v in origin.get("xyz").split()])
    rpy = np.array([float(v) for v in origin.get("rpy", "0 0 0").split()])
    values = {k: float(element.find("inertia").get(k, 0.0))
              for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    matrix = np.array([[values["ixx"], values["ixy"], values["ixz"]],
                       [values["ixy"], values["iyy"], values["iyz"]],
                       [values["ixz"], values["iyz"], values["izz"]]])
    rotation = pin.rpy.rpyToMatrix(*rpy)
    return pin.Inertia(float(element.find("mass").get("value")), xyz,
                       rotation @ matrix @ rotation.T)


@pytest.mark.parametrize("tip_fraction", [0.0, 0.3, 0.5])
@pytest.mark.parametrize("axis", ["y", "-z"])
def test_the_split_tree_has_the_urdfs_rigid_dynamics(tip_fraction, axis):
    root = arm(tip_fraction, axis)
    assert_same_dynamics(rigid(root), rigid(split(root)))


def test_the_link_keeps_the_line_and_the_shares_add_up_to_the_remainder():
    root = arm(0.3)
    tree = split(root)
    assert tree is not root
    assert root.find(f"link[@name='beam{ROOT_SUFFIX}']") is None          # the input untouched
    line = inertial_of(tree, "beam")
    axis = np.array([0.0, 1.0, 0.0])
    mass = RHO_A * LENGTH
    assert line.mass == pytest.approx(mass, rel=1e-15)
    np.testing.assert_allclose(line.lever, LENGTH / 2 * axis, atol=1e-15)
    expected = np.diag([mass * LENGTH**2 / 12, RHO_IP * LENGTH, mass * LENGTH**2 / 12])
    np.testing.assert_allclose(line.inertia, expected, rtol=0, atol=1e-15)
    whole = inertial_of(root, "beam")
    remainder_mass = whole.mass - mass
    root_share = inertial_of(tree, "beam" + ROOT_SUFFIX)
    tip_share = inertial_of(tree, "beam" + TIP_SUFFIX)
    assert root_share.mass == pytest.approx(0.7 * remainder_mass, rel=1e-14)
    assert tip_share.mass == pytest.approx(0.3 * remainder_mass, rel=1e-14)
    np.testing.assert_array_equal(tip_share.lever, np.zeros(3))
    np.testing.assert_array_equal(tip_share.inertia, np.zeros((3, 3)))
    tip_joint = tree.find(f"joint[@name='beam{TIP_SUFFIX}_joint']")
    assert tip_joint.find("parent").get("link") == "beam"
    assert tip_joint.find("origin").get("xyz") == "0.0 0.6 0.0"
    at_tip = pin.SE3(np.eye(3), LENGTH * axis)
    total = line + root_share + at_tip.act(tip_share)
    np.testing.assert_allclose(total.matrix(), whole.matrix(), rtol=0, atol=1e-14)


def test_tip_fraction_0_makes_no_tip_link_and_a_beam_alone_no_link_at_all():
    tree = split(arm(0.0))
    assert tree.find(f"link[@name='beam{TIP_SUFFIX}']") is None
    assert tree.find(f"link[@name='beam{ROOT_SUFFIX}']") is not None
    mass = RHO_A * LENGTH
    beam_alone = f"""<inertial><origin xyz="0 {LENGTH / 2!r} 0"/><mass value="{mass!r}"/>
        <inertia ixx="{mass * LENGTH**2 / 12!r}" ixy="0" ixz="0" iyy="{RHO_IP * LENGTH!r}"
                 iyz="0" izz="{mass * LENGTH**2 / 12!r}"/></inertial>"""
    for fraction in (0.0, 1.0):
        root = arm(fraction, inertial=beam_alone)
        tree = split(root)
        assert names(tree) == names(root)
        assert_same_dynamics(rigid(root), rigid(tree), states=2)


def names(root: etree._Element) -> set[str]:
    return {e.get("name") for e in root.findall("link")} | {
        e.get("name") for e in root.findall("joint")}


def test_a_file_without_version_2_links_is_returned_as_it_is():
    root = arm()
    root.find("pinflex").set("version", "1")
    plan = read_pinflex(arm(), "arm.urdf").links
    version_1 = tuple(type(item)(item.link, item.length, item.flexural_rigidity,
                                 item.mass_per_length, item.n_modes, item.damping_ratio)
                      for item in plan)
    assert split_remainder(root, version_1, "arm.urdf") is root


def test_a_point_remainder_at_the_root_moved_to_the_tip_is_no_body():
    """R a point mass at the origin: a tip share leaves a root share of negative inertia about
    its own centre of mass (tip_fraction 0.5), or a massless one with a first moment (1)."""
    mass = RHO_A * LENGTH
    lateral = mass * LENGTH**2 / 3            # the line's inertia about the origin, laterally
    point = f"""<inertial><origin xyz="0 {mass * LENGTH / 2 / (mass + 1.0)!r} 0"/>
        <mass value="{mass + 1.0!r}"/>
        <inertia ixx="{lateral - (mass * LENGTH / 2) ** 2 / (mass + 1.0)!r}" ixy="0" ixz="0"
                 iyy="0" iyz="0" izz="{lateral - (mass * LENGTH / 2) ** 2 / (mass + 1.0)!r}"/>
        </inertial>"""
    tree = split(arm(0.0, inertial=point, polar=False))
    root_share = inertial_of(tree, "beam" + ROOT_SUFFIX)
    assert root_share.mass == pytest.approx(1.0, rel=1e-12)
    np.testing.assert_allclose(root_share.lever, 0.0, atol=1e-12)
    np.testing.assert_allclose(root_share.inertia, 0.0, atol=1e-12)
    for fraction in (0.5, 1.0):
        with pytest.raises(ModelError) as error:
            split(arm(fraction, inertial=point, polar=False))
        assert "beam" in str(error.value)


def test_a_name_pinflex_would_make_that_the_urdf_has_is_a_model_error():
    root = arm()
    etree.SubElement(root, "link", name="beam" + ROOT_SUFFIX)
    with pytest.raises(ModelError):
        split(root)


# ---------------------------------------------------------------------------------------------
# The UR5's forearm (needs example-robot-data)
# ---------------------------------------------------------------------------------------------



def test_the_ur5_forearms_split_keeps_the_ur5s_rigid_dynamics(robots):
    path = MODELS / "ur5_flexible_forearm.urdf"
    root, _ = resolve_overlay(parse_urdf_file(path).getroot(), path)
    tree = split_remainder(root, read_pinflex(root, str(path)).links, str(path))
    assert {f"forearm_link{ROOT_SUFFIX}", f"forearm_link{TIP_SUFFIX}"} <= names(tree)
    tip_share = inertial_of(tree, "forearm_link" + TIP_SUFFIX)
    line_mass = 0.382018 * 0.39225
    assert tip_share.mass == pytest.approx(0.5 * (2.275 - line_mass), rel=1e-14)
    assert_same_dynamics(rigid(root), rigid(tree))


def test_the_panda_tools_inertial_is_its_line_so_no_remainder_link_is_made(robots):
    path = MODELS / "panda_flexible_tool.urdf"
    root, _ = resolve_overlay(parse_urdf_file(path).getroot(), path)
    tree = split_remainder(root, read_pinflex(root, str(path)).links, str(path))
    assert names(tree) == names(root)
    assert_same_dynamics(rigid(root), rigid(tree))
