"""pinflex.solve, the strategy (pinflex.solvers): seeds, warm starts, continuation, limits,
fallback and failures, on the paper's arm with one mode (fast)."""

from __future__ import annotations

import numpy as np
import pytest

import pinflex
import pinflex.solvers.seeds as seeds_module
import pinflex.solvers.strategy as strategy
from pinflex import InputError, Joints, PointToPoint, Tip, Weights
from pinflex.solvers.outcome import Failure
from pinflex.solvers.records import Stage
from pinflex.solvers.seeds import branch_candidates

GOAL = Tip(1.27, 0.1)


def test_halving_the_tolerance_changes_the_cost_by_less_than_1e_4(problem, solution):
    finer = pinflex.solve(problem, tol=5e-5, branches=False)
    assert finer.converged
    assert abs(finer.cost - solution.cost) < 1e-4 * solution.cost



def test_joint_space_ends_need_no_multipliers(one_mode_arm):
    problem = PointToPoint(one_mode_arm, Joints(0.0, 0.0, 0.0), Joints(-0.5, 0.2, 0.7), 2.0,
                           Weights(1e3, 1.0, 1.0))
    assert problem.n_parameters == 0
    solution = pinflex.solve(problem, tol=1e-4)
    assert solution.converged
    np.testing.assert_allclose(solution.x[-1, :3], [-0.5, 0.2, 0.7], atol=1e-8)
    assert solution.hamiltonian_variation < 1e-4


def test_a_failed_solve_says_so(problem):
    with pytest.warns(pinflex.ConvergenceWarning):
        failed = pinflex.solve(problem, tol=1e-4, branches=False, coarse_max_nodes=120,
                               max_nodes=150, fallback=False)
    assert not failed.converged and not failed.metrics()["converged"]
    assert failed.diagnostics["failure_kind"] in (Failure.NO_BRANCH, Failure.REFINEMENT)
    if failed.diagnostics["failure_kind"] == Failure.REFINEMENT:
        refinement = failed.diagnostics["refinement"]
        assert not refinement["success"] and refinement["n_nodes"] <= 150



def test_hard_torque_limit_is_met_with_the_true_saturation(one_mode_arm):
    """|tau_i| <= 0.5 N m where the unconstrained optimum peaks at 1.8 N m: the continuation
    walks the limit down and the saturation's smoothing to zero."""
    limited = PointToPoint(one_mode_arm, Tip(1.4, 0.0), GOAL, 3.0, Weights(50.0, 1.0, 50.0),
                           torque_limit=0.5)
    solution = pinflex.solve(limited, tol=1e-4, branches=False)
    assert solution.converged, solution.diagnostics
    assert solution.relaxation.torque.smoothing == 0.0                  # the true saturation
    assert np.all(solution.max_torque <= 0.5 + 1e-6)
    assert np.any(solution.max_torque >= 0.5 - 1e-6)                 # the bound is active
    assert solution.hamiltonian_variation < 1e-4
    np.testing.assert_allclose(solution.rigid_tip[-1], GOAL.position, atol=1e-8)




@pytest.mark.slow
def test_paper_case_1_within_both_limits(one_mode_arm):
    """Case 1 breaks the 0.5 rad/s speed limit and the 0.06 N m torque limit unconstrained; with
    both as hard limits it keeps them (torque exactly, speed to the barrier's tolerance)."""
    problem = PointToPoint(one_mode_arm, Tip(1.4, 0.0), GOAL, 3.0,
                           pinflex.paper.cases.PAPER_WEIGHTS[1], torque_limit=0.06, speed_limit=0.5)
    solution = pinflex.solve(problem, tol=1e-4, branches=False)
    assert solution.converged, solution.diagnostics
    assert np.all(solution.max_torque <= 0.06 + 1e-6)
    assert np.all(solution.max_speed <= 0.5 + 1e-4)
    assert solution.relaxation.torque.smoothing == 0.0
    assert solution.hamiltonian_variation < 1e-4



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
    assert [trial["stage"] for trial in trials] == [Stage.WARM_START]   # no default guesses
    assert warm.cost == pytest.approx(cold.cost, rel=1e-4)
    other_arm = PointToPoint(pinflex.load_paper_arm(), Tip(1.4, 0.0), GOAL, 3.0,
                             Weights(50.0, 1.0, 50.0))
    with pytest.raises(InputError, match="guess has 8 states"):
        pinflex.solve(other_arm, guess=solution)


def test_a_limit_walk_that_stops_short_is_a_failure(one_mode_arm, monkeypatch):
    """If the continuation cannot bring the limits down to the ones asked for, the solution of
    the looser problem it reached must not pass for a solution of this one."""
    def stuck(canonical, target, start, tol, max_nodes, say, **options):
        looser = target.with_limits(2.0 * target.torque_limit, 0.0, None, 1.0, 1.0)
        return canonical.relaxed(looser), start, [{"walk": 0.0, "converged": True}]

    monkeypatch.setattr(strategy, "limit_continuation", stuck)
    problem = PointToPoint(one_mode_arm, Tip(1.4, 0.0), GOAL, 3.0, Weights(50.0, 1.0, 50.0),
                           torque_limit=0.05)
    with pytest.warns(pinflex.ConvergenceWarning):
        solution = pinflex.solve(problem, tol=1e-3, branches=False, fallback=False)
    assert not solution.converged
    assert solution.diagnostics["failure_kind"] == Failure.LIMITS_SHORT
    reached = solution.diagnostics["limits_reached"]
    np.testing.assert_array_equal(reached["torque_limit"], [0.1, 0.1, 0.1])
    assert reached["speed_limit"] is None


def test_the_direct_seeds_try_every_branch_and_keep_the_cheapest(problem):
    """seed="direct" (the default): a direct solution from each branch's guess, and
    Pontryagin's solve from the cheapest one; it ends on the branch of that seed."""
    solution = pinflex.solve(problem, tol=1e-4)
    assert solution.converged
    trials = solution.diagnostics["branches"]
    seeds = [trial for trial in trials if trial["stage"] == Stage.DIRECT_SEED]
    assert [trial["start_branch"] for trial in seeds] == [
        candidate.branch_label() for candidate in branch_candidates(problem)]
    cheapest = min((trial for trial in seeds if trial["converged"]), key=lambda t: t["cost"])
    assert trials[-1]["stage"] == Stage.FROM_DIRECT_SEED
    assert trials[-1]["start_branch"] == cheapest["branch"] == solution.branch
    # the direct one collocates on 100 intervals only
    assert solution.cost == pytest.approx(cheapest["cost"], rel=5e-3)
    single = pinflex.solve(problem, tol=1e-4, branches=False)
    assert [(t["stage"], t["start_branch"]) for t in single.diagnostics["branches"]] == [
        (Stage.DIRECT_SEED, problem.branch_label()), (Stage.FROM_DIRECT_SEED, single.branch)]


def test_without_a_converged_direct_seed_the_branch_seeds_take_over(problem, monkeypatch):
    monkeypatch.setattr(seeds_module, "SEED_ITERATIONS", 1)     # no seed can converge
    solution = pinflex.solve(problem, tol=1e-4)
    assert solution.converged
    trials = solution.diagnostics["branches"]
    seeds = [trial for trial in trials if trial["stage"] == Stage.DIRECT_SEED]
    assert seeds and not any(trial["converged"] for trial in seeds)
    pontryagin = [trial for trial in trials if trial["stage"] == Stage.BRANCH_SEED]
    assert [trial["start_branch"] for trial in pontryagin] == [
        candidate.branch_label() for candidate in branch_candidates(problem)]
    assert solution.cost == pytest.approx(min(t["cost"] for t in pontryagin if t["converged"]),
                                          rel=1e-3)


@pytest.mark.slow
@pytest.mark.parametrize("name, start, goal, n_modes", [
    ("deluca_two_link", pinflex.Joints(0.0, 0.0), pinflex.Joints(np.pi / 4, 0.3), None),
    ("three_link_two_flexible", pinflex.Tip(1.2, 0.0), pinflex.Tip(0.9, 0.4), 1),   # for time
])
def test_both_methods_solve_the_arms_of_several_flexible_links(name, start, goal, n_modes):
    """Pontryagin's solution keeps H constant (the problem is autonomous) and direct collocation
    reaches the same cost to its discretisation error, on arms whose links 1 and 2 (De Luca and
    Siciliano's) or 2 and 3 (a redundant arm: tip ends on the self-motion manifold) bend."""
    arm = pinflex.FlexibleArm.from_urdf(pinflex.bundled_model(name), n_modes=n_modes)
    problem = pinflex.PointToPoint(arm, start, goal, 2.0, pinflex.Weights(1e4, 1.0, 1.0))
    solution = pinflex.solve(problem)
    assert solution.converged and solution.method == "pontryagin"
    assert np.ptp(solution.hamiltonian) < 1e-6 * abs(solution.hamiltonian).max()
    assert np.abs(solution.deflections).max(axis=0).min() > 1e-4       # every link bends
    direct = pinflex.solve_direct(problem)
    assert direct.converged
    assert direct.cost == pytest.approx(solution.cost, rel=1e-2)
