"""pinflex's own model under a prescribed joint motion: the columns the reference is compared to.

With theta(t) given, the modal rows of the equations of motion (docs/model.md, section 3) are an
ODE in (phi, dphi) alone: ddphi = R1([theta, phi, dtheta, dphi], ddtheta), ``arm.acceleration_control``.
:func:`replay_deflection` integrates it from rest (phi = dphi = 0) under a joint motion;
:func:`held_deflection` gives the vibration after the end with the joints held, where the rows
are affine in (phi, dphi) with constant coefficients, y' = A y + c, and the response is exact:
y(t) = y_s + expm(A t) (y(0) - y_s), y_s = -A^-1 c the static deflection (by A's
eigenvectors, or expm where they are close to parallel).
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from ..errors import InputError, PinflexError
from ..model.arm import FlexibleArm
from .motion import JointMotion

__all__ = ["arm_with_modes", "held_deflection", "replay_deflection"]


def held_deflection(arm: FlexibleArm, x_end: np.ndarray, t: np.ndarray) -> np.ndarray:
    """delta(t) (m,) m at the times t (m,) s after the end, from the state x_end (2n,), the
    joints held at theta(T) (dtheta = ddtheta = 0 from T on)."""
    nj, nm = arm.n_joints, arm.n_modes
    x = np.array(x_end, dtype=float)
    x[arm.nq:arm.nq + nj] = 0.0
    still = np.zeros(nj)

    def rate(y: np.ndarray) -> np.ndarray:   # y = (phi, dphi)
        state = x.copy()
        state[nj:arm.nq], state[arm.nq + nj:] = y[:nm], y[nm:]
        return np.concatenate([y[nm:], arm.acceleration_control(state, still)[0]])

    y0 = np.concatenate([x[nj:arm.nq], x[arm.nq + nj:]])
    c = rate(np.zeros(2 * nm))
    a = np.column_stack([rate(e) - c for e in np.eye(2 * nm)])   # exact: the rows are affine
    rest = -np.linalg.solve(a, c)
    values, vectors = np.linalg.eig(a)     # distinct: +-i omega_j, damped or not
    if np.linalg.cond(vectors) < 1e8:
        weights = np.linalg.solve(vectors, y0 - rest)
        modal = np.exp(np.outer(np.asarray(t, dtype=float), values)) * weights
        return np.sum(rest[:nm]) + np.real(modal @ vectors[:nm].sum(axis=0))
    return np.array([np.sum((rest + expm(a * s) @ (y0 - rest))[:nm]) for s in np.asarray(t)])


def replay_deflection(arm: FlexibleArm, motion: JointMotion, t: np.ndarray,
                      rtol: float = 1e-9, atol: float = 1e-12) -> np.ndarray:
    """delta (m,) m at the increasing times t (m,) s from motion.start, the beam at rest and
    undeformed at the start, the joints moving as ``motion`` says (DOP853, ``rtol``, ``atol`` m
    and m/s)."""
    nm = arm.n_modes

    def rhs(time: float, y: np.ndarray) -> np.ndarray:
        theta, dtheta, ddtheta = motion(np.array([time]))
        state = np.concatenate([theta[0], y[:nm], dtheta[0], y[nm:]])
        return np.concatenate([y[nm:], arm.acceleration_control(state, ddtheta[0])[0]])

    t = np.asarray(t, dtype=float)
    # one integration per interval between the samples, where theta is one polynomial: across
    # a sample its third derivative jumps, which an 8th-order method meets by tiny steps
    bounds = np.unique(np.concatenate([motion.knots[motion.knots < t[-1]], [t[-1]]]))
    y, found = np.zeros(2 * nm), np.empty(len(t))
    for a, b in itertools.pairwise(bounds):
        inside = (t >= a) & ((t < b) | (b == bounds[-1]))
        result = solve_ivp(rhs, (a, b), y, method="DOP853", t_eval=t[inside], rtol=rtol,
                           atol=atol, dense_output=True)
        if not result.success:
            raise PinflexError(f"the {nm}-mode replay failed: {result.message}")
        if inside.any():
            found[inside] = np.asarray(result.y)[:nm].sum(axis=0)
        y = result.sol(b)
    found[t <= bounds[0]] = 0.0
    return found


def arm_with_modes(arm: FlexibleArm, n_modes: int,
                   geometric_stiffening: bool | None = None) -> FlexibleArm:
    """The same arm (its file, damping ratio and gravity) with ``n_modes`` assumed modes, and
    geometric stiffening if asked for (None: the arm's)."""
    source = Path(str(arm.source))
    if not source.is_file():
        raise InputError(f"the arm comes from {arm.source}, not a file: it cannot be loaded with "
                         f"{n_modes} modes")
    if geometric_stiffening is None:
        geometric_stiffening = arm.beam.geometric_stiffening
    return FlexibleArm.from_urdf(source, n_modes=n_modes, damping_ratio=arm.beam.damping_ratio,
                                 gravity=tuple(float(g) for g in arm.gravity),
                                 geometric_stiffening=geometric_stiffening)
