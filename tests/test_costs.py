"""Running-cost terms (pinflex.ocp.costs): every term's gradients against differences, the
weighted sum, and a user's own term (examples/keep_out.py) through both methods."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import pinflex
from pinflex import InputError
from pinflex.io.serialisation import problem_to_dict
from pinflex.methods.pontryagin import Pontryagin
from pinflex.methods.pontryagin.barrier import JointBarrier, SpeedBarrier
from pinflex.ocp import (
    CostSum,
    CostTerm,
    Evaluation,
    JointLimit,
    JointSpeed,
    SpeedLimit,
    TermDerivatives,
    TipDeflection,
    TipTracking,
    TorqueEffort,
    WeightedTerm,
)
from pinflex.paper.cases import paper_path

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "keep_out.py"


def _example():
    spec = importlib.util.spec_from_file_location("keep_out_example", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


KEEP_OUT = _example()


def _points(arm: pinflex.FlexibleArm, rng: np.random.Generator, m: int = 6) -> Evaluation:
    x = np.column_stack([rng.uniform(-0.8, 0.8, (m, arm.n_joints)),
                         rng.normal(0.0, 0.01, (m, arm.n_modes)),
                         rng.normal(0.0, 0.3, (m, arm.n_joints)),
                         rng.normal(0.0, 0.05, (m, arm.n_modes))])
    tau = rng.normal(0.0, 0.5, (m, arm.n_joints))
    return Evaluation(arm, arm.create_data(), x, tau, rng.uniform(0.2, 2.8, m))


def _terms(arm: pinflex.FlexibleArm) -> dict[str, CostTerm]:
    # the keep-out disc sits where some of the random tips fall, so that its gradient is tested
    # inside the disc, not only where it is zero
    return {"deflection": TipDeflection(), "torque": TorqueEffort(), "speed": JointSpeed(),
            "tracking": TipTracking(paper_path()),
            "speed_barrier": SpeedBarrier(SpeedLimit(np.full(arm.n_joints, 0.5), 1e-2, 10.0)),
            "joint_barrier": JointBarrier(JointLimit.between(-0.7, 0.7, arm.n_joints, 1e-2, 10.0)),
            "keep_out": KEEP_OUT.KeepOut((1.3, 0.3), 0.6)}


@pytest.mark.parametrize("name", ["deflection", "torque", "speed", "tracking", "speed_barrier",
                                  "joint_barrier", "keep_out"])
def test_term_gradients_match_central_differences(paper_arm, rng, name):
    term = _terms(paper_arm)[name]
    points = _points(paper_arm, rng)
    d = term.calc_diff(points)
    np.testing.assert_array_equal(d.value, term.calc(points))
    assert np.any(d.value > 0.0)                            # the term is active at the points
    step = 1e-6
    for i in range(paper_arm.nx):
        shift = np.zeros_like(points.x)
        shift[:, i] = step
        plus = term.calc(Evaluation(paper_arm, points.data, points.x + shift, points.tau, points.t))
        minus = term.calc(Evaluation(paper_arm, points.data, points.x - shift, points.tau,
                                     points.t))
        np.testing.assert_allclose(d.state[:, i], (plus - minus) / (2 * step), rtol=1e-5,
                                   atol=1e-7 * max(1.0, np.abs(d.state).max()))
    for j in range(paper_arm.n_joints):
        shift = np.zeros_like(points.tau)
        shift[:, j] = step
        plus = term.calc(Evaluation(paper_arm, points.data, points.x, points.tau + shift, points.t))
        minus = term.calc(Evaluation(paper_arm, points.data, points.x, points.tau - shift,
                                     points.t))
        numeric = (plus - minus) / (2 * step)
        analytic = np.zeros_like(numeric) if d.torque is None else d.torque[:, j]
        np.testing.assert_allclose(analytic, numeric, rtol=1e-6, atol=1e-9)
    assert term.depends_on_torque == (d.torque is not None)


def test_tracking_time_partial_matches_differences(paper_arm, rng):
    term = TipTracking(paper_path())
    points = _points(paper_arm, rng)
    h = 1e-6

    def at(t: np.ndarray) -> np.ndarray:
        return term.calc(Evaluation(paper_arm, points.data, points.x, points.tau, t))

    np.testing.assert_allclose(term.time_partial(points),
                               (at(points.t + h) - at(points.t - h)) / (2 * h), rtol=1e-6)


def test_the_sum_weighs_and_names_its_terms(paper_arm, rng):
    costs = CostSum((WeightedTerm("deflection", 3.0, TipDeflection()),
                     WeightedTerm("torque", 2.0, TorqueEffort())))
    points = _points(paper_arm, rng)
    values, state, torque = costs.calc_diff(points)
    np.testing.assert_allclose(values["deflection"], 3.0 * points.phi.sum(axis=1) ** 2)
    np.testing.assert_allclose(torque, 4.0 * points.tau)
    np.testing.assert_allclose(state, 3.0 * TipDeflection().calc_diff(points).state)
    assert costs.torque_weight == 2.0 and costs.torque_separable
    assert costs.with_weights({"torque": 5.0}).weights == {"deflection": 3.0, "torque": 5.0}
    with pytest.raises(InputError, match="unique"):
        costs.with_term("torque", 1.0, TorqueEffort())
    with pytest.raises(InputError, match="no cost term"):
        costs.with_weights({"speed": 1.0})
    with pytest.raises(InputError, match="finite number >= 0"):
        costs.with_term("speed", -1.0, JointSpeed())
    with pytest.raises(InputError, match="CostTerm"):
        costs.with_term("speed", 1.0, "speed")


class QuarticTorque(CostTerm):
    """sum tau_i^4: a term Pontryagin's closed-form minimiser cannot take, direct collocation can."""

    depends_on_torque = True

    def calc(self, points: Evaluation) -> np.ndarray:
        return np.sum(points.tau**4, axis=1)

    def calc_diff(self, points: Evaluation) -> TermDerivatives:
        return TermDerivatives(self.calc(points), np.zeros_like(points.x), 4.0 * points.tau**3)


def test_a_term_in_the_torque_other_than_its_square_is_for_direct_collocation_only(one_mode_arm):
    problem = pinflex.paper_case(4, one_mode_arm).with_cost("quartic", 1.0, QuarticTorque())
    with pytest.raises(InputError, match="direct collocation"):
        Pontryagin(problem)
    direct = pinflex.solve_direct(problem, 50, tol=1e-6)
    assert direct.converged and direct.cost_terms["quartic"] > 0.0


def test_a_users_term_keeps_the_problem_and_adds_itself(one_mode_arm):
    case = pinflex.paper_case(4, one_mode_arm)
    problem = KEEP_OUT.keep_out_problem(one_mode_arm)
    assert type(problem) is type(case)
    np.testing.assert_array_equal(problem.goal.theta, case.goal.theta)
    assert list(problem.costs.weights) == ["deflection", "torque", "speed", "keep_out"]
    assert problem.weights == case.weights                   # the paper's three keep theirs
    with pytest.raises(InputError, match="no file description"):
        problem_to_dict(problem)                 # never written without the term


def test_a_users_term_is_solved_alike_by_both_methods(one_mode_arm):
    """The keep-out disc sits on the free optimum's tip path (it passes within 0.1 mm of the
    centre): both methods detour round it, and their J agree to 0.5 %."""
    problem = KEEP_OUT.keep_out_problem(one_mode_arm)
    term = problem.costs.term("keep_out")
    free = pinflex.solve(pinflex.paper_case(4, one_mode_arm), tol=1e-4, branches=False)
    pontryagin = pinflex.solve(problem, tol=1e-4, branches=False)
    direct = pinflex.solve_direct(problem, 200)
    assert pontryagin.converged and direct.converged

    def closest(solution: object) -> float:
        tip = one_mode_arm.elastic_tip_batch(solution.x[:, :one_mode_arm.nq])[0]
        return float(np.min(np.linalg.norm(tip - term.centre, axis=1)))

    assert closest(free) < 0.2 * term.radius
    assert closest(pontryagin) > 0.97 * term.radius and closest(direct) > 0.97 * term.radius
    assert direct.cost == pytest.approx(pontryagin.cost, rel=5e-3)
    assert pontryagin.cost > free.cost
    assert pontryagin.hamiltonian_variation < 1e-4
