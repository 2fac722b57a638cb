"""The version-2 ``<pinflex>`` element: spatial flexible links, their sections and checks."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from lxml import etree
from scipy import integrate

from pinflex import ModelError
from pinflex.model.description import read_pinflex
from pinflex.model.overlay import resolve_overlay
from pinflex.model.sections import (
    rectangle_section,
    rectangle_torsion_coefficient,
    tube_section,
)

MODELS = Path(__file__).resolve().parent.parent / "models"
LENGTH = 0.5
RHO_A = 0.3


def robot(flexible: str = "", version: str | None = "2", mass: float = 2.0,
          payload_xyz: str = "0 0 0.5", payload_com: str = "0 0 0",
          section: str = f'<section flexural_rigidity="300" mass_per_length="{RHO_A}"/>',
          extra: str = "", modes: int = 2) -> etree._Element:
    """A two-link robot whose 'beam' (mass ``mass`` at z = 0.3) is flexible; ``flexible``: the
    <flexible_link>'s extra attributes; ``extra``: more of its children."""
    version_attribute = "" if version is None else f' version="{version}"'
    text = f"""
    <robot name="r">
      <link name="base"/>
      <link name="beam"><inertial><origin xyz="0.01 0 0.3"/><mass value="{mass!r}"/>
        <inertia ixx="0.05" iyy="0.05" izz="0.004"/></inertial></link>
      <link name="load"><inertial><origin xyz="{payload_com}"/><mass value="0.4"/>
        <inertia ixx="1e-4" iyy="1e-4" izz="1e-4"/></inertial></link>
      <joint name="j1" type="revolute"><parent link="base"/><child link="beam"/>
        <axis xyz="0 1 0"/><limit effort="1" velocity="1" lower="-3" upper="3"/></joint>
      <joint name="mount" type="fixed"><parent link="beam"/><child link="load"/>
        <origin xyz="{payload_xyz}"/></joint>
      <pinflex{version_attribute}>
        <flexible_link link="beam" length="{LENGTH}" modes="{modes}" {flexible}>
          {section}{extra}
        </flexible_link>
        <tip link="beam" xyz="0 0 0.5"/>
      </pinflex>
    </robot>"""
    return etree.fromstring(text)


def link(**kwargs: object):
    return read_pinflex(robot(**kwargs), source="arm.urdf").links[0]


# ---------------------------------------------------------------------------------------------
# The version attribute and the version-1 defaults
# ---------------------------------------------------------------------------------------------


def test_version_1_and_an_absent_version_read_as_today_with_the_new_fields_at_their_defaults():
    section = '<section flexural_rigidity="300" mass_per_length="4.0"/>'
    root = robot(version="1", section=section, flexible='axis="z"')
    with pytest.raises(ModelError):                 # axis belongs to version 2
        read_pinflex(root)
    for version in ("1", None):
        text = etree.tostring(robot(version=version, section=section)).decode()
        root = etree.fromstring(text.replace('<origin xyz="0.01 0 0.3"/>',
                                             '<origin xyz="0.25 0 0"/>'))
        item = read_pinflex(root).links[0]
        assert (item.version, item.axis, item.deflection) == (1, (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))
        assert (item.flexural_rigidity_2, item.n_modes_2, item.torsional_rigidity,
                item.polar_inertia_per_length, item.torsion_modes, item.tip_fraction) == (
            None, 0, None, None, 0, 0.0)


@pytest.mark.parametrize("version", ["3", "2.0", "", "one"])
def test_an_unknown_version_is_a_model_error(version):
    with pytest.raises(ModelError):
        read_pinflex(robot(version=version))


def test_an_unresolved_overlay_base_is_refused_by_the_reader():
    root = robot()
    etree.SubElement(root.find("pinflex"), "base", package="example-robot-data", urdf="a.urdf")
    with pytest.raises(ModelError):
        read_pinflex(root)


# ---------------------------------------------------------------------------------------------
# Directions and counts
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("attributes", "axis", "deflection"), [
    ("", (1, 0, 0), (0, 1, 0)),
    ('axis="y"', (0, 1, 0), (0, 0, 1)),
    ('axis="z"', (0, 0, 1), (1, 0, 0)),
    ('axis="-z"', (0, 0, -1), (1, 0, 0)),
    ('axis="z" deflection="-y"', (0, 0, 1), (0, -1, 0)),
])
def test_axis_and_deflection_read_as_unit_vectors_with_the_cyclic_default(attributes, axis,
                                                                           deflection):
    item = link(flexible=attributes, payload_xyz=" ".join(str(LENGTH * a) for a in axis))
    assert item.version == 2
    assert item.axis == axis and item.deflection == deflection
    assert abs(np.dot(item.axis, item.deflection)) == 0.0


@pytest.mark.parametrize("attributes", ['axis="z" deflection="z"', 'axis="z" deflection="-z"',
                                        'axis="w"', 'axis="x" deflection="1 0 0"'])
def test_a_deflection_along_the_axis_or_an_unknown_direction_is_a_model_error(attributes):
    with pytest.raises(ModelError):
        link(flexible=attributes)


def test_the_mode_counts_default_to_plane_1_and_no_torsion():
    item = link(flexible='axis="z"', modes=3)
    assert (item.n_modes, item.n_modes_2, item.torsion_modes) == (3, 3, 0)
    item = link(flexible='axis="z" modes_2="0"')
    assert (item.n_modes, item.n_modes_2) == (2, 0)


@pytest.mark.parametrize("attributes", ['modes_2="-1"', 'torsion_modes="-1"', 'modes_2="x"',
                                        'torsion_modes="99"'])
def test_bad_mode_counts_are_model_errors(attributes):
    with pytest.raises(ModelError):
        link(flexible=f'axis="z" {attributes}')


def test_geometric_stiffening_is_refused_in_version_2():
    with pytest.raises(ModelError):
        link(flexible='axis="z" geometric_stiffening="true"')
    assert link(flexible='axis="z" geometric_stiffening="false"').geometric_stiffening is False


def test_torsion_modes_need_the_torsional_rigidity_and_the_polar_inertia():
    with pytest.raises(ModelError):
        link(flexible='axis="z" torsion_modes="1"')
    given = (f'<section flexural_rigidity="300" mass_per_length="{RHO_A}" '
             'torsional_rigidity="200" polar_inertia_per_length="1e-5"/>')
    item = link(flexible='axis="z" torsion_modes="1"', section=given)
    assert (item.torsion_modes, item.torsional_rigidity, item.polar_inertia_per_length) == (
        1, 200.0, 1e-5)
    assert item.flexural_rigidity_2 == item.flexural_rigidity == 300.0


# ---------------------------------------------------------------------------------------------
# Sections
# ---------------------------------------------------------------------------------------------


def annulus_integral(function, outer: float, inner: float) -> float:
    """The integral of function(y, z) over the annulus, by adaptive quadrature in polar form."""
    value, _ = integrate.dblquad(
        lambda theta, r: function(r * math.cos(theta), r * math.sin(theta)) * r,
        inner / 2, outer / 2, 0.0, 2.0 * math.pi, epsabs=0.0, epsrel=1e-12)
    return value


def test_the_tube_section_is_the_annulus_integrals():
    e, g, rho, outer, inner = 1.04e11, 2.69e10, 1600.0, 0.040, 0.036
    section = tube_section(outer, inner, e, rho, g)
    area = annulus_integral(lambda y, z: 1.0, outer, inner)
    second_y = annulus_integral(lambda y, z: y * y, outer, inner)
    second_z = annulus_integral(lambda y, z: z * z, outer, inner)
    polar = annulus_integral(lambda y, z: y * y + z * z, outer, inner)
    assert section.mass_per_length == pytest.approx(rho * area, rel=1e-11)
    assert section.flexural_rigidity == pytest.approx(e * second_y, rel=1e-11)
    assert section.flexural_rigidity_2 == pytest.approx(e * second_z, rel=1e-11)
    assert section.torsional_rigidity == pytest.approx(g * polar, rel=1e-11)
    assert section.polar_inertia_per_length == pytest.approx(rho * polar, rel=1e-11)


def test_the_design_notes_aluminium_tool_tube():
    """docs/design/spatial_links.md 2.3: the Al 6061-T6 20/16 mm tube, to its printed digits."""
    section = tube_section(0.020, 0.016, 68.9e9, 2700.0, 26.0e9)
    assert section.flexural_rigidity == pytest.approx(319.49, abs=0.005)
    assert section.torsional_rigidity == pytest.approx(241.12, abs=0.005)
    assert section.mass_per_length == pytest.approx(0.30536, abs=5e-6)
    assert section.polar_inertia_per_length == pytest.approx(2.5040e-5, abs=5e-10)


@pytest.mark.parametrize(("aspect", "beta"), [(1.0, 0.141), (1.5, 0.196), (2.0, 0.229),
                                              (2.5, 0.249), (3.0, 0.263), (4.0, 0.281),
                                              (5.0, 0.291), (10.0, 0.312)])
def test_the_rectangle_torsion_coefficient_is_roarks_table(aspect, beta):
    assert rectangle_torsion_coefficient(aspect) == pytest.approx(beta, abs=6e-4)


def test_the_rectangle_torsion_coefficient_tends_to_the_thin_strip():
    # the thin strip: beta = 1/3 - 0.21 / r (Roark's asymptote, 64 zeta(5) (31/32) / pi^5)
    for aspect in (50.0, 200.0):
        assert rectangle_torsion_coefficient(aspect) == pytest.approx(1 / 3 - 0.2101 / aspect,
                                                                      abs=2e-6)


def test_the_rectangle_section_and_the_old_form_without_shape():
    e, g, rho, width, thickness = 7.1e10, 2.7e10, 2710.0, 0.02, 0.005
    section = rectangle_section(width, thickness, e, rho, g)
    assert section.flexural_rigidity == pytest.approx(e * width * thickness**3 / 12, rel=1e-15)
    assert section.flexural_rigidity_2 == pytest.approx(e * thickness * width**3 / 12,
                                                        rel=1e-15)
    assert section.mass_per_length == pytest.approx(rho * width * thickness, rel=1e-15)
    assert section.torsional_rigidity == pytest.approx(
        g * rectangle_torsion_coefficient(4.0) * width * thickness**3, rel=1e-15)
    assert section.polar_inertia_per_length == pytest.approx(
        rho * width * thickness * (width**2 + thickness**2) / 12, rel=1e-15)
    swapped = rectangle_section(thickness, width, e, rho, g)
    assert swapped.torsional_rigidity == pytest.approx(section.torsional_rigidity, rel=1e-15)
    assert rectangle_section(width, thickness, e, rho).torsional_rigidity is None
    sizes = (f'width="{width}" thickness="{thickness}" youngs_modulus="{e}" '
             f'density="{rho}"')
    mass = rho * width * thickness * LENGTH
    old = link(flexible='axis="z"', mass=mass, section=f"<section {sizes}/>")
    shaped = link(flexible='axis="z"', mass=mass,
                  section=f'<section shape="rectangle" {sizes} shear_modulus="{g}"/>')
    assert old.flexural_rigidity == shaped.flexural_rigidity == section.flexural_rigidity
    assert old.flexural_rigidity_2 == shaped.flexural_rigidity_2
    assert (old.torsional_rigidity, shaped.torsional_rigidity) == (
        None, section.torsional_rigidity)


def test_the_tube_form_in_the_file():
    tube = ('<section shape="tube" outer_diameter="0.02" inner_diameter="0.016" '
            'youngs_modulus="68.9e9" shear_modulus="26e9" density="2700"/>')
    item = link(flexible='axis="z" torsion_modes="1"', section=tube)
    expected = tube_section(0.02, 0.016, 68.9e9, 2700.0, 26e9)
    assert (item.flexural_rigidity, item.flexural_rigidity_2, item.mass_per_length,
            item.torsional_rigidity, item.polar_inertia_per_length) == tuple(expected)


@pytest.mark.parametrize("section", [
    '<section shape="tube" outer_diameter="0.02" inner_diameter="0.02" youngs_modulus="1e9" '
    'density="2700"/>',
    '<section shape="tube" outer_diameter="0.02" inner_diameter="-0.01" youngs_modulus="1e9" '
    'density="2700"/>',
    '<section shape="tube" outer_diameter="0.02" inner_diameter="0.01" youngs_modulus="1e9"/>',
    '<section shape="tube" outer_diameter="0.02" inner_diameter="0.01" youngs_modulus="1e9" '
    'density="2700" width="0.01"/>',
    '<section shape="disc" outer_diameter="0.02"/>',
    '<section flexural_rigidity="300" mass_per_length="0.3" density="2700"/>',
    '<section flexural_rigidity="300" mass_per_length="0.3" torsional_rigidity="-1"/>',
    '<section shape="rectangle" width="0.02" thickness="0" youngs_modulus="1e9" '
    'density="2700"/>',
])
def test_a_bad_or_mixed_section_is_a_model_error(section):
    with pytest.raises(ModelError):
        link(flexible='axis="z"', mass=100.0, section=section)


def test_the_ur5_file_gives_the_design_notes_tube_within_their_rounding():
    """The overlay states the laminate's EI and GJ as docs/design/spatial_links.md 2.2 prints
    them; the material form of the same tube agrees within 0.1 %."""
    root = etree.parse(str(MODELS / "ur5_flexible_forearm.urdf")).getroot()
    section = root.find("pinflex/flexible_link/section")
    tube = tube_section(0.040, 0.036, 1.04e11, 1600.0, 2.69e10)
    for key, value in zip(("flexural_rigidity", "flexural_rigidity_2", "mass_per_length",
                           "torsional_rigidity", "polar_inertia_per_length"), tube):
        assert float(section.get(key)) == pytest.approx(value, rel=1e-3)


# ---------------------------------------------------------------------------------------------
# The whole-link inertial, the rigid remainder's share, the payload
# ---------------------------------------------------------------------------------------------


def test_the_version_2_inertial_must_hold_at_least_the_beams_mass():
    beam_mass = RHO_A * LENGTH
    assert link(flexible='axis="z"', mass=beam_mass).link == "beam"
    assert link(flexible='axis="z"', mass=beam_mass * (1 - 1e-10)).link == "beam"
    with pytest.raises(ModelError) as error:
        link(flexible='axis="z"', mass=beam_mass * (1 - 1e-8))
    assert "beam" in str(error.value)


def test_tip_fraction_defaults_to_0_and_must_lie_in_0_1():
    assert link(flexible='axis="z"').tip_fraction == 0.0
    extra = '<rigid_remainder tip_fraction="0.25"/>'
    assert link(flexible='axis="z"', extra=extra).tip_fraction == 0.25
    for bad in ("-0.1", "1.5", "nan", "half"):
        with pytest.raises(ModelError):
            link(flexible='axis="z"', extra=f'<rigid_remainder tip_fraction="{bad}"/>')


def test_rigid_remainder_belongs_to_version_2():
    section = '<section flexural_rigidity="300" mass_per_length="4.0"/>'
    with pytest.raises(ModelError):
        link(version="1", section=section, extra='<rigid_remainder tip_fraction="0.5"/>')


def test_the_version_2_payload_sits_at_length_along_the_axis():
    extra = '<payload link="load"/>'
    item = link(flexible='axis="z"', extra=extra)
    assert (item.payload_link, item.payload_mass) == ("load", 0.4)
    for xyz, com in (("0.5 0 0", "0 0 0"), ("0 0 0.4", "0 0 0"), ("0.001 0 0.5", "0 0 0"),
                     ("0 0 0.5", "0 0 0.01")):
        with pytest.raises(ModelError):
            link(flexible='axis="z"', extra=extra, payload_xyz=xyz, payload_com=com)


# ---------------------------------------------------------------------------------------------
# The bundled overlays' descriptions (they need example-robot-data)
# ---------------------------------------------------------------------------------------------



def test_the_bundled_overlays_read_as_the_design_notes_say(robots):
    read = {}
    for name in ("ur5_flexible_forearm", "panda_flexible_tool"):
        path = MODELS / f"{name}.urdf"
        root, _ = resolve_overlay(etree.parse(str(path)).getroot(), path)
        read[name] = read_pinflex(root, str(path))
    forearm = read["ur5_flexible_forearm"].links[0]
    assert (forearm.link, forearm.length, forearm.axis, forearm.deflection) == (
        "forearm_link", 0.39225, (0.0, 0.0, 1.0), (1.0, 0.0, 0.0))
    assert (forearm.n_modes, forearm.n_modes_2, forearm.torsion_modes, forearm.damping_ratio,
            forearm.tip_fraction) == (2, 2, 1, 0.01, 0.5)
    assert read["ur5_flexible_forearm"].tip == ("tool0", (0.0, 0.0, 0.0))
    tool = read["panda_flexible_tool"].links[0]
    assert (tool.link, tool.length, tool.axis, tool.payload_link, tool.payload_mass) == (
        "tool", 0.8, (0.0, 0.0, 1.0), "tool_payload", 0.5)
    assert (tool.n_modes, tool.n_modes_2, tool.torsion_modes) == (2, 2, 0)
    for plan in read.values():
        assert plan.gravity == (0.0, 0.0, -9.81)
