"""pinflex.Solution (pinflex.results): what a solve returns meets the necessary conditions,
its measures and files, on the paper's arm with one mode (fast)."""

from __future__ import annotations

import numpy as np
import pytest

import pinflex
from pinflex import Tip
from pinflex.methods.pontryagin import Pontryagin

GOAL = Tip(1.27, 0.1)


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
    h0 = Pontryagin(problem).hamiltonian_at(x, u, costate)
    for j in range(3):
        step = np.zeros_like(u)
        step[:, j] = 1e-3
        plus, minus = (Pontryagin(problem).hamiltonian_at(x, u + s, costate) for s in (step, -step))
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



def test_save_and_load_give_the_same_solution(solution, tmp_path):
    path = solution.save(tmp_path / "case")
    loaded = pinflex.load_solution(path)
    np.testing.assert_array_equal(loaded.x, solution.x)
    np.testing.assert_allclose(loaded.tau, solution.tau, rtol=1e-12, atol=1e-15)
    assert loaded.cost == pytest.approx(solution.cost, rel=1e-12)
    assert loaded.metrics()["max_deflection_mm"] == solution.metrics()["max_deflection_mm"]
    assert loaded.converged and loaded.branch == solution.branch
    assert loaded.problem.weights == solution.problem.weights




def _drawn(problem: pinflex.Problem, theta: np.ndarray, dtheta: np.ndarray) -> pinflex.Solution:
    """A Solution (not an optimum) with the given joint angles and speeds, (n_t, N), modes at rest."""
    arm = problem.arm
    x = np.zeros((len(theta), arm.nx))
    x[:, :arm.n_joints], x[:, arm.nq:arm.nq + arm.n_joints] = theta, dtheta
    return pinflex.Solution(problem, np.linspace(0.0, problem.duration, len(theta)), x,
                            np.zeros_like(x), np.zeros(problem.n_parameters), converged=True)


def test_speeds_beyond_the_urdfs_limit_are_violations_and_noticed(problem):
    limit = problem.arm.velocity_limit                                  # the URDF's 0.5 rad/s
    speeds = np.zeros((11, 3))
    speeds[5, 1] = limit[1] + 0.3
    beyond = _drawn(problem, np.zeros((11, 3)), speeds)
    np.testing.assert_allclose(beyond.metrics()["speed_violation_rad_s"], [0.0, 0.3, 0.0])
    assert "joint 2 by 0.3 rad/s" in beyond.limit_notice()
    assert "joint 1" not in beyond.limit_notice()
    within = _drawn(problem, np.zeros((11, 3)), 0.5 * speeds)
    assert within.metrics()["speed_violation_rad_s"] == [0.0, 0.0, 0.0]
    assert "speed" not in (within.limit_notice() or "")


def test_angles_of_continuous_joints_are_reported_wrapped(one_link_arm, paper_arm, problem):
    assert one_link_arm.continuous.tolist() == [True]                  # no <limit> in its URDF
    assert paper_arm.continuous.tolist() == [False, False, False]      # revolute, +-2 pi
    np.testing.assert_allclose(one_link_arm.wrap_angles([1.5 * np.pi, -np.pi, np.pi, 0.5]),
                               [-0.5 * np.pi, np.pi, np.pi, 0.5])
    np.testing.assert_allclose(paper_arm.wrap_angles([4.0, -4.0, 0.1]), [4.0, -4.0, 0.1])
    turning = pinflex.PointToPoint(one_link_arm, pinflex.Joints(7.0), pinflex.Joints(4.0), 1.0,
                                   pinflex.Weights(1.0, 1.0, 1.0))
    theta = np.linspace(7.0, 4.0, 11)[:, None]
    metrics = _drawn(turning, theta, np.full_like(theta, -3.0)).metrics()
    assert metrics["initial_joint_angles_rad"] == pytest.approx([7.0 - 2 * np.pi])
    assert metrics["final_joint_angles_rad"] == pytest.approx([4.0 - 2 * np.pi])
    bent = _drawn(problem, np.full((11, 3), 4.0), np.zeros((11, 3))).metrics()
    assert bent["final_joint_angles_rad"] == pytest.approx([4.0, 4.0, 4.0])   # revolute: as is
