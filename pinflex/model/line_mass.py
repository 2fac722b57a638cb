r"""The line mass of a flexible link in its clamp frame's spatial motion: one law for every beam.

A beam's deformation adds to the kinetic energy of the arm, in the LOCAL spatial velocity
nu = (V, omega) (6,) of the frame c it is clamped in,

.. math::  \Delta T = \tfrac12 \nu^T G(q)\,\nu + \nu^T C(q)\,\dot q + \tfrac12 \dot q^T M \dot q,

with q its modal coordinates (n,), G quadratic and C affine in q:

.. math::  G(q) = \textstyle\sum_k G^1_k q_k + \sum_{kl} G^2_{kl} q_k q_l, \qquad
           C(q) = C^0 + \textstyle\sum_k C^1_{:,:,k}\, q_k

(G^2 symmetric in k, l). The planar beam (:meth:`EulerBernoulliBeam.line_mass`, its axial
shortening included) and the spatial one (:meth:`SpatialBeam.line_mass`) differ only in these
constant tensors, so one set of functions gives every beam's dynamics and their derivatives
(docs/model.md, section 3; docs/design/spatial_links.md, section 3.4).

With alpha = d nu / dt (the LOCAL spatial acceleration, Pinocchio's, gravity folded in as
alpha_V - R^T g as in its RNEA) and the momentum p = G nu + C dq:

- the wrench the frame exerts on the deformation (it is applied to the chain as -W):
  W = dp/dt + nu x* p = G alpha + (dG/dt) nu + C ddq + (dC/dt) dq + nu x* p
  (Featherstone, *Rigid Body Dynamics Algorithms*, 2008, section 2.9: the force cross product
  nu x* f = (omega x f_V + ..., as in :func:`force_cross`));
- the modal rows, from Lagrange's equations:
  r = M ddq + C^T alpha + (dC/dt)^T nu - 1/2 nu^T dG/dq nu - nu^T dC/dq dq + K q + D dq;
- the gravity potential of the deformation, -(R^T g) . U(q), with U = int rho A u dx the shift of
  the line's first moment, which G holds: G[V, W] = -[U]x.

Batches: q, dq, ddq (m, n), nu and alpha (m, 6); the motion (m, 12) = [nu, alpha].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["LineMass", "force_cross"]

V1, V2, V3, W1, W2, W3 = range(6)


@dataclass(frozen=True)
class LineMass:
    """The constant tensors of a line mass (module docstring): g1 (6, 6, n), g2 (6, 6, n, n),
    c0 (6, n), c1 (6, n, n) with c1[:, j, k] = dC[:, j] / dq_k; the modal mass, stiffness and
    damping (n, n) in kg, N/m and N s/m (or the matching angular units of torsion)."""

    g1: np.ndarray
    g2: np.ndarray
    c0: np.ndarray
    c1: np.ndarray
    modal_mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    n_modes: int = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "n_modes", int(self.modal_mass.shape[0]))
        for name in ("g1", "g2", "c0", "c1", "modal_mass", "stiffness", "damping"):
            getattr(self, name).setflags(write=False)

    # ------------------------------------------------------------------ the quadratic form
    def inertia(self, q: np.ndarray) -> np.ndarray:
        """G(q) (m, 6, 6)."""
        return (np.einsum("ijk,mk->mij", self.g1, q)
                + np.einsum("ijkl,mk,ml->mij", self.g2, q, q))

    def inertia_gradient(self, q: np.ndarray) -> np.ndarray:
        """dG/dq_k (m, 6, 6, n) = G^1_k + 2 sum_l G^2_kl q_l."""
        return self.g1 + 2.0 * np.einsum("ijkl,ml->mijk", self.g2, q)

    def coupling(self, q: np.ndarray) -> np.ndarray:
        """C(q) (m, 6, n)."""
        return self.c0 + np.einsum("ijk,mk->mij", self.c1, q)

    def first_moment(self, q: np.ndarray) -> np.ndarray:
        """U(q) (m, 3) kg m: the shift of the line's first moment int rho A u dx, read off
        G[V, W] = -[U]x."""
        inertia = self.inertia(q)
        return np.stack((inertia[:, V2, W3], -inertia[:, V1, W3], inertia[:, V1, W2]), axis=1)

    # ------------------------------------------------------------------ dynamics
    def wrench(self, motion: np.ndarray, q: np.ndarray, dq: np.ndarray,
               ddq: np.ndarray) -> np.ndarray:
        """W (m, 6) = G alpha + (dG/dt) nu + C ddq + (dC/dt) dq + nu x* p (N, N m)."""
        nu, alpha = motion[:, :6], motion[:, 6:]
        d_inertia = self.inertia_gradient(q)
        coupling = self.coupling(q)
        momentum = _apply(self.inertia(q), nu) + _apply(coupling, dq)
        return (_apply(self.inertia(q), alpha)
                + _apply(np.einsum("mijk,mk->mij", d_inertia, dq), nu)
                + _apply(coupling, ddq) + np.einsum("ijk,mj,mk->mi", self.c1, dq, dq)
                + force_cross(nu, momentum))

    def modal_residual(self, motion: np.ndarray, q: np.ndarray, dq: np.ndarray,
                       ddq: np.ndarray) -> np.ndarray:
        """r (m, n) = M ddq + C^T alpha + (dC/dt)^T nu - 1/2 nu^T dG/dq nu - nu^T dC/dq dq
        + K q + D dq."""
        nu, alpha = motion[:, :6], motion[:, 6:]
        return (ddq @ self.modal_mass + np.einsum("mij,mi->mj", self.coupling(q), alpha)
                + np.einsum("ijl,ml,mi->mj", self.c1, dq, nu)
                - 0.5 * np.einsum("mijk,mi,mj->mk", self.inertia_gradient(q), nu, nu)
                - np.einsum("ijk,mi,mj->mk", self.c1, nu, dq)
                + q @ self.stiffness + dq @ self.damping)

    def wrench_derivatives(self, motion: np.ndarray, q: np.ndarray, dq: np.ndarray,
                           ddq: np.ndarray) -> tuple[np.ndarray, ...]:
        """(W (m, 6), dW/dmotion (m, 6, 12), dW/dq, dW/ddq, dW/dddq = C (m, 6, n))."""
        nu, alpha = motion[:, :6], motion[:, 6:]
        inertia, d_inertia, coupling = self.inertia(q), self.inertia_gradient(q), self.coupling(q)
        momentum = _apply(inertia, nu) + _apply(coupling, dq)
        cross = _force_cross_matrix(nu)
        rate = np.einsum("mijk,mk->mij", d_inertia, dq)                    # dG/dt
        d_motion = np.concatenate((rate + cross @ inertia + _momentum_cross(momentum), inertia),
                                  axis=2)
        d_nu_q = np.einsum("mijk,mj->mik", d_inertia, nu)                  # dG/dq_k nu
        d_q = (np.einsum("mijk,mj->mik", d_inertia, alpha)
               + 2.0 * np.einsum("ijkl,ml,mj->mik", self.g2, dq, nu)
               + np.einsum("ijk,mj->mik", self.c1, ddq)
               + cross @ (d_nu_q + np.einsum("ijk,mj->mik", self.c1, dq)))
        d_dq = (d_nu_q + np.einsum("ijk,mj->mik", self.c1, dq)
                + np.einsum("ikl,ml->mik", self.c1, dq) + cross @ coupling)
        wrench = (_apply(inertia, alpha) + _apply(rate, nu) + _apply(coupling, ddq)
                  + np.einsum("ijk,mj,mk->mi", self.c1, dq, dq) + force_cross(nu, momentum))
        return wrench, d_motion, d_q, d_dq, coupling

    def modal_residual_derivatives(self, motion: np.ndarray, q: np.ndarray, dq: np.ndarray
                                   ) -> tuple[np.ndarray, ...]:
        """(dr/dmotion (m, n, 12), dr/dq (m, n, n), dr/ddq (m, n, n), dr/dddq = M (n, n))."""
        nu, alpha = motion[:, :6], motion[:, 6:]
        d_inertia = self.inertia_gradient(q)
        d_nu = (np.einsum("ikl,ml->mki", self.c1, dq) - np.einsum("mijk,mj->mki", d_inertia, nu)
                - np.einsum("ijk,mj->mki", self.c1, dq))
        d_motion = np.concatenate((d_nu, np.swapaxes(self.coupling(q), 1, 2)), axis=2)
        d_q = (np.einsum("ikl,mi->mkl", self.c1, alpha)
               - np.einsum("ijkl,mi,mj->mkl", self.g2, nu, nu) + self.stiffness)
        twist = np.einsum("ikl,mi->mkl", self.c1, nu)
        d_dq = twist - np.swapaxes(twist, 1, 2) + self.damping
        return d_motion, d_q, d_dq, self.modal_mass

    # ------------------------------------------------------------------ energies
    def kinetic_energy(self, velocity: np.ndarray, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Delta T (m,) J at the frame velocities nu (m, 6)."""
        return (0.5 * np.einsum("mi,mij,mj->m", velocity, self.inertia(q), velocity)
                + np.einsum("mi,mij,mj->m", velocity, self.coupling(q), dq)
                + 0.5 * np.einsum("mi,ij,mj->m", dq, self.modal_mass, dq))

    def potential_energy(self, gravity_local: np.ndarray, q: np.ndarray) -> np.ndarray:
        """1/2 q^T K q - g . U(q) (m,) J, g (m, 3) in the clamp frame's axes (the rigid line's
        and the tip load's weight are Pinocchio's)."""
        return (0.5 * np.einsum("mi,ij,mj->m", q, self.stiffness, q)
                - np.einsum("mi,mi->m", gravity_local, self.first_moment(q)))


def force_cross(nu: np.ndarray, force: np.ndarray) -> np.ndarray:
    """nu x* f (m, 6) for motions nu = (v, omega) and forces f = (f, n), both (m, 6):
    (omega x f, omega x n + v x f)."""
    v, omega, f, n = nu[:, :3], nu[:, 3:], force[:, :3], force[:, 3:]
    return np.concatenate((np.cross(omega, f), np.cross(omega, n) + np.cross(v, f)), axis=1)


def _skew(vector: np.ndarray) -> np.ndarray:
    """[a]x (m, 3, 3) with [a]x b = a x b, for a (m, 3)."""
    x, y, z = vector[:, 0], vector[:, 1], vector[:, 2]
    zero = np.zeros_like(x)
    return np.stack((np.stack((zero, -z, y), axis=1), np.stack((z, zero, -x), axis=1),
                     np.stack((-y, x, zero), axis=1)), axis=1)


def _force_cross_matrix(nu: np.ndarray) -> np.ndarray:
    """The (m, 6, 6) matrix of f -> nu x* f: [[w x, 0], [v x, w x]]."""
    v, omega = _skew(nu[:, :3]), _skew(nu[:, 3:])
    zero = np.zeros_like(v)
    return np.concatenate((np.concatenate((omega, zero), axis=2),
                           np.concatenate((v, omega), axis=2)), axis=1)


def _momentum_cross(momentum: np.ndarray) -> np.ndarray:
    """The (m, 6, 6) matrix of nu -> nu x* p at fixed p = (f, n): [[0, -f x], [-f x, -n x]]."""
    f, n = _skew(momentum[:, :3]), _skew(momentum[:, 3:])
    zero = np.zeros_like(f)
    return np.concatenate((np.concatenate((zero, -f), axis=2),
                           np.concatenate((-f, -n), axis=2)), axis=1)


def _apply(matrices: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """A_k x_k for a batch: (m, r, c) @ (m, c) -> (m, r)."""
    return np.einsum("mij,mj->mi", matrices, vectors)
