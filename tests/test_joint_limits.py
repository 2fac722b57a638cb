"""Joint-angle limits (pinflex.ocp.constraints.JointLimit) in both methods: bounds in direct
collocation, barriers in Pontryagin's principle (in the running cost and at a free end), walked
in by the limit continuation; on the paper's case 4 with theta_3 <= 0.6 rad, where the free
optimum ends at 0.75 rad."""

from __future__ import annotations

import numpy as np
import pytest

import pinflex
from pinflex import InputError, Joints, PointToPoint, Tip, Weights
from pinflex.io.serialisation import problem_from_dict, problem_to_dict

UPPER = 0.6


@pytest.fixture(scope="module")
def limited(one_mode_arm) -> pinflex.Problem:
    return pinflex.paper_case(4, one_mode_arm).with_joint_limits(-np.pi, [np.pi, np.pi, UPPER])


@pytest.fixture(scope="module")
def direct(limited) -> pinflex.DirectSolution:
    return pinflex.solve_direct(limited, 200)


@pytest.fixture(scope="module")
def pontryagin(limited) -> pinflex.Solution:
    return pinflex.solve(limited, tol=1e-4, branches=False)


def test_the_free_optimum_breaks_the_limit(p2p_solution):
    assert p2p_solution.theta[:, 2].max() > UPPER + 0.1


def test_direct_collocation_holds_the_limits_as_bounds(direct, p2p_solution):
    assert direct.converged
    assert direct.x[:, 2].max() <= UPPER + 1e-7
    assert direct.x[-1, 2] == pytest.approx(UPPER, abs=1e-6)          # it binds at the goal
    assert direct.cost > p2p_solution.cost


def test_pontryagin_holds_them_and_agrees_with_direct(pontryagin, direct, limited):
    assert pontryagin.converged, pontryagin.diagnostics
    violation = pontryagin.metrics()["joint_violation_rad"]
    assert max(violation) < 1e-5 and violation == pontryagin.limit_violations()["joints"].tolist()
    assert pontryagin.theta[-1, 2] == pytest.approx(UPPER, abs=1e-4)
    assert pontryagin.cost == pytest.approx(direct.cost, rel=5e-3)
    assert pontryagin.hamiltonian_variation < 1e-4
    joints = pontryagin.relaxation.joints                             # at the problem's limits
    np.testing.assert_allclose(joints.upper, limited.constraints.joints.upper, rtol=1e-12)
    assert pontryagin.problem is not None and pontryagin.problem.joint_limits is not None
    np.testing.assert_allclose(pontryagin.rigid_tip[-1], [1.27, 0.1], atol=1e-8)


def test_a_limited_solution_and_problem_survive_save_and_load(pontryagin, tmp_path):
    assert problem_from_dict(problem_to_dict(pontryagin.problem)).joint_limits[1][2] == UPPER
    loaded = pinflex.load_solution(pontryagin.save(tmp_path / "limited"))
    assert loaded.cost == pytest.approx(pontryagin.cost, rel=1e-12)
    assert loaded.relaxation.joints.barrier == pontryagin.relaxation.joints.barrier


def test_bad_joint_limits_are_refused(one_mode_arm):
    goal = Tip(1.27, 0.1)
    with pytest.raises(InputError, match="lower < upper"):
        pinflex.paper_case(4, one_mode_arm).with_joint_limits(0.5, 0.5)
    with pytest.raises(InputError, match="3 of them"):
        pinflex.paper_case(4, one_mode_arm).with_joint_limits([0.0, 0.1], 1.0)
    with pytest.raises(InputError, match="outside the joint limits"):
        PointToPoint(one_mode_arm, Joints(0.0, 0.0, 0.0), Joints(0.5, 0.2, 0.9), 2.0,
                     Weights(1.0, 1.0, 1.0), joint_limits=(-1.0, 0.8))
    with pytest.raises(InputError, match=r"\(lower, upper\)"):
        PointToPoint(one_mode_arm, Tip(1.4, 0.0), goal, 3.0, joint_limits=0.5)
