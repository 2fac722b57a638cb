r"""Assumed-mode Euler-Bernoulli beam: the flexible last link.

The link is a uniform beam of length :math:`L`, clamped at its hub (frame N's origin)
and free at the tip, where it carries a point payload of mass :math:`m_p`. Its
transverse deflection along frame N's y axis is expanded on the beam's own
eigenfunctions (docs/model.md, section 2),

.. math::  w(x, t) = \sum_j \psi_j(x)\, \phi_j(t), \qquad \psi_j(L) = 1,

so that the tip deflection is :math:`\delta = \sum_j \phi_j` (metres). With
:math:`s = \beta L` and :math:`\mu = m_p / (\rho A L)` the frequency equation is

.. math::  1 + \cos s \cosh s + \mu s (\cos s \sinh s - \sin s \cosh s) = 0,
           \qquad \omega = \beta^2 \sqrt{EI / \rho A}.

Everything here is a constant of the beam, computed once when the beam is built
(roots, mode shapes, shape integrals); nothing depends on the arm's state.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field

import numpy as np
from numpy.polynomial.legendre import leggauss
from scipy.optimize import brentq

from ..errors import ModelError
from .line_mass import V1, V2, W3, LineMass

__all__ = ["MAX_MODES", "EulerBernoulliBeam"]

#: The most modes whose roots double precision resolves here. :func:`_eigenvalues` scans the
#: frequency equation, which divides by cosh(s), on s in [0, (M + 1) pi]; cosh(s) ~ e^s / 2 is
#: finite up to s = ln(2 * DBL_MAX) = 710.48, so (M + 1) pi must stay below it: M <= 225.
MAX_MODES = math.floor((math.log(sys.float_info.max) + math.log(2.0)) / math.pi) - 1


def _frequency_function(s: float, mu: float, j: float = 0.0) -> float:
    """The frequency equation of the clamped beam with a tip mass and rotary inertia, divided
    by cosh(s) so that it stays finite for large s:

    1 + cos s cosh s + mu s (cos s sinh s - sin s cosh s) - j s^3 (sin s cosh s + cos s sinh s)
    + mu j s^4 (1 - cos s cosh s) = 0,  mu = m / (rho A L), j = J / (rho A L^3)

    (the determinant of the tip's moment and shear conditions, section 2 of docs/model.md).
    """
    c, sn, th, sech = math.cos(s), math.sin(s), math.tanh(s), 1.0 / math.cosh(s)
    return (sech + c + mu * s * (c * th - sn) - j * s**3 * (sn + c * th)
            + mu * j * s**4 * (sech - c))


def _eigenvalues(mu: float, n_modes: int, j: float = 0.0) -> np.ndarray:
    """The first ``n_modes`` roots s_j = beta_j L of the clamped-loaded frequency equation."""
    # Root j lies below (j + 1/2) pi for any tip load (a load only lowers the frequencies);
    # scan a grid finer than the root spacing (about pi) and polish each sign change with
    # Brent's method.
    grid = np.linspace(1e-9, (n_modes + 1.0) * np.pi, 64 * (n_modes + 1) + 1)
    values = np.array([_frequency_function(s, mu, j) for s in grid])
    roots = []
    for lo, hi, f_lo, f_hi in zip(grid[:-1], grid[1:], values[:-1], values[1:]):
        if f_lo * f_hi < 0.0:
            roots.append(brentq(_frequency_function, lo, hi, args=(mu, j), xtol=1e-15,
                                rtol=1e-15))
            if len(roots) == n_modes:
                break
    return np.array(roots)


def _shape_coefficients(s: np.ndarray, mu: float, j: float) -> tuple[np.ndarray, ...]:
    """psi(xi) = 1/2 G e^(xi - s) + 1/2 H e^-xi - C1 cos xi - C2 sin xi at the roots s, from
    psi = C1 (cosh - cos) + C2 (sinh - sin) scaled by e^-s, (C1, C2) the null vector of the
    tip's moment row (or of its shear row, where that one is the better conditioned).

    G = e^s (C1 + C2) is formed without the cancellation of its two O(1) halves, so that high
    modes keep full precision. Returns (G, H, C1, C2), each (M,).
    """
    em, e2m, c, sn = np.exp(-s), np.exp(-2.0 * s), np.cos(s), np.sin(s)
    ch, sh = 0.5 * (1.0 + e2m), 0.5 * (1.0 - e2m)           # e^-s cosh s, e^-s sinh s
    js3, mus = j * s**3, mu * s
    # moment row: EI psi''(L) = J omega^2 psi'(L);  shear row: EI psi'''(L) = -m omega^2 psi(L)
    moment = (ch + em * c - js3 * (sh + em * sn), sh + em * sn - js3 * (ch - em * c))
    shear = (sh - em * sn + mus * (ch - em * c), ch + em * c + mus * (sh - em * sn))
    use_moment = np.hypot(*moment) >= np.hypot(*shear)
    c1 = np.where(use_moment, moment[1], shear[1])
    c2 = -np.where(use_moment, moment[0], shear[0])
    growing = np.where(use_moment, -em + sn - c + js3 * (sn + c - em),
                       em + c + sn + mus * (c - sn - em))
    return growing, c1 - c2, c1, c2


# ---------------------------------------------------------------------------------------------
# The beam in the moving frame of its hub
# ---------------------------------------------------------------------------------------------
# The beam is clamped in frame N, whose motion enters through six numbers, all in frame N's own
# axes (Pinocchio's LOCAL convention):
#
#     frame_motion = [v_x, v_y, omega, a_x, a_y, domega]
#
# (v_x, v_y, omega) is the planar spatial velocity of the frame, (a_x, a_y, domega) its spatial
# acceleration d/dt of those components, with gravity folded in as in Pinocchio's RNEA:
# (a_x, a_y) = spatial linear acceleration - R_N^T g. The deformation kinetic energy
#
#     dT = 1/2 dphi^T Mphi dphi + dphi^T (a v_y + b omega) - omega v_x a^T phi
#          + 1/2 omega^2 phi^T Mphi phi
#
# (docs/model.md, section 2, exact for a line mass) gives, by Lagrange's equations, the modal rows of
# B ddq + h and the extra wrench that frame N must exert on the deforming beam. The functions
# below take arrays whose last axis is the component axis, so that they also run over a batch.

VX, VY, OMEGA, AX, AY, DOMEGA = range(6)


class _MovingFrameTerms:
    """Mixin of :class:`EulerBernoulliBeam`: its dynamics in a moving, accelerating frame.

    The value functions accept one state (``frame_motion`` (6,), ``phi`` (M,)) or a batch
    (``(m, 6)``, ``(m, M)``); ``frame_motion.T`` unpacks either into its six components. They
    are written with few NumPy calls because they run once per state in the solver's loop.
    """

    line_a: np.ndarray
    line_b: np.ndarray
    line_modal_mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    geometric_stiffening: bool
    _foreshortening: tuple[np.ndarray, np.ndarray]   # H0, H1 (M, M)

    def modal_residual(self, frame_motion: np.ndarray, phi: np.ndarray, dphi: np.ndarray,
                       ddphi: np.ndarray) -> np.ndarray:
        """The modal rows of B ddq + h (N), shape (..., M):

        Mphi ddphi + a (a_y + omega v_x) + b domega - omega^2 Mphi phi + K phi + D dphi.
        """
        vx, vy, omega, ax, ay, domega = frame_motion.T
        drive = np.asarray(ay + omega * vx)[..., None]
        residual = ((ddphi - np.asarray(omega * omega)[..., None] * phi) @ self.line_modal_mass
                    + drive * self.line_a + np.asarray(domega)[..., None] * self.line_b
                    + phi @ self.stiffness + dphi @ self.damping)
        if self.geometric_stiffening:
            h0, h1 = self._foreshortening
            axial = np.asarray(ax - omega * vy)[..., None]      # the frame's classical a_x
            residual = (residual + np.asarray(omega * omega)[..., None] * (phi @ h1)
                        - axial * (phi @ h0))
        return residual

    def modal_residual_derivatives(self, frame_motion: np.ndarray, phi: np.ndarray
                                   ) -> tuple[np.ndarray, ...]:
        """The partials of :meth:`modal_residual`, for one state or a batch: d/dframe_motion
        (..., M, 6), d/dphi (..., M, M), d/ddphi = D (M, M), d/dddphi = Mphi (M, M)."""
        vx, vy, omega, ax, _, _ = frame_motion.T
        omega_, vx_ = np.asarray(omega)[..., None], np.asarray(vx)[..., None]
        d_motion = np.zeros((*np.shape(phi), 6))
        d_motion[..., VX] = omega_ * self.line_a
        d_motion[..., OMEGA] = vx_ * self.line_a - 2.0 * omega_ * (phi @ self.line_modal_mass)
        d_motion[..., AY] = self.line_a
        d_motion[..., DOMEGA] = self.line_b
        d_phi = self.stiffness - (omega_ * omega_)[..., None] * self.line_modal_mass
        if self.geometric_stiffening:
            h0, h1 = self._foreshortening
            h0_phi, h1_phi = phi @ h0, phi @ h1
            d_motion[..., VY] += omega_ * h0_phi
            d_motion[..., OMEGA] += 2.0 * omega_ * h1_phi + np.asarray(vy)[..., None] * h0_phi
            d_motion[..., AX] -= h0_phi
            axial = np.asarray(ax - omega * vy)[..., None, None]
            d_phi = d_phi + (omega_ * omega_)[..., None] * h1 - axial * h0
        return d_motion, d_phi, self.damping, self.line_modal_mass

    def frame_wrench(self, frame_motion: np.ndarray, phi: np.ndarray, dphi: np.ndarray,
                     ddphi: np.ndarray) -> np.ndarray:
        """Wrench (f_x, f_y, n_z) in frame N that frame N exerts on the beam's deformation, (..., 3).

        It is d/dt p + ad*_nu p for the momentum p = d(dT)/d nu, gravity on the shifted mass
        included; the rigid beam's own share is Pinocchio's. Units N, N, N m.
        """
        _, vy, omega, ax, _, domega = frame_motion.T
        s0, s1 = phi @ self.line_a, dphi @ self.line_a
        m_phi = phi @ self.line_modal_mass
        fx = -domega * s0 - 2.0 * omega * s1
        fy = ddphi @ self.line_a - omega * omega * s0
        nz = (ddphi @ self.line_b + (omega * vy - ax) * s0 + domega * np.vecdot(m_phi, phi)
              + 2.0 * omega * np.vecdot(m_phi, dphi))
        if self.geometric_stiffening:
            fx, fy, nz = self._foreshortening_wrench(frame_motion, phi, dphi, ddphi, fx, fy, nz)
        return np.array((fx, fy, nz)).T

    def _foreshortening_wrench(self, frame_motion, phi, dphi, ddphi, fx, fy, nz):
        """The wrench of the axial shortening u(x) = -1/2 phi^T H(x) phi: with c0 = phi H0 phi,
        c1 = phi H1 phi, s = phi H0 dphi, the momentum (-s, -omega c0 / 2, -v_y c0 / 2 -
        omega c1) gives f_x -= dphi H0 dphi + phi H0 ddphi - omega^2 c0 / 2,
        f_y -= domega c0 / 2 + 2 omega s, n_z -= (a_y + omega v_x) c0 / 2 + domega c1
        + 2 omega phi H1 dphi."""
        vx, _, omega, _, ay, domega = frame_motion.T
        h0, h1 = self._foreshortening
        h0_phi, h1_phi = phi @ h0, phi @ h1
        c0, c1 = np.vecdot(h0_phi, phi), np.vecdot(h1_phi, phi)
        s = np.vecdot(h0_phi, dphi)
        fx = fx - np.vecdot(dphi @ h0, dphi) - np.vecdot(h0_phi, ddphi) + 0.5 * omega**2 * c0
        fy = fy - 0.5 * domega * c0 - 2.0 * omega * s
        nz = nz - 0.5 * (ay + omega * vx) * c0 - domega * c1 - 2.0 * omega * np.vecdot(h1_phi, dphi)
        return fx, fy, nz

    def frame_wrench_derivatives(self, frame_motion: np.ndarray, phi: np.ndarray,
                                 dphi: np.ndarray, ddphi: np.ndarray) -> tuple[np.ndarray, ...]:
        """The wrench and its partials, for one state or a batch.

        Returns (wrench (..., 3), d/dframe_motion (..., 3, 6), d/dphi (..., 3, M),
        d/ddphi (..., 3, M), d/dddphi (3, M) = :attr:`frame_coupling`).
        """
        _, vy, omega, ax, _, domega = frame_motion.T
        a = self.line_a
        s0, s1 = phi @ a, dphi @ a
        m_phi, m_dphi = phi @ self.line_modal_mass, dphi @ self.line_modal_mass
        d_motion = np.zeros((*np.shape(s0), 3, 6))
        d_motion[..., 0, OMEGA] = -2.0 * s1
        d_motion[..., 0, DOMEGA] = -s0
        d_motion[..., 1, OMEGA] = -2.0 * omega * s0
        d_motion[..., 2, VY] = omega * s0
        d_motion[..., 2, OMEGA] = 2.0 * np.vecdot(phi, m_dphi) + vy * s0
        d_motion[..., 2, AX] = -s0
        d_motion[..., 2, DOMEGA] = np.vecdot(phi, m_phi)
        omega_, domega_ = np.asarray(omega)[..., None], np.asarray(domega)[..., None]
        d_phi = np.stack([-domega_ * a, -(omega_ * omega_) * a,
                          np.asarray(omega * vy - ax)[..., None] * a + 2.0 * domega_ * m_phi
                          + 2.0 * omega_ * m_dphi], axis=-2)
        d_dphi = np.stack([-2.0 * omega_ * a, np.zeros_like(m_phi), 2.0 * omega_ * m_phi], axis=-2)
        if self.geometric_stiffening:
            d_phi, d_dphi = self._foreshortening_wrench_partials(
                frame_motion, phi, dphi, ddphi, d_motion, d_phi, d_dphi)
        wrench = self.frame_wrench(frame_motion, phi, dphi, ddphi)
        return wrench, d_motion, d_phi, d_dphi, self.frame_coupling_batch(phi)

    def _foreshortening_wrench_partials(self, frame_motion, phi, dphi, ddphi, d_motion, d_phi,
                                        d_dphi):
        """Add the partials of :meth:`_foreshortening_wrench` (d_motion in place)."""
        vx, _, omega, _, ay, domega = frame_motion.T
        h0, h1 = self._foreshortening
        h0_phi, h1_phi, h0_dphi, h1_dphi = phi @ h0, phi @ h1, dphi @ h0, dphi @ h1
        c0, c1 = np.vecdot(h0_phi, phi), np.vecdot(h1_phi, phi)
        s = np.vecdot(h0_phi, dphi)
        d_motion[..., 0, OMEGA] += omega * c0
        d_motion[..., 1, OMEGA] -= 2.0 * s
        d_motion[..., 1, DOMEGA] -= 0.5 * c0
        d_motion[..., 2, VX] -= 0.5 * omega * c0
        d_motion[..., 2, OMEGA] -= 0.5 * vx * c0 + 2.0 * np.vecdot(h1_phi, dphi)
        d_motion[..., 2, AY] -= 0.5 * c0
        d_motion[..., 2, DOMEGA] -= c1
        omega_, domega_ = np.asarray(omega)[..., None], np.asarray(domega)[..., None]
        drive = np.asarray(ay + omega * vx)[..., None]
        d_phi = d_phi + np.stack([-(ddphi @ h0) + (omega_ * omega_) * h0_phi,
                                  -domega_ * h0_phi - 2.0 * omega_ * h0_dphi,
                                  -drive * h0_phi - 2.0 * domega_ * h1_phi
                                  - 2.0 * omega_ * h1_dphi], axis=-2)
        d_dphi = d_dphi + np.stack([-2.0 * h0_dphi, -2.0 * omega_ * h0_phi,
                                    -2.0 * omega_ * h1_phi], axis=-2)
        return d_phi, d_dphi

    def frame_inertia(self, phi: np.ndarray) -> np.ndarray:
        """G(phi) (3, 3): the deformation's share of the mass matrix in frame-N velocity coordinates.

        dT = 1/2 nu^T G nu + nu^T C dphi + 1/2 dphi^T Mphi dphi for nu = (v_x, v_y, omega), with
        G = [[0, 0, -a.phi], [0, 0, 0], [-a.phi, 0, phi^T Mphi phi]] and the constant
        C = :attr:`frame_coupling`.
        """
        return self.frame_inertia_batch(np.asarray(phi)[None])[0]

    def frame_inertia_batch(self, phi: np.ndarray) -> np.ndarray:
        """:meth:`frame_inertia` at many modal states: phi (m, M) -> G (m, 3, 3)."""
        s0 = phi @ self.line_a
        inertia = np.zeros((len(phi), 3, 3))
        inertia[:, 0, 2] = inertia[:, 2, 0] = -s0
        inertia[:, 2, 2] = np.vecdot(phi @ self.line_modal_mass, phi)
        if self.geometric_stiffening:
            # dT += -omega v_y c0 / 2 - omega^2 c1 / 2 (the shortening's share)
            h0, h1 = self._foreshortening
            c0, c1 = np.vecdot(phi @ h0, phi), np.vecdot(phi @ h1, phi)
            inertia[:, 1, 2] = inertia[:, 2, 1] = -0.5 * c0
            inertia[:, 2, 2] -= c1
        return inertia

    def frame_coupling_batch(self, phi: np.ndarray) -> np.ndarray:
        """C(phi) (..., 3, M): :attr:`frame_coupling`, and with geometric stiffening the row
        -(H0 phi)^T of v_x (dT += -v_x phi^T H0 dphi)."""
        coupling = np.broadcast_to(self._frame_coupling, (*np.shape(phi)[:-1], 3, len(self.line_a)))
        if not self.geometric_stiffening:
            return coupling
        coupling = coupling.copy()
        coupling[..., 0, :] = -(phi @ self._foreshortening[0])
        return coupling

    @property
    def frame_coupling(self) -> np.ndarray:
        """C (3, M) = [0; a^T; b^T] (kg, kg m): the velocity coupling of frame N and the modes."""
        return self._frame_coupling

    def deformation_kinetic_energy(self, velocity: np.ndarray, phi: np.ndarray,
                                   dphi: np.ndarray) -> float:
        """dT (J) for the frame velocity (v_x, v_y, omega) in frame N's axes."""
        vx, vy, omega = velocity
        energy = (0.5 * dphi @ self.line_modal_mass @ dphi
                  + dphi @ (self.line_a * vy + self.line_b * omega)
                  - omega * vx * (self.line_a @ phi)
                  + 0.5 * omega**2 * (phi @ self.line_modal_mass @ phi))
        if self.geometric_stiffening:
            h0, h1 = self._foreshortening
            energy += (-vx * (phi @ h0 @ dphi) - 0.5 * omega * vy * (phi @ h0 @ phi)
                       - 0.5 * omega**2 * (phi @ h1 @ phi))
        return float(energy)

    def deformation_potential_energy(self, gravity_local: np.ndarray, phi: np.ndarray) -> float:
        """1/2 phi^T K phi - g_y a^T phi (J), g along the frame's axes; with geometric stiffening
        also + g_x phi^T H0 phi / 2, the weight of the axially shortened beam and tip load."""
        energy = 0.5 * phi @ self.stiffness @ phi - gravity_local[1] * (self.line_a @ phi)
        if self.geometric_stiffening:
            energy += 0.5 * gravity_local[0] * (phi @ self._foreshortening[0] @ phi)
        return float(energy)


@dataclass(frozen=True)
class EulerBernoulliBeam(_MovingFrameTerms):
    r"""A clamped-free uniform beam with a tip point mass, discretised by its own modes.

    Parameters
    ----------
    length : float
        L, m.
    flexural_rigidity : float
        EI, N m^2.
    mass_per_length : float
        rho A, kg/m.
    tip_mass : float
        m_t, kg: the mass the tip carries (payload, and for a link inside the chain everything
        beyond it); 0 for a bare beam.
    n_modes : int
        M >= 1, number of assumed modes kept.
    damping_ratio : float
        zeta >= 0 of every mode: D_jj = 2 zeta omega_j Mphi_jj.
    tip_inertia : float
        J_t, kg m^2: the rotary inertia the tip carries, about the tip.
    geometric_stiffening : bool
        keep the axial shortening u(x) = -1/2 int_0^x w'^2 of the beam and its tip load in
        the kinetic energy (the centrifugal stiffening; docs/model.md, section 3.2); off by
        default, as in the paper.

    The modes are those of the beam clamped at x = 0 and loaded at its tip by (m_t, J_t); the
    dynamics of the arm use only the line mass's integrals (``line_*``), since the tip load's
    own motion is Pinocchio's (the bodies beyond ride the deformed tip).

    Attributes (computed once)
    --------------------------
    eigenvalues : (M,) array
        s_j = beta_j L, dimensionless.
    natural_frequencies : (M,) array
        omega_j, rad/s, ascending.
    a, b : (M,) arrays
        the loaded beam's a_j = int rhoA psi_j dx + m_t (kg), b_j = int rhoA x psi_j dx
        + m_t L + J_t psi_j'(L) (kg m).
    modal_mass : (M, M) array
        the loaded beam's Mphi_jk = int rhoA psi_j psi_k dx + m_t + J_t psi_j'(L) psi_k'(L)
        (kg); diagonal for these modes.
    line_a, line_b, line_modal_mass : (M,), (M,), (M, M)
        the same integrals of the line mass alone.
    tip_slopes : (M,) array
        psi_j'(L) (1/m); psi_j(L) = 1.
    stiffness : (M, M) array
        K = diag(omega_j^2 Mphi_jj) = EI int psi_j'' psi_k'' dx, N/m.
    damping : (M, M) array
        D = diag(2 zeta omega_j Mphi_jj), N s/m.
    """

    length: float
    flexural_rigidity: float
    mass_per_length: float
    tip_mass: float = 0.0
    n_modes: int = 2
    damping_ratio: float = 0.0
    tip_inertia: float = 0.0
    geometric_stiffening: bool = False

    eigenvalues: np.ndarray = field(init=False, repr=False)
    natural_frequencies: np.ndarray = field(init=False, repr=False)
    a: np.ndarray = field(init=False, repr=False)
    b: np.ndarray = field(init=False, repr=False)
    modal_mass: np.ndarray = field(init=False, repr=False)
    stiffness: np.ndarray = field(init=False, repr=False)
    damping: np.ndarray = field(init=False, repr=False)
    line_a: np.ndarray = field(init=False, repr=False)
    line_b: np.ndarray = field(init=False, repr=False)
    line_modal_mass: np.ndarray = field(init=False, repr=False)
    tip_slopes: np.ndarray = field(init=False, repr=False)
    _coefficients: tuple = field(init=False, repr=False)
    _foreshortening: tuple = field(init=False, repr=False)
    _scale: np.ndarray = field(init=False, repr=False)
    _frame_coupling: np.ndarray = field(init=False, repr=False)

    @classmethod
    def from_section(
        cls,
        length: float,
        youngs_modulus: float,
        density: float,
        width: float,
        thickness: float,
        tip_mass: float = 0.0,
        n_modes: int = 2,
        damping_ratio: float = 0.0,
        tip_inertia: float = 0.0,
        geometric_stiffening: bool = False,
    ) -> EulerBernoulliBeam:
        """Beam of rectangular section; ``thickness`` is the in-plane (bending) size, all SI."""
        for name, value in (("youngs_modulus", youngs_modulus), ("density", density),
                            ("width", width), ("thickness", thickness)):
            _require_positive(name, value)
        return cls(
            length=length,
            flexural_rigidity=youngs_modulus * width * thickness**3 / 12.0,
            mass_per_length=density * width * thickness,
            tip_mass=tip_mass,
            n_modes=n_modes,
            damping_ratio=damping_ratio,
            tip_inertia=tip_inertia,
            geometric_stiffening=geometric_stiffening,
        )

    def __post_init__(self) -> None:
        _require_positive("length", self.length)
        _require_positive("flexural_rigidity (EI)", self.flexural_rigidity)
        _require_positive("mass_per_length (rho*A)", self.mass_per_length)
        if not (_is_number(self.tip_mass) and np.isfinite(self.tip_mass) and self.tip_mass >= 0.0):
            raise ModelError(f"tip_mass must be >= 0 kg, got {self.tip_mass!r}")
        if not (_is_number(self.tip_inertia) and np.isfinite(self.tip_inertia)
                and self.tip_inertia >= 0.0):
            raise ModelError(f"tip_inertia must be >= 0 kg m^2, got {self.tip_inertia!r}")
        if not isinstance(self.geometric_stiffening, bool | np.bool_):
            raise ModelError("geometric_stiffening must be True or False, got "
                             f"{self.geometric_stiffening!r}")
        if isinstance(self.n_modes, bool) or not isinstance(self.n_modes, (int, np.integer)) \
                or self.n_modes < 1:
            raise ModelError(f"n_modes must be an integer >= 1, got {self.n_modes!r}")
        if self.n_modes > MAX_MODES:
            raise ModelError(modes_beyond_precision(self.n_modes))
        if not (_is_number(self.damping_ratio) and np.isfinite(self.damping_ratio)
                and self.damping_ratio >= 0.0):
            raise ModelError(f"damping_ratio must be >= 0, got {self.damping_ratio!r}")

        set_ = object.__setattr__  # frozen dataclass: the derived constants are set once, here
        line_mass = self.mass_per_length * self.length
        mu, j = self.tip_mass / line_mass, self.tip_inertia / (line_mass * self.length**2)
        s = _eigenvalues(mu, int(self.n_modes), j)
        if len(s) < self.n_modes:
            raise ModelError(f"found only {len(s)} of {self.n_modes} beam eigenvalues")
        set_(self, "eigenvalues", s)
        set_(self, "natural_frequencies",
             (s / self.length) ** 2 * math.sqrt(self.flexural_rigidity / self.mass_per_length))
        set_(self, "_coefficients", _shape_coefficients(s, mu, j))
        set_(self, "_scale", np.ones_like(s))
        set_(self, "_scale", 1.0 / self.mode_shapes(np.array([self.length]))[:, 0])
        set_(self, "tip_slopes", self.mode_shapes(np.array([self.length]), 1)[:, 0])

        x, weights = self.quadrature()
        psi = self.mode_shapes(x)
        rho_a, m_t, j_t, length = (self.mass_per_length, self.tip_mass, self.tip_inertia,
                                   self.length)
        set_(self, "line_a", rho_a * psi @ weights)
        set_(self, "line_b", rho_a * psi @ (weights * x))
        line_modal_mass = rho_a * (psi * weights) @ psi.T
        set_(self, "line_modal_mass", 0.5 * (line_modal_mass + line_modal_mass.T))
        slopes = self.tip_slopes
        set_(self, "a", self.line_a + m_t)
        set_(self, "b", self.line_b + m_t * length + j_t * slopes)
        set_(self, "modal_mass", self.line_modal_mass + m_t + j_t * np.outer(slopes, slopes))
        m_diag = np.diag(self.modal_mass)
        set_(self, "stiffness", np.diag(self.natural_frequencies**2 * m_diag))
        set_(self, "damping", np.diag(2.0 * self.damping_ratio * self.natural_frequencies * m_diag))
        set_(self, "_frame_coupling", np.stack([np.zeros_like(self.a), self.line_a, self.line_b]))
        set_(self, "_foreshortening", self._foreshortening_integrals(x, weights))
        for name in ("_frame_coupling", "eigenvalues", "natural_frequencies", "a", "b", "modal_mass",
                     "stiffness", "damping", "line_a", "line_b", "line_modal_mass", "tip_slopes"):
            getattr(self, name).setflags(write=False)

    def _foreshortening_integrals(self, x: np.ndarray, weights: np.ndarray) -> tuple:
        """H0 = int rhoA H(x) dx + m_t H(L), H1 = int rhoA x H(x) dx + m_t L H(L) (M, M), with
        H(x) = int_0^x psi' psi'^T: the axial shortening u(x) = -1/2 phi^T H(x) phi weighed by
        the line mass and the tip load (a point mass at the tip). By parts, H0 = int psi' psi'^T
        (rho A (L - x) + m_t) dx and H1 = int psi' psi'^T (rho A (L^2 - x^2) / 2 + m_t L) dx."""
        slope = self.mode_shapes(x, 1)
        rho_a, m_t, length = self.mass_per_length, self.tip_mass, self.length
        h0 = (slope * weights * (rho_a * (length - x) + m_t)) @ slope.T
        h1 = (slope * weights * (0.5 * rho_a * (length**2 - x**2) + m_t * length)) @ slope.T
        h0, h1 = 0.5 * (h0 + h0.T), 0.5 * (h1 + h1.T)
        for h in (h0, h1):
            h.setflags(write=False)
        return h0, h1

    @property
    def modes_argument(self) -> int:
        """The ``n_modes`` that :meth:`FlexibleArm.from_urdf` takes to build this beam again."""
        return int(self.n_modes)

    def tip_coordinates(self) -> dict[str, np.ndarray]:
        """The rows of S (:mod:`pinflex.model.chain`) by tip joint kind: the deflection
        sum_j psi_j(L) phi_j = sum_j phi_j and the slope sum_j psi_j'(L) phi_j, (M,) each."""
        return {"deflection": np.ones(int(self.n_modes)), "slope": np.array(self.tip_slopes)}

    @property
    def deflection_rows(self) -> np.ndarray:
        """The tip deflection's rows over the modal coordinates (1, M): delta = sum_j phi_j."""
        return np.ones((1, int(self.n_modes)))

    def line_mass(self) -> LineMass:
        """The beam's line mass as the tensors of :class:`~pinflex.model.line_mass.LineMass`, in
        the planar rows (V1, V2, W3) of the 6-D frame motion: G[V1, W3] = -a.phi,
        G[W3, W3] = phi^T Mphi phi, C = [0; a; b] on (V1, V2, W3), and with geometric stiffening
        G[V2, W3] -= c0 / 2, G[W3, W3] -= c1, C[V1] = -(H0 phi)^T (the terms of
        :meth:`frame_inertia_batch` and :meth:`frame_coupling_batch`). Valid for frame motions
        in the beam's plane (the planar arms): a spatial motion needs the out-of-plane terms of
        :class:`~pinflex.model.spatial_beam.SpatialBeam`."""
        n = int(self.n_modes)
        g1, g2 = np.zeros((6, 6, n)), np.zeros((6, 6, n, n))
        c0, c1 = np.zeros((6, n)), np.zeros((6, n, n))
        g1[V1, W3] = g1[W3, V1] = -self.line_a
        g2[W3, W3] = self.line_modal_mass
        c0[V2], c0[W3] = self.line_a, self.line_b
        if self.geometric_stiffening:
            h0, h1 = self._foreshortening
            g2[V2, W3] = g2[W3, V2] = -0.5 * h0
            g2[W3, W3] = g2[W3, W3] - h1
            c1[V1] = -h0
        return LineMass(g1, g2, c0, c1, self.line_modal_mass.copy(), self.stiffness.copy(),
                        self.damping.copy())

    # ------------------------------------------------------------------ shapes
    def mode_shapes(self, x: np.ndarray, derivative: int = 0) -> np.ndarray:
        """d^k psi_j / dx^k at the points x (m), shape (M, len(x)); k = ``derivative`` in 0..4."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        beta = self.eigenvalues[:, None] / self.length
        xi = beta * x[None, :]
        s = self.eigenvalues[:, None]
        growing, decaying, c1, c2 = (c[:, None] for c in self._coefficients)
        k = derivative
        shift = k * np.pi / 2.0
        value = (0.5 * growing * np.exp(xi - s) + 0.5 * decaying * (-1.0) ** k * np.exp(-xi)
                 - c1 * np.cos(xi + shift) - c2 * np.sin(xi + shift))
        return self._scale[:, None] * beta**k * value

    def quadrature(self) -> tuple[np.ndarray, np.ndarray]:
        """Gauss-Legendre nodes (m) and weights on [0, L], exact for products of two modes."""
        nodes, weights = leggauss(40 + 12 * int(self.n_modes))
        half = 0.5 * self.length
        return half * (nodes + 1.0), half * weights

    # --------------------------------------------------------------- derived
    @property
    def mass(self) -> float:
        """Mass of the beam alone, rho A L (kg)."""
        return self.mass_per_length * self.length

    @property
    def mass_ratio(self) -> float:
        """mu = m_t / (rho A L)."""
        return self.tip_mass / self.mass

    def deflection(self, x: np.ndarray, phi: np.ndarray) -> np.ndarray:
        """w(x) = sum_j psi_j(x) phi_j (m) at points x.

        phi of shape (M,) gives (len(x),); phi of shape (M, k) gives (len(x), k).
        """
        return self.mode_shapes(x).T @ np.asarray(phi, dtype=float)

    def static_tip_compliance(self) -> float:
        """Tip deflection per unit tip force of the truncated modal model, sum_j psi_j(L)^2 / K_jj (m/N).

        Tends to L^3 / (3 EI) from below as modes are added.
        """
        return float(np.sum(1.0 / np.diag(self.stiffness)))


def modes_beyond_precision(n_modes: int) -> str:
    """Why ``n_modes`` > :data:`MAX_MODES` is refused, for the message of whoever refuses it."""
    return (f"n_modes = {n_modes} is more than double precision resolves: the frequency "
            f"equation of mode {n_modes} needs cosh(s) up to s = {(n_modes + 1) * math.pi:.1f}, "
            f"beyond the largest double (cosh overflows above s = 710.5); at most {MAX_MODES} "
            "modes")


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool)


def _require_positive(name: str, value: float) -> None:
    if not (_is_number(value) and np.isfinite(value) and value > 0.0):
        raise ModelError(f"{name} must be a positive finite number, got {value!r}")
