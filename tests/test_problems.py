"""The point-to-point problem and the solver, on the paper's arm with one mode (fast)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import pinflex
from pinflex import InputError, Joints, PointToPoint, Tip, Weights


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(3)

GOAL = Tip(1.27, 0.1)


@pytest.fixture(scope="module")
def one_mode_arm() -> pinflex.FlexibleArm:
    return pinflex.load_paper_arm(n_modes=1)


@pytest.fixture(scope="module")
def problem(one_mode_arm) -> PointToPoint:
    return PointToPoint(one_mode_arm, Tip(1.4, 0.0), GOAL, 3.0, Weights(50.0, 1.0, 50.0))


@pytest.fixture(scope="module")
def solution(problem) -> pinflex.Solution:
    return pinflex.solve(problem, tol=1e-4, branches=False)


def test_stretched_start_is_fixed_in_joint_space_and_the_goal_is_free(problem):
    assert problem.start.kind == "joints"
    np.testing.assert_array_equal(problem.start.theta, np.zeros(3))
    assert problem.goal.kind == "tip" and problem.n_parameters == 2
    # 4n boundary conditions for 4n unknowns, plus the 2 multipliers
    residual = problem.boundary_residual(np.zeros(8), np.zeros(8), np.zeros(8), np.zeros(8),
                                         np.zeros(2))
    assert residual.size == 2 * problem.n_state + problem.n_parameters


def test_solution_meets_the_boundary_conditions(solution, problem):
    assert solution.converged, solution.diagnostics
    x0, x1 = solution.x[0], solution.x[-1]
    np.testing.assert_allclose(x0, 0.0, atol=1e-8)                     # stretched, at rest
    np.testing.assert_allclose(x1[3:], 0.0, atol=1e-8)                 # at rest, undeformed
    np.testing.assert_allclose(solution.rigid_tip[-1], GOAL.position, atol=1e-8)


def test_transversality_puts_the_final_joint_costate_in_the_row_space_of_zeta(solution,
                                                                             one_mode_arm):
    theta, lam_theta = solution.x[-1, :3], solution.costate[-1, :3]
    zeta = one_mode_arm.tip_jacobian(theta)
    null = np.eye(3) - np.linalg.pinv(zeta) @ zeta
    assert np.linalg.norm(null @ lam_theta) < 1e-8 * np.linalg.norm(lam_theta)


def test_control_minimises_the_hamiltonian_at_every_node(solution, problem):
    x, costate, u = solution.x[::7], solution.costate[::7], solution.u[::7]
    h0 = problem.hamiltonian_at(x, u, costate)
    for j in range(3):
        step = np.zeros_like(u)
        step[:, j] = 1e-3
        plus, minus = (problem.hamiltonian_at(x, u + s, costate) for s in (step, -step))
        gradient = (plus - minus) / 2e-3
        curvature = (plus - 2 * h0 + minus) / 1e-6
        # dH/du = 0 relative to the curvature (H is quadratic in u), and a minimum
        assert np.max(np.abs(gradient) / (curvature * 1e-3 + 1e-12)) < 1e-3
        assert np.all(curvature > 0)


def test_hamiltonian_is_constant(solution):
    assert solution.hamiltonian_variation < 1e-4


def test_cost_is_its_terms_and_the_deflection_peaks_early_and_late(solution):
    assert solution.cost == pytest.approx(sum(solution.cost_terms.values()), rel=1e-9)
    first, second = solution.deflection_peaks()
    assert 0.0 < first < 0.3 and 2.7 < second < 3.0


def test_halving_the_tolerance_changes_the_cost_by_less_than_1e_4(problem, solution):
    finer = pinflex.solve(problem, tol=5e-5, branches=False)
    assert finer.converged
    assert abs(finer.cost - solution.cost) < 1e-4 * solution.cost


def test_save_and_load_give_the_same_solution(solution, tmp_path):
    path = solution.save(tmp_path / "case")
    loaded = pinflex.load_solution(path)
    np.testing.assert_array_equal(loaded.x, solution.x)
    np.testing.assert_allclose(loaded.tau, solution.tau, rtol=1e-12, atol=1e-15)
    assert loaded.cost == pytest.approx(solution.cost, rel=1e-12)
    assert loaded.metrics()["max_deflection_mm"] == solution.metrics()["max_deflection_mm"]
    assert loaded.converged and loaded.branch == solution.branch
    assert loaded.problem.weights == solution.problem.weights


def test_joint_space_ends_need_no_multipliers(one_mode_arm):
    problem = PointToPoint(one_mode_arm, Joints(0.0, 0.0, 0.0), Joints(-0.5, 0.2, 0.7), 2.0,
                           Weights(1e3, 1.0, 1.0))
    assert problem.n_parameters == 0
    solution = pinflex.solve(problem, tol=1e-4)
    assert solution.converged
    np.testing.assert_allclose(solution.x[-1, :3], [-0.5, 0.2, 0.7], atol=1e-8)
    assert solution.hamiltonian_variation < 1e-4


def test_a_failed_solve_says_so(problem):
    with pytest.warns(pinflex.ConvergenceWarning, match="did not converge"):
        failed = pinflex.solve(problem, tol=1e-4, branches=False, coarse_max_nodes=120,
                               max_nodes=150)
    assert not failed.converged
    assert "NOT CONVERGED" in failed.summary()
    assert "max relative residual" in failed.diagnostics["failure"]


@pytest.mark.parametrize("make, match", [
    (lambda arm: PointToPoint(arm, Tip(1.4, 0.0), Tip(1.6, 0.0)), "out of reach"),
    (lambda arm: PointToPoint(arm, Tip(1.4, 0.0), GOAL, weights=Weights(1.0, 0.0, 1.0)),
     "w_tau must be > 0"),
    (lambda arm: PointToPoint(arm, Tip(1.4, 0.0), GOAL, duration=-3.0), "duration"),
    (lambda arm: PointToPoint(arm, Tip(1.4, 0.0), Joints(0.1, 0.2)), r"shape \(3,\)"),
    (lambda arm: PointToPoint(arm, (1.4, 0.0), GOAL), "pinflex.Tip or pinflex.Joints"),
    (lambda arm: Weights(-1.0, 1.0, 1.0), "w_phi"),
])
def test_bad_problems_are_refused(one_mode_arm, make, match):
    with pytest.raises(InputError, match=match):
        make(one_mode_arm)


def test_paper_cases_are_defined():
    for k in (1, 2, 3, 4):
        case = pinflex.paper_case(k)
        assert case.duration == 3.0 and case.weights == pinflex.problems.PAPER_WEIGHTS[k]
        assert case.start.kind == "joints" and case.goal.kind == "tip"
    assert pinflex.paper_case(4).weights == Weights(50.0, 1.0, 50.0)
    for k in (5, 6, 7, 8):
        case = pinflex.paper_case(k, formulation="elastic")
        assert case.duration == 3.0 and case.weights == pinflex.path_problems.PAPER_PATH_WEIGHTS[k]
    assert pinflex.paper_case(8, formulation="elastic").weights == pinflex.PathWeights(1, 14, 40)
    with pytest.raises(InputError, match="cases 1 to 8"):
        pinflex.paper_case(9)
    with pytest.raises(InputError, match="formulation must be one of"):
        pinflex.paper_case(5, formulation="rigid")


def test_branch_candidates_cover_the_elbow_patterns(problem):
    labels = [candidate.branch_label() for candidate in problem.branch_problems()]
    assert len(labels) == len(set(labels)) >= 2
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for candidate in problem.branch_problems():
            np.testing.assert_allclose(problem.arm.rigid_tip(candidate.goal.theta),
                                       GOAL.position, atol=1e-10)


def test_hard_torque_limit_is_met_with_the_true_saturation(one_mode_arm):
    """|tau_i| <= 0.5 N m where the unconstrained optimum peaks at 1.8 N m: the continuation
    walks the limit down and the saturation's smoothing to zero."""
    limited = PointToPoint(one_mode_arm, Tip(1.4, 0.0), GOAL, 3.0, Weights(50.0, 1.0, 50.0),
                           torque_limit=0.5)
    solution = pinflex.solve(limited, tol=1e-4, branches=False)
    assert solution.converged, solution.diagnostics
    assert solution.problem.torque_smoothing == 0.0                  # the true saturation
    assert np.all(solution.max_torque <= 0.5 + 1e-6)
    assert np.any(solution.max_torque >= 0.5 - 1e-6)                 # the bound is active
    assert solution.hamiltonian_variation < 1e-4
    np.testing.assert_allclose(solution.rigid_tip[-1], GOAL.position, atol=1e-8)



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
    _, _, h_x, _ = problem.canonical(x[None], costate[None])
    numeric = np.array([(problem.hamiltonian((x + e)[None], costate[None])
                         - problem.hamiltonian((x - e)[None], costate[None]))[0] / (2 * 1e-6)
                        for e in 1e-6 * np.eye(8)])
    np.testing.assert_allclose(h_x[0], numeric, rtol=1e-5, atol=1e-7 * np.abs(numeric).max())


@pytest.mark.slow
def test_paper_case_1_within_both_limits(one_mode_arm):
    """Case 1 breaks the 0.5 rad/s speed limit and the 0.06 N m torque limit unconstrained; with
    both as hard limits it keeps them (torque exactly, speed to the barrier's tolerance)."""
    problem = PointToPoint(one_mode_arm, Tip(1.4, 0.0), GOAL, 3.0,
                           pinflex.problems.PAPER_WEIGHTS[1], torque_limit=0.06, speed_limit=0.5)
    solution = pinflex.solve(problem, tol=1e-4, branches=False)
    assert solution.converged, solution.diagnostics
    assert np.all(solution.max_torque <= 0.06 + 1e-6)
    assert np.all(solution.max_speed <= 0.5 + 1e-4)
    assert solution.problem.torque_smoothing == 0.0
    assert solution.hamiltonian_variation < 1e-4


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
    system = pinflex.pmp.CanonicalSystem(problem)

    def rhs(lam: np.ndarray) -> np.ndarray:
        return system._rhs(np.vstack([x.T, lam.T]), None).T         # (m, 2 n_x)

    numeric = np.empty((5, 16, 8))
    for j in range(8):
        step = np.zeros_like(costate)
        step[:, j] = 1e-6
        numeric[:, :, j] = (rhs(costate + step) - rhs(costate - step)) / 2e-6
    exact = problem.costate_jacobian(x, costate)
    np.testing.assert_allclose(exact, numeric, atol=1e-7 * np.abs(numeric).max())


def test_fun_jac_uses_the_exact_costate_columns(one_mode_arm, rng):
    problem = PointToPoint(one_mode_arm, Tip(1.4, 0.0), GOAL, 3.0, Weights(50.0, 1.0, 50.0))
    y = np.concatenate([rng.normal(0.0, 0.3, (8, 4)), rng.normal(0.0, 0.05, (8, 4))])
    scale = np.abs(rng.normal(1.0, 0.5, 16)) + 0.1
    system = pinflex.pmp.CanonicalSystem(problem, scale)
    jacobian = system.fun_jac(None, y / scale[:, None])[0]
    unscaled = problem.costate_jacobian(y[:8].T, y[8:].T)
    np.testing.assert_allclose(jacobian[:, 8:], np.transpose(unscaled, (1, 2, 0))
                               * scale[None, 8:, None] / scale[:, None, None], rtol=1e-12)
    assert system.counts.jacobian_nodes == 4 * 9                 # state columns only differenced


@pytest.mark.parametrize("seed", ["direct", "branches"])
def test_shared_among_processes_the_solve_is_the_same(problem, seed):
    """The branches' seeds (direct solves or Pontryagin's coarse solves) run side by side and
    large meshes are split among workers: neither may change the answer."""
    serial = pinflex.solve(problem, tol=1e-4, workers=1, seed=seed)
    shared = pinflex.solve(problem, tol=1e-4, workers=2, seed=seed)
    assert serial.converged and shared.converged
    assert shared.branch == serial.branch
    assert shared.cost == pytest.approx(serial.cost, rel=1e-6)
    assert [trial["converged"] for trial in shared.diagnostics["branches"]] == \
        [trial["converged"] for trial in serial.diagnostics["branches"]]


def test_a_neighbouring_solution_warm_starts_the_solve(problem, solution, one_mode_arm):
    neighbour = problem.with_weights(Weights(70.0, 1.0, 40.0))
    warm = pinflex.solve(neighbour, tol=1e-4, guess=solution)
    cold = pinflex.solve(neighbour, tol=1e-4)
    assert warm.converged and cold.converged
    trials = warm.diagnostics["branches"]
    assert [trial["seed_branch"] for trial in trials] == ["warm start"]   # no default guesses
    assert warm.cost == pytest.approx(cold.cost, rel=1e-4)
    other_arm = PointToPoint(pinflex.load_paper_arm(), Tip(1.4, 0.0), GOAL, 3.0,
                             Weights(50.0, 1.0, 50.0))
    with pytest.raises(InputError, match="guess has 8 states"):
        pinflex.solve(other_arm, guess=solution)


def test_a_limit_walk_that_stops_short_is_a_failure(one_mode_arm, monkeypatch):
    """If the continuation cannot bring the limits down to the ones asked for, the solution of
    the looser problem it reached must not pass for a solution of this one."""
    import pinflex.solver as solver

    def stuck(problem, start, tol, max_nodes, say, **options):
        looser = problem.with_torque_limit(2.0 * problem.torque_limit)
        return looser, start, [{"walk": 0.0, "converged": True}]

    monkeypatch.setattr(solver, "_limit_continuation", stuck)
    problem = PointToPoint(one_mode_arm, Tip(1.4, 0.0), GOAL, 3.0, Weights(50.0, 1.0, 50.0),
                           torque_limit=0.05)
    with pytest.warns(pinflex.ConvergenceWarning, match="stopped short of the limits"):
        solution = pinflex.solve(problem, tol=1e-3, branches=False, fallback=False)
    assert not solution.converged
    assert "torque_limit [0.1, 0.1, 0.1] instead of [0.05, 0.05, 0.05]" in \
        solution.diagnostics["failure"]


def test_the_direct_seeds_try_every_branch_and_keep_the_cheapest(problem):
    """seed="direct" (the default): a direct solution from each branch's guess, and
    Pontryagin's solve from the cheapest one; it ends on the branch of that seed."""
    solution = pinflex.solve(problem, tol=1e-4)
    assert solution.converged
    trials = solution.diagnostics["branches"]
    seeds = [trial for trial in trials if trial["seed_branch"].startswith("direct from")]
    assert [trial["seed_branch"] for trial in seeds] == [
        f"direct from {candidate.branch_label()}" for candidate in problem.branch_problems()]
    cheapest = min((trial for trial in seeds if trial["converged"]), key=lambda t: t["cost"])
    assert trials[-1]["seed_branch"] == f"direct collocation ({cheapest['branch']})"
    assert solution.branch == cheapest["branch"]
    # the direct one collocates on 100 intervals only
    assert solution.cost == pytest.approx(cheapest["cost"], rel=5e-3)
    single = pinflex.solve(problem, tol=1e-4, branches=False)
    assert [t["seed_branch"] for t in single.diagnostics["branches"]] == [
        f"direct from {problem.branch_label()}", f"direct collocation ({single.branch})"]


def test_without_a_converged_direct_seed_the_branch_seeds_take_over(problem, monkeypatch):
    import pinflex.solver as solver

    monkeypatch.setattr(solver, "SEED_ITERATIONS", 1)           # no seed can converge
    solution = pinflex.solve(problem, tol=1e-4)
    assert solution.converged
    trials = solution.diagnostics["branches"]
    seeds = [trial for trial in trials if trial["seed_branch"].startswith("direct from")]
    assert seeds and not any(trial["converged"] for trial in seeds)
    pontryagin = trials[len(seeds) + 1:]                        # after the failed warm start
    assert [trial["seed_branch"] for trial in pontryagin] == [
        candidate.branch_label() for candidate in problem.branch_problems()]
    assert solution.cost == pytest.approx(min(t["cost"] for t in pontryagin if t["converged"]),
                                          rel=1e-3)
