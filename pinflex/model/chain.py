r"""The rigid chain that carries the deformation: the URDF with each flexible link's tip as joints.

A flexible link's deformation moves everything beyond it: the next joint and the bodies after
it ride the deformed tip, displaced by the tip deflection w(L) along the link's y axis and turned
by the tip slope w'(L) about z (De Luca and Siciliano's planar multi-link model, IEEE Trans.
SMC 21(4), 1991). pinflex lets Pinocchio carry that motion: between each flexible link and what
it carries, it inserts a prismatic joint along y (coordinate w(L)) and a revolute joint about z
(coordinate w'(L)) at the tip (L, 0, 0). Their coordinates are linear in the modal coordinates,

.. math::  q_p = S\,q,\qquad w_f(L) = \sum_j \psi_{fj}(L)\,\phi_{fj} = \sum_j \phi_{fj},\quad
           w_f'(L) = \sum_j \psi_{fj}'(L)\,\phi_{fj},

so that the chain's kinematics and the rigid bodies' dynamics in q are Pinocchio's of the
extended model mapped by the constant S (docs/model.md, section 3). At phi = 0 the extended
model is the URDF's own rigid chain.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from lxml import etree

from ..errors import ModelError

__all__ = ["DEFLECTION", "SLOPE", "TIP_BODY", "TipLoad", "deforming_chain", "tip_load"]

#: Name suffixes of what pinflex adds at a flexible link's tip (link name + suffix).
DEFLECTION, SLOPE, TIP_BODY = "__tip_deflection", "__tip_slope", "__tip"
_SHEAR_BODY = "__tip_shear"
#: Position bounds of the added joints: none in effect.
_UNBOUNDED = "1e10"


@dataclass(frozen=True)
class TipLoad:
    """What a flexible link's tip carries in the stretched pose: mass m (kg) and rotary
    inertia J about the tip's z axis (kg m^2)."""

    mass: float
    inertia: float


def deforming_chain(root: etree._Element, links: Sequence[tuple[str, float]],
                    source: str) -> etree._Element:
    """A copy of the URDF ``root`` with the tip joints of each flexible link (name, length L).

    Every joint whose parent is a flexible link and whose origin is at its tip (L, 0, z) is moved
    onto the tip body; one elsewhere on the link than its root or its tip is refused, because
    the modes carry loads at the tip only.
    """
    extended = copy.deepcopy(root)
    for name, length in links:
        for joint in extended.findall("joint"):
            parent = joint.find("parent")
            if parent is None or parent.get("link") != name:
                continue
            origin = joint.find("origin")
            xyz = (np.zeros(3) if origin is None or origin.get("xyz") is None
                   else np.array([float(v) for v in origin.get("xyz").split()]))
            if math.isclose(xyz[0], length, rel_tol=1e-9, abs_tol=1e-12) and abs(xyz[1]) < 1e-12:
                parent.set("link", name + TIP_BODY)
                origin.set("xyz", f"0 0 {float(xyz[2])!r}")
            elif np.linalg.norm(xyz[:2]) > 1e-12:
                raise ModelError(f"{source}: joint '{joint.get('name')}' hangs from flexible "
                                 f"link '{name}' at ({xyz[0]:g}, {xyz[1]:g}), neither at its "
                                 f"root nor at its tip ({length:g}, 0): pinflex's modes carry "
                                 "loads at the tip only")
        _add_tip_joints(extended, name, length)
    return extended


def _add_tip_joints(root: etree._Element, name: str, length: float) -> None:
    """link --(prismatic y, w(L))--> shear body --(revolute z, w'(L))--> tip body."""
    for body in (name + _SHEAR_BODY, name + TIP_BODY):
        etree.SubElement(root, "link", name=body)
    for joint_name, kind, parent, child, xyz, axis in (
            (name + DEFLECTION, "prismatic", name, name + _SHEAR_BODY, f"{length!r} 0 0",
             "0 1 0"),
            (name + SLOPE, "revolute", name + _SHEAR_BODY, name + TIP_BODY, "0 0 0", "0 0 1")):
        joint = etree.SubElement(root, "joint", name=joint_name, type=kind)
        etree.SubElement(joint, "parent", link=parent)
        etree.SubElement(joint, "child", link=child)
        etree.SubElement(joint, "origin", xyz=xyz, rpy="0 0 0")
        etree.SubElement(joint, "axis", xyz=axis)
        etree.SubElement(joint, "limit", effort="0", velocity="0", lower="-" + _UNBOUNDED,
                         upper=_UNBOUNDED)


def tip_load(model: pin.Model, deflection_joint: int) -> TipLoad:
    """The mass and the rotary inertia about the tip of everything beyond a flexible link's tip
    (the subtree of its deflection joint) in the stretched pose q_p = 0."""
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    tip = data.oMi[deflection_joint]
    total = pin.Inertia.Zero()
    for joint in model.subtrees[deflection_joint]:
        total += (tip.actInv(data.oMi[joint])).act(model.inertias[joint])
    lever = total.lever
    inertia = total.inertia[2, 2] + total.mass * (lever[0] ** 2 + lever[1] ** 2)
    return TipLoad(float(total.mass), float(inertia))
