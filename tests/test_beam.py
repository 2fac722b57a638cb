"""The assumed-mode beam: frequencies, mode shapes, shape integrals, statics, moving-frame terms."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from conftest import central_difference

from pinflex import EulerBernoulliBeam, ModelError
from pinflex.model.beam import OMEGA

# The paper's flexible link (MODEL.md section 1).
PAPER = dict(length=0.8, youngs_modulus=71e9, density=2710.0, width=0.020, thickness=0.0025,
             tip_mass=0.25)


def paper_beam(**overrides) -> EulerBernoulliBeam:
    return EulerBernoulliBeam.from_section(**{**PAPER, **overrides})


def test_paper_frequencies_match_to_a_tenth_of_a_percent():
    omega = paper_beam(n_modes=2).natural_frequencies
    assert omega[0] == pytest.approx(6.27, rel=1e-3)
    assert omega[1] == pytest.approx(91.23, rel=1e-3)


def test_section_gives_the_papers_ei_and_rho_a():
    beam = paper_beam()
    assert beam.flexural_rigidity == pytest.approx(1.8490, rel=1e-4)
    assert beam.mass_per_length == pytest.approx(0.1355, rel=1e-12)


def test_bare_cantilever_eigenvalues_are_the_textbook_ones():
    beam = paper_beam(tip_mass=0.0, n_modes=4)
    np.testing.assert_allclose(beam.eigenvalues, [1.8751040687, 4.6940911330, 7.8547574382,
                                                  10.9955407349], rtol=1e-9)


def test_frequencies_fall_as_the_payload_grows():
    light, heavy = paper_beam(tip_mass=0.05, n_modes=3), paper_beam(tip_mass=0.5, n_modes=3)
    assert np.all(heavy.natural_frequencies < light.natural_frequencies)
    assert np.all(np.diff(heavy.natural_frequencies) > 0)


@pytest.mark.parametrize("n_modes", [1, 3, 12])
def test_mode_shapes_meet_the_boundary_conditions(n_modes):
    beam = paper_beam(n_modes=n_modes)
    length, ei, m_p = beam.length, beam.flexural_rigidity, beam.tip_mass
    psi = lambda x, k: beam.mode_shapes(np.array([x]), k)[:, 0]  # noqa: E731
    scale = (beam.eigenvalues / length) ** 3
    np.testing.assert_allclose(psi(length, 0), 1.0, atol=1e-12)       # normalisation
    np.testing.assert_allclose(psi(0.0, 0), 0.0, atol=1e-12)          # clamped
    np.testing.assert_allclose(psi(0.0, 1) / scale ** (1 / 3), 0.0, atol=1e-11)
    np.testing.assert_allclose(psi(length, 2) / scale ** (2 / 3), 0.0, atol=1e-10)  # no moment
    # shear at the tip accelerates the payload: EI psi'''(L) = -m_p omega^2 psi(L)
    np.testing.assert_allclose(ei * psi(length, 3), -m_p * beam.natural_frequencies**2,
                               rtol=1e-8)


def test_mode_shape_derivatives_are_derivatives():
    beam = paper_beam(n_modes=4)
    x = np.linspace(0.05, 0.75, 9)
    for k in range(3):
        numeric = central_difference(lambda z, k=k: beam.mode_shapes(z, k).ravel(), x, 1e-6)
        per_mode = np.einsum("mii->mi", numeric.reshape(4, 9, 9))
        exact = beam.mode_shapes(x, k + 1)
        np.testing.assert_allclose(per_mode, exact, atol=1e-6 * np.abs(exact).max())


def test_modes_are_orthogonal_with_the_tip_mass_and_stiffness_is_their_bending_energy():
    beam = paper_beam(n_modes=6)
    mass = beam.modal_mass
    off_diagonal = mass - np.diag(np.diag(mass))
    assert np.max(np.abs(off_diagonal)) < 1e-10 * np.max(mass)
    x, w = beam.quadrature()
    curvature = beam.mode_shapes(x, 2)
    bending = beam.flexural_rigidity * (curvature * w) @ curvature.T
    np.testing.assert_allclose(bending, beam.stiffness, atol=1e-9 * np.max(beam.stiffness))


def test_shape_integrals_of_the_first_mode_by_trapezoid():
    beam = paper_beam(n_modes=2)
    x = np.linspace(0.0, beam.length, 20001)
    psi = beam.mode_shapes(x)
    rho_a, m_p = beam.mass_per_length, beam.tip_mass
    np.testing.assert_allclose(beam.a, rho_a * np.trapezoid(psi, x) + m_p, rtol=1e-7)
    np.testing.assert_allclose(beam.b, rho_a * np.trapezoid(psi * x, x) + m_p * beam.length,
                               rtol=1e-7)


def test_static_tip_deflection_converges_to_pl3_over_3ei():
    """A tip force P: K phi = psi(L) P, so delta = P sum 1/K_jj -> P L^3 / 3 EI from below."""
    force = 0.1
    exact = force * PAPER["length"] ** 3 / (3.0 * paper_beam().flexural_rigidity)
    errors = []
    for n_modes in (1, 2, 4, 8, 16):
        delta = force * paper_beam(n_modes=n_modes).static_tip_compliance()
        errors.append((exact - delta) / exact)
    assert all(e > 0 for e in errors)                     # truncation makes the beam stiffer
    assert all(e2 < e1 for e1, e2 in itertools.pairwise(errors))
    assert errors[1] < 1e-5 and errors[-1] < 1e-9


def test_deflection_sums_the_modes():
    beam = paper_beam(n_modes=3)
    phi = np.array([1e-3, -2e-4, 5e-5])
    assert beam.deflection(np.array([beam.length]), phi)[0] == pytest.approx(phi.sum(), abs=1e-15)


@pytest.mark.parametrize("bad, match", [
    (dict(length=-0.8), "length"),
    (dict(youngs_modulus=-71e9), "youngs_modulus"),
    (dict(youngs_modulus=0.0), "youngs_modulus"),
    (dict(density=float("nan")), "density"),
    (dict(tip_mass=-0.1), "tip_mass"),
    (dict(n_modes=0), "n_modes"),
    (dict(n_modes=2.5), "n_modes"),
    (dict(damping_ratio=-0.01), "damping_ratio"),
])
def test_bad_beam_data_is_refused(bad, match):
    with pytest.raises(ModelError, match=match):
        paper_beam(**bad)


# ------------------------------------------------------------------ moving-frame terms

def _moving_state(rng, n_modes):
    motion = rng.normal(size=6)
    return motion, rng.normal(0, 0.01, n_modes), rng.normal(0, 0.1, n_modes), \
        rng.normal(0, 1.0, n_modes)


@pytest.mark.parametrize("stiffening", [False, True])
@pytest.mark.parametrize("n_modes", [1, 2, 4])
def test_modal_residual_derivatives(rng, n_modes, stiffening):
    beam = paper_beam(n_modes=n_modes, damping_ratio=0.02, geometric_stiffening=stiffening)
    motion, phi, dphi, ddphi = _moving_state(rng, n_modes)
    d_motion, d_phi, d_dphi, d_ddphi = beam.modal_residual_derivatives(motion, phi)
    for analytic, f, z in (
        (d_motion, lambda m: beam.modal_residual(m, phi, dphi, ddphi), motion),
        (d_phi, lambda p: beam.modal_residual(motion, p, dphi, ddphi), phi),
        (d_dphi, lambda v: beam.modal_residual(motion, phi, v, ddphi), dphi),
        (d_ddphi, lambda a: beam.modal_residual(motion, phi, dphi, a), ddphi),
    ):
        # the residual is at most quadratic in each argument, so that a central difference
        # is exact at any step: a large one keeps the stiff modes' round-off small
        numeric = central_difference(f, z, 1e-2)
        np.testing.assert_allclose(analytic, numeric, atol=1e-6 * max(1.0, np.abs(numeric).max()))


@pytest.mark.parametrize("stiffening", [False, True])
@pytest.mark.parametrize("n_modes", [1, 2, 4])
def test_frame_wrench_derivatives(rng, n_modes, stiffening):
    beam = paper_beam(n_modes=n_modes, geometric_stiffening=stiffening)
    motion, phi, dphi, ddphi = _moving_state(rng, n_modes)
    _, d_motion, d_phi, d_dphi, d_ddphi = beam.frame_wrench_derivatives(motion, phi, dphi, ddphi)
    for analytic, f, z in (
        (d_motion, lambda m: beam.frame_wrench(m, phi, dphi, ddphi), motion),
        (d_phi, lambda p: beam.frame_wrench(motion, p, dphi, ddphi), phi),
        (d_dphi, lambda v: beam.frame_wrench(motion, phi, v, ddphi), dphi),
        (d_ddphi, lambda a: beam.frame_wrench(motion, phi, dphi, a), ddphi),
    ):
        # at most quadratic in each argument: a central difference is exact at any step, and
        # a large one keeps the round-off of the stiff modes' terms small
        np.testing.assert_allclose(analytic, central_difference(f, z, 1e-2), atol=1e-8)


@pytest.mark.parametrize("stiffening", [False, True])
def test_frame_inertia_is_the_hessian_of_the_deformation_energy(rng, stiffening):
    beam = paper_beam(n_modes=3, geometric_stiffening=stiffening)
    _, phi, dphi, _ = _moving_state(rng, 3)
    velocity = rng.normal(size=3)
    inertia, coupling = beam.frame_inertia(phi), beam.frame_coupling_batch(phi)
    # dT is quadratic in the velocities: central differences are exact at any step, and
    # steps of 0.1 keep the round-off of the stiff modes' terms small
    gradient = lambda nu: central_difference(  # noqa: E731
        lambda v: np.array([beam.deformation_kinetic_energy(v, phi, dphi)]), nu, 0.1)[0]
    np.testing.assert_allclose(central_difference(gradient, velocity, 0.1), inertia, atol=1e-10)
    gradient_dphi = central_difference(
        lambda v: np.array([beam.deformation_kinetic_energy(velocity, phi, v)]), dphi, 0.1)[0]
    np.testing.assert_allclose(gradient_dphi, beam.line_modal_mass @ dphi + coupling.T @ velocity,
                               atol=1e-10)


def test_batched_terms_equal_the_single_state_ones(rng):
    beam = paper_beam(n_modes=3, damping_ratio=0.05)
    states = [_moving_state(rng, 3) for _ in range(7)]
    motion, phi, dphi, ddphi = (np.array(s) for s in zip(*states))
    batch = (beam.frame_wrench(motion, phi, dphi, ddphi),
             beam.modal_residual(motion, phi, dphi, ddphi))
    for k in range(7):
        single = (beam.frame_wrench(motion[k], phi[k], dphi[k], ddphi[k]),
                  beam.modal_residual(motion[k], phi[k], dphi[k], ddphi[k]))
        for b, s in zip(batch, single):
            np.testing.assert_allclose(b[k], s, rtol=1e-14, atol=1e-14)


def test_spinning_clamp_gives_the_centrifugal_softening():
    """A bare beam spinning at omega about its clamp: ddphi = -(K/M - omega^2) phi zeroes its
    modal rows for a frame with no linear motion, the classic centrifugal softening of the
    assumed-mode model without geometric stiffening."""
    reference = paper_beam(n_modes=2)
    beam = EulerBernoulliBeam(reference.length, reference.flexural_rigidity,
                              reference.mass_per_length, n_modes=2)
    motion = np.zeros(6)
    motion[OMEGA] = 2.0
    phi = np.array([1e-3, 1e-4])
    ddphi = -(np.diag(beam.stiffness) / np.diag(beam.modal_mass) - 4.0) * phi
    np.testing.assert_allclose(beam.modal_residual(motion, phi, np.zeros(2), ddphi), 0.0,
                               atol=1e-12 * np.abs(beam.stiffness @ phi).max())


def test_centrifugal_stiffening_is_southwells():
    """A bare uniform cantilever spun at omega about its clamp: the first mode's geometric
    stiffness is omega^2 times the Southwell coefficient 1.1933 of its modal mass (Rayleigh's
    quotient with the non-rotating shape; Bhat, J. Sound Vib. 105, 1986), so that in the
    plane of rotation, where the centrifugal softening takes omega^2 away, its frequency is
    omega_1^2 + 0.1933 omega^2."""
    beam = EulerBernoulliBeam(1.0, 1.0, 1.0, n_modes=1, geometric_stiffening=True)
    h1 = beam._foreshortening[1]
    assert h1[0, 0] / beam.line_modal_mass[0, 0] == pytest.approx(1.1933, abs=1e-4)
    omega, phi = 3.0, np.array([1e-3])
    motion = np.zeros(6)
    motion[OMEGA] = omega
    # the modal row at rest in the spinning frame is (K + omega^2 (H1 - M)) phi
    stiffness = beam.modal_residual(motion, phi, np.zeros(1), np.zeros(1))[0] / phi[0]
    rotating = stiffness / beam.line_modal_mass[0, 0]
    assert rotating == pytest.approx(beam.natural_frequencies[0] ** 2 + 0.1933 * omega**2,
                                     rel=1e-4)
    # without stiffening, only the softening
    soft = EulerBernoulliBeam(1.0, 1.0, 1.0, n_modes=1)
    assert soft.modal_residual(motion, phi, np.zeros(1), np.zeros(1))[0] / phi[0] == (
        pytest.approx((beam.natural_frequencies[0] ** 2 - omega**2) * beam.line_modal_mass[0, 0],
                      rel=1e-12))
