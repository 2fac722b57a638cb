"""The rigid remainder of a spatial flexible link: its URDF inertial less the beam's line mass.

In ``<pinflex version="2">`` a flexible link's ``<inertial>`` is the whole link (a real robot's
forearm: the tube, the motor housings, the cables). The beam's own line mass is one part of it;
:func:`split_remainder` rewrites the tree so that the link's inertial is that line alone and the
rest, the remainder R, hangs on fixed child links. All quantities are in the link frame, about its
origin O (kg, kg m, kg m^2), with a the beam's unit axis and L its length:

- the link (URDF): mass m, first moment h = m c, inertia I_O = I_c + m (|c|^2 1 - c c^T), with I_c
  the ``<inertia>`` turned into link axes by the inertial's rpy;
- the line: m_l = rho A L, c_l = (L/2) a, inertia about c_l
  rho A L^3 / 12 (1 - a a^T) + rho I_p L a a^T (the last term 0 without rho I_p);
- the remainder: m_R = m - m_l, h_R = h - m_l c_l, I_R = I_O - I_O,line.

A share f = ``tip_fraction`` of R's mass goes as a point mass f m_R on the fixed child link
``<link>__rigid_tip`` at L a; the rest goes on ``<link>__rigid_root`` at the origin, with
mass (1 - f) m_R, first moment h_R - f m_R L a and inertia about O I_R - f m_R L^2 (1 - a a^T), so
that root + tip = R exactly. A part whose mass, first moment and inertia are 0 (within 1e-9 m,
1e-9 m L and 1e-9 m L^2) is left out; a massless part must carry no first moment, and one with an
inertia is kept as a pure rotary inertia (a section's own rotary inertia, which the line leaves
out). The root share must be a body:
mass >= 0 and its inertia about its own centre of mass positive semi-definite, within 1e-12 of
trace(I_O) (not a triangle of principal moments: a difference of bodies need not be one).
"""

from __future__ import annotations

import copy
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from lxml import etree

from ..errors import ModelError
from .description import (
    FlexibleLinkDescription,
    _float_attribute,
    _origin_xyz,
    _vector_attribute,
)
from .urdf_checks import inertia_matrix

__all__ = ["ROOT_SUFFIX", "TIP_SUFFIX", "Body", "split_remainder"]

ROOT_SUFFIX = "__rigid_root"
TIP_SUFFIX = "__rigid_tip"
_ZERO = 1e-9          # a mass, first moment or inertia below this (relative) is nothing
_PHYSICAL = 1e-12     # the root share's inertia checks, relative to trace(I_O)


class Body(NamedTuple):
    """A rigid body's inertia about a frame's origin O: mass (kg), first moment m c (kg m, (3,))
    and inertia about O (kg m^2, (3, 3)), all in that frame's axes."""

    mass: float
    first_moment: np.ndarray
    inertia: np.ndarray

    def __sub__(self, other: Body) -> Body:
        return Body(self.mass - other.mass, self.first_moment - other.first_moment,
                    self.inertia - other.inertia)


def split_remainder(root: etree._Element, links: tuple[FlexibleLinkDescription, ...],
                    source: str) -> etree._Element:
    """A copy of the URDF tree ``root`` in which each version-2 flexible link of ``links`` has the
    beam's line mass as its inertial and its rigid remainder on fixed child links (see the
    module's text); ``root`` is left as it is. A remainder that is no body is a ModelError naming
    the link, its tip_fraction and what failed."""
    spatial = [link for link in links if link.version == 2]
    if not spatial:
        return root
    tree = copy.deepcopy(root)
    elements = {link.get("name"): link for link in tree.findall("link")}
    names = set(elements) | {joint.get("name") for joint in tree.findall("joint")}
    for item in spatial:
        where = f"{source}: flexible link '{item.link}' (tip_fraction {item.tip_fraction:g})"
        element = elements[item.link]
        whole = _urdf_body(element, f"{source}: link '{item.link}'")
        line = _line_body(item)
        remainder = whole - line
        scale = (whole.mass, whole.mass * item.length, whole.mass * item.length**2)
        tip_point = item.length * np.asarray(item.axis)
        tip_mass = item.tip_fraction * remainder.mass
        tip = Body(tip_mass, tip_mass * tip_point, tip_mass * _shift(tip_point))
        root_share = remainder - tip
        if abs(root_share.mass) <= _ZERO * whole.mass:      # rounding: ρAL is the whole mass
            root_share = root_share._replace(mass=0.0)
        _replace_inertial(element, line)
        for suffix, body, at in ((ROOT_SUFFIX, root_share, np.zeros(3)),
                                 (TIP_SUFFIX, tip, tip_point)):
            if _is_nothing(body, scale, f"{where}: its {suffix[2:].replace('_', ' ')} share"):
                continue
            if suffix == ROOT_SUFFIX:
                _check_body(body, float(np.trace(whole.inertia)), where)
            _add_fixed_child(tree, item.link, suffix, body, at, names, source)
    return tree


def _urdf_body(link: etree._Element, where: str) -> Body:
    """The link's ``<inertial>`` about the link origin, in link axes."""
    inertial = link.find("inertial")
    if inertial is None or inertial.find("mass") is None:
        return Body(0.0, np.zeros(3), np.zeros((3, 3)))
    mass = _float_attribute(inertial.find("mass"), "value", f"{where} <inertial> <mass>")
    com = _origin_xyz(inertial)
    origin = inertial.find("origin")
    rpy = (np.zeros(3) if origin is None or origin.get("rpy") is None
           else np.array(_vector_attribute(origin, "rpy", f"{where} <inertial> <origin>", 3)))
    element = inertial.find("inertia")
    about_com = (np.zeros((3, 3)) if element is None
                 else inertia_matrix(element, f"{where} <inertial> <inertia>"))
    rotation = pin.rpy.rpyToMatrix(*rpy)
    return Body(mass, mass * com, rotation @ about_com @ rotation.T + mass * _shift(com))


def _line_body(item: FlexibleLinkDescription) -> Body:
    """The undeformed beam's line mass about the link origin: rho A L at (L/2) a, inertia about
    its centre rho A L^3/12 (1 - a a^T) + rho I_p L a a^T."""
    axis = np.asarray(item.axis, dtype=float)
    mass = item.mass_per_length * item.length
    polar = item.polar_inertia_per_length or 0.0
    along = np.outer(axis, axis)
    about_com = (mass * item.length**2 / 12.0 * (np.eye(3) - along)
                 + polar * item.length * along)
    com = item.length / 2.0 * axis
    return Body(mass, mass * com, about_com + mass * _shift(com))


def _shift(point: np.ndarray) -> np.ndarray:
    """|p|^2 1 - p p^T: a unit point mass's inertia about O at ``point`` (m^2)."""
    return float(point @ point) * np.eye(3) - np.outer(point, point)


def _is_nothing(body: Body, scale: tuple[float, float, float], where: str) -> bool:
    """True when ``body`` is nothing: its mass, first moment and inertia 0 (to 1e-9 of the
    link's). A massless share must have no first moment (a ModelError: no body is so); one with
    an inertia is a pure rotary inertia, such as a section's own, which the Euler-Bernoulli line
    leaves out and the rigid link keeps."""
    if abs(body.mass) > _ZERO * scale[0]:
        return False
    moment, inertia = np.abs(body.first_moment).max(), np.abs(body.inertia).max()
    if moment > _ZERO * scale[1]:
        raise ModelError(f"{where} has no mass but a first moment of {moment:.6g} kg m about the "
                         "link origin: no body is so (the link's <inertial> disagrees with the "
                         "beam's line mass, or tip_fraction puts too much at the tip)")
    return inertia <= _ZERO * scale[2]


def _check_body(body: Body, trace: float, where: str) -> None:
    """Mass >= 0 and the inertia about its own centre of mass positive semi-definite. (Not the
    triangle inequality: the remainder is a difference of bodies, such as a plate less its
    centre line, whose moments (0, m t^2/12, m w^2/12) need not be one body's.)"""
    tolerance = _PHYSICAL * trace
    if body.mass < 0.0:
        raise ModelError(f"{where}: the rigid remainder's root share has mass {body.mass:.6g} kg "
                         "< 0")
    com = _centre(body)
    moments = np.linalg.eigvalsh(body.inertia - body.mass * _shift(com))
    shown = ", ".join(f"{m:.6g}" for m in moments)
    if moments[0] < -tolerance:
        raise ModelError(f"{where}: the rigid remainder's root share (mass {body.mass:.6g} kg at "
                         f"{np.round(com, 6).tolist()}) has an inertia about its centre of mass "
                         f"that is not positive semi-definite (principal moments {shown} kg m^2)")


def _centre(body: Body) -> np.ndarray:
    """The centre of mass (3,) m; the origin for a pure rotary inertia (no mass)."""
    return body.first_moment / body.mass if body.mass > 0.0 else np.zeros(3)


def _replace_inertial(link: etree._Element, body: Body) -> None:
    for old in link.findall("inertial"):
        link.remove(old)
    com = body.first_moment / body.mass
    link.insert(0, _inertial_element(body.mass, com, body.inertia - body.mass * _shift(com)))


def _inertial_element(mass: float, com: np.ndarray, about_com: np.ndarray) -> etree._Element:
    """An ``<inertial>``: ``mass`` (kg) at ``com`` (m), inertia about it ``about_com`` (kg m^2),
    rpy 0; the numbers written to round-trip exactly."""
    inertial = etree.Element("inertial")
    etree.SubElement(inertial, "origin", xyz=_numbers(com), rpy="0 0 0")
    etree.SubElement(inertial, "mass", value=repr(float(mass)))
    keys = {"ixx": (0, 0), "ixy": (0, 1), "ixz": (0, 2), "iyy": (1, 1), "iyz": (1, 2),
            "izz": (2, 2)}
    etree.SubElement(inertial, "inertia",
                     **{key: repr(float(about_com[ij])) for key, ij in keys.items()})
    return inertial


def _numbers(vector: np.ndarray) -> str:
    return " ".join(repr(float(v)) for v in vector)


def _add_fixed_child(tree: etree._Element, parent: str, suffix: str, body: Body,
                     at: np.ndarray, names: set[str], source: str) -> None:
    """The link ``parent + suffix`` holding ``body`` (given about ``parent``'s origin) on a fixed
    joint at ``at`` of ``parent``, its frame translated, not turned. The tip's point mass is
    written with a zero inertia at the link's origin."""
    link_name, joint_name = parent + suffix, parent + suffix + "_joint"
    for name in (link_name, joint_name):
        if name in names:
            raise ModelError(f"{source}: the URDF already has a link or joint named {name!r}, "
                             f"which pinflex makes for the rigid remainder of '{parent}'")
        names.add(name)
    if suffix == TIP_SUFFIX:
        inertial = _inertial_element(body.mass, np.zeros(3), np.zeros((3, 3)))
    else:
        com = _centre(body)
        inertial = _inertial_element(body.mass, com - at, body.inertia - body.mass * _shift(com))
    etree.SubElement(tree, "link", name=link_name).append(inertial)
    joint = etree.SubElement(tree, "joint", name=joint_name, type="fixed")
    etree.SubElement(joint, "origin", xyz=_numbers(at), rpy="0 0 0")
    etree.SubElement(joint, "parent", link=parent)
    etree.SubElement(joint, "child", link=link_name)
