"""The physical sense of a URDF's rigid part: every ``<inertial>`` and every joint ``<limit>``.

URDF parsers read these numbers without judging them, and Pinocchio builds a model from a
negative mass or an impossible inertia; the mass matrix is then indefinite and every solver
downstream fails far from the cause. :func:`check_rigid_part` refuses them on loading, each
with a :class:`~pinflex.errors.ModelError` naming the file, the link or joint and the value.

A body's inertia (about its centre of mass) is physical when it is symmetric positive
semi-definite and its principal moments satisfy the triangle inequality I_1 <= I_2 + I_3 (each
is an integral of a sum of two squared distances); a point mass (zero inertia) and a thin rod
(one zero moment, the other two equal) are the edge cases that pass.
"""

from __future__ import annotations

import numpy as np
from lxml import etree

from ..errors import ModelError
from .description import _float_attribute, _vector_attribute

__all__ = ["check_rigid_part"]

#: Relative tolerance of the inertia checks, on the sum of the principal moments: values
#: printed to 5 significant digits pass, while a real violation is of the moments' own size.
INERTIA_TOLERANCE = 1e-4
_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def check_rigid_part(root: etree._Element, source: str) -> None:
    """Every link's ``<inertial>`` and every joint's ``<limit>`` of the ``<robot>`` ``root``."""
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is not None:
            check_inertial(inertial, f"{source}: link '{link.get('name')}' <inertial>")
    for joint in root.findall("joint"):
        limit = joint.find("limit")
        if limit is not None:
            check_limit(limit, f"{source}: joint '{joint.get('name')}' <limit>")


def check_inertial(inertial: etree._Element, where: str) -> None:
    """Mass finite and >= 0 (a massless link, an empty payload, is legal); origin finite;
    inertia finite, positive semi-definite, its principal moments a triangle."""
    mass = inertial.find("mass")
    if mass is not None:
        value = _float_attribute(mass, "value", f"{where} <mass>")
        if value < 0.0:
            raise ModelError(f"{where} <mass>: value = {value:g} kg is negative")
    origin = inertial.find("origin")
    if origin is not None:
        for key in ("xyz", "rpy"):
            if origin.get(key) is not None:
                _vector_attribute(origin, key, f"{where} <origin>", 3)
    inertia = inertial.find("inertia")
    if inertia is not None:
        check_inertia(inertia_matrix(inertia, f"{where} <inertia>"), f"{where} <inertia>")


def inertia_matrix(inertia: etree._Element, where: str) -> np.ndarray:
    """The symmetric 3x3 matrix of an ``<inertia>`` element, kg m^2 (absent entries 0)."""
    ixx, ixy, ixz, iyy, iyz, izz = (_float_attribute(inertia, key, where, default=0.0)
                                    for key in _INERTIA_KEYS)
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def check_inertia(matrix: np.ndarray, where: str) -> None:
    """``matrix`` (3, 3) kg m^2 positive semi-definite with principal moments I_1 <= I_2 + I_3."""
    moments = np.linalg.eigvalsh(matrix)                       # ascending
    tolerance = INERTIA_TOLERANCE * float(np.sum(np.abs(moments)))
    shown = ", ".join(f"{m:.6g}" for m in moments)
    if moments[0] < -tolerance:
        raise ModelError(f"{where}: the inertia is not positive semi-definite (principal "
                         f"moments {shown} kg m^2)")
    if moments[2] > moments[0] + moments[1] + tolerance:
        raise ModelError(f"{where}: the principal moments {shown} kg m^2 violate the triangle "
                         f"inequality I_3 <= I_1 + I_2 ({moments[2]:.6g} > "
                         f"{moments[0] + moments[1]:.6g}): no body has this inertia")


def check_limit(limit: etree._Element, where: str) -> None:
    """The attributes given finite; effort and velocity >= 0 (0: no limit); lower <= upper."""
    values = {key: _float_attribute(limit, key, where)
              for key in ("effort", "velocity", "lower", "upper") if limit.get(key) is not None}
    for key in ("effort", "velocity"):
        if values.get(key, 0.0) < 0.0:
            raise ModelError(f"{where}: {key} = {values[key]:g} is negative (0 means no limit)")
    if values.get("lower", -np.inf) > values.get("upper", np.inf):
        raise ModelError(f"{where}: lower = {values['lower']:g} exceeds upper = "
                         f"{values['upper']:g}")
