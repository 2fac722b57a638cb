"""Overlay URDFs: a base robot from example-robot-data's folder, removals, additions, <pinflex>.

The rules run on small hand-written bases in tmp_path (the package's folder monkeypatched), so
they need no package; the bundled overlays' tests need example-robot-data (the ``robots``
fixture skips without it).
"""

from __future__ import annotations

import hashlib
from importlib import metadata
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from lxml import etree

from pinflex import FlexibleArm, ModelError
from pinflex.model import robot_data
from pinflex.model.description import parse_urdf_file, read_pinflex
from pinflex.model.overlay import resolve_overlay

MODELS = Path(__file__).resolve().parent.parent / "models"

#: base -> a -> b -> (c, d), and e on b; a base <pinflex> that the overlay must replace
BASE = """<?xml version="1.0"?>
<robot name="base_robot">
  <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
  <link name="base"/>
  <link name="a"><inertial><mass value="1"/><inertia ixx="1e-3" iyy="1e-3" izz="1e-3"/></inertial></link>
  <link name="b"><inertial><mass value="1"/><inertia ixx="1e-3" iyy="1e-3" izz="1e-3"/></inertial></link>
  <link name="c"/><link name="d"/><link name="e"/>
  <joint name="ja" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
    <limit effort="1" velocity="1" lower="-1" upper="1"/></joint>
  <joint name="jb" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <origin xyz="0.5 0 0"/><limit effort="1" velocity="1" lower="-1" upper="1"/></joint>
  <joint name="jc" type="prismatic"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/>
    <limit effort="1" velocity="1" lower="0" upper="0.1"/></joint>
  <joint name="jd" type="fixed"><parent link="c"/><child link="d"/></joint>
  <joint name="je" type="fixed"><parent link="b"/><child link="e"/></joint>
  <pinflex version="1"><gravity xyz="0 0 -1"/></pinflex>
</robot>
"""


def overlay(body: str, pinflex: str = "", base: str = "base_description/urdf/base.urdf",
            version: str = "2") -> str:
    return f"""<?xml version="1.0"?>
<robot name="my_robot">
  <pinflex version="{version}">
    <base package="example-robot-data" urdf="{base}"/>
    {pinflex}
    <gravity xyz="0 0 -9.81"/>
  </pinflex>
  {body}
</robot>
"""


@pytest.fixture
def robots_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A stand-in for example-robot-data's robots folder holding BASE."""
    folder = tmp_path / "robots"
    (folder / "base_description" / "urdf").mkdir(parents=True)
    (folder / "base_description" / "urdf" / "base.urdf").write_text(BASE)
    monkeypatch.setattr(robot_data, "robots_directory", lambda: folder)
    return folder


def resolved(tmp_path: Path, text: str) -> tuple[etree._Element, list[Path]]:
    path = tmp_path / "overlay.urdf"
    path.write_text(text)
    return resolve_overlay(parse_urdf_file(path).getroot(), path)


def names(root: etree._Element, tag: str) -> set[str]:
    return {element.get("name") for element in root.findall(tag)}


def test_a_file_without_base_is_returned_unchanged(tmp_path: Path):
    path = tmp_path / "plain.urdf"
    path.write_text(BASE)
    root = parse_urdf_file(path).getroot()
    before = etree.tostring(root)
    result, sources = resolve_overlay(root, path)
    assert result is root and etree.tostring(result) == before
    assert sources == [path]


def test_removal_additions_and_pinflex_replacement(tmp_path: Path, robots_folder: Path):
    body = """<link name="tool"><inertial><mass value="0.2"/></inertial></link>
      <joint name="jt" type="fixed"><parent link="b"/><child link="tool"/></joint>
      <material name="blue"><color rgba="0 0 1 1"/></material>"""
    root, sources = resolved(tmp_path, overlay(body, '<remove link="c"/>'))
    assert sources == [tmp_path / "overlay.urdf",
                       robots_folder / "base_description" / "urdf" / "base.urdf"]
    assert names(root, "link") == {"base", "a", "b", "e", "tool"}
    assert names(root, "joint") == {"ja", "jb", "je", "jt"}
    assert names(root, "material") == {"grey", "blue"}
    assert root.get("name") == "my_robot"
    extensions = root.findall("pinflex")
    assert len(extensions) == 1
    assert extensions[0].get("version") == "2"
    assert [child.tag for child in extensions[0]] == ["gravity"]
    assert extensions[0].find("gravity").get("xyz") == "0 0 -9.81"
    model = pin.buildModelFromXML(etree.tostring(root, encoding="unicode"))
    assert list(model.names) == ["universe", "ja", "jb"]


def test_removing_a_subtree_removes_every_link_and_joint_below_it(tmp_path, robots_folder):
    root, _ = resolved(tmp_path, overlay("", '<remove link="b"/>'))
    assert names(root, "link") == {"base", "a"}
    assert names(root, "joint") == {"ja"}


def test_a_removed_link_may_be_defined_again(tmp_path, robots_folder):
    body = """<link name="c"><inertial><mass value="0.3"/></inertial></link>
      <joint name="jc" type="fixed"><parent link="b"/><child link="c"/></joint>"""
    root, _ = resolved(tmp_path, overlay(body, '<remove link="c"/>'))
    assert names(root, "link") == {"base", "a", "b", "c", "e"}
    assert root.find("joint[@name='jc']").get("type") == "fixed"


@pytest.mark.parametrize(("body", "pinflex"), [
    ('<link name="b"/>', ""),                                       # defined by the base
    ('<joint name="je" type="fixed"><parent link="a"/><child link="e"/></joint>',
     ""),                                                           # the same for a joint
    ('<link name="x"/><link name="x"/>', ""),                       # twice in the overlay
    ("", '<remove link="nowhere"/>'),                               # the base lacks it
    ("", '<remove link="c"/><remove link="d"/>'),                   # gone with c already
    ("", '<remove link="base"/>'),                                  # the root link
    ("", '<remove/>'),                                              # no link named
    ('<transmission name="t"/>', ""),                               # not an overlay element
    ("", '<base package="example-robot-data" urdf="x.urdf"/>'),     # two bases
])
def test_what_an_overlay_may_not_do_is_a_model_error(tmp_path, robots_folder, body, pinflex):
    with pytest.raises(ModelError):
        resolved(tmp_path, overlay(body, pinflex))


@pytest.mark.parametrize("text", [
    overlay("", base="missing_description/urdf/none.urdf"),
    overlay("", base="../outside.urdf"),
    overlay("", base="/etc/hostname"),
    overlay("", base=""),
    overlay("", version="1"),
    overlay("").replace('package="example-robot-data"', 'package="other-robot-data"'),
])
def test_a_bad_base_is_a_model_error(tmp_path, robots_folder, text):
    (tmp_path / "outside.urdf").write_text(BASE)
    with pytest.raises(ModelError):
        resolved(tmp_path, text)


def test_a_missing_package_is_a_model_error_naming_it(tmp_path, monkeypatch):
    def missing(name):
        raise metadata.PackageNotFoundError(name)

    monkeypatch.setattr(robot_data.metadata, "distribution", missing)
    path = tmp_path / "overlay.urdf"
    path.write_text(overlay(""))
    for read in (lambda: resolve_overlay(parse_urdf_file(path).getroot(), path),
                 lambda: FlexibleArm.from_urdf(path)):
        with pytest.raises(ModelError) as error:
            read()
        assert "example-robot-data" in str(error.value)


#: a planar one-link arm (the beam alone as the link's inertial) to carry a version-2 overlay
PLANAR_BASE = """<?xml version="1.0"?>
<robot name="planar">
  <link name="base"/>
  <link name="beam"><inertial><origin xyz="0.4 0 0"/><mass value="0.24"/>
    <inertia ixx="0" iyy="0.0128" izz="0.0128"/></inertial></link>
  <joint name="joint1" type="revolute"><parent link="base"/><child link="beam"/>
    <axis xyz="0 0 1"/><limit effort="0" velocity="0" lower="-3" upper="3"/></joint>
</robot>
"""


def test_load_arm_hashes_the_overlay_then_its_base(tmp_path, monkeypatch):
    folder = tmp_path / "robots"
    (folder / "planar_description").mkdir(parents=True)
    base = folder / "planar_description" / "planar.urdf"
    base.write_text(PLANAR_BASE)
    monkeypatch.setattr(robot_data, "robots_directory", lambda: folder)
    flexible = """<flexible_link link="beam" length="0.8" modes="1" modes_2="0">
        <section flexural_rigidity="300" mass_per_length="0.3"/></flexible_link>"""
    path = tmp_path / "overlay.urdf"
    path.write_text(overlay("", flexible, base="planar_description/planar.urdf"))
    arm = FlexibleArm.from_urdf(path)
    expected = hashlib.sha256(path.read_bytes() + base.read_bytes()).hexdigest()
    assert arm.source_sha256 == expected
    assert arm.source_sha256 != hashlib.sha256(path.read_bytes()).hexdigest()
    assert arm.n_joints == 1 and arm.n_modes == 1


# ---------------------------------------------------------------------------------------------
# The bundled overlays on example-robot-data's UR5 and Panda
# ---------------------------------------------------------------------------------------------



def bundled(name: str) -> tuple[etree._Element, list[Path]]:
    path = MODELS / f"{name}.urdf"
    return resolve_overlay(parse_urdf_file(path).getroot(), path)


def test_the_ur5_overlay_keeps_the_robot_and_its_wrist_sits_at_the_forearms_length(robots):
    root, sources = bundled("ur5_flexible_forearm")
    assert sources[1] == robot_data.robots_directory() / "ur_description/urdf/ur5_robot.urdf"
    base = parse_urdf_file(sources[1]).getroot()
    assert names(root, "link") == names(base, "link")
    assert names(root, "joint") == names(base, "joint")
    forearm = read_pinflex(root, str(sources[0])).links[0]
    wrist = root.find("joint[@name='wrist_1_joint']")
    assert wrist.find("parent").get("link") == forearm.link
    origin = np.array([float(v) for v in wrist.find("origin").get("xyz").split()])
    np.testing.assert_array_equal(origin, forearm.length * np.asarray(forearm.axis))
    model = pin.buildModelFromXML(etree.tostring(root, encoding="unicode"))
    assert model.nq == 6


def test_the_panda_overlay_has_the_tool_for_hand_and_only_revolute_joints(robots):
    root, _ = bundled("panda_flexible_tool")
    links = names(root, "link")
    assert {"tool", "tool_payload", "panda_link8"} <= links
    assert not links & {"panda_hand", "panda_hand_tcp", "panda_leftfinger", "panda_rightfinger"}
    model = pin.buildModelFromXML(etree.tostring(root, encoding="unicode"))
    assert model.nq == 7
    assert {model.joints[j].shortname() for j in range(1, model.njoints)} == {"JointModelRZ"}
    data = model.createData()
    q = pin.neutral(model)
    pin.framesForwardKinematics(model, data, q)
    flange = data.oMf[model.getFrameId("panda_link8")]
    payload = data.oMf[model.getFrameId("tool_payload")]
    np.testing.assert_allclose(flange.actInv(payload.translation), [0.0, 0.0, 0.8], atol=1e-12)
