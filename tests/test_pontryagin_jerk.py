"""The joint jerk as the control (pinflex.ocp.jerk, pinflex.methods.pontryagin.jerk): the
problem's sizes, the canonical system against differences of its Hamiltonian, the exact costate
columns, the rest ends' u = 0, and an optimum under gravity that starts and ends at the holding
torque, so that holding the motion's own final torque keeps the arm still."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import central_difference

import pinflex
from pinflex import InputError, Joints, PointToPoint, Tip, Weights
from pinflex.io.serialisation import problem_from_dict, problem_to_dict
from pinflex.methods.pontryagin import CanonicalSystem, JerkPontryagin, Pontryagin
from pinflex.model.simulation import simulate
from pinflex.ocp.statics import holding_torque

START, GOAL = Joints(-0.5, 0.3), Joints(0.2, 0.6)


@pytest.fixture(scope="module")
def vertical() -> pinflex.FlexibleArm:
    return pinflex.FlexibleArm.from_urdf(pinflex.bundled_model("two_link_vertical"))


def problems(vertical: pinflex.FlexibleArm, one_mode_arm: pinflex.FlexibleArm) -> list:
    """Under gravity with joint ends; the paper's arm with a tip goal and a speed barrier."""
    return [PointToPoint(vertical, START, GOAL, 2.0).with_jerk(1e-2),
            PointToPoint(one_mode_arm, Tip(1.4, 0.0), Tip(1.27, 0.1), 3.0,
                         Weights(50.0, 1.0, 50.0), speed_limit=0.4).with_jerk(0.3)]


def random_point(canonical: Pontryagin, rng: np.random.Generator, m: int = 4
                 ) -> tuple[np.ndarray, np.ndarray]:
    """States X = [x, u] near the guess's scale and costates [lambda, mu], (m, n_X) each."""
    ns, nj = canonical.n_state, canonical.arm.n_joints
    x = rng.normal(0.0, 0.3, (m, ns))
    x[:, nj:canonical.arm.nq] *= 1e-2                        # modal coordinates are small
    return x, rng.normal(0.0, 0.05, (m, ns))


def test_the_jerk_problem_has_u_as_a_state_and_keeps_its_weight(vertical):
    problem = PointToPoint(vertical, START, GOAL, 2.0)
    smooth = problem.with_jerk(1e-3)
    assert (problem.n_state, smooth.n_state) == (vertical.nx, vertical.nx + vertical.n_joints)
    assert smooth.n_control == problem.n_control == vertical.n_joints
    assert type(Pontryagin(smooth)) is JerkPontryagin and type(Pontryagin(problem)) is Pontryagin
    canonical = Pontryagin(smooth)
    assert type(canonical.relaxed(canonical.relaxation)) is JerkPontryagin
    assert smooth.with_jerk(None).n_state == vertical.nx
    assert problem_from_dict(problem_to_dict(smooth)).jerk.weight == 1e-3
    assert problem_from_dict(problem_to_dict(problem)).jerk is None
    for weight in (0.0, -1.0, float("nan"), "small"):
        with pytest.raises(InputError, match="jerk weight"):
            problem.with_jerk(weight)


def test_the_jerk_control_refuses_what_its_minimiser_cannot_take(vertical):
    """tau is a function of the state: a torque limit is no clip of the control any more."""
    limited = PointToPoint(vertical, START, GOAL, 2.0, torque_limit=10.0).with_jerk(1e-3)
    with pytest.raises(InputError, match="direct collocation"):
        Pontryagin(limited)


@pytest.mark.parametrize("index", [0, 1])
def test_the_costate_equation_is_the_state_gradient_of_the_hamiltonian(vertical, one_mode_arm,
                                                                       rng, index):
    """-dLambda/dt = dH/dX at fixed v; v* = -mu / (2 w_j) minimises H, which is quadratic in v:
    H(v* + d) - H(v*) = w_j |d|^2."""
    canonical = Pontryagin(problems(vertical, one_mode_arm)[index])
    x, costate = random_point(canonical, rng)
    v, _, h_x, _ = canonical.canonical(x, costate)
    for k in range(len(x)):
        numeric = central_difference(lambda z, k=k: canonical.hamiltonian_at(
            z[None], v[k:k + 1], costate[k:k + 1]), x[k])[0]
        np.testing.assert_allclose(h_x[k], numeric, rtol=1e-6,
                                   atol=1e-7 * np.abs(numeric).max())
    step = rng.normal(0.0, 3.0, v.shape)
    rise = canonical.hamiltonian_at(x, v + step, costate) - canonical.hamiltonian_at(x, v, costate)
    weight = canonical.problem.jerk.weight
    np.testing.assert_allclose(rise, weight * np.sum(step**2, axis=1), rtol=1e-6)


@pytest.mark.parametrize("index", [0, 1])
def test_the_exact_costate_columns_match_differences(vertical, one_mode_arm, rng, index):
    canonical = Pontryagin(problems(vertical, one_mode_arm)[index])
    x, costate = random_point(canonical, rng)
    system = CanonicalSystem(canonical)
    numeric = np.stack([central_difference(
        lambda lam, k=k: system._rhs(np.concatenate([x[k], lam])[:, None], None)[:, 0],
        costate[k]) for k in range(len(x))])
    exact = canonical.costate_jacobian(x, costate)
    np.testing.assert_allclose(exact, numeric, atol=1e-7 * np.abs(numeric).max())


def test_the_rest_ends_hold_u_at_zero(vertical, one_mode_arm):
    """2 n_X + n_p conditions; u(0) and u(T) enter as themselves, the arm's conditions as
    without the jerk."""
    for problem in problems(vertical, one_mode_arm):
        canonical, plain = Pontryagin(problem), Pontryagin(problem.with_jerk(None))
        _, y, p = pinflex.methods.guesses.initial_guess(problem, 11)
        ns, nx, nj = canonical.n_state, problem.arm.nx, problem.arm.n_joints
        y[nx:ns, 0], y[nx:ns, -1] = 0.1 + np.arange(nj), -0.2 - np.arange(nj)
        residual = canonical.boundary_residual(y[:ns, 0], y[ns:, 0], y[:ns, -1], y[ns:, -1], p)
        assert residual.size == 2 * ns + problem.n_parameters
        own = plain.boundary_residual(y[:nx, 0], y[ns:ns + nx, 0], y[:nx, -1],
                                      y[ns:ns + nx, -1], p)
        np.testing.assert_array_equal(residual[:own.size], own)
        np.testing.assert_array_equal(residual[own.size:], np.concatenate(
            [y[nx:ns, 0], y[nx:ns, -1]]))


def held_drift(arm: pinflex.FlexibleArm, x: np.ndarray, tau: np.ndarray) -> tuple[float, float]:
    """The largest joint drift (rad) and deflection change (m) in 2 s from the state x under
    the constant torque tau."""
    nj, nq = arm.n_joints, arm.nq
    held = simulate(arm, x[:nq], x[nq:], 2.0, torque=lambda t, q, dq: tau)
    return (float(np.max(np.abs(held.q[:, :nj] - x[:nj]))),
            float(np.max(np.abs(held.deflections - arm.deflection_matrix @ x[nj:nq]))))


@pytest.mark.slow
def test_the_jerk_optimum_starts_and_ends_at_the_holding_torque(vertical, tmp_path):
    """Under gravity, with u = dddtheta's rate as the control, tau(0) and tau(T) are the holding
    torques: holding the motion's own end torques keeps the arm still for 2 s on either side
    (issue 14's check); H is constant; the two methods agree on an optimum; a saved solution
    reloads."""
    problem = PointToPoint(vertical, START, GOAL, 2.0).with_jerk(1e-2)
    solution = pinflex.solve(problem)
    assert solution.converged and solution.method == "pontryagin", solution.summary()
    assert solution.hamiltonian_variation < 1e-8
    assert np.all(np.abs(solution.u[[0, -1]]) < 1e-12)
    for k, theta in ((0, START.angles), (-1, GOAL.angles)):
        np.testing.assert_allclose(solution.tau[k], holding_torque(vertical, np.asarray(theta)),
                                   rtol=1e-9)
        drift, change = held_drift(vertical, solution.x[k], solution.tau[k])
        assert drift < 1e-8 and change < 1e-8
    assert np.max(np.abs(solution.end_torque_jumps)) < 1e-9
    # The problem has two local optima: the default solve finds J = 96.4277, and IPOPT on 400
    # intervals started from it (its barrier moves the iterate at first) may stay there or
    # leave for the other, J = 95.3100 (casadi 3.8.2's does; its seed on 100 intervals reaches
    # 95.34). Whichever IPOPT settles on, Pontryagin's principle started from it must find
    # the same optimum: the methods agree on an optimum, not on which one a start leads to.
    direct = pinflex.solve_direct(problem, 400, guess=solution)
    assert direct.converged
    again = pinflex.solve(problem, guess=direct)
    assert again.converged and again.hamiltonian_variation < 1e-8, again.summary()
    assert direct.cost == pytest.approx(again.cost, rel=1e-5)
    assert solution.cost_terms["jerk"] > 0.0
    loaded = pinflex.load_solution(solution.save(tmp_path / "jerk"))
    assert loaded.cost == pytest.approx(solution.cost, rel=1e-12)
    np.testing.assert_allclose(loaded.jerk, solution.jerk, rtol=1e-12, atol=1e-12)


@pytest.mark.slow
def test_a_free_tip_goal_meets_the_direct_optimum_over_its_manifold(one_mode_arm):
    """At a tip goal the joint angles are free on the self-motion manifold: the transversality
    conditions (unchanged by u = 0) give the same end angles and J as direct collocation,
    whose NLP optimises over the manifold itself."""
    problem = PointToPoint(one_mode_arm, Tip(1.4, 0.0), Tip(1.27, 0.1), 3.0,
                           Weights(50.0, 1.0, 50.0)).with_jerk(1e-3)
    solution = pinflex.solve(problem)
    assert solution.converged and solution.method == "pontryagin"
    assert solution.hamiltonian_variation < 1e-8
    direct = pinflex.solve_direct(problem, 200, guess=solution)
    assert direct.converged
    assert direct.cost == pytest.approx(solution.cost, rel=1e-6)
    # 4.7e-10 apart; the guess's inverse kinematics lies 8e-7 from them
    np.testing.assert_allclose(direct.theta[-1], solution.theta[-1], atol=1e-8)
    assert np.max(np.abs(solution.tau[[0, -1]])) < 1e-12     # no gravity: the hold is no torque
