"""Beam cross-sections: the stiffness and inertia per length of a tube and of a rectangle.

A beam along its axis a bends along e1 (plane 1) and along e2 = a x e1 (plane 2) and twists about
a. Its section gives, in SI units,

- EI_1, EI_2 (N m^2): the flexural rigidities for the deflections along e1 and along e2;
- rho A (kg/m): the mass per length;
- GJ (N m^2): the torsional rigidity, None when no shear modulus is known;
- rho I_p (kg m): the polar inertia per length (I_p the polar second moment of the area).

These are the values the ``<section>`` element of ``<pinflex version="2">`` states directly, or
that :func:`tube_section` and :func:`rectangle_section` compute from the material and the sizes.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

__all__ = ["Section", "rectangle_section", "rectangle_torsion_coefficient", "tube_section"]


class Section(NamedTuple):
    """A beam's section: EI_1, EI_2, GJ in N m^2, rho A in kg/m, rho I_p in kg m (GJ and rho I_p
    None when unknown)."""

    flexural_rigidity: float
    flexural_rigidity_2: float
    mass_per_length: float
    torsional_rigidity: float | None = None
    polar_inertia_per_length: float | None = None


def tube_section(outer_diameter: float, inner_diameter: float, youngs_modulus: float,
                 density: float, shear_modulus: float | None = None) -> Section:
    """A circular tube, diameters D > d >= 0 (m), E and G in Pa, density rho in kg/m^3:

    A = pi (D^2 - d^2) / 4,  I = pi (D^4 - d^4) / 64 (both planes),  J = I_p = 2 I,
    EI_1 = EI_2 = E I,  GJ = G J,  rho A,  rho I_p = rho 2 I.
    """
    area = math.pi * (outer_diameter**2 - inner_diameter**2) / 4.0
    second_moment = math.pi * (outer_diameter**4 - inner_diameter**4) / 64.0
    polar = 2.0 * second_moment
    return Section(youngs_modulus * second_moment, youngs_modulus * second_moment,
                   density * area, None if shear_modulus is None else shear_modulus * polar,
                   density * polar)


def rectangle_section(width: float, thickness: float, youngs_modulus: float, density: float,
                      shear_modulus: float | None = None) -> Section:
    """A solid rectangle, ``thickness`` t along e1 and ``width`` w along e2 (m), E, G in Pa,
    rho in kg/m^3:

    EI_1 = E w t^3 / 12,  EI_2 = E t w^3 / 12,  rho A = rho w t,
    rho I_p = rho w t (w^2 + t^2) / 12,  GJ = G beta a b^3 (a >= b the two sides, beta of
    :func:`rectangle_torsion_coefficient` at a / b), None without G.
    """
    long_side, short_side = max(width, thickness), min(width, thickness)
    torsion = None
    if shear_modulus is not None:
        beta = rectangle_torsion_coefficient(long_side / short_side)
        torsion = shear_modulus * beta * long_side * short_side**3
    return Section(youngs_modulus * width * thickness**3 / 12.0,
                   youngs_modulus * thickness * width**3 / 12.0,
                   density * width * thickness, torsion,
                   density * width * thickness * (width**2 + thickness**2) / 12.0)


def rectangle_torsion_coefficient(aspect: float) -> float:
    """Roark's beta of a solid rectangle's torsion constant J = beta a b^3, sides a >= b,
    ``aspect`` = a / b >= 1, from Saint-Venant's series

    beta = 1/3 - 64 / (pi^5 r) sum_{n = 1, 3, 5, ...} tanh(n pi r / 2) / n^5,   r = a / b

    (summed to n = 1999: the rest is below 1e-14). beta(1) = 0.1406, beta(2) = 0.2287, and
    beta -> 1/3 as r -> infinity (the thin strip).
    """
    n = np.arange(1, 2000, 2, dtype=float)
    series = float(np.sum(np.tanh(n * math.pi * aspect / 2.0) / n**5))
    return 1.0 / 3.0 - 64.0 / (math.pi**5 * aspect) * series
