r"""The rigid chain that carries the deformation: the URDF with each flexible link's tip as joints.

A flexible link's deformation moves everything beyond it: the next joint and the bodies after
it ride the deformed tip (De Luca and Siciliano's planar multi-link model, IEEE Trans. SMC
21(4), 1991; in space, Book's, Int. J. Robotics Research 3(3), 1984). pinflex lets Pinocchio
carry that motion: between each flexible link and what it carries, it inserts joints at the tip
(L along the beam, in the clamp frame's axes: x the beam, e1 = y, e2 = z), in this order
(:data:`TIP_JOINTS`): a prismatic joint along e1 (the deflection w_1(L)), one along e2 (w_2(L)),
a revolute joint about e2 (the slope w_1'(L)), one about -e1 (w_2'(L)), and one about the beam
axis (the twist theta(L)); a link gets only those of its directions that have modes, so a planar
link's are today's pair, along y and about z. Their coordinates are linear in the modal
coordinates,

.. math::  q_p = S\,q,\qquad w(L) = \sum_j \psi_j(L)\,\phi_j = \sum_j \phi_j,\quad
           w'(L) = \sum_j \psi_j'(L)\,\phi_j,\quad \theta(L) = \sum_k \chi_k(L)\,\theta_k,

so that the chain's kinematics and the rigid bodies' dynamics in q are Pinocchio's of the
extended model mapped by the constant S (docs/model.md, section 3). At zero deformation the
extended model is the URDF's own rigid chain. The order of the joints matters only at second
order in the deformation, beyond the assumed-mode model's first-order kinematics.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from lxml import etree

from ..errors import ModelError

__all__ = ["DEFLECTION", "DEFLECTION_2", "SLOPE", "SLOPE_2", "TIP_BODY", "TIP_JOINTS", "TWIST",
           "TipChain", "TipLoad", "deforming_chain", "tip_load"]

#: The tip joints in chain order by kind, each (joint type, axis in the clamp frame's axes: x
#: along the beam, y = e1, z = e2): the deflections along e1 and e2, the slopes of each (about
#: e2 and -e1, so that positive slopes tilt the tangent towards +e1 and +e2), the twist about the
#: tangent. A beam's ``tip_coordinates()`` gives each kind's row of S; the joint is named
#: link + "__tip_" + kind.
TIP_JOINTS = {"deflection": ("prismatic", "0 1 0"), "deflection_2": ("prismatic", "0 0 1"),
              "slope": ("revolute", "0 0 1"), "slope_2": ("revolute", "0 -1 0"),
              "twist": ("revolute", "1 0 0")}
#: Name suffixes of what pinflex adds at a flexible link's tip (link name + suffix).
DEFLECTION, SLOPE, DEFLECTION_2, SLOPE_2, TWIST = (f"__tip_{kind}" for kind in (
    "deflection", "slope", "deflection_2", "slope_2", "twist"))
TIP_BODY = "__tip"
_SHEAR_BODY = "__tip_shear"
#: Position bounds of the added joints: none in effect.
_UNBOUNDED = "1e10"


@dataclass(frozen=True)
class TipLoad:
    """What a flexible link's tip carries in the stretched pose: mass m (kg), rotary inertia J
    about the tip's z axis (kg m^2), and the whole inertia matrix about the tip in the clamp
    frame's axes (3, 3) (kg m^2; [2, 2] is J for a planar link)."""

    mass: float
    inertia: float
    inertia_matrix: np.ndarray | None = None


@dataclass(frozen=True)
class TipChain:
    """What :func:`deforming_chain` needs of one flexible link: its name, its beam's length L
    (m), the clamp frame's axes in the link's frame (3, 3) (columns: the beam axis, e1, e2), the
    tip joints it gets (kinds of :data:`TIP_JOINTS`), and whether a joint at
    the tip may sit off the axis (``spatial``; a planar link's tip is (L, 0, z))."""

    link: str
    length: float
    axes: np.ndarray = field(default_factory=lambda: np.eye(3))
    joints: tuple[str, ...] = ("deflection", "slope")
    spatial: bool = False


def deforming_chain(root: etree._Element, links: Sequence[TipChain],
                    source: str) -> etree._Element:
    """A copy of the URDF ``root`` with the tip joints of each flexible link.

    Every joint whose parent is a flexible link and whose origin is at its tip (L along the
    beam axis) is moved onto the tip body; one elsewhere on the link than its root or its tip is
    refused, because the modes carry loads at the tip only.
    """
    extended = copy.deepcopy(root)
    for link in links:
        tip = pin.SE3(np.asarray(link.axes, dtype=float),
                      link.length * np.asarray(link.axes, dtype=float)[:, 0])
        for joint in extended.findall("joint"):
            parent = joint.find("parent")
            if parent is not None and parent.get("link") == link.link:
                _carry(joint, link, tip, source)
        _add_tip_joints(extended, link, tip)
    return extended


def _carry(joint: etree._Element, link: TipChain, tip: pin.SE3, source: str) -> None:
    """Move a joint that hangs from a flexible link's tip onto the tip body (its origin then
    relative to the tip frame); leave one at its root; refuse one in between."""
    origin = joint.find("origin")
    if origin is None:
        origin = etree.SubElement(joint, "origin")
    placement = _placement(origin)
    along, lateral = tip.rotation.T @ placement.translation, None
    lateral = np.linalg.norm(along[1:] if link.spatial else along[1:2])
    at_tip = math.isclose(along[0], link.length, rel_tol=1e-9, abs_tol=1e-12)
    if at_tip and (link.spatial or lateral < 1e-12):
        joint.find("parent").set("link", link.link + TIP_BODY)
        moved = tip.actInv(placement)
        origin.set("xyz", " ".join(repr(float(v)) for v in moved.translation))
        origin.set("rpy", " ".join(repr(float(v)) for v in pin.rpy.matrixToRpy(moved.rotation)))
    elif (abs(along[0]) > 1e-12 if link.spatial else np.linalg.norm(along[:2]) > 1e-12):
        raise ModelError(f"{source}: joint '{joint.get('name')}' hangs from flexible link "
                         f"'{link.link}' at {along[0]:g} m along its beam (lateral offset "
                         f"{lateral:g} m), neither at its root nor at its tip ({link.length:g} m "
                         "along it): pinflex's modes carry loads at the tip only")


def _placement(origin: etree._Element) -> pin.SE3:
    """The SE3 of a URDF <origin xyz rpy> (fixed-axis roll, pitch, yaw)."""
    xyz = np.array([float(v) for v in (origin.get("xyz") or "0 0 0").split()])
    rpy = np.array([float(v) for v in (origin.get("rpy") or "0 0 0").split()])
    return pin.SE3(pin.rpy.rpyToMatrix(rpy), xyz)


def _add_tip_joints(root: etree._Element, link: TipChain, tip: pin.SE3) -> None:
    """link --(the tip joints, in TIP_JOINTS' order)--> ... --> tip body, the first at the
    tip frame (L along the beam, the clamp's axes), the others at the same point."""
    name, joints = link.link, [kind for kind in TIP_JOINTS if kind in link.joints]
    # a planar link's one intermediate body keeps its name of old (the extended model of the
    # planar arms is unchanged)
    bodies = ([name + _SHEAR_BODY] if joints == ["deflection", "slope"]
              else [f"{name}__tip_{kind}_body" for kind in joints[:-1]])
    bodies.append(name + TIP_BODY)
    for body in bodies:
        etree.SubElement(root, "link", name=body)
    parents = [name, *bodies[:-1]]
    for k, (kind, parent, child) in enumerate(zip(joints, parents, bodies)):
        joint_type, axis = TIP_JOINTS[kind]
        joint = etree.SubElement(root, "joint", name=f"{name}__tip_{kind}", type=joint_type)
        etree.SubElement(joint, "parent", link=parent)
        etree.SubElement(joint, "child", link=child)
        xyz = " ".join(repr(float(v)) for v in tip.translation) if k == 0 else "0 0 0"
        rpy = (" ".join(repr(float(v)) for v in pin.rpy.matrixToRpy(tip.rotation)) if k == 0
               else "0 0 0")
        etree.SubElement(joint, "origin", xyz=xyz, rpy=rpy)
        etree.SubElement(joint, "axis", xyz=axis)
        etree.SubElement(joint, "limit", effort="0", velocity="0", lower="-" + _UNBOUNDED,
                         upper=_UNBOUNDED)


def tip_load(model: pin.Model, first_tip_joint: int) -> TipLoad:
    """The mass and the rotary inertia about the tip of everything beyond a flexible link's tip
    (the subtree of its first tip joint) in the stretched pose q_p = 0, in the axes of that
    joint (the clamp frame's)."""
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    tip = data.oMi[first_tip_joint]
    total = pin.Inertia.Zero()
    for joint in model.subtrees[first_tip_joint]:
        total += (tip.actInv(data.oMi[joint])).act(model.inertias[joint])
    lever = total.lever
    about_tip = total.inertia + total.mass * (lever @ lever * np.eye(3) - np.outer(lever, lever))
    about_tip.setflags(write=False)
    return TipLoad(float(total.mass), float(about_tip[2, 2]), about_tip)
