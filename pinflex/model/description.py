"""The arm description: parameter tables, the URDF written from them, and the ``<pinflex>`` element.

A pinflex arm is an ordinary URDF (read by Pinocchio for the rigid part) plus one extension
element, ``<pinflex>``, a child of ``<robot>``, that names the flexible links (one
``<flexible_link>`` each, the chain's last link always among them) and carries their beam data.
URDF parsers ignore unknown elements, so the file stays valid for every other tool::

    <pinflex version="1">
      <flexible_link link="link3" length="0.8" modes="2" damping_ratio="0.0">
        <!-- optional attribute geometric_stiffening="true": the centrifugal stiffening -->
        <section youngs_modulus="7.1e10" density="2710" width="0.02" thickness="0.0025"/>
        <!-- or, for any section: <section flexural_rigidity="1.849" mass_per_length="0.1355"/> -->
        <payload link="payload"/>          <!-- optional: a body centred on the beam's tip -->
        <!-- optional: <tip_load mass="1.2" inertia="0.13"/>, the load the modes are computed
             for (kg, kg m^2 about the tip); by default what the link carries, stretched -->
      </flexible_link>
      <!-- a rigid last link: <tip link="link4" xyz="0.3 0 0"/>, the arm's tip in its frame -->
      <gravity xyz="0 0 -9.81"/>           <!-- optional, base frame, m/s^2; this is the default -->
    </pinflex>

Conventions the URDF must follow (checked on loading, see :mod:`pinflex.model.loading`):

- each flexible link is the child of a revolute joint; its frame has x along the beam; the
  chain's last link is flexible (the tip is its beam's end) or ``<tip>`` names it and its tip;
- its own ``<inertial>`` is the undeformed beam alone (mass rho*A*L at (L/2, 0, z)); hubs and the
  payload are separate links on fixed joints, so that the beam's line mass is not counted twice;
- what hangs from a flexible link (the next joint, the payload) sits at its root or its tip
  (L, 0, z); the payload link's centre of mass at its origin.

Version 2, ``<pinflex version="2">``, describes spatial links (real robots' URDFs; an overlay's
``<base>`` and ``<remove>`` are :mod:`pinflex.model.overlay`'s)::

    <flexible_link link="forearm_link" length="0.39225" axis="z" deflection="x" modes="2"
                   modes_2="2" torsion_modes="1" damping_ratio="0.01">
      <section flexural_rigidity="4493.5" flexural_rigidity_2="4493.5" mass_per_length="0.382018"
               torsional_rigidity="2323.3" polar_inertia_per_length="1.3829e-4"/>
      <!-- or <section shape="tube" outer_diameter= inner_diameter= youngs_modulus=
           shear_modulus= density=/>, or shape="rectangle" width= thickness= (along e1)
           youngs_modulus= density= [shear_modulus=]: pinflex.model.sections -->
      <rigid_remainder tip_fraction="0.5"/>   <!-- optional, default 0 -->
    </flexible_link>

- ``axis`` (default x) is the beam's direction in the link frame, ``deflection`` e1 the plane-1
  deflection's, each one of x, y, z, -x, -y, -z; e1 defaults to the next axis in the cycle
  x -> y -> z -> x (so (axis, e1, e2) is (x, y, z), (y, z, x) or (z, x, y)), e2 = axis x e1;
- ``modes`` (>= 1) are plane 1's, ``modes_2`` (default ``modes``) plane 2's, ``torsion_modes``
  (default 0) need GJ and rho I_p; ``flexural_rigidity_2`` defaults to ``flexural_rigidity``;
  shear_modulus absent: no GJ; geometric stiffening is not available in version 2;
- the link's ``<inertial>`` is the WHOLE link (its mass at least the beam's rho A L): the loader
  splits it into the beam's line and a rigid remainder (:mod:`pinflex.model.remainder`);
- a ``<payload>`` is mounted at L along ``axis``, its centre of mass at its origin.

The bundled arms are written by :func:`write_urdf` from TOML parameter tables (``models/*.toml``);
see :class:`ArmParameters` for the table's keys; the overlays on real robots
(``models/ur5_flexible_forearm.urdf``, ``models/panda_flexible_tool.urdf``) are hand-written.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from numbers import Real
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np
from lxml import etree

from ..errors import ModelError, PinflexError
from .beam import MAX_MODES, EulerBernoulliBeam, modes_beyond_precision
from .sections import Section, rectangle_section, tube_section

if TYPE_CHECKING:
    import yourdfpy

__all__ = [
    "DEFAULT_GRAVITY",
    "ArmParameters",
    "FlexibleLinkDescription",
    "LinkParameters",
    "PinflexDescription",
    "read_pinflex",
    "write_urdf",
]

DEFAULT_GRAVITY = (0.0, 0.0, -9.81)

# ---------------------------------------------------------------------------------------------
# Parameter tables
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class LinkParameters:
    """One link: a uniform rectangular bar along its frame's x axis, and the hub at its joint.

    ``thickness`` is the in-plane size (the bending direction of a flexible link), ``width``
    the out-of-plane one; SI units. The bar's inertia about its centre is the box inertia,
    so I_zz = m (L^2 + t^2) / 12 (docs/model.md, section 1.4).
    """

    length: float
    width: float
    thickness: float
    density: float
    hub_mass: float
    hub_inertia: float
    #: rho A (kg/m) when given directly; otherwise density * width * thickness
    mass_per_length: float | None = None
    #: a flexible link (its beam data: the arm's [flexible] defaults unless given here)
    flexible: bool = False
    youngs_modulus: float | None = None
    flexural_rigidity: float | None = None
    modes: int | None = None
    damping_ratio: float | None = None

    @property
    def mass(self) -> float:
        if self.mass_per_length is not None:
            return self.mass_per_length * self.length
        return self.density * self.length * self.width * self.thickness

    def bar_inertia(self) -> np.ndarray:
        """3x3 inertia about the bar's centre in the link frame (x along, y in plane, z out)."""
        m, lx, ly, lz = self.mass, self.length, self.thickness, self.width
        return np.diag([m * (ly**2 + lz**2), m * (lx**2 + lz**2), m * (lx**2 + ly**2)]) / 12.0


@dataclass(frozen=True)
class ArmParameters:
    """A planar arm of N links about +z, any of them flexible beams (by default the last).

    TOML keys (all SI; unknown keys are refused)::

        name = "paper_arm"
        gravity = [0.0, 0.0, -9.81]      # optional; along the joint axes = a horizontal arm
        [hub]                            # default motor of every joint
        mass = 0.2                       # kg, at the joint
        inertia = 0.02                   # kg m^2 about the joint axis
        [[link]]                         # one table per link, base to tip
        length = 0.3
        width = 0.01                     # out of plane
        thickness = 0.015                # in plane
        density = 2710.0                 # or mass_per_length (kg/m) instead
        # hub_mass, hub_inertia          # optional per-link override of [hub]
        # flexible = true                # a flexible link (the last one is, unless some say so)
        # youngs_modulus or flexural_rigidity (N m^2), modes, damping_ratio: per-link overrides
        [flexible]                       # the flexible links' defaults
        youngs_modulus = 71e9            # or flexural_rigidity
        modes = 2
        damping_ratio = 0.0
        [payload]
        mass = 0.25                      # at the last link's tip
        inertia = 0.0                    # optional, kg m^2 about the tip's z axis
        [limits]                         # optional, written as URDF <limit effort velocity>
        effort = 0.06                    # N m
        velocity = 0.5                   # rad/s
        # lower = -3.14, upper = 3.14    # rad, both or neither: <limit lower upper> (+-2 pi)

    Without ``[limits]`` the joints are written as URDF ``continuous`` joints (a ``revolute`` one
    must state both limits); one of effort and velocity left out is written as 0, which pinflex
    reads as "no limit"; the position range is +-2 pi unless ``lower`` and ``upper`` say.
    """

    name: str
    links: tuple[LinkParameters, ...]
    youngs_modulus: float | None = None
    modes: int = 2
    damping_ratio: float = 0.0
    payload_mass: float = 0.0
    gravity: tuple[float, float, float] = DEFAULT_GRAVITY
    effort_limit: float | None = None
    velocity_limit: float | None = None
    link_names: tuple[str, ...] = field(default=())
    flexural_rigidity: float | None = None
    payload_inertia: float = 0.0
    position_lower: float | None = None
    position_upper: float | None = None

    def __post_init__(self) -> None:
        if len(self.links) < 1:
            raise ModelError("an arm needs at least one link")
        for i, link in enumerate(self.links, start=1):
            for key in ("length", "width", "thickness", "density"):
                _positive(f"link {i} {key}", getattr(link, key))
            for key in ("hub_mass", "hub_inertia"):
                _non_negative(f"link {i} {key}", getattr(link, key))
            for key in ("mass_per_length", "youngs_modulus", "flexural_rigidity"):
                if getattr(link, key) is not None:
                    _positive(f"link {i} {key}", getattr(link, key))
        _non_negative("payload mass", self.payload_mass)
        _non_negative("payload inertia", self.payload_inertia)
        for key in ("effort_limit", "velocity_limit"):
            if getattr(self, key) is not None:
                _positive(f"limits {key}", getattr(self, key))
        bounds = (self.position_lower, self.position_upper)
        if (bounds[0] is None) != (bounds[1] is None):
            raise ModelError("limits lower and upper go together (rad): give both or neither")
        if bounds[0] is not None and not (_is_finite_number(bounds[0])
                                          and _is_finite_number(bounds[1])
                                          and bounds[0] < bounds[1]):
            raise ModelError(f"limits lower must be below upper (rad), got {bounds}")
        if not (isinstance(self.gravity, tuple | list) and len(self.gravity) == 3
                and all(map(_is_finite_number, self.gravity))):
            raise ModelError(f"gravity must be 3 finite numbers (m/s^2), got {self.gravity!r}")
        if not self.link_names:
            object.__setattr__(self, "link_names",
                               tuple(f"link{i}" for i in range(1, len(self.links) + 1)))
        # The beams validate modes and damping with the same messages the URDF loader gives.
        for i in self.flexible_indices:
            self.link_beam(i)

    @property
    def flexible_indices(self) -> tuple[int, ...]:
        """The flexible links (0-based): those marked so, or the last one."""
        marked = tuple(i for i, link in enumerate(self.links) if link.flexible)
        return marked or (len(self.links) - 1,)

    @property
    def flexible_link(self) -> LinkParameters:
        return self.links[-1]

    def section(self, i: int) -> tuple[float, float]:
        """(EI N m^2, rho A kg/m) of flexible link i (0-based)."""
        link = self.links[i]
        rigidity = link.flexural_rigidity
        if rigidity is None:
            modulus = link.youngs_modulus or self.youngs_modulus
            if modulus is None and self.flexural_rigidity is not None:
                rigidity = self.flexural_rigidity
            elif modulus is None:
                raise ModelError(f"flexible link {i + 1} has neither youngs_modulus nor "
                                 "flexural_rigidity (per link or in [flexible])")
            else:
                _positive("flexible youngs_modulus", modulus)
                rigidity = modulus * link.width * link.thickness**3 / 12.0
        return rigidity, link.mass / link.length

    def link_beam(self, i: int, tip_mass: float = 0.0, tip_inertia: float = 0.0
                  ) -> EulerBernoulliBeam:
        """Flexible link i's beam (0-based) with the given tip load."""
        link = self.links[i]
        rigidity, mass_per_length = self.section(i)
        return EulerBernoulliBeam(
            link.length, rigidity, mass_per_length, tip_mass=tip_mass, tip_inertia=tip_inertia,
            n_modes=self.modes if link.modes is None else link.modes,
            damping_ratio=self.damping_ratio if link.damping_ratio is None else link.damping_ratio)

    def beam(self) -> EulerBernoulliBeam:
        """The last link's beam, the payload at its tip."""
        return self.link_beam(len(self.links) - 1, self.payload_mass, self.payload_inertia)

    @classmethod
    def from_toml(cls, path: str | Path) -> ArmParameters:
        """Read a parameter table; every problem is a :class:`ModelError` naming the key."""
        path = Path(path)
        if not path.is_file():
            raise ModelError(f"parameter file not found: {path}")
        try:
            table = tomllib.loads(path.read_text(encoding="utf-8"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise ModelError(f"malformed TOML in {path}: {exc}") from None
        return cls.from_dict(table, source=str(path))

    @classmethod
    def from_dict(cls, table: dict, source: str = "parameter table") -> ArmParameters:
        _known_keys(table, {"name", "gravity", "hub", "link", "flexible", "payload", "limits"},
                    source)
        hub = table.get("hub", {})
        _known_keys(hub, {"mass", "inertia"}, f"{source} [hub]")
        defaults = (_number(hub, "mass", f"{source} [hub]", 0.0),
                    _number(hub, "inertia", f"{source} [hub]", 0.0))
        links_table = table.get("link")
        if not isinstance(links_table, list) or not links_table:
            raise ModelError(f"{source}: no [[link]] tables")
        links = tuple(_link_from_dict(entry, f"{source} [[link]] {i}", defaults)
                      for i, entry in enumerate(links_table, start=1))
        flexible = table.get("flexible")
        if not isinstance(flexible, dict):
            raise ModelError(f"{source}: no [flexible] table (youngs_modulus, modes, damping_ratio)")
        where = f"{source} [flexible]"
        _known_keys(flexible, {"youngs_modulus", "flexural_rigidity", "modes", "damping_ratio"},
                    where)
        payload = table.get("payload", {})
        _known_keys(payload, {"mass", "inertia"}, f"{source} [payload]")
        limits = table.get("limits", {})
        _known_keys(limits, {"effort", "velocity", "lower", "upper"}, f"{source} [limits]")
        limit_values = {}
        for key in ("effort", "velocity"):
            if key in limits:
                limit_values[key] = _number(limits, key, f"{source} [limits]")
                _positive(f"{source} [limits] {key}", limit_values[key])
        gravity = table.get("gravity", DEFAULT_GRAVITY)
        if not (isinstance(gravity, list | tuple) and len(gravity) == 3
                and all(isinstance(g, int | float) and not isinstance(g, bool)
                        and math.isfinite(g) for g in gravity)):
            raise ModelError(f"{source}: gravity must be a list of 3 finite numbers, "
                             f"got {gravity!r}")
        return cls(
            name=str(table.get("name", "arm")),
            links=links,
            youngs_modulus=_optional_number(flexible, "youngs_modulus", where),
            flexural_rigidity=_optional_number(flexible, "flexural_rigidity", where),
            modes=_integer(flexible, "modes", where, 2),
            damping_ratio=_number(flexible, "damping_ratio", where, 0.0),
            payload_mass=_number(payload, "mass", f"{source} [payload]", 0.0),
            payload_inertia=_number(payload, "inertia", f"{source} [payload]", 0.0),
            gravity=tuple(float(g) for g in gravity),
            effort_limit=limit_values.get("effort"),
            velocity_limit=limit_values.get("velocity"),
            position_lower=_optional_number(limits, "lower", f"{source} [limits]"),
            position_upper=_optional_number(limits, "upper", f"{source} [limits]"),
        )


_LINK_KEYS = {"length", "width", "thickness", "density", "hub_mass", "hub_inertia",
              "mass_per_length", "flexible", "youngs_modulus", "flexural_rigidity", "modes",
              "damping_ratio"}


def _link_from_dict(entry: dict, where: str, hub: tuple[float, float]) -> LinkParameters:
    """One [[link]] table; ``hub`` the [hub] defaults (mass, inertia)."""
    _known_keys(entry, _LINK_KEYS, where)
    flexible = entry.get("flexible", False)
    if not isinstance(flexible, bool):
        raise ModelError(f"{where}: 'flexible' must be true or false, got {flexible!r}")
    return LinkParameters(
        length=_number(entry, "length", where),
        width=_number(entry, "width", where),
        thickness=_number(entry, "thickness", where),
        density=_number(entry, "density", where, 1.0 if "mass_per_length" in entry else None),
        hub_mass=_number(entry, "hub_mass", where, hub[0]),
        hub_inertia=_number(entry, "hub_inertia", where, hub[1]),
        mass_per_length=_optional_number(entry, "mass_per_length", where),
        flexible=flexible,
        youngs_modulus=_optional_number(entry, "youngs_modulus", where),
        flexural_rigidity=_optional_number(entry, "flexural_rigidity", where),
        modes=_integer(entry, "modes", where, None),
        damping_ratio=_optional_number(entry, "damping_ratio", where),
    )


def _optional_number(table: dict, key: str, where: str) -> float | None:
    return _number(table, key, where) if key in table else None


def _integer(table: dict, key: str, where: str, default: int | None) -> int | None:
    value = table.get(key, default)
    if value is not None and (not isinstance(value, int) or isinstance(value, bool)):
        raise ModelError(f"{where}: {key} must be an integer, got {value!r}")
    return value


# ---------------------------------------------------------------------------------------------
# Writing the URDF (yourdfpy) with its <pinflex> element
# ---------------------------------------------------------------------------------------------

_LINK_COLOUR = (0.55, 0.60, 0.68, 1.0)
_FLEX_COLOUR = (0.85, 0.45, 0.15, 1.0)
_HUB_COLOUR = (0.15, 0.15, 0.18, 1.0)
_PAYLOAD_COLOUR = (0.80, 0.10, 0.10, 1.0)


def _origin(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    transform = np.eye(4)
    transform[:3, 3] = (x, y, z)
    return transform


def _yourdfpy() -> ModuleType:
    """yourdfpy, which only writing a URDF needs: an extra (``pip install "pinflex[urdf]"``),
    as it pulls trimesh[easy] (embreex, networkx, shapely, manifold3d, ...: 27 packages, about
    95 MB) that loading an arm, solving and drawing never use."""
    try:
        import yourdfpy
    except ImportError:
        raise PinflexError('writing a URDF needs yourdfpy: pip install "pinflex[urdf]"') from None
    return yourdfpy


def _material(name: str, rgba: tuple[float, ...]) -> yourdfpy.Material:
    yourdfpy = _yourdfpy()
    return yourdfpy.Material(name=name, color=yourdfpy.Color(rgba=np.array(rgba)))


def _joint_limit(params: ArmParameters) -> yourdfpy.Limit | None:
    """Every joint's ``<limit>``: URDF's revolute joints must state effort and velocity limits;
    an arm without any limit gets continuous joints (none at all), which pinflex reads as
    revolute ones. The position range is +-2 pi unless the table gives one."""
    if all(value is None for value in (params.effort_limit, params.velocity_limit,
                                       params.position_lower)):
        return None
    lower, upper = ((-2.0 * math.pi, 2.0 * math.pi) if params.position_lower is None
                    else (params.position_lower, params.position_upper))
    return _yourdfpy().Limit(effort=params.effort_limit or 0.0,
                             velocity=params.velocity_limit or 0.0, lower=lower, upper=upper)


def build_urdf(params: ArmParameters) -> yourdfpy.URDF:
    """The arm as a yourdfpy URDF (without the ``<pinflex>`` element, which yourdfpy cannot hold)."""
    yourdfpy = _yourdfpy()
    links = [yourdfpy.Link(name="base_link", visuals=[yourdfpy.Visual(
        name="base", origin=_origin(z=-0.03),
        geometry=yourdfpy.Geometry(cylinder=yourdfpy.Cylinder(radius=0.05, length=0.02)),
        material=_material("hub", _HUB_COLOUR))])]
    joints = []
    parent, offset = "base_link", 0.0
    limit = _joint_limit(params)
    joint_type = "continuous" if limit is None else "revolute"
    for i, (link, name) in enumerate(zip(params.links, params.link_names), start=1):
        flexible = i - 1 in params.flexible_indices
        joints.append(yourdfpy.Joint(
            name=f"joint{i}", type=joint_type, parent=parent, child=name,
            origin=_origin(offset), axis=np.array([0.0, 0.0, 1.0]), limit=limit))
        links.append(yourdfpy.Link(
            name=name,
            inertial=yourdfpy.Inertial(origin=_origin(link.length / 2.0), mass=link.mass,
                                       inertia=link.bar_inertia()),
            visuals=[yourdfpy.Visual(
                name=f"{name}_bar", origin=_origin(link.length / 2.0),
                geometry=yourdfpy.Geometry(box=yourdfpy.Box(
                    size=np.array([link.length, link.thickness, link.width]))),
                material=_material("flexible" if flexible else "link",
                                   _FLEX_COLOUR if flexible else _LINK_COLOUR))]))
        # The hub is a separate body on a fixed joint: Pinocchio merges it into link i, and
        # the flexible link's own inertial stays the beam alone.
        hub_radius = max(0.02, 1.5 * link.width)
        links.append(yourdfpy.Link(
            name=f"hub{i}",
            inertial=yourdfpy.Inertial(origin=_origin(), mass=link.hub_mass, inertia=np.diag(
                [link.hub_inertia / 2.0, link.hub_inertia / 2.0, link.hub_inertia])),
            visuals=[yourdfpy.Visual(
                name=f"hub{i}_motor", origin=_origin(),
                geometry=yourdfpy.Geometry(cylinder=yourdfpy.Cylinder(
                    radius=hub_radius, length=max(0.03, 2.0 * link.width))),
                material=_material("hub", _HUB_COLOUR))]))
        joints.append(yourdfpy.Joint(name=f"hub{i}_mount", type="fixed", parent=name,
                                     child=f"hub{i}", origin=_origin()))
        parent, offset = name, link.length
    links.append(yourdfpy.Link(
        name="payload",
        inertial=yourdfpy.Inertial(origin=_origin(), mass=params.payload_mass,
                                   inertia=np.diag([0.5, 0.5, 1.0]) * params.payload_inertia),
        visuals=[yourdfpy.Visual(
            name="payload_mass", origin=_origin(),
            geometry=yourdfpy.Geometry(sphere=yourdfpy.Sphere(radius=0.025)),
            material=_material("payload", _PAYLOAD_COLOUR))]))
    joints.append(yourdfpy.Joint(name="payload_mount", type="fixed", parent=parent,
                                 child="payload", origin=_origin(offset)))
    robot = yourdfpy.Robot(name=params.name, links=links, joints=joints)
    return yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)


def pinflex_element(params: ArmParameters) -> etree._Element:
    """The ``<pinflex>`` extension element for ``params``: one ``<flexible_link>`` per flexible
    link, its section as (E, density, width, thickness) or, where the table gives EI or rho A
    directly, as (EI, rho A)."""
    root = etree.Element("pinflex", version="1")
    last = len(params.links) - 1
    for i in params.flexible_indices:
        link, beam = params.links[i], params.link_beam(i)
        flexible = etree.SubElement(root, "flexible_link", link=params.link_names[i],
                                    length=repr(link.length), modes=str(beam.n_modes),
                                    damping_ratio=repr(beam.damping_ratio))
        modulus = link.youngs_modulus or params.youngs_modulus
        if link.flexural_rigidity is None and link.mass_per_length is None and modulus:
            etree.SubElement(flexible, "section", youngs_modulus=repr(modulus),
                             density=repr(link.density), width=repr(link.width),
                             thickness=repr(link.thickness))
        else:
            etree.SubElement(flexible, "section", flexural_rigidity=repr(beam.flexural_rigidity),
                             mass_per_length=repr(beam.mass_per_length))
        if i == last:
            etree.SubElement(flexible, "payload", link="payload")
    etree.SubElement(root, "gravity", xyz=" ".join(repr(g) for g in params.gravity))
    if last not in params.flexible_indices:            # a rigid last link: its end is the tip
        etree.SubElement(root, "tip", link=params.link_names[last],
                         xyz=f"{params.links[last].length!r} 0.0 0.0")
    return root


def write_urdf(params: ArmParameters, path: str | Path) -> Path:
    """Write the arm's URDF, with its ``<pinflex>`` element, and check it with yourdfpy (the
    extra ``pinflex[urdf]``; a :class:`pinflex.PinflexError` says so when it is missing)."""
    yourdfpy = _yourdfpy()
    urdf = build_urdf(params)
    if not urdf.validate():
        raise ModelError(f"yourdfpy refuses the generated URDF: {urdf.errors}")
    tree = urdf.write_xml()
    root = tree.getroot()
    root.insert(0, etree.Comment(
        f" Generated by pinflex from the parameter table of '{params.name}'; edit the table, "
        "not this file. "))
    root.append(pinflex_element(params))
    etree.indent(tree, space="  ")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tree.write(str(path), xml_declaration=True, encoding="utf-8", pretty_print=True)
    check = yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False)
    if not check.validate():
        raise ModelError(f"yourdfpy refuses the written URDF {path}: {check.errors}")
    return path


# ---------------------------------------------------------------------------------------------
# Reading the <pinflex> element
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class FlexibleLinkDescription:
    """One ``<flexible_link>`` of the ``<pinflex>`` element, checked against the URDF's links.

    ``tip_load`` (mass kg, rotary inertia about the tip kg m^2): the load its modes are computed
    for, when the element gives one (``<tip_load mass= inertia=/>``); otherwise None, and the arm
    takes what the link carries in the stretched pose (docs/model.md, section 2).

    ``flexural_rigidity`` and ``n_modes`` are plane 1's (the deflection along ``deflection``,
    e1); a version-1 element is planar: axis x, e1 = y, no plane-2 or torsion data.
    """

    link: str
    length: float
    flexural_rigidity: float
    mass_per_length: float
    n_modes: int
    damping_ratio: float
    payload_link: str | None = None
    payload_mass: float = 0.0
    tip_load: tuple[float, float] | None = None
    geometric_stiffening: bool = False
    #: the ``<pinflex>`` version the element was read as: 1 (planar: the fields below keep
    #: their defaults) or 2 (spatial)
    version: int = 1
    #: the beam's direction, a unit vector of the link frame
    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    #: e1, the direction of the plane-1 deflection (a unit vector of the link frame, _|_ axis)
    deflection: tuple[float, float, float] = (0.0, 1.0, 0.0)
    #: EI_2 (N m^2), for the deflection along e2 = axis x e1; version 2 always gives it
    flexural_rigidity_2: float | None = None
    #: the modes of the deflection along e2
    n_modes_2: int = 0
    #: GJ (N m^2), None when the section gives none (rigid in torsion)
    torsional_rigidity: float | None = None
    #: rho I_p (kg m), the section's polar inertia per length; None when not given
    polar_inertia_per_length: float | None = None
    #: the torsion modes (0: rigid in torsion)
    torsion_modes: int = 0
    #: the share of the rigid remainder's mass carried at the beam's tip (version 2), in [0, 1]
    tip_fraction: float = 0.0

    def beam(self, n_modes: int | None = None, damping_ratio: float | None = None,
             tip_mass: float = 0.0, tip_inertia: float = 0.0,
             geometric_stiffening: bool | None = None) -> EulerBernoulliBeam:
        """The link's beam, its modes loaded by ``tip_load`` if given, else by (``tip_mass``,
        ``tip_inertia``); the arguments that are not None override the element's values."""
        if self.tip_load is not None:
            tip_mass, tip_inertia = self.tip_load
        return EulerBernoulliBeam(
            length=self.length, flexural_rigidity=self.flexural_rigidity,
            mass_per_length=self.mass_per_length, tip_mass=tip_mass, tip_inertia=tip_inertia,
            n_modes=self.n_modes if n_modes is None else n_modes,
            damping_ratio=self.damping_ratio if damping_ratio is None else damping_ratio,
            geometric_stiffening=(self.geometric_stiffening if geometric_stiffening is None
                                  else geometric_stiffening))


@dataclass(frozen=True)
class PinflexDescription:
    """The ``<pinflex>`` element: the flexible links in the file's order, gravity, and the tip
    of a rigid last link (``<tip link= xyz=/>``: the link and the point in its frame, m), None
    when the last link is flexible (its tip is the beam's end)."""

    links: tuple[FlexibleLinkDescription, ...]
    gravity: tuple[float, float, float]
    tip: tuple[str, tuple[float, float, float]] | None = None


def parse_urdf_file(path: str | Path) -> etree._ElementTree:
    """Parse a URDF file into an XML tree; a missing file or malformed XML is a ModelError."""
    path = Path(path)
    if not path.is_file():
        if path.exists():
            raise ModelError(f"URDF {path} is not a file"
                             f"{' (a folder)' if path.is_dir() else ''}")
        raise ModelError(f"URDF file not found: {path}")
    try:
        tree = etree.parse(str(path), etree.XMLParser(remove_comments=True))
    except (etree.XMLSyntaxError, OSError) as exc:
        # lxml reports bytes that are not in the declared encoding as an OSError
        raise ModelError(f"malformed XML in {path}: {exc}") from None
    if tree.getroot().tag != "robot":
        raise ModelError(f"{path}: the root element is <{tree.getroot().tag}>, not <robot>")
    return tree


def read_pinflex(root: etree._Element, source: str = "URDF") -> PinflexDescription:
    """Read and check the ``<pinflex>`` element of a parsed URDF ``<robot>``: its version ("1",
    "2" or absent, which is "1"), one or more ``<flexible_link>`` elements, each naming a
    different link, and an optional gravity. An overlay's ``<base>`` must have been resolved
    first (:func:`pinflex.model.overlay.resolve_overlay`)."""
    extension = root.find("pinflex")
    if extension is None:
        raise ModelError(f"{source} has no <pinflex> element, so no link is marked flexible "
                         "(see pinflex.model.description for its format)")
    version = _pinflex_version(extension, source)
    elements = extension.findall("flexible_link")
    if not elements:
        raise ModelError(f"{source}: <pinflex> has no <flexible_link> element")
    links = tuple(_read_flexible_link(root, element, source, version) for element in elements)
    names = [link.link for link in links]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ModelError(f"{source}: <pinflex> names link(s) {', '.join(twice)} flexible twice")
    gravity = DEFAULT_GRAVITY
    gravity_element = extension.find("gravity")
    if gravity_element is not None:
        gravity = _vector_attribute(gravity_element, "xyz", f"{source} <pinflex> <gravity>", 3)
    tip = None
    tip_element = extension.find("tip")
    if tip_element is not None:
        where = f"{source} <pinflex> <tip>"
        tip = (_attribute(tip_element, "link", where),
               _vector_attribute(tip_element, "xyz", where, 3))
        if tip[0] not in {link.get("name") for link in root.findall("link")}:
            raise ModelError(f"{where}: link '{tip[0]}' is not a link of the URDF")
    return PinflexDescription(links, gravity, tip)


def _pinflex_version(extension: etree._Element, source: str) -> int:
    """The ``version`` attribute of ``<pinflex>``: 1 (also when absent) or 2; an overlay's
    ``<base>``/``<remove>`` left unresolved is refused."""
    raw = extension.get("version")
    if raw not in (None, "1", "2"):
        raise ModelError(f"{source}: <pinflex version={raw!r}>: the versions are \"1\" (planar "
                         "links) and \"2\" (spatial links)")
    for tag in ("base", "remove"):
        if extension.find(tag) is not None:
            raise ModelError(f"{source}: <pinflex> has a <{tag}>, an overlay's, not resolved: "
                             "load the file with FlexibleArm.from_urdf (or resolve_overlay)")
    return 2 if raw == "2" else 1


def _read_flexible_link(root: etree._Element, flexible: etree._Element,
                        source: str, version: int = 1) -> FlexibleLinkDescription:
    where = f"{source} <flexible_link>"
    name = _attribute(flexible, "link", where)
    where = f"{source} <flexible_link link={name!r}>"
    links = {link.get("name"): link for link in root.findall("link")}
    if name not in links:
        raise ModelError(f"{source}: flexible link '{name}' is not a link of the URDF "
                         f"(links: {', '.join(sorted(k for k in links if k))})")
    length = _float_attribute(flexible, "length", where)
    _positive(f"{where} length", length)
    n_modes = _mode_count(flexible, "modes", where, default=2, minimum=1)
    damping_ratio = _float_attribute(flexible, "damping_ratio", where, default=0.0)
    if damping_ratio < 0.0:
        raise ModelError(f"{where}: damping_ratio must be >= 0, got {damping_ratio:g}")
    if version == 2:
        return _read_spatial_link(root, links, flexible, source,
                                  FlexibleLinkDescription(name, length, 0.0, 0.0, n_modes,
                                                          damping_ratio, version=2))
    _refuse_version_2_data(flexible, where)
    flexural_rigidity, mass_per_length = _read_section(flexible, where)
    stiffening = flexible.get("geometric_stiffening", "false")
    if stiffening not in ("true", "false"):
        raise ModelError(f"{where}: geometric_stiffening must be 'true' or 'false', got "
                         f"{stiffening!r}")
    _check_beam_inertial(links[name], name, length, mass_per_length, source)

    payload_link, payload_mass = _read_payload(root, links, flexible, name, length, source)
    return FlexibleLinkDescription(
        link=name, length=length, flexural_rigidity=flexural_rigidity,
        mass_per_length=mass_per_length, n_modes=n_modes, damping_ratio=damping_ratio,
        payload_link=payload_link, payload_mass=payload_mass,
        tip_load=_read_tip_load(flexible, where), geometric_stiffening=stiffening == "true")


def _mode_count(flexible: etree._Element, key: str, where: str, default: int,
                minimum: int) -> int:
    """An integer attribute counting modes: ``minimum`` to MAX_MODES."""
    value = _int_attribute(flexible, key, where, default=default)
    if value < minimum:
        raise ModelError(f"{where}: {key} must be an integer >= {minimum}, got {value}")
    if value > MAX_MODES:
        raise ModelError(f"{where}: {key}: {modes_beyond_precision(value)}")
    return value


def _read_payload(root: etree._Element, links: dict, flexible: etree._Element, name: str,
                  length: float, source: str,
                  axis: tuple[float, float, float] | None = None) -> tuple[str | None, float]:
    """(payload link or None, its mass kg) of ``<payload link=.../>``, checked."""
    payload = flexible.find("payload")
    if payload is None:
        return None, 0.0
    where = f"{source} <flexible_link link={name!r}> <payload>"
    payload_link = _attribute(payload, "link", where)
    return payload_link, _check_payload(root, links, name, payload_link, length, source, axis)


def _read_tip_load(flexible: etree._Element, where: str) -> tuple[float, float] | None:
    """(mass kg, inertia kg m^2) of ``<tip_load>``, or None."""
    load = flexible.find("tip_load")
    if load is None:
        return None
    tip_load = tuple(_float_attribute(load, key, f"{where} <tip_load>")
                     for key in ("mass", "inertia"))
    for key, value in zip(("mass", "inertia"), tip_load):
        _non_negative(f"{where} <tip_load> {key}", value)
    return tip_load


def _read_section(flexible: etree._Element, where: str) -> tuple[float, float]:
    """(EI N m^2, rho A kg/m) from ``<section>``: given so, or from E, density and the sizes."""
    section = flexible.find("section")
    if section is None:
        raise ModelError(f"{where} has no <section> element")
    if section.get("flexural_rigidity") is not None:
        flexural_rigidity = _float_attribute(section, "flexural_rigidity", f"{where} <section>")
        mass_per_length = _float_attribute(section, "mass_per_length", f"{where} <section>")
    else:
        values = {key: _float_attribute(section, key, f"{where} <section>")
                  for key in ("youngs_modulus", "density", "width", "thickness")}
        for key, value in values.items():
            _positive(f"{where} <section> {key}", value)
        flexural_rigidity = values["youngs_modulus"] * values["width"] * values["thickness"] ** 3 / 12
        mass_per_length = values["density"] * values["width"] * values["thickness"]
    _positive(f"{where} flexural rigidity (EI)", flexural_rigidity)
    _positive(f"{where} mass per length (rho*A)", mass_per_length)
    return flexural_rigidity, mass_per_length


def _check_beam_inertial(link: etree._Element, name: str, length: float, mass_per_length: float,
                         source: str) -> None:
    inertial = link.find("inertial")
    mass = _inertial_mass(inertial, f"{source}: link '{name}'")
    expected = mass_per_length * length
    if not math.isclose(mass, expected, rel_tol=1e-3):
        raise ModelError(
            f"{source}: flexible link '{name}' has mass {mass:g} kg in its <inertial>, but its "
            f"beam data give rho*A*L = {expected:g} kg; the link's own inertial must be the "
            "undeformed beam alone (put hubs and payload on separate fixed links)")
    com = _origin_xyz(inertial)
    if not (math.isclose(com[0], length / 2.0, rel_tol=1e-6, abs_tol=1e-9)
            and abs(com[1]) < 1e-9):
        raise ModelError(f"{source}: flexible link '{name}' has its centre of mass at "
                         f"{_format_xyz(com)}, expected ({length / 2:g}, 0, z): the beam lies "
                         "along x")


# --- version 2: spatial links -----------------------------------------------------------------

#: the attributes and children only version 2 reads (a version-1 element giving one is refused)
_VERSION_2_ATTRIBUTES = ("axis", "deflection", "modes_2", "torsion_modes")
_DIRECTIONS = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
#: e1 by default: the next axis in the cycle x -> y -> z -> x, so that (axis, e1, e2) is the
#: right-handed (x, y, z), (y, z, x) or (z, x, y) for a positive axis (the UR5's forearm: z, x)
_DEFAULT_DEFLECTION = {"x": "y", "y": "z", "z": "x"}


def _refuse_version_2_data(flexible: etree._Element, where: str) -> None:
    given = [f"attribute '{key}'" for key in _VERSION_2_ATTRIBUTES
             if flexible.get(key) is not None]
    given += ["<rigid_remainder>"] * (flexible.find("rigid_remainder") is not None)
    if given:
        raise ModelError(f"{where}: {', '.join(given)} belong(s) to <pinflex version=\"2\">; "
                         "this file's <pinflex> is version 1 (planar)")


def _read_spatial_link(root: etree._Element, links: dict, flexible: etree._Element, source: str,
                       common: FlexibleLinkDescription) -> FlexibleLinkDescription:
    """A version-2 ``<flexible_link>``; ``common``: its link, length, modes and damping, read."""
    name, length = common.link, common.length
    where = f"{source} <flexible_link link={name!r}>"
    axis, deflection = _beam_directions(flexible, where)
    stiffening = flexible.get("geometric_stiffening", "false")
    if stiffening not in ("true", "false"):
        raise ModelError(f"{where}: geometric_stiffening must be 'true' or 'false', got "
                         f"{stiffening!r}")
    if stiffening == "true":
        raise ModelError(f"{where}: geometric_stiffening=\"true\" is not available for spatial "
                         "links (version 2) yet: only in <pinflex version=\"1\">")
    n_modes_2 = _mode_count(flexible, "modes_2", where, default=common.n_modes, minimum=0)
    torsion_modes = _mode_count(flexible, "torsion_modes", where, default=0, minimum=0)
    section = _read_spatial_section(flexible, where)
    if torsion_modes > 0 and None in (section.torsional_rigidity,
                                      section.polar_inertia_per_length):
        raise ModelError(f"{where}: torsion_modes={torsion_modes} needs the section's torsional "
                         "rigidity and polar inertia per length (torsional_rigidity= and "
                         "polar_inertia_per_length=, or a shape with shear_modulus=)")
    _check_whole_inertial(links[name], name, length, section.mass_per_length, source)
    payload_link, payload_mass = _read_payload(root, links, flexible, name, length, source, axis)
    return FlexibleLinkDescription(
        link=name, length=length, flexural_rigidity=section.flexural_rigidity,
        mass_per_length=section.mass_per_length, n_modes=common.n_modes,
        damping_ratio=common.damping_ratio, payload_link=payload_link,
        payload_mass=payload_mass, tip_load=_read_tip_load(flexible, where), version=2,
        axis=axis, deflection=deflection, flexural_rigidity_2=section.flexural_rigidity_2,
        n_modes_2=n_modes_2, torsional_rigidity=section.torsional_rigidity,
        polar_inertia_per_length=section.polar_inertia_per_length,
        torsion_modes=torsion_modes, tip_fraction=_read_tip_fraction(flexible, where))


def _beam_directions(flexible: etree._Element, where: str
                     ) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """(axis, e1) of ``axis="x|y|z|-x|-y|-z"`` (default "x") and ``deflection`` (the same set;
    default :data:`_DEFAULT_DEFLECTION`), perpendicular unit vectors of the link frame."""
    vectors = []
    for key in ("axis", "deflection"):
        default = "x" if key == "axis" else _DEFAULT_DEFLECTION[vectors[0][1]]
        raw = flexible.get(key, default)
        letter = raw.removeprefix("-")
        if letter not in _DIRECTIONS:
            raise ModelError(f"{where}: {key}={raw!r}; expected one of x, y, z, -x, -y, -z (a "
                             "direction of the link frame)")
        sign = -1.0 if raw.startswith("-") else 1.0
        vectors.append((tuple(sign * v + 0.0 for v in _DIRECTIONS[letter]), letter))
    (axis, axis_letter), (deflection, deflection_letter) = vectors
    if axis_letter == deflection_letter:
        raise ModelError(f"{where}: deflection={flexible.get('deflection')!r} is not "
                         f"perpendicular to axis={flexible.get('axis', 'x')!r}")
    return axis, deflection


def _read_spatial_section(flexible: etree._Element, where: str) -> Section:
    """The version-2 ``<section>``: rigidities given, or a tube's or a rectangle's material and
    sizes (:mod:`pinflex.model.sections`); an attribute of another form is refused."""
    section = flexible.find("section")
    if section is None:
        raise ModelError(f"{where} has no <section> element")
    where = f"{where} <section>"
    shape = section.get("shape")
    if shape is None and section.get("flexural_rigidity") is not None:
        form, required, optional = "given", ("flexural_rigidity", "mass_per_length"), (
            "flexural_rigidity_2", "torsional_rigidity", "polar_inertia_per_length")
    elif shape == "tube":
        form, required, optional = shape, ("outer_diameter", "inner_diameter",
                                           "youngs_modulus", "density"), ("shear_modulus",)
    elif shape in ("rectangle", None):
        form, required, optional = "rectangle", ("width", "thickness", "youngs_modulus",
                                                 "density"), ("shear_modulus",)
    else:
        raise ModelError(f"{where}: shape={shape!r}; expected \"tube\" or \"rectangle\" (or "
                         "no shape and flexural_rigidity=, mass_per_length=)")
    unknown = sorted(set(section.keys()) - {"shape", *required, *optional})
    if unknown:
        raise ModelError(f"{where}: attribute(s) {', '.join(unknown)} do not belong to the "
                         f"{form} form (it takes {', '.join(required + optional)})")
    values = {key: _float_attribute(section, key, where) for key in required}
    values |= {key: _float_attribute(section, key, where) for key in optional
               if section.get(key) is not None}
    for key, value in values.items():
        if key != "inner_diameter":
            _positive(f"{where} {key}", value)
    return _section_values(form, values, where)


def _section_values(form: str, values: dict[str, float], where: str) -> Section:
    if form == "given":
        return Section(values["flexural_rigidity"],
                       values.get("flexural_rigidity_2", values["flexural_rigidity"]),
                       values["mass_per_length"], values.get("torsional_rigidity"),
                       values.get("polar_inertia_per_length"))
    if form == "tube":
        if not 0.0 <= values["inner_diameter"] < values["outer_diameter"]:
            raise ModelError(f"{where}: inner_diameter={values['inner_diameter']:g} m must be in "
                             f"[0, outer_diameter={values['outer_diameter']:g} m)")
        return tube_section(values["outer_diameter"], values["inner_diameter"],
                            values["youngs_modulus"], values["density"],
                            values.get("shear_modulus"))
    return rectangle_section(values["width"], values["thickness"], values["youngs_modulus"],
                             values["density"], values.get("shear_modulus"))


def _read_tip_fraction(flexible: etree._Element, where: str) -> float:
    """``<rigid_remainder tip_fraction=/>``: the remainder's share carried at the tip, [0, 1]."""
    remainder = flexible.find("rigid_remainder")
    if remainder is None:
        return 0.0
    value = _float_attribute(remainder, "tip_fraction", f"{where} <rigid_remainder>",
                             default=0.0)
    if not 0.0 <= value <= 1.0:
        raise ModelError(f"{where} <rigid_remainder>: tip_fraction={value:g} must be in [0, 1]")
    return value


def _check_whole_inertial(link: etree._Element, name: str, length: float,
                          mass_per_length: float, source: str) -> None:
    """Version 2: the link's ``<inertial>`` is the whole link, so its mass holds the beam's."""
    mass = _inertial_mass(link.find("inertial"), f"{source}: link '{name}'")
    beam = mass_per_length * length
    if mass < beam * (1.0 - 1e-9):
        raise ModelError(f"{source}: flexible link '{name}' has mass {mass:g} kg in its "
                         f"<inertial>, less than its beam's rho*A*L = {beam:g} kg; in version 2 "
                         "the link's inertial is the whole link, the beam and the rest")


def _check_payload(root: etree._Element, links: dict, flexible: str, payload: str,
                   length: float, source: str,
                   axis: tuple[float, float, float] | None = None) -> float:
    """The payload's mass (kg), checked: one fixed joint at the beam's tip, the centre of mass
    at its origin. Version 1 (``axis`` None): at (L, 0, z), the centre of mass at (0, 0, z);
    version 2: at L * axis exactly, the centre of mass at the origin."""
    if payload not in links:
        raise ModelError(f"{source}: payload link '{payload}' is not a link of the URDF")
    mount = [j for j in root.findall("joint")
             if j.find("child") is not None and j.find("child").get("link") == payload]
    parent = mount[0].find("parent") if len(mount) == 1 else None
    if (parent is None or mount[0].get("type") != "fixed" or parent.get("link") != flexible):
        raise ModelError(f"{source}: payload link '{payload}' must hang on one fixed joint "
                         f"from the flexible link '{flexible}'")
    xyz = _origin_xyz(mount[0])
    if axis is None:
        mounted = (math.isclose(xyz[0], length, rel_tol=1e-9, abs_tol=1e-12)
                   and abs(xyz[1]) < 1e-12)
        tip, checked = f"({length:g}, 0, z)", slice(0, 2)
    else:
        mounted = np.linalg.norm(xyz - length * np.asarray(axis)) <= 1e-9 * length
        tip, checked = _format_xyz(length * np.asarray(axis)), slice(0, 3)
    if not mounted:
        raise ModelError(f"{source}: payload '{payload}' is mounted at {_format_xyz(xyz)}, but the "
                         f"beam's tip is at {tip} of '{flexible}'")
    where = f"{source}: payload link '{payload}'"
    inertial = links[payload].find("inertial")
    mass = _inertial_mass(inertial, where)
    if mass < 0.0:
        raise ModelError(f"{where} has negative mass {mass:g}")
    if inertial is not None and np.linalg.norm(_origin_xyz(inertial)[checked]) > 1e-12:
        raise ModelError(f"{where} must have its centre of mass at its link origin (the "
                         "beam's tip): the mode shapes load the tip there")
    return mass


def _inertial_mass(inertial: etree._Element | None, where: str) -> float:
    if inertial is None or inertial.find("mass") is None:
        return 0.0
    return _float_attribute(inertial.find("mass"), "value", f"{where} <inertial> <mass>")


def _format_xyz(xyz: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:g}" for v in xyz) + ")"


def _origin_xyz(element: etree._Element | None) -> np.ndarray:
    origin = None if element is None else element.find("origin")
    if origin is None or origin.get("xyz") is None:
        return np.zeros(3)
    return np.array(_vector_attribute(origin, "xyz", "<origin>", 3))


# ---------------------------------------------------------------------------------------------
# Small checked readers
# ---------------------------------------------------------------------------------------------


def _attribute(element: etree._Element, key: str, where: str) -> str:
    value = element.get(key)
    if value is None:
        raise ModelError(f"{where} lacks the attribute '{key}'")
    return value


def _float_attribute(element: etree._Element, key: str, where: str,
                     default: float | None = None) -> float:
    raw = element.get(key)
    if raw is None:
        if default is None:
            raise ModelError(f"{where} lacks the attribute '{key}'")
        return default
    try:
        value = float(raw)
    except ValueError:
        raise ModelError(f"{where}: attribute '{key}' = {raw!r} is not a number") from None
    if not math.isfinite(value):
        raise ModelError(f"{where}: attribute '{key}' = {raw!r} is not finite")
    return value


def _int_attribute(element: etree._Element, key: str, where: str, default: int) -> int:
    raw = element.get(key)
    if raw is None:
        return default
    try:
        return int(raw)
    except ValueError:
        raise ModelError(f"{where}: attribute '{key}' = {raw!r} is not an integer") from None


def _vector_attribute(element: etree._Element, key: str, where: str,
                      size: int) -> tuple[float, ...]:
    raw = _attribute(element, key, where)
    try:
        values = tuple(float(v) for v in raw.split())
    except ValueError:
        raise ModelError(f"{where}: attribute '{key}' = {raw!r} is not {size} numbers") from None
    if len(values) != size:
        raise ModelError(f"{where}: attribute '{key}' = {raw!r} is not {size} numbers")
    if not all(math.isfinite(v) for v in values):
        raise ModelError(f"{where}: attribute '{key}' = {raw!r} is not finite")
    return values


def _known_keys(table: object, allowed: set[str], where: str) -> None:
    if not isinstance(table, dict):
        raise ModelError(f"{where} must be a table")
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise ModelError(f"{where}: unknown key(s) {', '.join(unknown)} "
                         f"(allowed: {', '.join(sorted(allowed))})")


def _number(table: dict, key: str, where: str, default: float | None = None) -> float:
    if key not in table:
        if default is None:
            raise ModelError(f"{where}: missing key '{key}'")
        return float(default)
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ModelError(f"{where}: '{key}' must be a number, got {value!r}")
    return float(value)


def _is_finite_number(value: object) -> bool:
    return (isinstance(value, Real) and not isinstance(value, bool | np.bool_)
            and math.isfinite(value))


def _positive(name: str, value: float) -> None:
    if not (_is_finite_number(value) and value > 0.0):
        raise ModelError(f"{name} must be positive, got {value!r}")


def _non_negative(name: str, value: float) -> None:
    if not (_is_finite_number(value) and value >= 0.0):
        raise ModelError(f"{name} must be >= 0, got {value!r}")
