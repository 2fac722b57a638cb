r"""The line mass of a spatial flexible link in its moving clamp frame: bending in two planes
and torsion (docs/design/spatial_links.md, section 3.4).

The beam runs along x of its clamp frame c, from the clamp to x = L. It deflects by
v(x) = psi_y(x)^T phi_y along y and w(x) = psi_z(x)^T phi_z along z (two
:class:`~pinflex.model.beam.EulerBernoulliBeam` families), and twists by
chi(x)^T theta about x (a :class:`~pinflex.model.torsion.TorsionShaft`). With
nu = (V, omega) (6,) the clamp frame's velocity in its own axes (Pinocchio's LOCAL), a line
point at r_0 + u = (x, v, w) moves at V + omega x (r_0 + u) + du/dt. The deformation's share of
the kinetic energy of the line (its rigid share rho A L, rho I_p L is the link's own inertial
in Pinocchio) is exactly

.. math::  \Delta T = \tfrac12 \nu^T G(q)\,\nu + \nu^T C(q)\,\dot q + \tfrac12 \dot q^T M \dot q,
           \qquad q = [\phi_y, \phi_z, \theta],

with, for s_i = a_i^T phi_i, t_i = b_i^T phi_i (a_i = int rho A psi_i, b_i = int rho A x psi_i,
M_ij = int rho A psi_i psi_j^T) and (V1, V2, V3, W1, W2, W3) the components of nu,

- G: G[V1,W2] = s_z, G[V1,W3] = -s_y, G[V2,W1] = -s_z, G[V3,W1] = s_y, G[W1,W2] = -t_y,
  G[W1,W3] = -t_z, G[W2,W2] = phi_z^T M_zz phi_z, G[W3,W3] = phi_y^T M_yy phi_y,
  G[W2,W3] = -phi_y^T M_yz phi_z, G[W1,W1] = G[W2,W2] + G[W3,W3] (symmetric);
- C: rows V2 and W3 on phi_y: a_y, b_y; rows V3 and W2 on phi_z: a_z, -b_z; row W1: -M_yz phi_z
  on phi_y, M_yz^T phi_y on phi_z (the two planes' gyroscopic coupling through the spin), and
  c_theta = int rho I_p chi on theta;
- M = blockdiag(M_yy, M_zz, int rho I_p chi chi^T).

Restricted to (V1, V2, W3) and the y family it is the planar beam's
(:meth:`EulerBernoulliBeam.frame_inertia_batch`, :attr:`EulerBernoulliBeam.frame_coupling`).
The potential energy is 1/2 q^T K q - g_y a_y^T phi_y - g_z a_z^T phi_z for gravity g in c's axes.
Geometric stiffening is the planar beam's only (not yet in 3-D).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import block_diag

from ..errors import ModelError
from .beam import EulerBernoulliBeam
from .line_mass import V1, V2, V3, W1, W2, W3, LineMass
from .torsion import TorsionShaft

__all__ = ["SpatialBeam"]

@dataclass(frozen=True)
class SpatialBeam:
    """A beam along x of its clamp frame: ``bending_y`` (deflection along y), ``bending_z``
    (along z, or None: rigid in that plane), ``torsion`` (about x, or None: rigid in torsion).
    Both bending families share the beam's length, line mass and tip mass (each has its own EI
    and tip rotary inertia, about z and y respectively); the shaft shares the length. Modal
    coordinates q = [phi_y, phi_z, theta] (module docstring)."""

    bending_y: EulerBernoulliBeam
    bending_z: EulerBernoulliBeam | None = None
    torsion: TorsionShaft | None = None

    n_y: int = field(init=False, repr=False)
    n_z: int = field(init=False, repr=False)
    n_modes: int = field(init=False, repr=False)
    cross_mass: np.ndarray = field(init=False, repr=False)
    line_modal_mass: np.ndarray = field(init=False, repr=False)
    stiffness: np.ndarray = field(init=False, repr=False)
    damping: np.ndarray = field(init=False, repr=False)
    _line: LineMass = field(init=False, repr=False)

    def __post_init__(self) -> None:
        _check_families(self.bending_y, self.bending_z, self.torsion)
        set_ = object.__setattr__
        families = self._families()
        set_(self, "n_y", int(self.bending_y.n_modes))
        set_(self, "n_z", 0 if self.bending_z is None else int(self.bending_z.n_modes))
        set_(self, "n_modes", sum(int(f.n_modes) for f in families))
        set_(self, "cross_mass", self._cross_mass())
        for name in ("line_modal_mass", "stiffness", "damping"):
            set_(self, name, block_diag(*(getattr(f, name) for f in families)))
        for name in ("cross_mass", "line_modal_mass", "stiffness", "damping"):
            getattr(self, name).setflags(write=False)
        set_(self, "_line", self._line_mass())

    def _families(self) -> list:
        return [f for f in (self.bending_y, self.bending_z, self.torsion) if f is not None]

    def _cross_mass(self) -> np.ndarray:
        """M_yz = int rho A psi_y psi_z^T (n_y, n_z) kg."""
        y, z = self.bending_y, self.bending_z
        if z is None:
            return np.zeros((self.n_y, 0))
        x, weights = (y if y.n_modes >= z.n_modes else z).quadrature()   # exact for both
        return y.mass_per_length * (y.mode_shapes(x) * weights) @ z.mode_shapes(x).T

    def _line_mass(self) -> LineMass:
        """The tensors of G and C (module docstring) for :class:`LineMass`."""
        n, ny, nz = self.n_modes, self.n_y, self.n_z
        y_, z_, t_ = slice(0, ny), slice(ny, ny + nz), slice(ny + nz, n)
        g1, g2 = np.zeros((6, 6, n)), np.zeros((6, 6, n, n))
        c0, c1 = np.zeros((6, n)), np.zeros((6, n, n))
        y = self.bending_y
        for (i, j), value in (((V1, W3), -y.line_a), ((V3, W1), y.line_a),
                              ((W1, W2), -y.line_b)):
            g1[i, j, y_] = g1[j, i, y_] = value
        for row in (W1, W3):
            g2[row, row, y_, y_] = y.line_modal_mass
        c0[V2, y_], c0[W3, y_] = y.line_a, y.line_b
        z = self.bending_z
        if z is not None:
            for (i, j), value in (((V1, W2), z.line_a), ((V2, W1), -z.line_a),
                                  ((W1, W3), -z.line_b)):
                g1[i, j, z_] = g1[j, i, z_] = value
            for row in (W1, W2):
                g2[row, row, z_, z_] = z.line_modal_mass
            cross = self.cross_mass                       # G[W2, W3] = -phi_y^T M_yz phi_z
            g2[W2, W3, y_, z_] = g2[W3, W2, y_, z_] = -0.5 * cross
            g2[W2, W3, z_, y_] = g2[W3, W2, z_, y_] = -0.5 * cross.T
            c0[V3, z_], c0[W2, z_] = z.line_a, -z.line_b
            c1[W1, y_, z_], c1[W1, z_, y_] = -cross, cross.T   # the planes' gyroscopic coupling
        if self.torsion is not None:
            c0[W1, t_] = self.torsion.line_c
        return LineMass(g1, g2, c0, c1, self.line_modal_mass.copy(), self.stiffness.copy(),
                        self.damping.copy())

    @property
    def modes_argument(self) -> dict[str, int]:
        """The ``n_modes`` that :meth:`FlexibleArm.from_urdf` takes to build this beam again:
        the count of each family by its ``<flexible_link>`` attribute's name."""
        return {"modes": self.n_y, "modes_2": self.n_z,
                "torsion_modes": 0 if self.torsion is None else int(self.torsion.n_modes)}

    def tip_coordinates(self) -> dict[str, np.ndarray]:
        """The rows of S (:mod:`pinflex.model.chain`) by tip joint kind, (n_modes,) each: the
        deflections along y and z (psi(L) = 1), their slopes psi'(L) and the twist (chi(L) = 1),
        for the families the beam has."""
        ny, nz, n = self.n_y, self.n_z, self.n_modes
        y_, z_, t_ = slice(0, ny), slice(ny, ny + nz), slice(ny + nz, n)
        rows = {}
        for kind, columns, family, values in (
                ("deflection", y_, self.bending_y, None),
                ("deflection_2", z_, self.bending_z, None),
                ("slope", y_, self.bending_y, "tip_slopes"),
                ("slope_2", z_, self.bending_z, "tip_slopes"),
                ("twist", t_, self.torsion, None)):
            if family is not None:
                rows[kind] = np.zeros(n)
                rows[kind][columns] = 1.0 if values is None else getattr(family, values)
        return rows

    @property
    def deflection_rows(self) -> np.ndarray:
        """The tip deflections along y and along z (of the families the beam has) as rows over
        the modal coordinates (1 or 2, n_modes): sum_j phi_yj and sum_j phi_zj."""
        rows = self.tip_coordinates()
        return np.stack([rows[kind] for kind in ("deflection", "deflection_2") if kind in rows])

    @property
    def length(self) -> float:
        """L (m), the beam's."""
        return self.bending_y.length

    @property
    def damping_ratio(self) -> float:
        """zeta of the bending modes along y (the loader gives every family the link's)."""
        return self.bending_y.damping_ratio

    @property
    def geometric_stiffening(self) -> bool:
        """False: not available in 3-D yet."""
        return False

    def line_mass(self) -> LineMass:
        """The beam's line mass (:class:`~pinflex.model.line_mass.LineMass`)."""
        return self._line

    @property
    def natural_frequencies(self) -> np.ndarray:
        """Bending along y, along z, then torsion (rad/s), each family in increasing order."""
        return np.concatenate([f.natural_frequencies for f in self._families()])

    def frame_inertia_batch(self, q: np.ndarray) -> np.ndarray:
        """G(q) (m, 6, 6) at modal states q (m, n_modes) (module docstring)."""
        return self._line.inertia(q)

    def frame_coupling_batch(self, q: np.ndarray) -> np.ndarray:
        """C(q) (m, 6, n_modes) at modal states q (m, n_modes) (module docstring)."""
        return self._line.coupling(q)

    def deformation_kinetic_energy(self, velocity: np.ndarray, q: np.ndarray,
                                   dq: np.ndarray) -> float:
        """Delta T (J) for the clamp frame's velocity nu = (V, omega) (6,) in its own axes."""
        return float(self._line.kinetic_energy(velocity[None], q[None], dq[None])[0])

    def deformation_potential_energy(self, gravity_local: np.ndarray, q: np.ndarray) -> float:
        """1/2 q^T K q - g_y a_y^T phi_y - g_z a_z^T phi_z (J), g (3,) in the clamp frame's axes
        (the line's share; the tip mass is a body of the rigid chain)."""
        return float(self._line.potential_energy(gravity_local[None], q[None])[0])


def _check_families(y: object, z: object, shaft: object) -> None:
    """One beam: both bending families of the same line and tip mass, the shaft as long."""
    if not (isinstance(y, EulerBernoulliBeam)
            and (z is None or isinstance(z, EulerBernoulliBeam))):
        raise ModelError("a spatial beam's bending families must be EulerBernoulliBeam "
                         "(the one along z may be None)")
    if shaft is not None and not isinstance(shaft, TorsionShaft):
        raise ModelError("a spatial beam's torsion must be a TorsionShaft or None")
    for name in ("length", "mass_per_length", "tip_mass"):
        if z is not None and not np.isclose(getattr(y, name), getattr(z, name), rtol=1e-12,
                                            atol=0.0):
            raise ModelError(f"the bending families of a spatial beam differ in {name}: "
                             f"{getattr(y, name)!r} along y, {getattr(z, name)!r} along z")
    if y.geometric_stiffening or (z is not None and z.geometric_stiffening):
        raise ModelError("geometric stiffening is not available for a spatial beam yet")
    if shaft is not None and not np.isclose(shaft.length, y.length, rtol=1e-12, atol=0.0):
        raise ModelError(f"the torsion shaft's length {shaft.length!r} m is not the beam's "
                         f"{y.length!r} m")
