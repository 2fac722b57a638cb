"""Rest means rest, under gravity (issue 14, item 1): optimal motions of arms in a vertical plane
start and end at equilibria, held by the holding torque before 0 and after T, by both methods;
a tip end's transversality is the stationarity of the optimal cost over its rest manifold."""

from __future__ import annotations

import numpy as np
import pytest
from test_statics import three_link_vertical

import pinflex
from pinflex import Joints, PointToPoint, Tip, Weights
from pinflex.model.simulation import simulate
from pinflex.ocp.statics import holding_torque, static_deflection, static_rest

START, GOAL = Joints(-0.5, 0.3), Joints(0.2, 0.6)


@pytest.fixture(scope="module")
def vertical_problem() -> PointToPoint:
    arm = pinflex.FlexibleArm.from_urdf(pinflex.bundled_model("two_link_vertical"))
    return PointToPoint(arm, START, GOAL, 2.0)


def assert_held_at_rest(arm: pinflex.FlexibleArm, x: np.ndarray) -> None:
    """x is an equilibrium: the beam at phi_s, R1(x, 0) = 0, and 2 s under the constant holding
    torque tau_s(theta) (before 0, or after T) move neither the joints nor the beam."""
    nj, nq = arm.n_joints, arm.nq
    assert np.max(np.abs(x[nq:])) < 1e-12
    assert np.max(np.abs(x[nj:nq] - static_deflection(arm, x[:nj]))) < 1e-12
    assert np.max(np.abs(arm.acceleration_control(x, np.zeros(nj))[0])) < 1e-9
    hold = holding_torque(arm, x[:nj])
    held = simulate(arm, x[:nq], x[nq:], 2.0, torque=lambda t, q, dq: hold)
    assert np.max(np.abs(held.q[:, :nj] - x[:nj])) < 1e-8                  # rad
    deflections = arm.deflection_matrix @ x[nj:nq]                        # every link's, m
    assert np.max(np.abs(held.deflections - deflections)) < 1e-8


def ends_of(solution) -> tuple[np.ndarray, np.ndarray]:
    return solution.x[0], solution.x[-1]


def test_the_direct_solution_starts_and_ends_held_at_rest(vertical_problem):
    arm = vertical_problem.arm
    solution = pinflex.solve_direct(vertical_problem, 20)
    assert solution.converged
    for x in ends_of(solution):
        assert_held_at_rest(arm, x)


def test_several_flexible_links_start_and_end_held_at_rest():
    """De Luca and Siciliano's arm in a vertical plane: both links sag at rest, link 2 riding
    link 1's deformed tip (the static deflection solves nonlinear modal rows)."""
    arm = pinflex.FlexibleArm.from_urdf(pinflex.bundled_model("deluca_two_link"),
                                        gravity=(0.0, -9.81, 0.0))
    problem = PointToPoint(arm, Joints(-0.3, 0.4), Joints(0.3, 0.2), 2.0, Weights(1e3, 1.0, 1.0))
    solution = pinflex.solve_direct(problem, 20)
    assert solution.converged
    for x in ends_of(solution):
        assert np.abs(arm.deflection_matrix @ x[2:6]).min() > 1e-3         # both links sag
        assert_held_at_rest(arm, x)


@pytest.mark.slow
def test_the_pontryagin_solution_starts_and_ends_held_at_rest(vertical_problem):
    solution = pinflex.solve(vertical_problem)
    assert solution.converged and solution.method == "pontryagin"
    arm = vertical_problem.arm
    for x in ends_of(solution):
        assert_held_at_rest(arm, x)
    # the torque steps at the ends are what u = ddtheta puts there: tau(0) - tau_s = B_u u(0)
    _, tau0, _, slope = arm.acceleration_control_affine_batch(solution.x[[0, -1]])
    steps = np.einsum("kij,kj->ki", slope, solution.u[[0, -1]])
    assert np.max(np.abs(solution.end_torque_jumps - steps)) < 1e-9
    assert np.max(np.abs(solution.holding_torques - tau0)) < 1e-9


@pytest.mark.slow
def test_a_tip_end_is_stationary_over_its_rest_manifold(tmp_path):
    """A 3-link vertical arm with its goal a tip position: the optimum's end angles theta* on
    the self-motion manifold make the optimal cost J(theta_T) of the same motion with the goal
    fixed in joint space stationary. Re-solved at theta(e), e = -h, 0, h along the manifold:

    - J(theta*) is the tip end's J;
    - the slope of J by differences is below a quarter of lambda_phi^T S t, the slope that the
      paper's condition lambda_theta = zeta^T nu (without S) would leave there;
    - each joint-end solution's own sensitivity dJ/de = -(lambda_theta + S^T lambda_phi)(T) . t(e)
      (t = d theta / d e, the manifold's tangent) integrates to J(h) - J(-h) (Simpson's rule)
      and its change to J's second difference (t(e), not t(0): the manifold is curved and
      J's gradient zeta^T nu across it is not zero)."""
    arm = three_link_vertical(tmp_path, n_modes=1)     # one mode: the same conditions, faster
    start, reference = Joints(-1.0, 0.6, 0.4), np.array([-0.3, 0.5, 0.7])
    tip = arm.rigid_tip(reference)
    weights = Weights(1e4, 1.0, 1.0)
    free = pinflex.solve(PointToPoint(arm, start, Tip(*tip), 2.0, weights, goal_angles=reference),
                         tol=1e-8, branches=False)
    assert free.converged
    theta, nj, nq = free.theta[-1], arm.n_joints, arm.nq
    normal = np.linalg.svd(arm.tip_jacobian(theta))[2][-1]        # null space of zeta

    def on_manifold(step: float) -> np.ndarray:
        q = theta + step * normal
        for _ in range(20):
            q = q - np.linalg.pinv(arm.tip_jacobian(q)) @ (arm.rigid_tip(q) - tip)
        return q

    def sensitivity(solution, step: float) -> float:
        q, costate = solution.theta[-1], solution.costate[-1]
        tangent = (on_manifold(step + 1e-5) - on_manifold(step - 1e-5)) / 2e-5
        slope = static_rest(arm, q).slope[0]
        return float(-(costate[:nj] + slope.T @ costate[nj:nq]) @ tangent)

    h = 0.02
    cost, slopes = {}, {}
    for step in (-h, 0.0, h):
        problem = PointToPoint(arm, start, Joints(*on_manifold(step)), 2.0, weights)
        guess = pinflex.Solution(problem, free.t, free.x, free.costate, np.zeros(0), False)
        fixed = pinflex.solve(problem, tol=1e-8, guess=guess, branches=False)
        assert fixed.converged
        cost[step], slopes[step] = fixed.cost, sensitivity(fixed, step)
    assert abs(cost[0.0] - free.cost) < 1e-9 * free.cost
    slope = (cost[h] - cost[-h]) / (2 * h)
    costate = free.costate[-1]
    paper_slope = float(costate[nj:nq] @ static_rest(arm, theta).slope[0] @ normal)
    assert abs(slope) < 0.25 * abs(paper_slope)
    simpson = h / 3.0 * (slopes[-h] + 4.0 * slopes[0.0] + slopes[h])
    second = cost[h] + cost[-h] - 2.0 * cost[0.0]
    assert second > 0.0                                            # a minimum
    assert abs(simpson - (cost[h] - cost[-h])) < 0.01 * second
    assert abs(0.5 * h * (slopes[h] - slopes[-h]) - second) < 0.05 * second
