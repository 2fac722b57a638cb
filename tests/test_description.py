"""Parameter tables (TOML) and the URDF written from them, with its ``<pinflex>`` element."""

from __future__ import annotations

import copy
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
import yourdfpy
from lxml import etree

import pinflex
from pinflex import ArmParameters, FlexibleArm, ModelError, bundled_model, write_urdf
from pinflex.app.cli import main
from pinflex.model.description import build_urdf, read_pinflex

ROOT = Path(__file__).resolve().parent.parent
MODELS = ROOT / "models"
TABLES = sorted(MODELS.glob("*.toml"))
TABLE_IDS = [path.stem for path in TABLES]
PAPER_TABLE = MODELS / "paper_arm.toml"


# ---------------------------------------------------------------------------------------------
# Helpers
# ---------------------------------------------------------------------------------------------


def raw_table(path: Path = PAPER_TABLE) -> dict:
    return tomllib.loads(path.read_text())


def with_edit(table: dict, section: str | tuple[str, int] | None, key: str,
              value: object) -> dict:
    """A copy of ``table`` with ``key = value`` set at top level, in [section] or [[link]] i."""
    table = copy.deepcopy(table)
    if section is None:
        target = table
    elif isinstance(section, tuple):
        target = table[section[0]][section[1]]
    else:
        target = table.setdefault(section, {})
    target[key] = value
    return table


def bar_mass(link: dict) -> float:
    return link["density"] * link["length"] * link["width"] * link["thickness"]


def bar_inertia(link: dict) -> np.ndarray:
    """Box inertia about the centre: x along the link, y = thickness (in plane), z = width."""
    m, length, t, w = bar_mass(link), link["length"], link["thickness"], link["width"]
    return np.diag([m * (t**2 + w**2), m * (length**2 + w**2), m * (length**2 + t**2)]) / 12.0


def translation(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    transform = np.eye(4)
    transform[:3, 3] = (x, y, z)
    return transform


def load_yourdfpy(path: Path) -> yourdfpy.URDF:
    return yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False)


@pytest.fixture(params=TABLES, ids=TABLE_IDS)
def table_path(request: pytest.FixtureRequest) -> Path:
    return request.param


@pytest.fixture
def written(table_path: Path, tmp_path: Path) -> Path:
    return write_urdf(ArmParameters.from_toml(table_path), tmp_path / "out" / "arm.urdf")


# ---------------------------------------------------------------------------------------------
# Reading tables
# ---------------------------------------------------------------------------------------------


def test_all_bundled_tables_are_found() -> None:
    assert TABLE_IDS == ["deluca_two_link", "four_link", "paper_arm", "three_link_two_flexible",
                         "two_link_vertical"]


def test_bundled_table_parses(table_path: Path) -> None:
    table = raw_table(table_path)
    params = ArmParameters.from_toml(table_path)
    assert params.name == table["name"] == table_path.stem
    assert len(params.links) == len(table["link"])
    assert params.link_names == tuple(f"link{i}" for i in range(1, len(table["link"]) + 1))
    assert params.youngs_modulus == table["flexible"]["youngs_modulus"]
    assert params.modes == table["flexible"]["modes"]
    assert params.payload_mass == table["payload"]["mass"]
    assert params.gravity == tuple(table["gravity"])
    for link, entry in zip(params.links, table["link"], strict=True):
        assert link.length == entry["length"]
        assert link.hub_mass == table["hub"]["mass"]
        assert link.mass == pytest.approx(bar_mass(entry), rel=1e-15)


def test_paper_arm_table_values() -> None:
    params = ArmParameters.from_toml(PAPER_TABLE)
    assert [link.length for link in params.links] == [0.3, 0.3, 0.8]
    np.testing.assert_allclose(params.beam().natural_frequencies, [6.2695, 91.2261], atol=5e-5)


@pytest.mark.parametrize(("section", "key"), [
    (None, "colour"),
    (("link", 1), "colour"),
    (("link", 0), "hub_radius"),
    ("flexible", "poisson_ratio"),
    ("hub", "radius"),
    ("payload", "offset"),
    ("limits", "torque"),
])
def test_unknown_key_is_refused(section: object, key: str) -> None:
    table = with_edit(raw_table(), section, key, 1.0)
    where = {None: r"parameter table: ", ("link", 1): r"\[\[link\]\] 2: ",
             ("link", 0): r"\[\[link\]\] 1: "}.get(section, rf"\[{section}\]: ")
    with pytest.raises(ModelError, match=rf"{where}unknown key\(s\) {key} \(allowed: "):
        ArmParameters.from_dict(table)


def test_unknown_key_in_a_file_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "arm.toml"
    path.write_text(PAPER_TABLE.read_text().replace("[flexible]\n", "[flexible]\nshear = 1\n"))
    with pytest.raises(ModelError, match=r"unknown key\(s\) shear") as info:
        ArmParameters.from_toml(path)
    assert f"{path} [flexible]" in str(info.value)


def test_malformed_toml(tmp_path: Path) -> None:
    path = tmp_path / "broken.toml"
    path.write_text(PAPER_TABLE.read_text().replace("[payload]", "[payload"))
    with pytest.raises(ModelError, match="malformed TOML in") as info:
        ArmParameters.from_toml(path)
    assert str(path) in str(info.value)


def test_missing_table_file(tmp_path: Path) -> None:
    path = tmp_path / "absent.toml"
    with pytest.raises(ModelError, match="parameter file not found") as info:
        ArmParameters.from_toml(path)
    assert str(path) in str(info.value)


def test_table_that_is_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "latin1.toml"
    path.write_bytes(PAPER_TABLE.read_bytes().replace(b'"paper_arm"', b'"bras_\xe9"'))
    with pytest.raises(ModelError, match=str(path)):
        ArmParameters.from_toml(path)


@pytest.mark.parametrize(("index", "key", "value"), [
    (0, "length", 0.0), (0, "length", -0.3), (2, "length", 0.0),
    (1, "density", 0.0), (2, "density", -2710.0),
    (0, "width", 0.0), (2, "thickness", -0.0025),
])
def test_non_positive_link_dimension_is_refused(index: int, key: str, value: float) -> None:
    table = with_edit(raw_table(), ("link", index), key, value)
    with pytest.raises(ModelError, match=rf"link {index + 1} {key} must be positive, got "):
        ArmParameters.from_dict(table)


@pytest.mark.parametrize(("section", "key", "value", "message"), [
    (("link", 1), "length", "long", r"\[\[link\]\] 2: 'length' must be a number, got 'long'"),
    (("link", 1), "density", True, r"\[\[link\]\] 2: 'density' must be a number, got True"),
    ("flexible", "modes", 2.0, r"\[flexible\]: modes must be an integer, got 2\.0"),
    ("flexible", "modes", 0, r"n_modes must be an integer >= 1, got 0"),
    ("flexible", "damping_ratio", -0.1, r"damping_ratio must be >= 0"),
    ("flexible", "youngs_modulus", 0.0, r"flexible youngs_modulus must be positive"),
    ("payload", "mass", -0.25, r"payload mass must be >= 0"),
    (None, "gravity", [0.0, -9.81], r"gravity must be a list of 3 finite numbers"),
    (None, "link", [], r"no \[\[link\]\] tables"),
    (None, "hub", 0.2, r"\[hub\] must be a table"),
])
def test_bad_value_is_refused(section: object, key: str, value: object, message: str) -> None:
    with pytest.raises(ModelError, match=message):
        ArmParameters.from_dict(with_edit(raw_table(), section, key, value))


def test_missing_keys_are_named() -> None:
    table = raw_table()
    del table["flexible"]["youngs_modulus"]
    with pytest.raises(ModelError, match=r"flexible link 3 has neither youngs_modulus nor "
                                         r"flexural_rigidity"):
        ArmParameters.from_dict(table)
    del table["flexible"]
    with pytest.raises(ModelError, match=r"no \[flexible\] table"):
        ArmParameters.from_dict(table)


def test_non_numeric_hub_value_is_refused() -> None:
    with pytest.raises(ModelError, match=r"\[hub\].*mass"):
        ArmParameters.from_dict(with_edit(raw_table(), "hub", "mass", "heavy"))


@pytest.mark.parametrize(("key", "value"), [("effort", "strong"), ("effort", -0.06),
                                            ("velocity", True)])
def test_bad_limit_is_refused(key: str, value: object) -> None:
    with pytest.raises(ModelError, match=rf"\[limits\].*{key}"):
        ArmParameters.from_dict(with_edit(raw_table(), "limits", key, value))


def test_non_finite_gravity_is_refused() -> None:
    with pytest.raises(ModelError, match="gravity"):
        ArmParameters.from_dict(with_edit(raw_table(), None, "gravity", [0.0, 0.0, float("nan")]))


def test_table_without_limits_can_be_written(tmp_path: Path) -> None:
    table = raw_table()
    del table["limits"]
    path = write_urdf(ArmParameters.from_dict(table), tmp_path / "unlimited.urdf")
    arm = FlexibleArm.from_urdf(path)
    assert np.all(np.isinf(arm.effort_limit))


# ---------------------------------------------------------------------------------------------
# The URDF round trip
# ---------------------------------------------------------------------------------------------


def test_written_urdf_is_valid(written: Path) -> None:
    urdf = load_yourdfpy(written)
    assert urdf.validate(), urdf.errors
    assert urdf.base_link == "base_link"


def test_written_joints_match_the_table(table_path: Path, written: Path) -> None:
    table = raw_table(table_path)
    links = table["link"]
    n = len(links)
    joints = load_yourdfpy(written).joint_map
    expected_names = set()
    for i in range(1, n + 1):
        offset = links[i - 2]["length"] if i > 1 else 0.0
        parent = f"link{i - 1}" if i > 1 else "base_link"
        revolute, hub = joints[f"joint{i}"], joints[f"hub{i}_mount"]
        expected_names |= {revolute.name, hub.name}
        kind = "revolute" if "limits" in table else "continuous"
        assert (revolute.type, revolute.parent, revolute.child) == (kind, parent,
                                                                    f"link{i}")
        np.testing.assert_array_equal(revolute.axis, [0.0, 0.0, 1.0])
        np.testing.assert_allclose(revolute.origin, translation(offset), atol=1e-15)
        if "limits" in table:
            assert revolute.limit.effort == table["limits"]["effort"]
            assert revolute.limit.velocity == table["limits"]["velocity"]
        else:
            assert revolute.limit is None
        assert (hub.type, hub.parent, hub.child) == ("fixed", f"link{i}", f"hub{i}")
        np.testing.assert_allclose(hub.origin, np.eye(4), atol=1e-15)
    payload = joints["payload_mount"]
    assert (payload.type, payload.parent, payload.child) == ("fixed", f"link{n}", "payload")
    np.testing.assert_allclose(payload.origin, translation(links[-1]["length"]), atol=1e-15)
    assert set(joints) == expected_names | {"payload_mount"}


def test_written_links_match_the_table(table_path: Path, written: Path) -> None:
    table = raw_table(table_path)
    links = load_yourdfpy(written).link_map
    n = len(table["link"])
    assert set(links) == ({"base_link", "payload"} | {f"link{i}" for i in range(1, n + 1)}
                          | {f"hub{i}" for i in range(1, n + 1)})
    for i, entry in enumerate(table["link"], start=1):
        inertial = links[f"link{i}"].inertial
        assert inertial.mass == pytest.approx(bar_mass(entry), rel=1e-12)
        np.testing.assert_allclose(inertial.origin, translation(entry["length"] / 2.0),
                                   atol=1e-15)
        np.testing.assert_allclose(inertial.inertia, bar_inertia(entry), rtol=1e-12, atol=0.0)
        hub = links[f"hub{i}"].inertial
        assert hub.mass == table["hub"]["mass"]
        assert hub.inertia[2, 2] == table["hub"]["inertia"]
        np.testing.assert_allclose(hub.origin, np.eye(4), atol=1e-15)
    payload = links["payload"].inertial
    assert payload.mass == table["payload"]["mass"]
    rotary = table["payload"].get("inertia", 0.0)       # a disc about the tip's z axis
    np.testing.assert_array_equal(payload.inertia, np.diag([0.5, 0.5, 1.0]) * rotary)
    np.testing.assert_allclose(payload.origin, np.eye(4), atol=1e-15)


def test_per_link_hub_override(tmp_path: Path) -> None:
    table = with_edit(raw_table(), ("link", 1), "hub_mass", 0.5)
    table["link"][2]["hub_inertia"] = 0.03
    links = load_yourdfpy(write_urdf(ArmParameters.from_dict(table), tmp_path / "a.urdf")).link_map
    assert [links[f"hub{i}"].inertial.mass for i in (1, 2, 3)] == [0.2, 0.5, 0.2]
    assert [links[f"hub{i}"].inertial.inertia[2, 2] for i in (1, 2, 3)] == [0.02, 0.02, 0.03]


def test_pinflex_element_survives(table_path: Path, written: Path) -> None:
    table = raw_table(table_path)
    beam, flexible = table["link"][-1], table["flexible"]
    root = etree.parse(str(written)).getroot()
    element = read_pinflex(root, source=str(written))
    description = element.links[-1]
    assert description.link == f"link{len(table['link'])}"
    assert description.length == beam["length"]
    assert description.flexural_rigidity == pytest.approx(
        flexible["youngs_modulus"] * beam["width"] * beam["thickness"] ** 3 / 12.0, rel=1e-12)
    assert description.mass_per_length == pytest.approx(
        beam["density"] * beam["width"] * beam["thickness"], rel=1e-12)
    assert description.n_modes == flexible["modes"]
    assert description.damping_ratio == flexible["damping_ratio"]
    assert description.payload_link == "payload"
    assert description.payload_mass == table["payload"]["mass"]
    assert element.gravity == tuple(table["gravity"])


def test_build_urdf_has_no_pinflex_element() -> None:
    urdf = build_urdf(ArmParameters.from_toml(PAPER_TABLE))
    assert isinstance(urdf, yourdfpy.URDF)
    assert urdf.validate(), urdf.errors
    root = urdf.write_xml().getroot()
    assert root.tag == "robot" and root.find("pinflex") is None
    with pytest.raises(ModelError, match="has no <pinflex> element"):
        read_pinflex(root)


def test_bundled_urdfs_are_up_to_date() -> None:
    result = subprocess.run([sys.executable, str(ROOT / "scripts" / "generate_models.py"),
                             "--check"], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert result.returncode == 0, result.stderr
    assert "out of date" not in result.stderr


def test_written_urdf_is_the_bundled_file(table_path: Path, written: Path) -> None:
    assert written.read_text() == table_path.with_suffix(".urdf").read_text()


def test_written_urdf_has_the_bundled_dynamics(table_path: Path, written: Path) -> None:
    fresh = FlexibleArm.from_urdf(written)
    bundled = FlexibleArm.from_urdf(bundled_model(table_path.stem))
    rng = np.random.default_rng(2024)
    q = rng.uniform(-np.pi, np.pi, bundled.nq)
    q[bundled.n_joints:] *= 0.01
    dq = rng.uniform(-1.0, 1.0, bundled.nq)
    assert fresh.nq == bundled.nq
    np.testing.assert_allclose(fresh.mass_matrix(q), bundled.mass_matrix(q), rtol=1e-13)
    np.testing.assert_allclose(fresh.nonlinear_effects(q, dq), bundled.nonlinear_effects(q, dq),
                               rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(fresh.natural_frequencies(), bundled.natural_frequencies(),
                               rtol=1e-14)


@pytest.mark.parametrize("name", ["paper_arm", "two_link_vertical", "four_link"])
def test_visual_geometry_builds_a_scene_that_spans_the_arm(name: str) -> None:
    """yourdfpy turns every visual into a trimesh geometry; the scene's extent along x at rest is
    the arm's reach plus the payload sphere, and it follows the joints."""
    params = ArmParameters.from_toml(MODELS / f"{name}.toml")
    urdf = yourdfpy.URDF.load(str(MODELS / f"{name}.urdf"), build_scene_graph=True,
                              load_meshes=True)
    n = len(params.links)
    expected = {"base", "payload_mass"} | {f"link{i}_bar" for i in range(1, n + 1)} | {
        f"hub{i}_motor" for i in range(1, n + 1)}
    assert set(urdf.scene.geometry) == expected
    reach = sum(link.length for link in params.links)
    assert urdf.scene.bounds[1][0] == pytest.approx(reach + 0.025, abs=1e-9)
    urdf.update_cfg({f"joint{i}": 0.0 for i in range(2, n + 1)} | {"joint1": np.pi / 2})
    assert urdf.scene.bounds[1][1] == pytest.approx(reach + 0.025, abs=1e-9)


def test_loading_an_arm_needs_no_yourdfpy() -> None:
    # yourdfpy (and the trimesh[easy] it pulls) is the extra pinflex[urdf]: only writing needs it
    script = ("import sys, pinflex; pinflex.load_paper_arm(); "
              "print(sorted({'yourdfpy', 'trimesh'} & set(sys.modules)))")
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    assert run.stdout.strip() == "[]"


def test_writing_without_yourdfpy_says_which_extra(monkeypatch, tmp_path, capsys) -> None:
    monkeypatch.setitem(sys.modules, "yourdfpy", None)                # import yourdfpy fails
    with pytest.raises(pinflex.PinflexError, match=r"pinflex\[urdf\]"):
        write_urdf(ArmParameters.from_toml(PAPER_TABLE), tmp_path / "arm.urdf")
    assert main(["urdf", str(PAPER_TABLE), "-o", str(tmp_path / "arm.urdf")]) == 2
    assert "pinflex[urdf]" in capsys.readouterr().err
    assert not (tmp_path / "arm.urdf").exists()


def test_a_tables_position_range_reaches_the_arm(tmp_path: Path) -> None:
    from pinflex.ocp import joint_range_of

    table = with_edit(with_edit(raw_table(), "limits", "lower", -1.0), "limits", "upper", 1.5)
    path = write_urdf(ArmParameters.from_dict(table), tmp_path / "arm.urdf")
    lower, upper = joint_range_of(pinflex.FlexibleArm.from_urdf(path))
    assert lower.tolist() == [-1.0] * 3 and upper.tolist() == [1.5] * 3
    with pytest.raises(ModelError, match=r"limits lower and upper go together"):
        ArmParameters.from_dict(with_edit(raw_table(), "limits", "lower", -1.0))
    with pytest.raises(ModelError, match=r"limits lower must be below upper"):
        ArmParameters.from_dict(with_edit(with_edit(raw_table(), "limits", "lower", 1.0),
                                          "limits", "upper", -1.0))
