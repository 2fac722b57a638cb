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
    damping (n, n) in kg, N/m and N s/m (or the matching angular units of torsion).

    The contractions run as matrix products on the tensors flattened once (``_g1``: (36, n),
    ``_g2``: (36, n^2), ``_c1``: (6 n, n)): they run once per solver evaluation over every node.
    """

    g1: np.ndarray
    g2: np.ndarray
    c0: np.ndarray
    c1: np.ndarray
    modal_mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    n_modes: int = field(init=False)
    _g1: np.ndarray = field(init=False, repr=False)
    _g2: np.ndarray = field(init=False, repr=False)
    _c1: np.ndarray = field(init=False, repr=False)
    _columns: tuple = field(init=False, repr=False)

    def __post_init__(self) -> None:
        n = int(self.modal_mass.shape[0])
        set_ = object.__setattr__
        set_(self, "n_modes", n)
        set_(self, "_g1", self.g1.reshape(36, n))
        set_(self, "_g2", self.g2.reshape(36, n * n))
        set_(self, "_c1", self.c1.reshape(6 * n, n))
        # the same tensors arranged for the partials' columns: [j, (i, k)] of G^1 and C^1,
        # [(j, l), (i, k)] of G^2, and C^1 as [i, (k, l)]
        set_(self, "_columns", (self.g1.transpose(1, 0, 2).reshape(6, 6 * n),
                                self.g2.transpose(1, 3, 0, 2).reshape(6 * n, 6 * n),
                                self.c1.transpose(1, 0, 2).reshape(n, 6 * n),
                                self.c1.reshape(6, n * n)))
        for name in ("g1", "g2", "c0", "c1", "modal_mass", "stiffness", "damping"):
            getattr(self, name).setflags(write=False)

    # ------------------------------------------------------------------ the quadratic form
    def inertia(self, q: np.ndarray) -> np.ndarray:
        """G(q) (m, 6, 6)."""
        return self._bilinear(q, q) + (q @ self._g1.T).reshape(-1, 6, 6)

    def _bilinear(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """sum_kl G^2_kl a_k b_l (m, 6, 6)."""
        outer = (a[:, :, None] * b[:, None, :]).reshape(len(a), a.shape[1] * b.shape[1])
        return (outer @ self._g2.T).reshape(-1, 6, 6)

    def inertia_rate(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """dG/dt (m, 6, 6) = G^1 . dq + 2 sum_kl G^2_kl q_k dq_l."""
        return (dq @ self._g1.T).reshape(-1, 6, 6) + 2.0 * self._bilinear(q, dq)

    def inertia_gradient(self, q: np.ndarray) -> np.ndarray:
        """dG/dq_k (m, 6, 6, n) = G^1_k + 2 sum_l G^2_kl q_l."""
        n = self.n_modes
        grad = (q @ self.g2.reshape(36 * n, n).T).reshape(-1, 6, 6, n)
        return self.g1 + 2.0 * grad

    def coupling(self, q: np.ndarray) -> np.ndarray:
        """C(q) (m, 6, n)."""
        return self.c0 + self._coupling_rate(q)

    def _coupling_rate(self, dq: np.ndarray) -> np.ndarray:
        """sum_k C^1_{:,:,k} dq_k (m, 6, n): dC/dt at the rates dq (C is affine)."""
        return (dq @ self._c1.T).reshape(-1, 6, self.n_modes)

    def first_moment(self, q: np.ndarray) -> np.ndarray:
        """U(q) (m, 3) kg m: the shift of the line's first moment int rho A u dx, read off
        G[V, W] = -[U]x."""
        inertia = self.inertia(q)
        return np.stack((inertia[:, V2, W3], -inertia[:, V1, W3], inertia[:, V1, W2]), axis=1)

    # ------------------------------------------------------------------ dynamics
    def wrench(self, motion: np.ndarray, q: np.ndarray, dq: np.ndarray,
               ddq: np.ndarray) -> np.ndarray:
        """W (m, 6) = G alpha + (dG/dt) nu + C ddq + (dC/dt) dq + nu x* p (N, N m)."""
        return self._wrench_parts(motion, q, dq, ddq)[0]

    def _wrench_parts(self, motion: np.ndarray, q: np.ndarray, dq: np.ndarray,
                      ddq: np.ndarray) -> tuple[np.ndarray, ...]:
        """(W, G, dG/dt, C, dC/dt, p): the wrench and the pieces its partials reuse."""
        nu, alpha = motion[:, :6], motion[:, 6:]
        inertia, rate = self.inertia(q), self.inertia_rate(q, dq)
        coupling, coupling_rate = self.coupling(q), self._coupling_rate(dq)
        momentum = _apply(inertia, nu) + _apply(coupling, dq)
        wrench = (_apply(inertia, alpha) + _apply(rate, nu) + _apply(coupling, ddq)
                  + _apply(coupling_rate, dq) + force_cross(nu, momentum))
        return wrench, inertia, rate, coupling, coupling_rate, momentum

    def modal_residual(self, motion: np.ndarray, q: np.ndarray, dq: np.ndarray,
                       ddq: np.ndarray) -> np.ndarray:
        """r (m, n) = M ddq + C^T alpha + (dC/dt)^T nu - 1/2 nu^T dG/dq nu - nu^T dC/dq dq
        + K q + D dq."""
        nu, alpha = motion[:, :6], motion[:, 6:]
        n = self.n_modes
        spin = (nu[:, :, None] * nu[:, None, :]).reshape(len(nu), 36)       # nu nu^T
        centrifugal = 0.5 * (spin @ self._g1) + np.einsum(
            "mkl,ml->mk", (spin @ self._g2).reshape(-1, n, n), q)          # 1/2 nu^T dG/dq nu
        gyroscopic = (nu[:, :, None] * dq[:, None, :]).reshape(len(nu), 6 * n) @ self._c1
        return (ddq @ self.modal_mass + _apply_t(self.coupling(q), alpha)
                + _apply_t(self._coupling_rate(dq), nu) - centrifugal - gyroscopic
                + q @ self.stiffness + dq @ self.damping)

    def wrench_derivatives(self, motion: np.ndarray, q: np.ndarray, dq: np.ndarray,
                           ddq: np.ndarray) -> tuple[np.ndarray, ...]:
        """(W (m, 6), dW/dmotion (m, 6, 12), dW/dq, dW/ddq, dW/dddq = C (m, 6, n))."""
        nu, alpha = motion[:, :6], motion[:, 6:]
        wrench, inertia, rate, coupling, coupling_rate, momentum = self._wrench_parts(
            motion, q, dq, ddq)
        cross = _force_cross_matrix(nu)
        d_motion = np.concatenate((rate + cross @ inertia + _momentum_cross(momentum), inertia),
                                  axis=2)
        # dG/dq_k x = G^1_k x + 2 sum_l G^2_kl q_l x: the columns k of (m, 6, n)
        d_nu_q = self._gradient_apply(q, nu)
        c1_dq = self._c1_columns(dq)                    # sum_j C^1[:, j, k] dq_j (m, 6, n)
        d_q = (self._gradient_apply(q, alpha) + 2.0 * self._g2_columns(dq, nu)
               + self._c1_columns(ddq) + cross @ (d_nu_q + c1_dq))
        d_dq = d_nu_q + c1_dq + coupling_rate + cross @ coupling
        return wrench, d_motion, d_q, d_dq, coupling

    def _g2_columns(self, a: np.ndarray, x: np.ndarray) -> np.ndarray:
        """sum_lj G^2[:, j, k, l] a_l x_j (m, 6, n)."""
        weights = (x[:, :, None] * a[:, None, :]).reshape(len(a), 6 * self.n_modes)  # (j, l)
        return (weights @ self._columns[1]).reshape(-1, 6, self.n_modes)

    def _gradient_apply(self, q: np.ndarray, x: np.ndarray) -> np.ndarray:
        """(dG/dq_k) x for each k (m, 6, n)."""
        return ((x @ self._columns[0]).reshape(-1, 6, self.n_modes)
                + 2.0 * self._g2_columns(q, x))

    def _c1_columns(self, x: np.ndarray) -> np.ndarray:
        """sum_j C^1[:, j, k] x_j (m, 6, n)."""
        return (x @ self._columns[2]).reshape(-1, 6, self.n_modes)

    def modal_residual_derivatives(self, motion: np.ndarray, q: np.ndarray, dq: np.ndarray
                                   ) -> tuple[np.ndarray, ...]:
        """(dr/dmotion (m, n, 12), dr/dq (m, n, n), dr/ddq (m, n, n), dr/dddq = M (n, n))."""
        nu, alpha = motion[:, :6], motion[:, 6:]
        n = self.n_modes
        d_nu = np.swapaxes(self._coupling_rate(dq) - self._gradient_apply(q, nu)
                           - self._c1_columns(dq), 1, 2)
        d_motion = np.concatenate((d_nu, np.swapaxes(self.coupling(q), 1, 2)), axis=2)
        spin = (nu[:, :, None] * nu[:, None, :]).reshape(len(nu), 36)
        d_q = ((alpha @ self._columns[3] - spin @ self._g2).reshape(-1, n, n) + self.stiffness)
        twist = (nu @ self._columns[3]).reshape(-1, n, n)
        d_dq = twist - np.swapaxes(twist, 1, 2) + self.damping
        return d_motion, d_q, d_dq, self.modal_mass

    # ------------------------------------------------------------------ energies
    def kinetic_energy(self, velocity: np.ndarray, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Delta T (m,) J at the frame velocities nu (m, 6)."""
        return (0.5 * np.einsum("mi,mi->m", velocity, _apply(self.inertia(q), velocity))
                + np.einsum("mi,mi->m", velocity, _apply(self.coupling(q), dq))
                + 0.5 * np.einsum("mi,mi->m", dq, dq @ self.modal_mass))

    def potential_energy(self, gravity_local: np.ndarray, q: np.ndarray) -> np.ndarray:
        """1/2 q^T K q - g . U(q) (m,) J, g (m, 3) in the clamp frame's axes (the rigid line's
        and the tip load's weight are Pinocchio's)."""
        return (0.5 * np.einsum("mi,mi->m", q, q @ self.stiffness)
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
    return (matrices @ vectors[:, :, None])[:, :, 0]


def _apply_t(matrices: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """A_k^T x_k for a batch: (m, r, c), (m, r) -> (m, c)."""
    return (vectors[:, None, :] @ matrices)[:, 0, :]
