"""The path problem (the paper's example 2) in both formulations, on the paper's arm with one
mode (fast)."""

from __future__ import annotations

import numpy as np
import pytest

import pinflex
from pinflex import InputError, PathConstrained, PathTracking, PathWeights
from pinflex.io.serialisation import problem_from_dict, problem_to_dict
from pinflex.methods.guesses import initial_guess
from pinflex.methods.pontryagin import Pontryagin
from pinflex.paper.cases import paper_path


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
    t, y, _ = initial_guess(tracking, 31)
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
    _, _, h_x, _ = Pontryagin(problem).canonical(x[None], costate[None], t)
    numeric = np.array([(Pontryagin(problem).hamiltonian((x + e)[None], costate[None], t)
                         - Pontryagin(problem).hamiltonian((x - e)[None], costate[None], t))[0] / 2e-6
                        for e in 1e-6 * np.eye(8)])
    np.testing.assert_allclose(h_x[0], numeric, rtol=1e-5, atol=1e-7 * np.abs(numeric).max())
    partial = Pontryagin(problem).hamiltonian_time_partial(x[None], costate[None], t)
    numeric_t = (Pontryagin(problem).hamiltonian(x[None], costate[None], t + 1e-6)
                 - Pontryagin(problem).hamiltonian(x[None], costate[None], t - 1e-6)) / 2e-6
    np.testing.assert_allclose(partial, numeric_t, rtol=1e-6)


def test_tracking_solution_survives_save_and_load(tracking_solution, tmp_path):
    path = tracking_solution.save(tmp_path / "tracking")
    again = pinflex.load_solution(path)
    assert isinstance(again.problem, PathTracking)
    assert again.cost == pytest.approx(tracking_solution.cost, rel=1e-12)
    np.testing.assert_allclose(again.tau, tracking_solution.tau, rtol=1e-12, atol=1e-15)
    assert problem_from_dict(problem_to_dict(tracking_solution.problem)).describe() == \
        tracking_solution.problem.describe()


def test_bad_path_problems_are_refused(one_mode_arm, tracking):
    with pytest.raises(InputError, match=r"path must be a pinflex\.paths\.TipPath"):
        PathTracking(one_mode_arm, [(1.4, 0.0)], PathWeights(1, 1, 1))
    with pytest.raises(InputError, match=r"weights must be a pinflex\.PathWeights"):
        PathTracking(one_mode_arm, paper_path(), pinflex.Weights(1, 1, 1))
    with pytest.raises(InputError, match="weight w_e must be a finite number"):
        PathWeights(1.0, 1.0, -1.0)
    with pytest.raises(InputError, match="depends on time"):
        Pontryagin(tracking).canonical(np.zeros((1, 8)), np.zeros((1, 8)))
    with pytest.raises(InputError, match="unknown problem kind 'spline'"):
        problem_from_dict({"kind": "spline"})


# --------------------------------------------------------------------------------------------
# The constrained formulation (the paper's)

NUDGED = paper_path(start_angle=0.05)


@pytest.fixture(scope="module")
def constrained(one_mode_arm) -> PathConstrained:
    return PathConstrained(one_mode_arm, NUDGED, PathWeights(1.0, 14.0, 40.0))


@pytest.fixture(scope="module")
def constrained_solution(constrained) -> pinflex.Solution:
    return pinflex.solve(constrained, tol=1e-5, branches=False)


def test_constrained_boundary_conditions_count_to_4n(constrained):
    n_x = constrained.n_state
    assert constrained.n_parameters == 0
    residual = Pontryagin(constrained).boundary_residual(*(np.zeros(n_x) for _ in range(4)), np.zeros(0))
    assert residual.size == 2 * n_x


def test_constrained_solution_meets_its_boundary_conditions(constrained_solution, constrained,
                                                            one_mode_arm):
    assert constrained_solution.converged, constrained_solution.diagnostics
    x0, x1 = constrained_solution.x[0], constrained_solution.x[-1]
    np.testing.assert_allclose(x0[:3], constrained.start.theta, atol=1e-10)
    np.testing.assert_allclose(x0[3:], 0.0, atol=1e-10)
    np.testing.assert_allclose(x1[[3, 7]], 0.0, atol=1e-10)                   # imposed
    np.testing.assert_allclose(x1[4:7][constrained.free_joints], 0.0, atol=1e-10)
    # the other rates are zero because the constraint holds zeta dtheta = dsigma_d/dt = 0,
    # to the collocation's accuracy (tol 1e-5 here)
    np.testing.assert_allclose(x1[4:7], 0.0, atol=1e-7)
    lam1 = constrained_solution.costate[-1]
    np.testing.assert_allclose(lam1[:3], 0.0, atol=1e-10)
    np.testing.assert_allclose(one_mode_arm.tip_jacobian(x1[:3]) @ lam1[4:7], 0.0, atol=1e-10)


def test_rigid_tip_stays_on_the_path(constrained_solution, constrained):
    deviation = constrained.path_deviation(constrained_solution.x, constrained_solution.t)
    assert deviation.max() < 1e-8
    # so the elastic tip's error is the deflection, at right angles to the last link
    error = np.linalg.norm(constrained_solution.elastic_tip
                           - constrained.desired_tip(constrained_solution.t), axis=1)
    np.testing.assert_allclose(error, np.abs(constrained_solution.delta), atol=1e-8)


def test_constrained_hamiltonian_changes_only_by_its_explicit_time_derivative(
        constrained_solution):
    assert constrained_solution.hamiltonian_variation < 1e-5


def test_constrained_control_meets_the_constraint_and_minimises_h_on_it(constrained, rng):
    t, y, _ = initial_guess(constrained, 41)
    x, costate, tt = y[:8, 20:21].T, rng.normal(0.0, 0.05, (1, 8)), t[20:21]
    minimiser = Pontryagin(constrained).minimiser
    control = minimiser.control(x, costate, tt)
    tip = constrained.arm.rigid_tip_motion_batch(x[:, :3], x[:, 4:7], control.u)
    c = constrained.constraints.path.acceleration_residual(tip, tt)
    epsilon = minimiser.epsilon
    np.testing.assert_allclose(c, epsilon * control.mu / (2 * 14.0), atol=1e-12)
    assert np.abs(c).max() < 1e-9
    # any other acceleration on the constraint raises H: move along zeta's null space
    zeta = constrained.arm.tip_jacobian(x[0, :3])
    null = np.linalg.svd(zeta)[2][-1]
    h_star = Pontryagin(constrained).hamiltonian_at(x, control.u, costate, tt)[0]
    for step in (-1e-2, 1e-2):
        assert Pontryagin(constrained).hamiltonian_at(x, control.u + step * null, costate, tt)[0] > h_star


def test_constrained_costate_equation_is_the_gradient_of_the_minimised_hamiltonian(
        constrained, rng):
    t, y, _ = initial_guess(constrained, 41)
    x = y[:8, 25].copy()
    x[3], x[7] = 0.003, 0.02
    x[:3] += 1e-3 * rng.normal(size=3)                      # off the path: c's terms count
    costate, tt = rng.normal(0.0, 0.05, 8), t[25:26]
    _, _, h_x, _ = Pontryagin(constrained).canonical(x[None], costate[None], tt)
    numeric = np.array([(Pontryagin(constrained).hamiltonian((x + e)[None], costate[None], tt)
                         - Pontryagin(constrained).hamiltonian((x - e)[None], costate[None], tt))[0] / 2e-6
                        for e in 1e-6 * np.eye(8)])
    np.testing.assert_allclose(h_x[0], numeric, rtol=1e-5, atol=1e-7 * np.abs(numeric).max())
    partial = Pontryagin(constrained).hamiltonian_time_partial(x[None], costate[None], tt)
    numeric_t = (Pontryagin(constrained).hamiltonian(x[None], costate[None], tt + 1e-6)
                 - Pontryagin(constrained).hamiltonian(x[None], costate[None], tt - 1e-6)) / 2e-6
    np.testing.assert_allclose(partial, numeric_t, rtol=1e-5)


def test_constrained_refuses_what_it_cannot_do(one_mode_arm):
    with pytest.raises(InputError, match="singular pose of the arm"):
        PathConstrained(one_mode_arm, paper_path(), PathWeights(1, 14, 40))
    with pytest.raises(InputError, match="limits are not available in the constrained"):
        PathConstrained(one_mode_arm, NUDGED, PathWeights(1, 14, 40), torque_limit=0.06)
    with pytest.raises(InputError, match="needs at least 3"):
        PathConstrained(pinflex.FlexibleArm.from_urdf(pinflex.bundled_model("two_link_vertical")),
                        paper_path(start_angle=0.05), PathWeights(1, 1, 1))


@pytest.mark.parametrize("rate", [0.0, 2.0])
def test_constrained_exact_costate_columns_match_differences(one_mode_arm, rng, rate):
    problem = PathConstrained(one_mode_arm, NUDGED, PathWeights(1.0, 14.0, 40.0),
                              constraint_rate=rate)
    t, y, _ = initial_guess(problem, 41)
    x = y[:8, 10:15].T + np.column_stack([1e-3 * rng.normal(size=(5, 3)), np.full(5, 0.003),
                                          0.05 * rng.normal(size=(5, 3)), np.full(5, 0.02)])
    costate, tt = rng.normal(0.0, 0.05, (5, 8)), t[10:15]
    system = pinflex.methods.pontryagin.CanonicalSystem(Pontryagin(problem))

    def rhs(lam: np.ndarray) -> np.ndarray:
        return system._rhs(np.vstack([x.T, lam.T]), tt).T

    numeric = np.empty((5, 16, 8))
    for j in range(8):
        step = np.zeros_like(costate)
        step[:, j] = 1e-6
        numeric[:, :, j] = (rhs(costate + step) - rhs(costate - step)) / 2e-6
    exact = Pontryagin(problem).costate_jacobian(x, costate, tt)
    np.testing.assert_allclose(exact, numeric, atol=1e-7 * np.abs(numeric).max())


@pytest.mark.slow
def test_hard_torque_limit_holds_on_a_path_too(one_mode_arm):
    """Case 5's weights on the elastic formulation use up to 0.031 N m; held to 0.02 N m, the
    saturated minimiser meets the limit exactly and the tip still follows the path."""
    problem = PathTracking(one_mode_arm, paper_path(), PathWeights(1.0, 1.0, 100.0),
                           torque_limit=0.02)
    solution = pinflex.solve(problem, tol=1e-4, branches=False)
    assert solution.converged, solution.diagnostics
    assert solution.relaxation.torque.smoothing == 0.0              # the true saturation
    assert solution.max_torque.max() <= 0.02 + 1e-9
    assert solution.max_torque.max() > 0.02 - 1e-6               # and it is used
    assert solution.metrics()["max_tracking_error_mm"] < 16.0
