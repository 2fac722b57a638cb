"""The point-to-point problem (pinflex.ocp.point_to_point) and its ends, on the paper's arm with
one mode."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import pinflex
from pinflex import InputError, Joints, PointToPoint, Tip, Weights
from pinflex.methods.pontryagin import Pontryagin
from pinflex.ocp import JointEnd, Pose, TipEnd
from pinflex.solvers.seeds import branch_candidates

GOAL = Tip(1.27, 0.1)


def test_stretched_start_is_fixed_in_joint_space_and_the_goal_is_free(problem):
    assert isinstance(problem.start, JointEnd) and problem.start.pose is Pose.STRETCHED
    assert problem.start.singular
    np.testing.assert_array_equal(problem.start.theta, np.zeros(3))
    assert isinstance(problem.goal, TipEnd) and problem.n_parameters == 2
    # 4n boundary conditions for 4n unknowns, plus the 2 multipliers
    residual = Pontryagin(problem).boundary_residual(np.zeros(8), np.zeros(8), np.zeros(8), np.zeros(8),
                                         np.zeros(2))
    assert residual.size == 2 * problem.n_state + problem.n_parameters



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
        assert case.duration == 3.0 and case.weights == pinflex.paper.cases.PAPER_WEIGHTS[k]
        assert isinstance(case.start, JointEnd) and isinstance(case.goal, TipEnd)
    assert pinflex.paper_case(4).weights == Weights(50.0, 1.0, 50.0)
    for k in (5, 6, 7, 8):
        case = pinflex.paper_case(k, formulation="elastic")
        assert case.duration == 3.0 and case.weights == pinflex.paper.cases.PAPER_PATH_WEIGHTS[k]
    assert pinflex.paper_case(8, formulation="elastic").weights == pinflex.PathWeights(1, 14, 40)
    with pytest.raises(InputError, match="cases 1 to 8"):
        pinflex.paper_case(9)
    with pytest.raises(InputError, match="formulation must be one of"):
        pinflex.paper_case(5, formulation="rigid")


def test_branch_candidates_cover_the_elbow_patterns(problem):
    labels = [candidate.branch_label() for candidate in branch_candidates(problem)]
    assert len(labels) == len(set(labels)) >= 2
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for candidate in branch_candidates(problem):
            np.testing.assert_allclose(problem.arm.rigid_tip(candidate.goal.theta),
                                       GOAL.position, atol=1e-10)




def test_a_problem_composed_by_hand_is_the_point_to_point_one(one_mode_arm, rng):
    """The kinds only compose parts: the same parts, put together by hand, give the same
    canonical system."""
    from pinflex.ocp import CostSum, JointSpeed, TipDeflection, TorqueEffort, WeightedTerm
    from pinflex.ocp.ends import resolve_end

    kind = PointToPoint(one_mode_arm, Tip(1.4, 0.0), GOAL, 3.0, Weights(50.0, 1.0, 50.0))
    start = resolve_end(one_mode_arm, Tip(1.4, 0.0), "start", np.zeros(3))
    goal = resolve_end(one_mode_arm, GOAL, "goal", start.theta)
    costs = CostSum((WeightedTerm("deflection", 50.0, TipDeflection()),
                     WeightedTerm("torque", 1.0, TorqueEffort()),
                     WeightedTerm("speed", 50.0, JointSpeed())))
    composed = pinflex.Problem(one_mode_arm, start, goal, 3.0, costs)
    assert composed.weights == {"deflection": 50.0, "torque": 1.0, "speed": 50.0}
    x, costate = rng.normal(0.0, 0.1, (5, 8)), rng.normal(0.0, 0.05, (5, 8))
    ours, theirs = Pontryagin(kind), Pontryagin(composed)
    for a, b in zip(ours.canonical(x, costate), theirs.canonical(x, costate)):
        np.testing.assert_array_equal(a, b)
    ends = (np.zeros(8), np.zeros(8), x[0], costate[0], np.array([0.1, 0.2]))
    np.testing.assert_array_equal(ours.boundary_residual(*ends), theirs.boundary_residual(*ends))
    with pytest.raises(InputError, match="torque term of positive weight"):
        pinflex.Problem(one_mode_arm, start, goal, 3.0, costs.with_weights({"torque": 0.0}))
