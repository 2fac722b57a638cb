"""The path problem (the paper's example 2) in both formulations, on the paper's arm with one
mode (fast)."""

from __future__ import annotations

import numpy as np
import pytest

import pinflex
from pinflex import InputError
from pinflex.paths import paper_path
from pinflex.problems import PathTracking, PathWeights, problem_from_dict


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(5)


@pytest.fixture(scope="module")
def one_mode_arm() -> pinflex.FlexibleArm:
    return pinflex.load_paper_arm(n_modes=1)


@pytest.fixture(scope="module")
def tracking(one_mode_arm) -> PathTracking:
    return PathTracking(one_mode_arm, paper_path(), PathWeights(1.0, 14.0, 40.0))


@pytest.fixture(scope="module")
def tracking_solution(tracking) -> pinflex.Solution:
    return pinflex.solve(tracking, tol=1e-5, branches=False)


def test_tracking_ends_are_the_paths(tracking):
    assert tracking.start.kind == "joints"                      # (1.4, 0): stretched
    np.testing.assert_array_equal(tracking.start.theta, np.zeros(3))
    assert tracking.goal.kind == "tip"
    np.testing.assert_allclose(tracking.goal.position, paper_path().end)
    np.testing.assert_allclose(tracking.desired_tip(np.array([0.0, 3.0])),
                               [paper_path().start, paper_path().end])


def test_initial_guess_puts_the_rigid_tip_on_the_path(tracking, one_mode_arm):
    t, y, _ = tracking.initial_guess(31)
    tips = np.array([one_mode_arm.rigid_tip(theta) for theta in y[:3].T])
    np.testing.assert_allclose(tips, tracking.desired_tip(t), atol=1e-9)


def test_tracking_solution_meets_the_boundary_conditions(tracking_solution, tracking):
    assert tracking_solution.converged, tracking_solution.diagnostics
    np.testing.assert_allclose(tracking_solution.x[0], 0.0, atol=1e-8)
    np.testing.assert_allclose(tracking_solution.x[-1, 3:], 0.0, atol=1e-8)
    np.testing.assert_allclose(tracking_solution.rigid_tip[-1], tracking.goal.position, atol=1e-8)


def test_hamiltonian_changes_only_by_its_explicit_time_derivative(tracking_solution):
    """dH/dt = dH/dt|explicit on an optimum of a time-varying problem; H itself is not
    constant here, so the check is not empty."""
    h = tracking_solution.hamiltonian
    assert np.ptp(h) > 1e-3 * np.abs(h).max()
    assert tracking_solution.hamiltonian_variation < 1e-5


def test_elastic_tip_tracks_the_path_within_the_papers_bound(tracking_solution, tracking):
    error = np.linalg.norm(tracking_solution.elastic_tip
                           - tracking.desired_tip(tracking_solution.t), axis=1)
    assert error.max() < 0.016
    assert tracking_solution.cost_terms["tracking"] == pytest.approx(
        np.trapezoid(40.0 * error**2, tracking_solution.t), rel=1e-3)


@pytest.mark.parametrize("limits", [{}, {"torque_limit": 0.05}])
def test_tracking_costate_equation_is_the_gradient_of_the_minimised_hamiltonian(
        one_mode_arm, rng, limits):
    problem = PathTracking(one_mode_arm, paper_path(), PathWeights(1.0, 14.0, 40.0), **limits)
    x = np.concatenate([rng.uniform(-0.5, 0.5, 3), [0.003], rng.normal(0, 0.2, 3), [0.02]])
    costate = rng.normal(0.0, 0.05, 8)
    t = np.array([1.3])
    _, _, h_x, _ = problem.canonical(x[None], costate[None], t)
    numeric = np.array([(problem.hamiltonian((x + e)[None], costate[None], t)
                         - problem.hamiltonian((x - e)[None], costate[None], t))[0] / 2e-6
                        for e in 1e-6 * np.eye(8)])
    np.testing.assert_allclose(h_x[0], numeric, rtol=1e-5, atol=1e-7 * np.abs(numeric).max())
    partial = problem.hamiltonian_time_partial(x[None], costate[None], t)
    numeric_t = (problem.hamiltonian(x[None], costate[None], t + 1e-6)
                 - problem.hamiltonian(x[None], costate[None], t - 1e-6)) / 2e-6
    np.testing.assert_allclose(partial, numeric_t, rtol=1e-6)


def test_tracking_solution_survives_save_and_load(tracking_solution, tmp_path):
    path = tracking_solution.save(tmp_path / "tracking")
    again = pinflex.load_solution(path)
    assert isinstance(again.problem, PathTracking)
    assert again.cost == pytest.approx(tracking_solution.cost, rel=1e-12)
    np.testing.assert_allclose(again.tau, tracking_solution.tau, rtol=1e-12, atol=1e-15)
    assert problem_from_dict(tracking_solution.problem.to_dict()).describe() == \
        tracking_solution.problem.describe()


def test_bad_path_problems_are_refused(one_mode_arm, tracking):
    with pytest.raises(InputError, match=r"path must be a pinflex\.paths\.TipPath"):
        PathTracking(one_mode_arm, [(1.4, 0.0)], PathWeights(1, 1, 1))
    with pytest.raises(InputError, match=r"weights must be a pinflex\.PathWeights"):
        PathTracking(one_mode_arm, paper_path(), pinflex.Weights(1, 1, 1))
    with pytest.raises(InputError, match="weight w_e must be a finite number"):
        PathWeights(1.0, 1.0, -1.0)
    with pytest.raises(InputError, match="depends on time: pass the times"):
        tracking.canonical(np.zeros((1, 8)), np.zeros((1, 8)))
    with pytest.raises(InputError, match="unknown problem kind 'spline'"):
        problem_from_dict({"kind": "spline"})
