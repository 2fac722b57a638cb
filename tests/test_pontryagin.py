"""The canonical system of a problem (pinflex.methods.pontryagin.Pontryagin): the minimiser of
H, the costate equation and its exact Jacobian columns, against differences."""

from __future__ import annotations

import numpy as np
import pytest

import pinflex
from pinflex import PointToPoint, Tip, Weights
from pinflex.methods.pontryagin import Pontryagin


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(3)


GOAL = Tip(1.27, 0.1)

@pytest.mark.parametrize("limits", [{}, {"speed_limit": 0.4}, {"torque_limit": 0.05}])
def test_costate_equation_is_the_gradient_of_the_minimised_hamiltonian(one_mode_arm, rng,
                                                                       limits):
    """dlambda/dt = -dH/dx: by the envelope theorem the x-gradient of H(x, u*(x, lambda),
    lambda) is the canonical system's dH/dx, barrier and the true saturation included (a
    smoothed saturation minimises H plus a torque-only term, which the envelope would see)."""
    problem = PointToPoint(one_mode_arm, Tip(1.4, 0.0), GOAL, 3.0, Weights(50.0, 1.0, 50.0),
                           **limits)
    x = np.concatenate([rng.uniform(-0.5, 0.5, 3), [0.003], rng.normal(0, 0.2, 3), [0.02]])
    costate = rng.normal(0.0, 0.05, 8)
    _, _, h_x, _ = Pontryagin(problem).canonical(x[None], costate[None])
    numeric = np.array([(Pontryagin(problem).hamiltonian((x + e)[None], costate[None])
                         - Pontryagin(problem).hamiltonian((x - e)[None], costate[None]))[0] / (2 * 1e-6)
                        for e in 1e-6 * np.eye(8)])
    np.testing.assert_allclose(h_x[0], numeric, rtol=1e-5, atol=1e-7 * np.abs(numeric).max())



@pytest.mark.parametrize("limits", [{}, {"torque_limit": 0.05},
                                    {"torque_limit": 0.05, "torque_smoothing": 0.01},
                                    {"speed_limit": 0.4}])
def test_exact_costate_columns_of_the_jacobian_match_differences(one_mode_arm, rng, limits):
    """d[f; -dH/dx]/d lambda from the affine structure against central differences."""
    problem = PointToPoint(one_mode_arm, Tip(1.4, 0.0), GOAL, 3.0, Weights(50.0, 1.0, 50.0),
                           **limits)
    x = np.column_stack([rng.normal(0.0, 0.3, (5, 3)), rng.normal(0.0, 0.003, 5),
                         rng.normal(0.0, 0.3, (5, 3)), rng.normal(0.0, 0.03, 5)])
    costate = rng.normal(0.0, 0.05, (5, 8))
    system = pinflex.methods.pontryagin.CanonicalSystem(Pontryagin(problem))

    def rhs(lam: np.ndarray) -> np.ndarray:
        return system._rhs(np.vstack([x.T, lam.T]), None).T         # (m, 2 n_x)

    numeric = np.empty((5, 16, 8))
    for j in range(8):
        step = np.zeros_like(costate)
        step[:, j] = 1e-6
        numeric[:, :, j] = (rhs(costate + step) - rhs(costate - step)) / 2e-6
    exact = Pontryagin(problem).costate_jacobian(x, costate)
    np.testing.assert_allclose(exact, numeric, atol=1e-7 * np.abs(numeric).max())


def test_fun_jac_uses_the_exact_costate_columns(one_mode_arm, rng):
    problem = PointToPoint(one_mode_arm, Tip(1.4, 0.0), GOAL, 3.0, Weights(50.0, 1.0, 50.0))
    y = np.concatenate([rng.normal(0.0, 0.3, (8, 4)), rng.normal(0.0, 0.05, (8, 4))])
    scale = np.abs(rng.normal(1.0, 0.5, 16)) + 0.1
    system = pinflex.methods.pontryagin.CanonicalSystem(Pontryagin(problem), scale)
    jacobian = system.fun_jac(None, y / scale[:, None])[0]
    unscaled = Pontryagin(problem).costate_jacobian(y[:8].T, y[8:].T)
    np.testing.assert_allclose(jacobian[:, 8:], np.transpose(unscaled, (1, 2, 0))
                               * scale[None, 8:, None] / scale[:, None, None], rtol=1e-12)
    assert system.counts.jacobian_nodes == 4 * 9                 # state columns only differenced


