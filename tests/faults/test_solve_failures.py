"""Issue 13, classes 1 and 2: a solve never crashes, ends within its time limit, and returns the
result that exists.

Class 1: problems whose stages fail numerically (a duration of 1e300 s or 1e-9 s, a singular
Schur complement, non-finite values from the model, IPOPT's callbacks failing) return
``converged = False`` with the reason, and a solve that runs into ``time_limit`` stops there.
Class 2: where Pontryagin's solve fails but the direct fallback converged, that solution is
returned, labelled ``method == "direct"``, with Pontryagin's failure beside it.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
import pytest

import pinflex
from pinflex import PointToPoint, Tip, Weights
from pinflex.methods.direct import HermiteSimpson
from pinflex.methods.direct.ipopt import run_ipopt
from pinflex.methods.pontryagin import Pontryagin, solve_canonical
from pinflex.methods.pontryagin import canonical as canonical_module
from pinflex.methods.pontryagin.canonical import STATUS_NUMERICAL_FAILURE, STATUS_TIME_LIMIT
from pinflex.paper.cases import paper_path
from pinflex.solvers import fallback, strategy
from pinflex.solvers.outcome import Failure
from pinflex.solvers.records import Stage

GOAL = Tip(1.27, 0.1)


def _problem(arm, duration: float, **limits) -> PointToPoint:
    return PointToPoint(arm, Tip(1.4, 0.0), GOAL, duration, Weights(50.0, 1.0, 50.0), **limits)


def _failed_quietly(problem, **options) -> pinflex.Solution:
    """Solve, expecting a ConvergenceWarning and no other warning (no numpy overflow noise)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        solution = pinflex.solve(problem, tol=1e-3, **options)
    kinds = {type(w.message) for w in caught}
    assert kinds == {pinflex.ConvergenceWarning}, [str(w.message)[:200] for w in caught]
    assert not solution.converged
    return solution


# ---------------------------------------------------------------- class 1: never a crash
def test_an_absurdly_long_duration_fails_cleanly(one_mode_arm):
    """duration = 1e300 s: the collocation's squares overflow (before: 64 numpy warnings, then
    an error about an x the user never passed)."""
    solution = _failed_quietly(_problem(one_mode_arm, 1e300), branches=False)
    assert solution.diagnostics["failure_kind"] == Failure.NO_BRANCH
    assert np.isfinite(solution.x).all()


def test_an_absurdly_short_duration_fails_cleanly(one_mode_arm):
    """duration = 1e-9 s (before: LinAlgError from a pool worker after 186 s)."""
    solution = _failed_quietly(_problem(one_mode_arm, 1e-9), branches=False, time_limit=120.0)
    assert solution.diagnostics["failure_kind"] in (Failure.NO_BRANCH, Failure.TIME_LIMIT)


def test_a_singular_schur_complement_in_a_stage_is_a_failed_stage(one_mode_arm, monkeypatch):
    """A LinAlgError raised inside solve_bvp's evaluations (as the limit continuation of a
    0.05 s move under a 0.06 N m torque limit met one: a singular Schur complement B_u) ends
    that stage with its status, not the solve."""
    def singular(fun, *args, **options):
        raise np.linalg.LinAlgError("Singular matrix")

    monkeypatch.setattr(canonical_module, "solve_bvp", singular)
    solution = _failed_quietly(_problem(one_mode_arm, 3.0), branches=False, seed="branches",
                               workers=1, fallback=False)
    assert solution.diagnostics["failure_kind"] == Failure.NO_BRANCH
    trial = solution.diagnostics["branches"][-1]
    assert not trial["converged"]
    assert f"status {STATUS_NUMERICAL_FAILURE}" in trial["result"]


def test_non_finite_values_from_the_model_fail_the_stage(one_mode_arm):
    """The model refuses non-finite states with a NonFiniteError; inside solve_bvp that is a
    diverging iterate, so the stage fails with its status."""
    canonical = Pontryagin(_problem(one_mode_arm, 3.0))
    t = np.linspace(0.0, 3.0, 11)
    y = np.zeros((2 * canonical.n_state, t.size))
    y[0, 5] = np.nan
    result = solve_canonical(canonical, t, y, np.zeros(canonical.n_parameters), tol=1e-3)
    assert not result.success and result.status == STATUS_NUMERICAL_FAILURE
    assert result.interpolant(np.array([0.0, 3.0])).shape == (2 * canonical.n_state, 2)


def test_ipopt_callbacks_that_fail_give_a_failed_run(one_mode_arm):
    """A failing evaluation inside IPOPT is NaN to IPOPT and the reason in the stats."""
    nlp = HermiteSimpson(_problem(one_mode_arm, 3.0), 10)
    nlp.constraints = lambda z: (_ for _ in ()).throw(np.linalg.LinAlgError("Singular matrix"))
    z, _, stats = run_ipopt(nlp, nlp.initial_guess(), 1e-8, 50, False)
    assert not stats["success"]
    assert "LinAlgError" in stats["evaluation_failure"]
    assert z.shape == (nlp.n_variables,)


def test_the_time_limit_stops_a_solve_where_it_is(problem):
    """A solve that cannot finish in its time_limit stops at it, says so, and returns (without
    the fallback, whose converged direct seed would otherwise be the answer)."""
    start = time.monotonic()
    solution = _failed_quietly(problem, time_limit=0.3, fallback=False)
    elapsed = time.monotonic() - start
    assert solution.diagnostics["failure_kind"] == Failure.TIME_LIMIT
    assert solution.diagnostics["time_limit"] == 0.3
    # the bound: the limit, plus one evaluation of the stage running, plus building the result
    assert elapsed < 0.3 + 5.0


def test_a_stage_at_the_time_limit_stops_with_its_status(problem):
    from pinflex.methods import deadline

    canonical = Pontryagin(problem)
    from pinflex.methods.guesses import initial_guess

    t, y, p = initial_guess(problem)
    with deadline.time_limit(1e-9):
        result = solve_canonical(canonical, t, y, p, tol=1e-3)
    assert not result.success and result.status == STATUS_TIME_LIMIT


def test_time_limit_must_be_a_positive_number(problem):
    for bad in (0.0, -1.0, "10", True):
        with pytest.raises(pinflex.InputError, match="time_limit"):
            pinflex.solve(problem, time_limit=bad)


# ---------------------------------------------------------------- class 2: what exists is returned
def test_a_converged_direct_fallback_is_returned_when_pontryagin_cannot_refine(problem,
                                                                              solution):
    """max_nodes too small for Pontryagin's solve: the direct fallback's solution is returned,
    converged, labelled direct, and close to Pontryagin's optimum of the same problem."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", pinflex.ConvergenceWarning)      # it is no failure
        direct = pinflex.solve(problem, tol=1e-4, branches=False, coarse_max_nodes=120,
                               max_nodes=150)
    assert direct.converged and direct.method == "direct"
    assert direct.metrics()["method"] == "direct"
    assert direct.diagnostics["pontryagin_failure"]["kind"] in (Failure.NO_BRANCH,
                                                                Failure.REFINEMENT)
    assert "failure" not in direct.diagnostics
    # the cost recomputed from the direct's own controls: Hermite-Simpson on 100 intervals
    assert direct.cost == pytest.approx(solution.cost, rel=2e-3)
    np.testing.assert_allclose(direct.x[-1, :3], solution.x[-1, :3], atol=2e-3)


def test_a_limit_walk_that_stops_short_returns_the_direct_solution_at_the_limits(
        one_mode_arm, monkeypatch):
    """The user's case of the issue: the continuation to the limits stops short, the direct
    fallback reaches them, Pontryagin's walk from it stops short again: the direct solution,
    which holds the limits, is returned (before: the looser problem's, as a failure)."""
    def stuck(canonical, target, start, tol, max_nodes, say, **options):
        looser = target.with_limits(2.0 * target.torque_limit, 0.0, None, 1.0, 1.0)
        return canonical.relaxed(looser), start, [{"walk": 0.0, "converged": True}]

    def stuck_again(problem, direct, tol, max_nodes, say):
        canonical = Pontryagin(problem)
        failed = solve_canonical(canonical, np.linspace(0.0, problem.duration, 5),
                                 np.full((2 * problem.n_state, 5), np.nan),
                                 np.zeros(problem.n_parameters))
        return (canonical, failed), {"limit_continuation": [], "result": failed.describe()}

    monkeypatch.setattr(strategy, "limit_continuation", stuck)
    monkeypatch.setattr(fallback, "start_at_limits", stuck_again)
    problem = _problem(one_mode_arm, 3.0, torque_limit=0.05)
    solution = pinflex.solve(problem, tol=1e-3, branches=False)
    assert solution.converged and solution.method == "direct"
    assert solution.diagnostics["pontryagin_failure"]["kind"] == Failure.LIMITS_SHORT
    assert np.max(solution.limit_violations()["torque"]) < 1e-6
    assert np.max(np.abs(solution.tau)) == pytest.approx(0.05, rel=1e-3)   # the limit is active


def test_a_direct_solution_survives_its_file(problem, tmp_path):
    """Saved and loaded, a solution by direct collocation is still one: the same controls,
    cost and label."""
    direct = pinflex.solve_direct(problem, 40)
    solution = pinflex.Solution.from_direct(direct, {"note": "from the fallback"})
    assert solution.cost == pytest.approx(direct.cost, rel=1e-9)
    np.testing.assert_allclose(solution.tau, direct.tau, atol=1e-10)
    loaded = pinflex.load_solution(solution.save(tmp_path / "direct"))
    assert loaded.method == "direct" and loaded.converged == direct.converged
    np.testing.assert_array_equal(loaded.u, solution.u)
    assert loaded.cost == solution.cost


def test_the_command_line_reports_a_direct_result_as_such(monkeypatch, tmp_path, capsys):
    """`pinflex solve`: the direct fallback's solution is written, the exit status is 0 and
    stderr says by which method and why Pontryagin's did not converge."""
    from pinflex.app import cli

    def stuck(canonical, target, start, tol, max_nodes, say, **options):
        looser = target.with_limits(2.0 * target.torque_limit, 0.0, None, 1.0, 1.0)
        return canonical.relaxed(looser), start, [{"walk": 0.0, "converged": True}]

    def no_pontryagin(problem, direct, tol, max_nodes, say):
        raise np.linalg.LinAlgError("Singular matrix")

    monkeypatch.setattr(strategy, "limit_continuation", stuck)
    monkeypatch.setattr(fallback, "start_at_limits", no_pontryagin)
    file = tmp_path / "limited.toml"
    file.write_text('kind = "point_to_point"\nduration = 3.0\nstart = { tip = [1.4, 0.0] }\n'
                    'goal = { tip = [1.27, 0.1] }\ntorque_limit = 0.05\n'
                    '[arm]\nmodel = "paper_arm"\nn_modes = 1\n'
                    '[weights]\nw_phi = 50.0\nw_tau = 1.0\nw_v = 50.0\n')
    status = cli.main(["solve", str(file), "--tol", "1e-3", "--single-branch", "--no-html",
                       "-q", "--out", str(tmp_path / "out")])
    assert status == 0
    loaded = pinflex.load_solution(tmp_path / "out" / "limited.npz")
    assert loaded.converged and loaded.method == "direct"
    assert "direct collocation" in capsys.readouterr().err


@pytest.mark.parametrize("make", [
    lambda arm: _problem(arm, 1e-300),
    lambda arm: pinflex.PathConstrained(arm, paper_path(start_angle=0.05),
                                        pinflex.PathWeights(1.0, 14.0, 40.0),
                                        constraint_rate=1e300),
])
def test_a_problem_that_overflows_at_its_own_guess_is_refused_at_once(one_mode_arm, make):
    """No stage can start where the initial guess itself overflows: an InputError before any
    work, naming the scales to check (before: the failure's own Solution raised again)."""
    start = time.monotonic()
    with pytest.raises(pinflex.InputError) as info:
        pinflex.solve(make(one_mode_arm), tol=1e-3)
    assert "initial guess" in str(info.value) and "duration" in str(info.value)
    assert time.monotonic() - start < 5.0


def test_a_converged_direct_seed_is_returned_when_pontryagin_fails(one_mode_arm, monkeypatch):
    """The direct seed of a problem without limits is a solution of it: where Pontryagin's
    stages and the fallback fail (here, stand-ins that fail), it is returned, labelled."""
    nan_guess = np.full((2 * 8, 5), np.nan)

    def failed_warm_start(canonical, guess, tol, max_nodes):
        return solve_canonical(canonical, np.linspace(0.0, 3.0, 5), nan_guess,
                               np.zeros(canonical.n_parameters))

    def no_rescue(problem, tol, max_nodes, say):
        with pytest.warns(pinflex.ConvergenceWarning):
            direct = pinflex.solve_direct(problem, 10, max_iterations=1)
        return fallback.Rescue(direct, None, {"direct": direct.summary()})

    monkeypatch.setattr(strategy, "warm_start", failed_warm_start)
    monkeypatch.setattr(strategy, "direct_rescue", no_rescue)
    monkeypatch.setattr(strategy, "_branch_seeds", lambda *args: None)
    problem = _problem(one_mode_arm, 3.0)
    solution = pinflex.solve(problem, tol=1e-3, branches=False)
    assert solution.converged and solution.method == "direct"
    seed = solution.diagnostics["branches"][0]
    assert seed["stage"] == Stage.DIRECT_SEED and seed["converged"]
    assert solution.cost == pytest.approx(seed["cost"], rel=1e-9)


def test_seed_workers_past_the_time_limit_are_stopped():
    """A worker stuck in one long step (an IPOPT iteration of a large arm, here a sleep) past
    the time limit is stopped by its parent, and the stage ends at the limit."""
    from pinflex.methods import deadline
    from pinflex.solvers.seeds import STOP_GRACE, in_processes

    start = time.monotonic()
    with deadline.time_limit(0.5), pytest.raises(deadline.TimeLimitReached):
        in_processes(time.sleep, [(30.0,), (30.0,)], 2)
    assert time.monotonic() - start < 0.5 + STOP_GRACE + 2.0
