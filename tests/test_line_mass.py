"""The line mass's one law for every beam (pinflex.model.line_mass): the wrench and the modal
rows of a spatial beam against d'Alembert's principle integrated along the line, the planar
beam's tensors against its own planar functions, the power balance, and every analytic
derivative against central differences."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from pinflex.model.beam import EulerBernoulliBeam
from pinflex.model.line_mass import force_cross
from pinflex.model.spatial_beam import SpatialBeam
from pinflex.model.torsion import TorsionShaft

LINE = dict(length=0.8, mass_per_length=0.30536, tip_mass=0.5)
PLANAR = [0, 1, 5]                                   # V1, V2, W3 of a 6-D motion or force


def spatial_beam(torsion: bool = True) -> SpatialBeam:
    """Two families whose shapes differ (other EI and tip inertias), and a torsion shaft."""
    along_y = EulerBernoulliBeam(**LINE, flexural_rigidity=319.49, n_modes=3, tip_inertia=2.2e-4)
    along_z = EulerBernoulliBeam(**LINE, flexural_rigidity=250.0, n_modes=2, tip_inertia=6e-3)
    shaft = TorsionShaft(0.8, 241.12, 2.504e-5, tip_inertia=2.25e-4, n_modes=2) if torsion else None
    return SpatialBeam(along_y, along_z, shaft)


def random_arguments(rng: np.random.Generator, n: int, m: int = 3) -> tuple[np.ndarray, ...]:
    """motion (m, 12), q, dq, ddq (m, n)."""
    return (rng.normal(0.0, 1.0, (m, 12)), rng.normal(0.0, 0.05, (m, n)),
            rng.normal(0.0, 1.0, (m, n)), rng.normal(0.0, 3.0, (m, n)))


def dalembert(spatial: SpatialBeam, motion: np.ndarray, q: np.ndarray, dq: np.ndarray,
              ddq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The line's wrench about the clamp (its deformed share) and its modal rows, from each
    point's absolute acceleration A + alpha x r + omega x (omega x r) + 2 omega x du + ddu
    (A = a + omega x V, the classical acceleration of the clamp) and the sections' spin, by
    Gauss quadrature on 80 points."""
    y, z, shaft = spatial.bending_y, spatial.bending_z, spatial.torsion
    ny, nz = spatial.n_y, spatial.n_z
    nodes, weights = np.polynomial.legendre.leggauss(80)
    x, weights = 0.4 * (nodes + 1.0), 0.4 * weights
    shapes = (y.mode_shapes(x), z.mode_shapes(x))
    velocity, omega, acceleration, spin_rate = motion[:3], motion[3:6], motion[6:9], motion[9:]

    def lateral(c: np.ndarray) -> np.ndarray:
        return np.stack([0 * x, c[:ny] @ shapes[0], c[ny:ny + nz] @ shapes[1]], axis=1)

    r0 = np.stack([x, 0 * x, 0 * x], axis=1)
    origin = acceleration + np.cross(omega, velocity)

    def absolute(r: np.ndarray, du: np.ndarray, ddu: np.ndarray) -> np.ndarray:
        return (origin + np.cross(spin_rate, r) + np.cross(omega, np.cross(omega, r))
                + 2.0 * np.cross(omega, du) + ddu)

    r = r0 + lateral(q)
    deformed, rigid = absolute(r, lateral(dq), lateral(ddq)), absolute(r0, 0 * r0, 0 * r0)
    rho_a = LINE["mass_per_length"]
    force = rho_a * weights @ (deformed - rigid)
    moment = rho_a * weights @ (np.cross(r, deformed) - np.cross(r0, rigid))
    rows = np.concatenate([rho_a * shapes[0] @ (weights * deformed[:, 1]),
                           rho_a * shapes[1] @ (weights * deformed[:, 2])])
    if shaft is not None:
        chi = shaft.mode_shapes(x)
        twist_rate, twist_acceleration = dq[ny + nz:] @ chi, ddq[ny + nz:] @ chi
        rho_ip = shaft.polar_inertia_per_length
        moment += rho_ip * (weights @ twist_acceleration * np.array([1.0, 0.0, 0.0])
                            + weights @ twist_rate * np.cross(omega, [1.0, 0.0, 0.0]))
        rows = np.concatenate([rows, rho_ip * chi @ (weights * (spin_rate[0]
                                                                + twist_acceleration))])
    line = spatial.line_mass()
    return np.concatenate([force, moment]), rows + line.stiffness @ q + line.damping @ dq


@pytest.mark.parametrize("torsion", [True, False])
def test_the_wrench_and_the_modal_rows_are_dalemberts(rng, torsion):
    spatial = spatial_beam(torsion)
    line = spatial.line_mass()
    motion, q, dq, ddq = random_arguments(rng, spatial.n_modes)
    wrench = line.wrench(motion, q, dq, ddq)
    residual = line.modal_residual(motion, q, dq, ddq)
    for k in range(len(q)):
        expected_wrench, expected_rows = dalembert(spatial, motion[k], q[k], dq[k], ddq[k])
        np.testing.assert_allclose(wrench[k], expected_wrench, rtol=1e-11,
                                   atol=1e-12 * np.abs(expected_wrench).max())
        np.testing.assert_allclose(residual[k], expected_rows, rtol=1e-11,
                                   atol=1e-12 * np.abs(expected_rows).max())


@pytest.mark.parametrize("stiffening", [False, True])
def test_in_its_plane_the_planar_beam_is_its_own_planar_law(rng, stiffening):
    """EulerBernoulliBeam.line_mass() through the 6-D law gives the planar frame_wrench and
    modal_residual (axial shortening included) and nothing out of the plane."""
    beam = EulerBernoulliBeam(**LINE, flexural_rigidity=319.49, n_modes=3, tip_inertia=2e-4,
                              geometric_stiffening=stiffening)
    line = beam.line_mass()
    motion, q, dq, ddq = random_arguments(rng, 3, m=5)
    out_of_plane = [2, 3, 4, 8, 9, 10]
    motion[:, out_of_plane] = 0.0
    planar_motion = motion[:, [0, 1, 5, 6, 7, 11]]
    wrench = line.wrench(motion, q, dq, ddq)
    expected = beam.frame_wrench(planar_motion, q, dq, ddq)
    np.testing.assert_allclose(wrench[:, PLANAR], expected, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(wrench[:, [2, 3, 4]], 0.0, atol=1e-15)
    np.testing.assert_allclose(line.modal_residual(motion, q, dq, ddq),
                               beam.modal_residual(planar_motion, q, dq, ddq), rtol=1e-12,
                               atol=1e-13)
    np.testing.assert_allclose(line.inertia(q)[:, PLANAR][:, :, PLANAR],
                               beam.frame_inertia_batch(q), rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(line.coupling(q)[:, PLANAR], beam.frame_coupling_batch(q),
                               rtol=1e-13, atol=1e-16)


def test_the_power_balances_the_kinetic_energy(rng):
    """W . nu + (r - K q - D dq) . dq = d(Delta T)/dt along a smooth motion with alpha = d nu/dt
    (the Euler-Poincare equations' energy identity; nu x* p does no work)."""
    spatial = spatial_beam()
    line, n = spatial.line_mass(), spatial.n_modes
    coefficients = rng.normal(0.0, 1.0, (3, 6 + n))

    def path(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        value = coefficients[0] * np.sin(t) + coefficients[1] * np.cos(2 * t) + coefficients[2] * t
        rate = coefficients[0] * np.cos(t) - 2 * coefficients[1] * np.sin(2 * t) + coefficients[2]
        accel = -coefficients[0] * np.sin(t) - 4 * coefficients[1] * np.cos(2 * t)
        return value, rate, accel

    t, h = 0.7, 1e-5
    value, rate, accel = path(t)
    nu, alpha = value[:6], rate[:6]
    q, dq, ddq = 0.05 * value[6:], 0.05 * rate[6:], 0.05 * accel[6:]
    motion = np.concatenate([nu, alpha])[None]
    power = (line.wrench(motion, q[None], dq[None], ddq[None])[0] @ nu
             + (line.modal_residual(motion, q[None], dq[None], ddq[None])[0]
                - line.stiffness @ q - line.damping @ dq) @ dq)

    def energy(s: float) -> float:
        v, r, _ = path(s)
        return line.kinetic_energy(v[None, :6], 0.05 * v[None, 6:], 0.05 * r[None, 6:])[0]

    rate_of_energy = (energy(t + h) - energy(t - h)) / (2 * h)
    assert power == pytest.approx(rate_of_energy, rel=1e-7)


def test_the_force_cross_product_does_no_work(rng):
    nu, force = rng.normal(size=(4, 6)), rng.normal(size=(4, 6))
    np.testing.assert_allclose(np.einsum("mi,mi->m", force_cross(nu, force), nu), 0.0,
                               atol=1e-13)


def central_difference(function, argument: np.ndarray, h: float) -> np.ndarray:
    """d function / d argument (m, rows, columns) for batched functions of (m, columns)."""
    columns = []
    for j in range(argument.shape[1]):
        step = np.zeros_like(argument)
        step[:, j] = h
        columns.append((function(argument + step) - function(argument - step)) / (2 * h))
    return np.stack(columns, axis=-1)


LINES = {"spatial": lambda: spatial_beam().line_mass(),
         "planar, stiffened": lambda: EulerBernoulliBeam(
             **LINE, flexural_rigidity=319.49, n_modes=3, tip_inertia=2e-4,
             geometric_stiffening=True).line_mass()}


@pytest.mark.parametrize("kind", sorted(LINES))
def test_the_derivatives_are_the_differences(rng, kind):
    """On the line without its strain (K = D = 0 here: the stiff modes' K q would drown the
    rest in rounding; K and D enter the partials as themselves, checked apart)."""
    full = LINES[kind]()
    line = replace(full, stiffness=np.zeros_like(full.stiffness),
                   damping=np.zeros_like(full.damping))
    motion, q, dq, ddq = random_arguments(rng, line.n_modes)
    wrench, w_motion, w_q, w_dq, w_ddq = line.wrench_derivatives(motion, q, dq, ddq)
    r_motion, r_q, r_dq, r_ddq = line.modal_residual_derivatives(motion, q, dq)
    np.testing.assert_allclose(wrench, line.wrench(motion, q, dq, ddq), rtol=1e-14, atol=1e-15)
    _, full_q, full_dq, _ = full.modal_residual_derivatives(motion, q, dq)
    np.testing.assert_allclose(full_q - r_q, np.broadcast_to(full.stiffness, r_q.shape), rtol=0,
                               atol=1e-8 * np.abs(full.stiffness).max())
    np.testing.assert_allclose(full_dq - r_dq, np.broadcast_to(full.damping, r_dq.shape),
                               rtol=0, atol=1e-12)
    # both are polynomials of degree 2 in each argument, so central differences are exact but
    # for rounding
    h = 1e-2
    for function, analytic in ((line.wrench, (w_motion, w_q, w_dq, w_ddq)),
                               (line.modal_residual, (r_motion, r_q, r_dq, r_ddq))):
        arguments = [motion, q, dq, ddq]
        for position, expected in enumerate(analytic):
            def varied(value, position=position, function=function, arguments=arguments):
                changed = list(arguments)
                changed[position] = value
                return function(*changed)
            numeric = central_difference(varied, arguments[position], h)
            rounding = 1e-14 * np.abs(function(*arguments)).max() / h
            np.testing.assert_allclose(np.broadcast_to(expected, numeric.shape), numeric,
                                       rtol=1e-10, atol=rounding)


def test_the_potential_is_the_weight_of_the_shifted_first_moment(rng):
    """U(q) read off G is int rho A u: (0, a_y . phi_y, a_z . phi_z) for the spatial beam."""
    spatial = spatial_beam()
    q = rng.normal(0.0, 0.05, (3, spatial.n_modes))
    ny, nz = spatial.n_y, spatial.n_z
    expected = np.stack([0 * q[:, 0], q[:, :ny] @ spatial.bending_y.line_a,
                         q[:, ny:ny + nz] @ spatial.bending_z.line_a], axis=1)
    np.testing.assert_allclose(spatial.line_mass().first_moment(q), expected, rtol=1e-13,
                               atol=1e-16)
